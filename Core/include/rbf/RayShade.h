// SPDX-License-Identifier: BSD-3-Clause
// The ray caster's shading of a sample: Phong lighting from the analytic gradient and the
// gradient-opacity factor. Part of RayCast.h; include that.
#pragma once

#include "rbf/RayMarch.h"

namespace rbf
{
namespace detail
{

struct RayShade
{
  Vec3 viewWorld; // unit, towards the eye
};

/// Phong shading with two-sided lighting (VTK's default for volumes) of colour c.
RBF_HOSTDEV RBF_INLINE void shadeColor(const RenderParams& p, Vec3 gradOct, Vec3 view, float* r,
  float* g, float* b)
{
  Vec3 n = make_vec3(gradOct.x * p.octreeScale.x, gradOct.y * p.octreeScale.y,
    gradOct.z * p.octreeScale.z);
  float len = vlength(n);
  float kd = 0.0f, ks = 0.0f;
  if (len > 0.0f)
  {
    n = n * (1.0f / len);
    float nl = dot(n, p.lightDirection);
    kd = fabsf(nl);
    Vec3 h = p.lightDirection + view;
    float hl = vlength(h);
    if (hl > 0.0f && p.specular > 0.0f)
    {
      float nh = fabsf(dot(n, h)) / hl;
      ks = powf(nh, p.specularPower);
    }
  }
  float s = p.ambient + p.diffuse * kd;
  float sp = p.specular * ks;
  *r = *r * s + sp;
  *g = *g * s + sp;
  *b = *b * s + sp;
  *r = *r > 1.0f ? 1.0f : *r;
  *g = *g > 1.0f ? 1.0f : *g;
  *b = *b > 1.0f ? 1.0f : *b;
}

/// The gradient-opacity factor of a sample whose octree-space gradient is gradOct.
RBF_HOSTDEV RBF_INLINE float gradientOpacityFactor(const RenderParams& p, Vec3 gradOct)
{
  Vec3 n = make_vec3(gradOct.x * p.octreeScale.x, gradOct.y * p.octreeScale.y,
    gradOct.z * p.octreeScale.z);
  float x = vlength(n) * p.gradientScale;
  if (!(x > 0.0f)) // also catches NaN
    x = 0.0f;
  if (x > static_cast<float>(GradientTableSize - 1))
    x = static_cast<float>(GradientTableSize - 1);
  int i = static_cast<int>(x);
  if (i > GradientTableSize - 2)
    i = GradientTableSize - 2;
  const float f = x - static_cast<float>(i);
  const float* e = p.gradientOpacityTable + i;
  return e[0] + f * (e[1] - e[0]);
}

} // namespace detail
} // namespace rbf
