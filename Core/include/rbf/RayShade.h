// SPDX-License-Identifier: BSD-3-Clause
// The ray caster's shading of a sample: its gradient (central differences over one voxel or
// the analytic one, RenderParams::normal), VTK's Phong lighting and the gradient-opacity
// factor. Part of RayCast.h; include that.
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

/// One light's diffuse (kd) and specular (ks) factors at unit normal n, as
/// vtkEncodedGradientShader computes them: n.l where positive, (n.h)^power where also n.h > 0.001.
RBF_HOSTDEV RBF_INLINE void lightFactors(
  const RenderParams& p, Vec3 n, Vec3 view, Vec3 light, float* kd, float* ks)
{
  *kd = 0.0f;
  *ks = 0.0f;
  const float nl = dot(n, light);
  if (nl > 0.0f)
  {
    *kd = nl;
    const Vec3 h = light + view;
    const float hl = vlength(h);
    const float nh = hl > 0.0f ? dot(n, h) / hl : 0.0f;
    if (nh > 0.001f && p.specular > 0.0f)
      *ks = powf(nh, p.specularPower);
  }
}

/**
 * Phong shading of colour c as VTK's volume mappers shade (vtkEncodedGradientShader, two-sided
 * lighting): the normal is turned towards the viewer, then colour x (ambient la + the sum over
 * the lights of diffuse ld max(n.l, 0)) + the sum of specular ls (n.h)^power where n.l > 0 and
 * n.h > 0.001; a zero gradient gets the ambient term alone.
 */
RBF_HOSTDEV RBF_INLINE void shadeColor(const RenderParams& p, Vec3 gradOct, Vec3 view, float* r,
  float* g, float* b)
{
  Vec3 n = make_vec3(gradOct.x * p.octreeScale.x, gradOct.y * p.octreeScale.y,
    gradOct.z * p.octreeScale.z);
  const float len = vlength(n);
  Vec3 dsum = make_vec3(0.0f, 0.0f, 0.0f), ssum = dsum;
  if (len > 0.0f)
  {
    n = n * ((dot(n, view) < 0.0f ? -1.0f : 1.0f) / len);
    float kd, ks;
    lightFactors(p, n, view, p.lightDirection, &kd, &ks);
    dsum = p.lightDiffuse * kd;
    ssum = p.lightSpecular * ks;
    for (int i = 0; i < p.moreLightCount; ++i)
    {
      const RenderParams::Light& l = p.moreLights[i];
      lightFactors(p, n, view, l.direction, &kd, &ks);
      dsum = dsum + l.diffuse * kd;
      ssum = ssum + l.specular * ks;
    }
  }
  const float outR = *r * (p.ambient * p.lightAmbient.x + p.diffuse * dsum.x) + p.specular * ssum.x;
  const float outG = *g * (p.ambient * p.lightAmbient.y + p.diffuse * dsum.y) + p.specular * ssum.y;
  const float outB = *b * (p.ambient * p.lightAmbient.z + p.diffuse * dsum.z) + p.specular * ssum.z;
  *r = outR > 1.0f ? 1.0f : outR;
  *g = outG > 1.0f ? 1.0f : outG;
  *b = outB > 1.0f ? 1.0f : outB;
}

/**
 * The gradient (octree units) that shades the sample at u evaluated at depth `level` and
 * that gradient opacity reads, as p.normal defines it. CentralDifference: per axis
 * (F(u + h e) - F(u - h e)) / 2h with h = p.normalStep (one voxel), F the exact value-only
 * evaluation (evaluateBlend, no early out).
 */
template <int Blend, int Mode>
RBF_HOSTDEV RBF_INLINE Vec3 shadingGradient(
  const RenderParams& p, RayEval<Blend, Mode>& ev, Vec3 u, int level)
{
  Vec3 g = make_vec3(0.0f, 0.0f, 0.0f);
  if (p.normal == NormalMode::CentralDifference)
  {
    const Vec3 h = p.normalStep;
    const float fx0 = ev.offsetValue(p.tree, 0, make_vec3(u.x - h.x, u.y, u.z), level);
    const float fx1 = ev.offsetValue(p.tree, 1, make_vec3(u.x + h.x, u.y, u.z), level);
    const float fy0 = ev.offsetValue(p.tree, 2, make_vec3(u.x, u.y - h.y, u.z), level);
    const float fy1 = ev.offsetValue(p.tree, 3, make_vec3(u.x, u.y + h.y, u.z), level);
    const float fz0 = ev.offsetValue(p.tree, 4, make_vec3(u.x, u.y, u.z - h.z), level);
    const float fz1 = ev.offsetValue(p.tree, 5, make_vec3(u.x, u.y, u.z + h.z), level);
    return make_vec3(
      (fx1 - fx0) * (0.5f / h.x), (fy1 - fy0) * (0.5f / h.y), (fz1 - fz0) * (0.5f / h.z));
  }
  ev.value(p.tree, u, level, &g);
  return g;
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
