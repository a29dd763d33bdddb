// SPDX-License-Identifier: BSD-3-Clause
// The ray caster's march, shared by every blend mode: ray geometry (box clipping, cell exits,
// cropping), the sample lattice and its level of detail, empty-space skipping by node bounds
// and by the skip grid, the per-ray evaluator, and a ray's set-up and output. Part of
// RayCast.h; include that.
#pragma once

#include "rbf/Descent.h"
#include "rbf/RenderParams.h"
#include "rbf/SparseSkipGrid.h"

#include <type_traits>

namespace rbf
{
namespace detail
{

RBF_HOSTDEV RBF_INLINE float hashToUnit(uint32_t x, uint32_t y, uint32_t seed)
{
  uint32_t h = x * 0x8da6b343u ^ y * 0xd8163841u ^ seed * 0xcb1ab31fu;
  h ^= h >> 16;
  h *= 0x7feb352du;
  h ^= h >> 15;
  h *= 0x846ca68bu;
  h ^= h >> 16;
  return static_cast<float>(h >> 8) * (1.0f / 16777216.0f);
}

RBF_HOSTDEV RBF_INLINE float vlength(Vec3 v) { return sqrtRn(dot(v, v)); }

/// Intersect [*t0, *t1] with the slab lo <= o + t d <= hi on every axis.
RBF_HOSTDEV RBF_INLINE void clipToBox(Vec3 o, Vec3 d, Vec3 lo, Vec3 hi, float* t0, float* t1)
{
  for (int a = 0; a < 3; ++a)
  {
    float oa = get(o, a), da = get(d, a), la = get(lo, a), ha = get(hi, a);
    if (da == 0.0f)
    {
      if (oa < la || oa > ha)
      {
        *t1 = -1.0f;
        *t0 = 0.0f;
        return;
      }
      continue;
    }
    float inv = divRn(1.0f, da);
    float ta = (la - oa) * inv, tb = (ha - oa) * inv;
    if (ta > tb)
    {
      float s = ta;
      ta = tb;
      tb = s;
    }
    if (ta > *t0)
      *t0 = ta;
    if (tb < *t1)
      *t1 = tb;
  }
}

/// Distance along the ray from u (inside the cell) to the exit of the depth-d cell c.
RBF_HOSTDEV RBF_INLINE float cellExit(Vec3 u, Vec3 d, const int c[3], int depth)
{
  float size = divRn(1.0f, static_cast<float>(1 << depth));
  float best = 3.0e38f;
  for (int a = 0; a < 3; ++a)
  {
    float da = get(d, a);
    if (da == 0.0f)
      continue;
    // mulRn: fused into the subtraction by nvcc, the face would move by an ulp on the GPU.
    float face = mulRn(da > 0.0f ? static_cast<float>(c[a] + 1) : static_cast<float>(c[a]), size);
    float ta = divRn(face - get(u, a), da);
    if (ta < best)
      best = ta;
  }
  return best < 0.0f ? 0.0f : best;
}

/// Is u inside a visible cropping region?
RBF_HOSTDEV RBF_INLINE bool cropVisible(const RenderParams& p, Vec3 u)
{
  int idx = 0, mul = 1;
  for (int a = 0; a < 3; ++a)
  {
    float v = get(u, a);
    int r = v < p.croppingPlanes[2 * a] ? 0 : (v > p.croppingPlanes[2 * a + 1] ? 2 : 1);
    idx += r * mul;
    mul *= 3;
  }
  return (p.croppingFlags >> idx) & 1u;
}

/// LOD reduction (levels dropped) at distance t.
RBF_HOSTDEV RBF_INLINE int lodReduction(const RenderParams& p, float t, float tEntry)
{
  if (!p.lod || !(p.lodDistance > 0.0f))
    return 0;
  // addRn: t is usually a product, which nvcc would fuse with the subtraction; a one-ulp
  // difference at a whole-number distance flips the reduction and the sample lattice.
  float r = divRn(addRn(t, -tEntry), p.lodDistance);
  if (!(r > 0.0f))
    return 0;
  int ri = r >= static_cast<float>(p.lodMaxReduction) ? p.lodMaxReduction : static_cast<int>(r);
  return ri < 0 ? 0 : (ri > 20 ? 20 : ri);
}

/**
 * The sample lattice with LOD: sample k (at t = (k + jitter) * step) is taken when k is a
 * multiple of 2^r(t_k). r grows with t, so this set depends only on positions: whichever
 * sample the march (or an empty-space jump) starts from, the next member is the same. Each
 * member stands for the base steps up to the next member (the paper's integer step ratio),
 * so jumps over empty space never change the image, with or without LOD.
 */
RBF_HOSTDEV RBF_INLINE int nextMember(
  const RenderParams& p, int c, float jit, float tEntry)
{
  for (int guard = 0; guard < 32; ++guard)
  {
    int r = lodReduction(p, (static_cast<float>(c) + jit) * p.sampleDistance, tEntry);
    int m = (1 << r) - 1;
    int up = (c + m) & ~m;
    if (up == c)
      return c;
    c = up;
  }
  return c;
}

/// Depth a sample at t evaluates with: the octree's (or maxLevel's) minus the LOD reduction,
/// not below lodMinLevel once reduced. Never increases along the ray.
RBF_HOSTDEV RBF_INLINE int sampleLevel(const RenderParams& p, float t, float tEntry, int depthMax)
{
  int red = lodReduction(p, t, tEntry);
  int level = depthMax - red;
  if (level < p.lodMinLevel && red > 0)
    level = p.lodMinLevel < depthMax ? p.lodMinLevel : depthMax;
  return level;
}

/// Shallowest node on the path to u, at most maxLevel deep, whose bounds make it skippable by
/// pred; returns its depth (and cell) or -1. The descent of rbf::locate (PointDescent).
/// A node's bounds hold for F truncated at its own depth or deeper (rbf::nodeBounds), so
/// the caller may skip its cell only where every sample in it uses at least that depth.
template <NodeForm F = NodeForm::Either, typename Pred>
RBF_HOSTDEV RBF_INLINE int skippableCell(const OctreeView& tree, Vec3 u, int cell[3], Pred pred,
  int maxLevel, int* deepest = nullptr)
{
  const int depthLimit = maxLevel < tree.levels - 1 ? maxLevel : tree.levels - 1;
  PointDescent at(u);
  for (int d = 0; d <= depthLimit; ++d)
  {
    if (d > 0 && !at.down<F>(tree))
      return -1;
    cell[0] = at.cell[0];
    cell[1] = at.cell[1];
    cell[2] = at.cell[2];
    if (deepest)
      *deepest = d;
    float lo, hi;
    nodeBounds<F>(tree, at.node, &lo, &hi);
    if (pred(lo, hi))
      return d;
  }
  return -1;
}

/// Whether cell c of the skip grid of depth d (1..tree.skipGridDepth) is skippable by pred;
/// *from (optional): the depth whose cell held the bound (skipGridCell: coarser where a
/// sparse depth kept no block there).
template <typename Pred>
RBF_HOSTDEV RBF_INLINE bool gridCellSkippable(
  const OctreeView& tree, int d, const int c[3], Pred pred, int* from = nullptr)
{
  int at;
  const uint32_t q = skipGridCell(tree, d, c, &at);
  if (from)
    *from = at;
  uint32_t cl, ch; // node codes, dequantised as nodeBounds does
  skipGridCodes(tree.skipGridWindow, q, &cl, &ch);
  const float lo = tree.boundLo + static_cast<float>(cl) * tree.boundScale;
  const float hi = tree.boundLo + static_cast<float>(ch) * tree.boundScale;
  return pred(lo, hi);
}

/**
 * The cell at u of the skip grid of depth d (1..tree.skipGridDepth; OctreeView::skipGrid)
 * and whether its bound makes it skippable by pred. Holds for samples whose level is at
 * least d, as the node bounds do for theirs.
 */
template <typename Pred>
RBF_HOSTDEV RBF_INLINE bool gridSkippable(
  const OctreeView& tree, int d, Vec3 u, int cell[3], Pred pred, int* from = nullptr)
{
  const int res = 1 << d;
  const float pu[3] = { clamp01(u.x), clamp01(u.y), clamp01(u.z) };
  for (int a = 0; a < 3; ++a)
    cell[a] = cellIndex(pu[a], res);
  return gridCellSkippable(tree, d, cell, pred, from);
}

/// Distance to the exit of u's cell in the skip grid of depth d = min(the sample's level,
/// the finest grid's depth) when that grid lets the ray jump it: the exit's level reaches d
/// too (levels only fall along the ray, so every skipped sample's does) and the cell's
/// bound satisfies pred; else -1.
template <typename Pred>
RBF_HOSTDEV RBF_INLINE float gridJump(const RenderParams& p, Vec3 u, Vec3 dir, float t,
  float tEntry, int depthMax, Pred pred)
{
  if (!p.tree.skipGrid)
    return -1.0f;
  const int level = sampleLevel(p, t, tEntry, depthMax);
  const int g = level < p.tree.skipGridDepth ? level : p.tree.skipGridDepth;
  int cell[3], from = g;
  if (g < 1 || !gridSkippable(p.tree, g, u, cell, pred, &from))
    return -1.0f;
  // Climb to the coarsest skippable cell on u's path: air inside a shallow leaf is one
  // jump, not one per finest cell (every grid holds for levels >= its depth, and a coarser
  // cell's exit is never nearer). A sparse grid's bound that came from a coarser depth is
  // that depth's cell: the climb starts there.
  int d = from;
  cell[0] >>= g - from;
  cell[1] >>= g - from;
  cell[2] >>= g - from;
  while (d > 1)
  {
    const int c[3] = { cell[0] >> 1, cell[1] >> 1, cell[2] >> 1 };
    int up = d - 1;
    if (!gridCellSkippable(p.tree, d - 1, c, pred, &up))
      break;
    cell[0] = c[0] >> (d - 1 - up);
    cell[1] = c[1] >> (d - 1 - up);
    cell[2] = c[2] >> (d - 1 - up);
    d = up;
  }
  const float te = t + cellExit(u, dir, cell, d);
  return sampleLevel(p, te, tEntry, depthMax) >= d ? te : -1.0f;
}

/// Where the march resumes after jumping a cell whose exit is at te: the first lattice
/// member after k from a hair before the exit (a sample that rounds onto the face is still
/// evaluated).
RBF_HOSTDEV RBF_INLINE int memberAfterExit(const RenderParams& p, float te, int k, float jit, float tEntry)
{
  const float step = p.sampleDistance;
  int kn = static_cast<int>(floorf(divRn(te - mulRn(1e-4f, step), step) - jit)) + 1;
  kn = kn > k + 1 ? kn : k + 1;
  return nextMember(p, kn, jit, tEntry);
}

/**
 * The last lattice member before kn, walking from member k (whose successor is next); k
 * when next >= kn. The same member as stepping nextMember from next, without visiting
 * each: the reduction never falls along the ray (float arithmetic is monotone), so once
 * the member c and kn - 1 have the same reduction r, every sample between has r and the
 * members there are the multiples of 2^r. Without LOD that is the first step; a skipped
 * cell holds many samples, and stepping through them one nextMember (a division) each was
 * half of the isosurface caster's own time with LOD (R-M iso frame: about 10 %).
 */
RBF_HOSTDEV RBF_INLINE int lastMemberBefore(
  const RenderParams& p, int kn, int k, int next, float jit, float tEntry)
{
  const float step = p.sampleDistance;
  const int rEnd = lodReduction(p, (static_cast<float>(kn - 1) + jit) * step, tEntry);
  int last = k, c = next;
  while (c < kn)
  {
    const int r = lodReduction(p, (static_cast<float>(c) + jit) * step, tEntry);
    if (r == rEnd)
      return (kn - 1) & ~((1 << r) - 1);
    last = c;
    c = nextMember(p, c + 1, jit, tEntry);
  }
  return last;
}

/// Which per-ray evaluator castRay uses: the plain evaluator at every sample, or through a
/// SlotCache of node indices and NodeTerm constants. Both give the same image bit for bit;
/// they differ in speed and per-ray memory (DefaultRayCacheMode, RayCast.h). RayCacheFast
/// added to either evaluates with evaluateBlendFast's arithmetic (RenderParams::
/// exactEvaluation off): the same descent and skipping, the fast exponential.
/// RayNodesPaper32 or RayNodesCompact added to the plain evaluator compiles it for that node
/// form only (NodeForm; the CUDA kernels' copies); without either it reads the view's form
/// at run time.
enum RayCacheMode : int
{
  RayCacheNone = 0,
  RayCacheFast = 1,
  RayCacheTerms = 2,
  RayNodesPaper32 = 4,
  RayNodesCompact = 8
};

/// The node form of a RayCacheMode.
constexpr NodeForm rayNodeForm(int mode)
{
  return (mode & RayNodesCompact) ? NodeForm::Compact
    : (mode & RayNodesPaper32)    ? NodeForm::Paper32
                                  : NodeForm::Either;
}

/// The evaluator of one ray: evaluateBlend (or evaluateBlendFast) and the skip test's
/// descent, optionally sharing one SlotCache (the skip test reads the own-cell path of the
/// same descent).
template <int Blend, int Mode, typename = void>
struct RayEval
{
  enum : bool
  {
    Fast = (Mode & RayCacheFast) != 0
  };
  SlotCache<Blend, true> cache;
  /// Caches of the six rays parallel to this one through the points u +- h e_a of a
  /// central-difference normal (offsetValue), each reset on its first use in a ray.
  SlotCache<Blend, true> offsetCache[6];
  unsigned offsetLive;
  RBF_HOSTDEV void reset()
  {
    cache.reset();
    offsetLive = 0;
  }
  RBF_HOSTDEV float value(
    const OctreeView& tree, Vec3 u, int level, Vec3* grad, TailCull* cull = nullptr)
  {
    return Fast ? evaluateBlendCachedFast<Blend>(tree, u, level, grad, cache, cull)
                : evaluateBlendCached<Blend>(tree, u, level, grad, cache, cull);
  }
  /**
   * The value (no gradient, no early out) at u on the i-th of six rays parallel to this
   * one (i = 0..5, one per offset of a central difference, the same i for the same offset
   * along the ray): evaluateBlend's value (evaluateBlendFast's when Fast) bit for bit,
   * through that ray's own descent cache, so consecutive samples' offset points share their
   * descent as the samples do.
   */
  RBF_HOSTDEV float offsetValue(const OctreeView& tree, int i, Vec3 u, int level)
  {
    if (!((offsetLive >> i) & 1u))
    {
      offsetCache[i].reset();
      offsetLive |= 1u << i;
    }
    return Fast ? evaluateBlendCachedFast<Blend>(tree, u, level, nullptr, offsetCache[i])
                : evaluateBlendCached<Blend>(tree, u, level, nullptr, offsetCache[i]);
  }
  /// The same evaluation at a point off the ray (no cache: the ray's stays as it is).
  RBF_HOSTDEV float pointValue(const OctreeView& tree, Vec3 u, int level, Vec3* grad = nullptr)
  {
    return Fast ? evaluateBlendFast<Blend>(tree, u, level, grad)
                : evaluateBlend<Blend>(tree, u, level, grad);
  }
  /// skippableCell through the cache (same result).
  template <typename Pred>
  RBF_HOSTDEV int skippable(const OctreeView& tree, Vec3 u, int cell[3], Pred pred,
    int maxLevel, int* deepest = nullptr)
  {
    if (tree.levels > SlotCache<Blend, true>::MaxDepth)
      return skippableCell(tree, u, cell, pred, maxLevel, deepest);
    const int depthLimit = maxLevel < tree.levels - 1 ? maxLevel : tree.levels - 1;
    if (depthLimit < 0) // as skippableCell: nothing descended, nothing written
      return -1;
    const int n = cache.update(tree, clamp01(u.x), clamp01(u.y), clamp01(u.z), depthLimit);
    const int L = tree.levels;
    for (int d = 0; d < n; ++d)
    {
      const uint32_t node = cache.node[d][0];
      if (node == NoNode)
        return -1;
      cell[0] = cache.key[0] >> (L - d);
      cell[1] = cache.key[1] >> (L - d);
      cell[2] = cache.key[2] >> (L - d);
      if (deepest)
        *deepest = d;
      float lo, hi;
      nodeBounds(tree, node, &lo, &hi);
      if (pred(lo, hi))
        return d;
    }
    return -1;
  }
};

/// The plain descent at every sample (the GPU's), exact or fast, for node form F.
template <int Blend, bool FastEval, NodeForm F>
struct RayEvalPlain
{
  RBF_HOSTDEV void reset() {}
  RBF_HOSTDEV float value(
    const OctreeView& tree, Vec3 u, int level, Vec3* grad, TailCull* cull = nullptr)
  {
    return FastEval ? evaluateBlendFast<Blend, F>(tree, u, level, grad, cull)
                    : evaluateBlend<Blend, F>(tree, u, level, grad, cull);
  }
  RBF_HOSTDEV float pointValue(const OctreeView& tree, Vec3 u, int level, Vec3* grad = nullptr)
  {
    return value(tree, u, level, grad);
  }
  RBF_HOSTDEV float offsetValue(const OctreeView& tree, int, Vec3 u, int level)
  {
    return value(tree, u, level, nullptr);
  }
  template <typename Pred>
  RBF_HOSTDEV int skippable(const OctreeView& tree, Vec3 u, int cell[3], Pred pred,
    int maxLevel, int* deepest = nullptr)
  {
    return skippableCell<F>(tree, u, cell, pred, maxLevel, deepest);
  }
};

template <int Blend, int Mode>
struct RayEval<Blend, Mode, typename std::enable_if<(Mode & RayCacheTerms) == 0>::type>
  : RayEvalPlain<Blend, (Mode & RayCacheFast) != 0, rayNodeForm(Mode)>
{
};

struct CompositeSkip
{
  float lo, hi;
  RBF_HOSTDEV bool operator()(float a, float b) const { return b < lo || a > hi; }
};
struct MaxSkip
{
  float cur;
  RBF_HOSTDEV bool operator()(float, float b) const { return b <= cur; }
};
struct MinSkip
{
  float cur;
  RBF_HOSTDEV bool operator()(float a, float) const { return a >= cur; }
};
struct IsoSkip
{
  const float* iso;
  int n;
  RBF_HOSTDEV bool operator()(float a, float b) const
  {
    for (int i = 0; i < n; ++i)
      if (iso[i] >= a && iso[i] <= b)
        return false;
    return true;
  }
};

RBF_HOSTDEV RBF_INLINE void writePixel(
  const RenderParams& p, int idx, float r, float g, float b, float a, float depth)
{
  if (p.rgbaOut)
  {
    float* o = p.rgbaOut + 4 * static_cast<size_t>(idx);
    o[0] = r;
    o[1] = g;
    o[2] = b;
    o[3] = a;
  }
  if (p.rgba8Out)
  {
    uint8_t* o = p.rgba8Out + 4 * static_cast<size_t>(idx);
    float c[4] = { r, g, b, a };
    for (int i = 0; i < 4; ++i)
    {
      float v = c[i] * 255.0f + 0.5f;
      v = v < 0.0f ? 0.0f : (v > 255.0f ? 255.0f : v);
      o[i] = static_cast<uint8_t>(v);
    }
  }
  if (p.depthOut)
    p.depthOut[idx] = depth;
}

/// Narrow [*t0, *t1] to the piece box (RenderParams::pieceFaces) for the ray through pixel
/// centre (fx, fy) with lattice offset jit. The entry stays a face crossing (the march
/// starts at the first lattice sample at or after it); the exit becomes the last float
/// before the first lattice sample that the same computation gives at the crossing, so the
/// neighbour that enters there starts exactly at that sample.
RBF_HOSTDEV RBF_INLINE void clipToPiece(
  const RenderParams& p, float fx, float fy, float jit, float* t0, float* t1)
{
  const Vec3 o = p.dataRayOrigin + fx * p.dataRayOriginDx + fy * p.dataRayOriginDy;
  const Vec3 d = p.dataRayDir + fx * p.dataRayDirDx + fy * p.dataRayDirDy;
  const float len = vlength(d);
  float enter = -3.0e38f, exit = 3.0e38f;
  for (int a = 0; a < 3; ++a)
  {
    const float oa = get(o, a), da = get(d, a);
    for (int side = 0; side < 2; ++side)
    {
      if (!((p.pieceFaces >> (2 * a + side)) & 1))
        continue;
      const float f = side ? p.pieceHi[a] : p.pieceLo[a];
      if (da == 0.0f)
      {
        if (side ? oa >= f : oa < f)
          *t1 = -1.0f;
        continue;
      }
      const float tf = mulRn(divRn(addRn(f, -oa), da), len);
      if ((side == 0) == (da > 0.0f))
        enter = tf > enter ? tf : enter;
      else
        exit = tf < exit ? tf : exit;
    }
  }
  if (enter > *t0)
    *t0 = enter;
  if (exit < 3.0e38f)
  {
    const float step = p.sampleDistance;
    const int k = static_cast<int>(ceilf(divRn(exit, step) - jit));
    const float last = nextafterf((static_cast<float>(k) + jit) * step, -3.0e38f);
    if (last < *t1)
      *t1 = last;
  }
}

/// Where the sample lattice of one ray starts and ends.
struct RaySetup
{
  Vec3 start, dir; // octree space; dir advances one WORLD unit per unit of t
  Vec3 viewWorld;  // unit world vector towards the eye
  float t0, t1;    // world distances from start
  float jit;       // lattice offset in steps
};

RBF_HOSTDEV RBF_INLINE bool setupRay(const RenderParams& p, int x, int y, RaySetup* s)
{
  float fx = static_cast<float>(x) + 0.5f, fy = static_cast<float>(y) + 0.5f;
  Vec3 o = p.rayOrigin + fx * p.rayOriginDx + fy * p.rayOriginDy;
  Vec3 d = p.rayDir + fx * p.rayDirDx + fy * p.rayDirDy;
  Vec3 dw = make_vec3(divRn(d.x, p.octreeScale.x), divRn(d.y, p.octreeScale.y),
    divRn(d.z, p.octreeScale.z));
  float len = vlength(dw);
  if (!(len > 0.0f) || !(p.sampleDistance > 0.0f))
    return false;
  s->start = o;
  s->dir = d * divRn(1.0f, len);
  s->viewWorld = dw * divRn(-1.0f, len);
  float t0 = 0.0f, t1 = len;
  if (p.depthLimit)
  {
    float lim = p.depthLimit[static_cast<size_t>(y) * p.width + x];
    if (lim < t1)
      t1 = lim;
  }
  clipToBox(o, s->dir, p.volumeLo, p.volumeHi, &t0, &t1);
  for (int i = 0; i < p.clipCount && i < MaxClipPlanes && t0 <= t1; ++i)
  {
    Vec3 n = make_vec3(p.clipPlanes[i][0], p.clipPlanes[i][1], p.clipPlanes[i][2]);
    float dn = dot(n, s->dir);
    float f0 = dot(n, o) + p.clipPlanes[i][3]; // value at t = 0
    if (dn == 0.0f)
    {
      if (f0 < 0.0f)
        t1 = -1.0f;
      continue;
    }
    float tc = divRn(-f0, dn);
    if (dn > 0.0f)
      t0 = tc > t0 ? tc : t0;
    else
      t1 = tc < t1 ? tc : t1;
  }
  const float jit =
    p.jitter ? hashToUnit(static_cast<uint32_t>(x), static_cast<uint32_t>(y), p.jitterSeed) : 0.0f;
  if (p.pieceFaces)
    clipToPiece(p, fx, fy, jit, &t0, &t1);
  if (!(t0 <= t1))
    return false;
  s->t0 = t0;
  s->t1 = t1;
  s->jit = jit;
  return true;
}

} // namespace detail
} // namespace rbf
