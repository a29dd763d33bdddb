// SPDX-License-Identifier: BSD-3-Clause
// The composite ray: its march over the visited samples, the shading of one sample and
// front-to-back compositing, split so that a backend may run them as separate passes (the
// CUDA wavefront, Core/cuda/CudaWavefront.cu) or as one loop (castRayComposite). Part of
// RayCast.h; include that.
#pragma once

#include "rbf/RayMarch.h"
#include "rbf/RayShade.h"

namespace rbf
{
namespace detail
{

/// Where a composite march stands between two visited samples: all a ray caster that stops
/// the march and resumes it later (the CUDA wavefront, Core/cuda/CudaWavefront.cu) keeps.
struct CompositeMarch
{
  int k;             // the next lattice index the march considers
  float noSkipUntil; // the node skip test cannot succeed before this t (see the march)
  bool jumped;       // an empty-space jump since the last visited sample
};

RBF_HOSTDEV RBF_INLINE CompositeMarch compositeMarchStart(const RenderParams& p, const RaySetup& s)
{
  CompositeMarch m;
  const int k = static_cast<int>(ceilf(divRn(s.t0, p.sampleDistance) - s.jit));
  m.k = nextMember(p, k, s.jit, s.t0);
  m.noSkipUntil = -1.0f;
  m.jumped = false;
  return m;
}

/**
 * The composite march of one ray from m.k on: empty-space skipping (skip grid, node bounds)
 * and cropping decide which lattice samples are visited, and each one is handed to
 * visit(u, t, k, next, level, afterJump), which returns false to stop the march (then m.k =
 * next: a later call resumes with the following sample). k..next-1 are the base steps the
 * sample stands for (LOD's integer step ratio); afterJump: an empty-space jump came since the
 * previous visited sample. Returns true when the ray's end was reached. Which samples are
 * visited depends on positions and bounds only, never on what visit computed.
 */
template <int Blend, int Mode, typename Visit>
RBF_HOSTDEV RBF_INLINE bool marchComposite(const RenderParams& p, const RaySetup& s,
  RayEval<Blend, Mode>& ev, CompositeMarch& m, Visit&& visit)
{
  const float step = p.sampleDistance;
  const int depthMax = p.maxLevel < p.tree.levels - 1 ? p.maxLevel : p.tree.levels - 1;
  CompositeSkip skip;
  skip.lo = p.visibleLo;
  skip.hi = p.visibleHi;
  int k = m.k;
  while (true)
  {
    float t = (static_cast<float>(k) + s.jit) * step;
    if (t > s.t1)
    {
      m.k = k;
      return true;
    }
    Vec3 u = s.start + t * s.dir;
    if (p.skipEmpty)
    {
      // The skip grid first (one load): finer than the node cells where the octree stops
      // early, e.g. the air next to a surface inside a coarse leaf.
      const float tg = gridJump(p, u, s.dir, t, s.t0, depthMax, skip);
      if (tg >= 0.0f)
      {
        k = memberAfterExit(p, tg, k, s.jit, s.t0);
        m.jumped = true;
        continue;
      }
    }
    // The skip test depends only on the cells on the sample's path: after a failed test it
    // cannot succeed before the deepest of those cells is left.
    if (p.skipEmpty && t >= m.noSkipUntil)
    {
      int cell[3], deepest = 0;
      int d = ev.skippable(p.tree, u, cell, skip, sampleLevel(p, t, s.t0, depthMax), &deepest);
      if (d < 0)
        m.noSkipUntil = t + cellExit(u, s.dir, cell, deepest) - mulRn(1e-4f, step);
      else
      {
        float te = t + cellExit(u, s.dir, cell, d);
        // Levels only fall along the ray: if the exit's is still >= d, so is every skipped one.
        if (sampleLevel(p, te, s.t0, depthMax) >= d)
        {
          k = memberAfterExit(p, te, k, s.jit, s.t0);
          m.jumped = true;
          continue;
        }
      }
    }
    int next = nextMember(p, k + 1, s.jit, s.t0);
    if (!p.cropping || cropVisible(p, u))
    {
      const bool afterJump = m.jumped;
      m.jumped = false;
      if (!visit(u, t, k, next, sampleLevel(p, t, s.t0, depthMax), afterJump))
      {
        m.k = next;
        return false;
      }
    }
    k = next;
  }
}

/**
 * Opacity of the composite sample at u (0: transparent) and, where it is not 0, its colour,
 * shaded with shadingGradient (RayShade.h) when the property shades. withGrad: evaluate value
 * and analytic gradient in one pass (worth it where the sample likely contributes); else the value
 * alone, which may stop early on the tail bounds, and the gradient only if the sample is visible.
 * The value is the same bits either way.
 */
template <int Blend, int Mode>
RBF_HOSTDEV RBF_INLINE float shadeCompositeSample(const RenderParams& p, RayEval<Blend, Mode>& ev,
  Vec3 u, int level, Vec3 view, bool withGrad, float* r, float* g, float* b)
{
  Vec3 grad;
  const bool needGrad = p.shade || p.gradientOpacity;
  // Only the analytic normal comes with the value in one pass.
  withGrad = withGrad && needGrad && p.normal == NormalMode::Analytic;
  // A value-only evaluation may stop once the sample is known to be invisible (the tail
  // bounds; with skipping only, so that skipping off evaluates everything). Gradient
  // opacity only lowers the opacity (its table is in [0, 1]): the scalar test stays exact.
  TailCull cull{ p.visibleLo, p.visibleHi, false };
  float v = ev.value(p.tree, u, level, withGrad ? &grad : nullptr,
    p.skipEmpty && !withGrad ? &cull : nullptr);
  // Opacity and colour from one table position (one division).
  const float pos = cull.culled ? 0.0f : tablePosition(p.tf, v);
  float a = cull.culled ? 0.0f : opacityAt(p.tf, pos);
  if (a > 0.0f)
  {
    if (needGrad && !withGrad)
      grad = shadingGradient(p, ev, u, level);
    if (p.gradientOpacity)
    {
      a *= gradientOpacityFactor(p, grad);
      if (!(a > 0.0f))
        return 0.0f;
    }
    colorAt(p.tf, pos, r, g, b);
    if (p.shade)
      shadeColor(p, grad, view, r, g, b);
  }
  return a;
}

/// A ray's front-to-back composite so far (premultiplied colour, opacity, depth of the first
/// contributing sample or -1).
struct CompositeAccum
{
  float r, g, b, a, depth;
};

/// Composite a visible sample (opacity a > 0) at t standing for base steps k..next-1, once
/// per base step (the paper's integer step ratio); true once the ray may stop.
RBF_HOSTDEV RBF_INLINE bool compositeSample(const RenderParams& p, CompositeAccum& c, float r,
  float g, float b, float a, int k, int next, float t)
{
  if (c.depth < 0.0f)
    c.depth = t;
  for (int i = k; i < next; ++i)
  {
    float w = (1.0f - c.a) * a;
    c.r += w * r;
    c.g += w * g;
    c.b += w * b;
    c.a += w;
  }
  return c.a >= p.earlyTermination;
}

/**
 * The per-ray gradient guess of castRayComposite: the gradient only where the sample likely
 * contributes. After a transparent sample the value alone (most unskipped samples are still
 * transparent), after a contributing one value and gradient in one pass (the next one likely
 * contributes too); a jump over skipped cells starts over. `shade` returns the opacity and,
 * where asked, whether the gradient came with the value (CudaBenchmark --census counts the
 * second evaluations with it).
 */
struct CompositeGradientGuess
{
  bool lastContributed = false;
  template <typename Eval>
  RBF_HOSTDEV RBF_INLINE float shade(const RenderParams& p, Eval& ev, Vec3 u, int level,
    const Vec3& view, bool afterJump, float* r, float* g, float* b, bool* withGradient = nullptr)
  {
    if (afterJump)
      lastContributed = false;
    if (withGradient)
      *withGradient = lastContributed;
    const float a = shadeCompositeSample(p, ev, u, level, view, lastContributed, r, g, b);
    lastContributed = a > 0.0f;
    return a;
  }
};

template <int Blend, int Mode>
RBF_HOSTDEV inline void castRayComposite(const RenderParams& p, int idx, const RaySetup& s)
{
  RayEval<Blend, Mode> ev;
  ev.reset();
  CompositeMarch m = compositeMarchStart(p, s);
  CompositeAccum c{ 0.0f, 0.0f, 0.0f, 0.0f, -1.0f };
  CompositeGradientGuess guess;
  marchComposite(p, s, ev, m, [&](Vec3 u, float t, int k, int next, int level, bool afterJump) {
    float r = 0.0f, g = 0.0f, b = 0.0f;
    const float a = guess.shade(p, ev, u, level, s.viewWorld, afterJump, &r, &g, &b);
    return !(a > 0.0f && compositeSample(p, c, r, g, b, a, k, next, t));
  });
  writePixel(p, idx, c.r, c.g, c.b, c.a, c.depth);
}

} // namespace detail
} // namespace rbf
