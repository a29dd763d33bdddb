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

/**
 * Phong shading of colour c as VTK's volume mappers shade (vtkEncodedGradientShader, two-sided
 * lighting): the normal is turned towards the viewer, then colour x (ambient la + diffuse ld
 * max(n.l, 0)) + specular ls (n.h)^power where n.l > 0 and n.h > 0.001; a zero gradient gets
 * the ambient term alone.
 */
RBF_HOSTDEV RBF_INLINE void shadeColor(const RenderParams& p, Vec3 gradOct, Vec3 view, float* r,
  float* g, float* b)
{
  Vec3 n = make_vec3(gradOct.x * p.octreeScale.x, gradOct.y * p.octreeScale.y,
    gradOct.z * p.octreeScale.z);
  float len = vlength(n);
  float kd = 0.0f, ks = 0.0f;
  if (len > 0.0f)
  {
    n = n * ((dot(n, view) < 0.0f ? -1.0f : 1.0f) / len);
    const float nl = dot(n, p.lightDirection);
    Vec3 h = p.lightDirection + view;
    const float hl = vlength(h);
    if (nl > 0.0f)
    {
      kd = nl;
      const float nh = hl > 0.0f ? dot(n, h) / hl : 0.0f;
      if (nh > 0.001f && p.specular > 0.0f)
        ks = powf(nh, p.specularPower);
    }
  }
  const float d = p.diffuse * kd, sp = p.specular * ks;
  const float outR = *r * (p.ambient * p.lightAmbient.x + d * p.lightDiffuse.x) + sp * p.lightSpecular.x;
  const float outG = *g * (p.ambient * p.lightAmbient.y + d * p.lightDiffuse.y) + sp * p.lightSpecular.y;
  const float outB = *b * (p.ambient * p.lightAmbient.z + d * p.lightDiffuse.z) + sp * p.lightSpecular.z;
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
    return make_vec3((fx1 - fx0) * (0.5f / h.x), (fy1 - fy0) * (0.5f / h.y),
      (fz1 - fz0) * (0.5f / h.z));
  }
  if (p.normal == NormalMode::Coarse)
  {
    const Vec3 h = p.normalStep;
    const float c[3] = { u.x / h.x - 0.5f, u.y / h.y - 0.5f, u.z / h.z - 0.5f };
    int i0[3];
    float t[3];
    for (int a = 0; a < 3; ++a)
    {
      i0[a] = static_cast<int>(floorf(c[a]));
      t[a] = c[a] - static_cast<float>(i0[a]);
    }
    float memo[4][4][4];
    bool have[4][4][4] = {};
    auto F = [&](int i, int j, int k) {
      if (!have[i][j][k])
      {
        memo[i][j][k] = evaluateBlend<Blend>(p.tree,
          make_vec3((static_cast<float>(i0[0] + i - 1) + 0.5f) * h.x,
            (static_cast<float>(i0[1] + j - 1) + 0.5f) * h.y,
            (static_cast<float>(i0[2] + k - 1) + 0.5f) * h.z),
          level, nullptr);
        have[i][j][k] = true;
      }
      return memo[i][j][k];
    };
    float nx = 0, ny = 0, nz = 0;
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 2; ++b)
        for (int cc = 0; cc < 2; ++cc)
        {
          const float w = (a ? t[0] : 1 - t[0]) * (b ? t[1] : 1 - t[1]) * (cc ? t[2] : 1 - t[2]);
          const int i = a + 1, j = b + 1, k = cc + 1;
          float gx = (F(i + 1, j, k) - F(i - 1, j, k)) * (0.5f / h.x) * p.octreeScale.x;
          float gy = (F(i, j + 1, k) - F(i, j - 1, k)) * (0.5f / h.y) * p.octreeScale.y;
          float gz = (F(i, j, k + 1) - F(i, j, k - 1)) * (0.5f / h.z) * p.octreeScale.z;
          const float l = sqrtf(gx * gx + gy * gy + gz * gz);
          if (l > 0)
          {
            nx += w * gx / l;
            ny += w * gy / l;
            nz += w * gz / l;
          }
        }
    return make_vec3(nx / p.octreeScale.x, ny / p.octreeScale.y, nz / p.octreeScale.z);
  }
  if (p.normal == NormalMode::Smoothed)
  {
    evaluateBlendRange<Blend>(p.tree, u, 0, level, &g, 0.0f, nullptr, &p.normalStep);
    return g;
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
