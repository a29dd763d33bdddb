// SPDX-License-Identifier: BSD-3-Clause
// The single-source ray-cast kernel of the paper's section 4: one function castRay() that
// the CPU backend (OpenMP loop over pixels, RenderCPU.cxx) and the CUDA backend (one thread
// per pixel) both call with the same RenderParams. VTK-free, pointer-free POD parameters
// apart from the node buffer and the per-pixel input/output arrays, which each backend points
// at its own memory (host or device).
#pragma once

#include "rbf/Composite.h"
#include "rbf/RayMarch.h"
#include "rbf/RayShade.h"
#include "rbf/RenderParams.h"

namespace rbf
{
namespace detail
{

template <int Blend, int Mode, bool Max>
RBF_HOSTDEV inline void castRayExtremum(const RenderParams& p, int idx, const RaySetup& s)
{
  RayEval<Blend, Mode> ev;
  ev.reset();
  const float step = p.sampleDistance;
  const int depthMax = p.maxLevel < p.tree.levels - 1 ? p.maxLevel : p.tree.levels - 1;
  float best = Max ? -3.0e38f : 3.0e38f, depth = -1.0f;
  bool any = false;
  int k = static_cast<int>(ceilf(divRn(s.t0, step) - s.jit));
  k = nextMember(p, k, s.jit, s.t0);
  while (true)
  {
    float t = (static_cast<float>(k) + s.jit) * step;
    if (t > s.t1)
      break;
    Vec3 u = s.start + t * s.dir;
    if (p.skipEmpty && any)
    {
      int cell[3], d;
      const int here = sampleLevel(p, t, s.t0, depthMax);
      if (Max)
      {
        MaxSkip m;
        m.cur = best;
        d = ev.skippable(p.tree, u, cell, m, here);
      }
      else
      {
        MinSkip m;
        m.cur = best;
        d = ev.skippable(p.tree, u, cell, m, here);
      }
      if (d >= 0 && sampleLevel(p, t + cellExit(u, s.dir, cell, d), s.t0, depthMax) < d)
        d = -1;
      float te = d >= 0 ? t + cellExit(u, s.dir, cell, d) : -1.0f;
      if (te < 0.0f)
      {
        if (Max)
        {
          MaxSkip m;
          m.cur = best;
          te = gridJump(p, u, s.dir, t, s.t0, depthMax, m);
        }
        else
        {
          MinSkip m;
          m.cur = best;
          te = gridJump(p, u, s.dir, t, s.t0, depthMax, m);
        }
      }
      if (te >= 0.0f)
      {
        k = memberAfterExit(p, te, k, s.jit, s.t0);
        continue;
      }
    }
    int next = nextMember(p, k + 1, s.jit, s.t0);
    if (!p.cropping || cropVisible(p, u))
    {
      int level = sampleLevel(p, t, s.t0, depthMax);
      // Once there is an extremum, a sample known not to beat it stops early (the tail
      // bounds; with skipping only, as for the composite).
      TailCull cull{ Max ? best : -3.0e38f, Max ? 3.0e38f : best, false };
      float v = ev.value(p.tree, u, level, nullptr, p.skipEmpty && any ? &cull : nullptr);
      if (!cull.culled && (Max ? v > best : v < best))
      {
        best = v;
        depth = t;
      }
      any = true;
    }
    k = next;
  }
  if (!any)
  {
    writePixel(p, idx, 0, 0, 0, 0, -1.0f);
    return;
  }
  // Opacity and colour from one table position (one division, the same values).
  const float pos = tablePosition(p.tf, best);
  float a = opacityAt(p.tf, pos), r, g, b;
  colorAt(p.tf, pos, &r, &g, &b);
  writePixel(p, idx, r * a, g * a, b * a, a, depth);
}

template <int Blend, int Mode>
RBF_HOSTDEV inline void castRayIso(const RenderParams& p, int idx, const RaySetup& s)
{
  RayEval<Blend, Mode> ev;
  ev.reset();
  const float step = p.sampleDistance;
  const int depthMax = p.maxLevel < p.tree.levels - 1 ? p.maxLevel : p.tree.levels - 1;
  const int nIso = p.isoCount < MaxIsoValues ? p.isoCount : MaxIsoValues;
  float cr = 0.0f, cg = 0.0f, cb = 0.0f, ca = 0.0f, depth = -1.0f;
  IsoSkip skip;
  skip.iso = p.isoValues;
  skip.n = nIso;
  bool havePrev = false;
  float vPrev = 0.0f, tPrev = 0.0f, noSkipUntil = -1.0f;
  // Once the previous sample lies below (above) every iso value, a sample known to stay below
  // (above) them all crosses none: its evaluation may stop early (the tail bounds, with
  // skipping). Such a sample's value is then unknown; should the next sample cross, it is
  // evaluated again in full (same bits), so the crossings are exactly those without it.
  float isoLo = 3.0e38f, isoHi = -3.0e38f;
  for (int i = 0; i < nIso; ++i)
  {
    isoLo = p.isoValues[i] < isoLo ? p.isoValues[i] : isoLo;
    isoHi = p.isoValues[i] > isoHi ? p.isoValues[i] : isoHi;
  }
  int prevSide = 0; // -1: below every iso value, 1: above every one, 0: neither
  bool prevKnown = true;
  Vec3 uPrev = s.start;
  int levelPrev = 0;
  int k = static_cast<int>(ceilf(divRn(s.t0, step) - s.jit));
  k = nextMember(p, k, s.jit, s.t0);
  while (nIso > 0)
  {
    float t = (static_cast<float>(k) + s.jit) * step;
    if (t > s.t1)
      break;
    Vec3 u = s.start + t * s.dir;
    int next = nextMember(p, k + 1, s.jit, s.t0);
    int level = sampleLevel(p, t, s.t0, depthMax);
    bool inCrop = !p.cropping || cropVisible(p, u);
    if (!inCrop)
    {
      havePrev = false;
      k = next;
      continue;
    }
    TailCull cull{ prevSide < 0 ? isoLo : -3.0e38f, prevSide > 0 ? isoHi : 3.0e38f, false };
    const bool mayCull = p.skipEmpty && havePrev && prevSide != 0;
    float v = ev.value(p.tree, u, level, nullptr, mayCull ? &cull : nullptr);
    if (!cull.culled && havePrev && !prevKnown)
      vPrev = ev.value(p.tree, uPrev, levelPrev, nullptr);
    if (havePrev && !cull.culled)
    {
      // Crossings inside (tPrev, t], nearest first (iso values sorted by crossing distance).
      float done = -1.0f;
      for (int pass = 0; pass < nIso; ++pass)
      {
        float bestF = 2.0f;
        int bi = -1;
        for (int i = 0; i < nIso; ++i)
        {
          float iso = p.isoValues[i];
          bool cross = (vPrev < iso && v >= iso) || (vPrev > iso && v <= iso);
          if (!cross)
            continue;
          float f = (iso - vPrev) / (v - vPrev);
          if (f > done && f < bestF)
          {
            bestF = f;
            bi = i;
          }
        }
        if (bi < 0)
          break;
        done = bestF;
        float tc = tPrev + bestF * (t - tPrev);
        Vec3 uc = s.start + tc * s.dir;
        float iso = p.isoValues[bi];
        const float pos = tablePosition(p.tf, iso);
        float a = opacityAt(p.tf, pos);
        if (a > 0.0f)
        {
          float r, g, b;
          colorAt(p.tf, pos, &r, &g, &b);
          if (p.shade)
          {
            shadeColor(p, shadingGradient(p, ev, uc, level), s.viewWorld, &r, &g, &b);
          }
          if (depth < 0.0f)
            depth = tc;
          float w = (1.0f - ca) * a;
          cr += w * r;
          cg += w * g;
          cb += w * b;
          ca += w;
        }
      }
      if (ca >= p.earlyTermination)
        break;
    }
    havePrev = true;
    prevKnown = !cull.culled;
    if (prevKnown) // a culled sample stays on its predecessor's side
    {
      vPrev = v;
      prevSide = v < isoLo ? -1 : (v > isoHi ? 1 : 0);
    }
    tPrev = t;
    uPrev = u;
    levelPrev = level;
    if (p.skipEmpty)
    {
      int cell[3], deepest = 0;
      int d = t >= noSkipUntil ? ev.skippable(p.tree, u, cell, skip, level, &deepest) : -1;
      if (d < 0 && t >= noSkipUntil)
        noSkipUntil = t + cellExit(u, s.dir, cell, deepest) - mulRn(1e-4f, step);
      if (d >= 0 && sampleLevel(p, t + cellExit(u, s.dir, cell, d), s.t0, depthMax) < d)
        d = -1;
      float te = d >= 0 ? t + cellExit(u, s.dir, cell, d) : gridJump(p, u, s.dir, t, s.t0, depthMax, skip);
      if (te >= 0.0f)
      {
        // No crossing inside the cell: resume at the last lattice sample inside it, so the
        // crossing test at the cell exit sees the same pair of samples as without skipping.
        int kn = static_cast<int>(floorf(divRn(te - mulRn(1e-4f, step), step) - s.jit)) + 1;
        const int last = lastMemberBefore(p, kn, k, next, s.jit, s.t0);
        if (last > k)
        {
          k = last;
          continue;
        }
      }
    }
    k = next;
  }
  writePixel(p, idx, cr, cg, cb, ca, depth);
}

} // namespace detail

/// Per-ray evaluator by default: node indices and constants cached on the CPU (a few KB of
/// stack per ray, measured 2x faster); on the GPU the plain descent: there the cache lives
/// in local memory, 1.3-3.3x slower on an H100 (Docs/CUDA.md).
#if defined(__CUDA_ARCH__)
constexpr int DefaultRayCacheMode = detail::RayCacheNone;
#else
constexpr int DefaultRayCacheMode = detail::RayCacheTerms;
#endif

/// castRay for one blend (1, 4, 8) and blend mode known at compile time (what a backend
/// that compiles one copy of the march per frame kind calls; castRay picks it at run time).
template <int Mode, int Blend, BlendMode BM>
RBF_HOSTDEV inline void castRayFixed(const RenderParams& p, int x, int y)
{
  if (x < 0 || y < 0 || x >= p.width || y >= p.height)
    return;
  const int idx = y * p.width + x;
  detail::RaySetup s;
  if (p.tree.nodeCount == 0 || !detail::setupRay(p, x, y, &s))
  {
    detail::writePixel(p, idx, 0, 0, 0, 0, -1.0f);
    return;
  }
  if constexpr (BM == BlendMode::MaximumIntensity)
    detail::castRayExtremum<Blend, Mode, true>(p, idx, s);
  else if constexpr (BM == BlendMode::MinimumIntensity)
    detail::castRayExtremum<Blend, Mode, false>(p, idx, s);
  else if constexpr (BM == BlendMode::Isosurface)
    detail::castRayIso<Blend, Mode>(p, idx, s);
  else
    detail::castRayComposite<Blend, Mode>(p, idx, s);
}

/// The blend mode a frame runs (anything unknown composites, as castRay does).
RBF_HOSTDEV inline BlendMode effectiveBlendMode(const RenderParams& p)
{
  return p.blendMode == BlendMode::MaximumIntensity || p.blendMode == BlendMode::MinimumIntensity ||
      p.blendMode == BlendMode::Isosurface
    ? p.blendMode
    : BlendMode::Composite;
}

/// The blend a frame runs: 1, 4, or 8 for anything else.
RBF_HOSTDEV inline int effectiveBlend(const RenderParams& p)
{
  return p.blend == 1 || p.blend == 4 ? p.blend : 8;
}

namespace detail
{
RBF_HOSTDEV_TEMPLATE_CALLS_ANY
template <int Blend, typename Kind>
RBF_HOSTDEV inline auto withBlendMode(const RenderParams& p, const Kind& kind)
  -> decltype(kind.template run<Blend, BlendMode::Composite>())
{
  switch (effectiveBlendMode(p))
  {
    case BlendMode::MaximumIntensity:
      return kind.template run<Blend, BlendMode::MaximumIntensity>();
    case BlendMode::MinimumIntensity:
      return kind.template run<Blend, BlendMode::MinimumIntensity>();
    case BlendMode::Isosurface:
      return kind.template run<Blend, BlendMode::Isosurface>();
    default:
      return kind.template run<Blend, BlendMode::Composite>();
  }
}

template <int Mode>
struct CastRayKind
{
  const RenderParams& p;
  int x, y;
  template <int Blend, BlendMode BM>
  RBF_HOSTDEV void run() const
  {
    castRayFixed<Mode, Blend, BM>(p, x, y);
  }
};
} // namespace detail

/**
 * The one place a frame's run-time blend and blend mode become compile-time ones: returns
 * kind.run<Blend, BM>() for effectiveBlend(p) and effectiveBlendMode(p). castRay and the CPU
 * backend's tile table (Core/src/RenderTiles.h) both go through it, so they cannot disagree
 * on which copy of the march a frame runs.
 */
RBF_HOSTDEV_TEMPLATE_CALLS_ANY
template <typename Kind>
RBF_HOSTDEV inline auto withFrameKind(const RenderParams& p, const Kind& kind)
  -> decltype(kind.template run<1, BlendMode::Composite>())
{
  const int blend = effectiveBlend(p);
  if (blend == 1)
    return detail::withBlendMode<1>(p, kind);
  if (blend == 4)
    return detail::withBlendMode<4>(p, kind);
  return detail::withBlendMode<8>(p, kind);
}

/// Trace the ray of pixel (x, y) and write its outputs. Pixels outside the image are ignored.
/// Mode (detail::RayCacheMode) changes only the speed, never the image.
template <int Mode = DefaultRayCacheMode>
RBF_HOSTDEV inline void castRay(const RenderParams& p, int x, int y)
{
  withFrameKind(p, detail::CastRayKind<Mode>{ p, x, y });
}

} // namespace rbf
