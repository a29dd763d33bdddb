// SPDX-License-Identifier: BSD-3-Clause
// The one evaluator of the RBF octree: value and analytic gradient at a point of octree
// space, with 1-, 4- or 8-sample blending (paper 4.3) and a maximum depth (level of
// detail). The fitter's error, the sampler and both ray casters call this code.
#pragma once

#include "rbf/GaussExp.h"
#include "rbf/NodeLoad.h"
#include "rbf/Octree.h"

namespace rbf
{

/**
 * The reconstructed function (see Docs/Reconstruction.md):
 *
 *   F(u) = sum over depths d <= maxLevel, sum over nodes n at depth d of B_n(u) g_n(u)
 *   g_n(u) = w0_n + w1_n exp(-|(u - mu_n) / sigma_n|^2 / 2)
 *
 * B_n is a partition of unity per depth. 1-sample: B_n is the indicator of the node's cell.
 * 8-sample: a tensor product, per axis own weight 1 - s(t) and neighbour weight s(t), where
 * t = |frac - 1/2| is the distance from the cell centre in cells and s(t) = 2 t^2 (so the
 * neighbour gets 1/2 at the shared face; the quadratic ramp makes F C1 so lighting from the
 * analytic gradient shows no creases). The support of B_n is the cell grown by half a cell
 * on each side: exactly the region the node was fitted on (its 4^3 bordered block).
 * 4-sample: the own cell and the 3 face neighbours nearest to u, weights of the 8-sample
 * scheme restricted to those four and renormalised (continuous across faces away from
 * edges; the paper's cheaper approximation). A node missing at some depth (its parent is a
 * leaf, or the depth is beyond maxLevel) contributes 0, which keeps F continuous where
 * neighbours sit at different depths. Across the domain boundary there is no neighbour;
 * its weight goes to the own cell.
 *
 * Nodes are found by location codes: cell index k at depth d, children 2k + bit.
 */

namespace detail
{

/// Clamp to [0, 1]; NaN goes to 0 (so cell indices stay defined for any input).
RBF_HOSTDEV RBF_INLINE float clamp01(float v) { return v > 0.0f ? (v < 1.0f ? v : 1.0f) : 0.0f; }

/// Per-axis position relative to the cells at one depth.
struct AxisState
{
  int own;      // cell index containing u
  int nbr;      // nearest neighbouring cell index, or -1 when outside the domain
  float s;      // neighbour weight in [0, 1/2]
  float ds;     // d s / d u (octree units)
};

/// u in [0, 1] (clamped by the caller), so u * res >= 0 and truncation is floor.
RBF_HOSTDEV RBF_INLINE AxisState axisState(float u, int res, bool blend)
{
  AxisState a;
  float c = u * static_cast<float>(res);
  int o = static_cast<int>(c);
  if (o > res - 1)
    o = res - 1;
  a.own = o;
  a.nbr = -1;
  a.s = 0.0f;
  a.ds = 0.0f;
  if (blend)
  {
    float d = c - static_cast<float>(o) - 0.5f;
    int n = d >= 0.0f ? o + 1 : o - 1;
    if (n >= 0 && n < res)
    {
      float t = fabsf(d);
      if (t > 0.5f)
        t = 0.5f;
      a.nbr = n;
      a.s = 2.0f * t * t;
      a.ds = (d >= 0.0f ? 4.0f : -4.0f) * t * static_cast<float>(res);
    }
  }
  return a;
}

/// The blend slots a mode uses, numbered compactly: slot bits are x + 2y + 4z (bit set =
/// the neighbour on that axis). 1-sample: {0}; 4-sample: {0, 1, 2, 4}; 8-sample: all.
template <int Blend>
struct Slots
{
  static constexpr int count = Blend == 1 ? 1 : (Blend == 4 ? 4 : 8);
  RBF_HOSTDEV static constexpr int bits(int i) { return Blend == 4 ? (i == 3 ? 4 : i) : i; }
  /// Compact index of a slot whose bits are used by this mode.
  RBF_HOSTDEV static constexpr int index(int bits) { return Blend == 4 ? (bits == 4 ? 3 : bits) : bits; }
};

/// Partition-of-unity weights of one depth's slots and their gradients.
template <int Blend>
struct SlotWeights
{
  float wt[Slots<Blend>::count], wgx[Slots<Blend>::count], wgy[Slots<Blend>::count],
    wgz[Slots<Blend>::count];
  float inv, sgx, sgy, sgz;
};

template <int Blend, bool Grad = true>
RBF_HOSTDEV RBF_INLINE void slotWeights(
  const AxisState& ax, const AxisState& ay, const AxisState& az, SlotWeights<Blend>& w)
{
  float sum = 0.0f;
  w.sgx = w.sgy = w.sgz = 0.0f;
#ifdef __CUDACC__
#pragma unroll
#endif
  for (int i = 0; i < Slots<Blend>::count; ++i)
  {
    const int s = Slots<Blend>::bits(i);
    float fx = (s & 1) ? ax.s : 1.0f - ax.s;
    float fy = (s & 2) ? ay.s : 1.0f - ay.s;
    float fz = (s & 4) ? az.s : 1.0f - az.s;
    w.wt[i] = fx * fy * fz;
    sum += w.wt[i];
    if (Grad)
    {
      float dfx = (s & 1) ? ax.ds : -ax.ds, dfy = (s & 2) ? ay.ds : -ay.ds,
            dfz = (s & 4) ? az.ds : -az.ds;
      w.wgx[i] = dfx * fy * fz;
      w.wgy[i] = fx * dfy * fz;
      w.wgz[i] = fx * fy * dfz;
      w.sgx += w.wgx[i];
      w.sgy += w.wgy[i];
      w.sgz += w.wgz[i];
    }
  }
  // 8-sample weights sum to one by construction; 4-sample ones are renormalised.
  w.inv = Blend == 4 ? 1.0f / sum : 1.0f;
}

/**
 * Slot i's term b g at p and, with Grad, its gradient b grad g + g grad b, for the node
 * constants (mx..w1; NodeTerm): the one body of the Gaussians in every evaluation path. The
 * caller sums a depth's slot terms with pairwiseSlots, absent slots and slots of weight 0
 * as 0.
 */
template <int Blend, bool Grad>
RBF_HOSTDEV RBF_INLINE void slotContribution(const SlotWeights<Blend>& w, int i, float mx,
  float my, float mz, float ix, float iy, float iz, float w0, float w1, float px, float py,
  float pz, float& tv, float& tgx, float& tgy, float& tgz)
{
  const float dx = (px - mx) * ix, dy = (py - my) * iy, dz = (pz - mz) * iz;
  const float e = w1 * gaussExp(-0.5f * (dx * dx + dy * dy + dz * dz));
  const float g = w0 + e;
  const float b = w.wt[i] * w.inv;
  tv = b * g;
  if (Grad)
  {
    float bgx = w.wgx[i], bgy = w.wgy[i], bgz = w.wgz[i];
    if (Blend == 4)
    {
      bgx = (w.wgx[i] - w.wt[i] * w.inv * w.sgx) * w.inv;
      bgy = (w.wgy[i] - w.wt[i] * w.inv * w.sgy) * w.inv;
      bgz = (w.wgz[i] - w.wt[i] * w.inv * w.sgz) * w.inv;
    }
    tgx = b * (-e * dx * ix) + g * bgx;
    tgy = b * (-e * dy * iy) + g * bgy;
    tgz = b * (-e * dz * iz) + g * bgz;
  }
}

/// One slot's (or a sum of slots') term and gradient.
struct SlotSum
{
  float v, gx, gy, gz;
};

/**
 * leaf(i0) + ... + leaf(i0 + N - 1) added pairwise, ((0 + 1) + (2 + 3)) + ((4 + 5) + ...):
 * the one order of a depth's slot sums in every path. Added as they are computed, only
 * log2(N) partial sums are alive at a time (what keeps 8-sample blending in
 * registers on the GPU, where a depth's 8 x 4 terms held for one sum spilled).
 */
template <int N, typename Leaf>
RBF_HOSTDEV RBF_INLINE SlotSum pairwiseSlots(int i0, const Leaf& leaf)
{
  if constexpr (N == 1)
    return leaf(i0);
  else
  {
    const SlotSum a = pairwiseSlots<N / 2>(i0, leaf);
    const SlotSum b = pairwiseSlots<N / 2>(i0 + N / 2, leaf);
    return SlotSum{ a.v + b.v, a.gx + b.gx, a.gy + b.gy, a.gz + b.gz };
  }
}

/// The node of slot i at depth d (cells cx, cy, cz of that depth) from the slots of depth
/// d - 1 (location codes: children 2k + bit); ownPrev = the own cells of depth d - 1.
template <int Blend>
RBF_HOSTDEV RBF_INLINE uint32_t childSlot(const OctreeView& tree, const uint32_t* prev, int cx,
  int cy, int cz, const int ownPrev[3])
{
  if (cx < 0 || cy < 0 || cz < 0)
    return NoNode;
  int ps = ((cx >> 1) != ownPrev[0] ? 1 : 0) | ((cy >> 1) != ownPrev[1] ? 2 : 0) |
    ((cz >> 1) != ownPrev[2] ? 4 : 0);
  uint32_t parent = prev[Slots<Blend>::index(ps)];
  if (parent == NoNode)
    return NoNode;
  uint32_t first = loadFirstChild(tree.nodes + parent);
  if (first == 0)
    return NoNode;
  return first + static_cast<uint32_t>((cx & 1) | ((cy & 1) << 1) | ((cz & 1) << 2));
}

} // namespace detail

/// One node's constants (NodeTerm.h); cellLo/cellSize locate the node's cell.
RBF_HOSTDEV RBF_INLINE NodeTerm nodeTerm(
  const PackedNode& n, float lox, float loy, float loz, float cellSize)
{
  NodeTerm t;
  t.mx = lox + dequantizeCentre(n.mu[0]) * cellSize;
  t.my = loy + dequantizeCentre(n.mu[1]) * cellSize;
  t.mz = loz + dequantizeCentre(n.mu[2]) * cellSize;
  t.ix = 1.0f / n.sigma[0];
  t.iy = 1.0f / n.sigma[1];
  t.iz = 1.0f / n.sigma[2];
  t.w0 = n.w0;
  t.w1 = n.w1;
  return t;
}

/// The term of node nd, whose cell at its depth is (cx, cy, cz): precomputed when the view
/// carries terms, else from the node (the same bits: computeNodeTerms calls nodeTerm).
RBF_HOSTDEV RBF_INLINE NodeTerm slotTerm(
  const OctreeView& tree, uint32_t nd, int cx, int cy, int cz, float cellSize)
{
  if (tree.terms)
    return loadTerm(tree.terms + nd);
  return nodeTerm(loadNode(tree.nodes + nd), cx * cellSize, cy * cellSize, cz * cellSize, cellSize);
}

/// nodeTerm of every node of the tree, by node index (out holds tree.nodeCount terms).
/// Children outside the buffer are left out (their terms stay untouched). OpenMP.
void computeNodeTerms(const OctreeView& tree, NodeTerm* out);

namespace detail
{
/// Slot i of a depth from its node (NoNode or weight 0: nothing): the slot's cell, its
/// NodeTerm (two 128-bit loads on the GPU, of the node or of its precomputed term) and its
/// contribution. What the plain descent and the node-index cache both evaluate.
template <int Blend, bool Grad>
RBF_HOSTDEV RBF_INLINE SlotSum nodeSlot(const OctreeView& tree, uint32_t node, int i,
  const SlotWeights<Blend>& w, const AxisState& ax, const AxisState& ay, const AxisState& az,
  float cellSize, float px, float py, float pz)
{
  SlotSum r{ 0.0f, 0.0f, 0.0f, 0.0f };
  if (node == NoNode || w.wt[i] <= 0.0f)
    return r;
  const int s = Slots<Blend>::bits(i);
  const int cx = (s & 1) ? ax.nbr : ax.own;
  const int cy = (s & 2) ? ay.nbr : ay.own;
  const int cz = (s & 4) ? az.nbr : az.own;
  const NodeTerm t = slotTerm(tree, node, cx, cy, cz, cellSize);
  slotContribution<Blend, Grad>(
    w, i, t.mx, t.my, t.mz, t.ix, t.iy, t.iz, t.w0, t.w1, px, py, pz, r.v, r.gx, r.gy, r.gz);
  return r;
}
} // namespace detail

/**
 * Early out of a value-only evaluation (the composite ray caster's transparent samples):
 * before depth d >= 1, if the sum of depths < d plus the bound of what the sample's depth-d
 * node and those below it add (OctreeView::tails) misses [lo, hi], F(u) lies outside the
 * visible range, so the evaluation stops with culled = true and its value is only a partial
 * sum (use it for nothing). With no tails, or culled false, the value is the evaluator's,
 * bit for bit. Only for full sums (minLevel 0, start 0, or start = the depths below
 * minLevel).
 */
struct TailCull
{
  float lo, hi;
  bool culled;
};

namespace detail
{
RBF_HOSTDEV RBF_INLINE bool tailMisses(
  const OctreeView& tree, uint32_t node, float value, const TailCull& cull)
{
  const uint32_t q = tree.tails[node];
  const float tlo = static_cast<float>(static_cast<int>(q & 0xFFFFu) - 32768) * tree.tailScale;
  const float thi = static_cast<float>(static_cast<int>(q >> 16) - 32768) * tree.tailScale;
  return value + thi < cull.lo || value + tlo > cull.hi;
}
} // namespace detail

/**
 * The terms of F(u) from depths minLevel..maxLevel and, if grad is non-null, their gradient
 * (octree units). u is clamped to the unit cube. maxLevel: deepest depth used (0 = root
 * only); values >= levels use the whole octree. minLevel > 0 gives one level's increment
 * (what the fitter adds level by level); the full F is minLevel = 0.
 * `start` is the value the terms are added onto, in the same order and float arithmetic
 * as the full evaluation: a fitter that keeps evaluateRange(0..d-1) per sample and passes
 * it here gets exactly evaluate(0..d), bit for bit.
 * cull (value only, grad null): stop early where the sample is known to be invisible.
 */
template <int Blend>
RBF_HOSTDEV inline float evaluateBlendRange(const OctreeView& tree, Vec3 u, int minLevel,
  int maxLevel, Vec3* grad, float start = 0.0f, TailCull* cull = nullptr)
{
  typedef detail::Slots<Blend> S;
  float px = detail::clamp01(u.x), py = detail::clamp01(u.y), pz = detail::clamp01(u.z);
  float value = start, gx = 0.0f, gy = 0.0f, gz = 0.0f;
  if (tree.nodeCount == 0)
  {
    if (grad)
      *grad = make_vec3(0, 0, 0);
    return start;
  }
  int depthLimit = tree.levels - 1;
  if (maxLevel < depthLimit)
    depthLimit = maxLevel < 0 ? 0 : maxLevel;

  const bool blend = Blend != 1;
  uint32_t slotNode[S::count];
  int ownPrev[3] = { 0, 0, 0 };
  for (int i = 0; i < S::count; ++i)
    slotNode[i] = NoNode;
  slotNode[0] = 0; // level 0: the root; neighbours are outside the domain

  for (int d = 0; d <= depthLimit; ++d)
  {
    const int res = 1 << d;
    detail::AxisState ax = detail::axisState(px, res, blend);
    detail::AxisState ay = detail::axisState(py, res, blend);
    detail::AxisState az = detail::axisState(pz, res, blend);
    // Find this depth's nodes from the previous depth's slots (location-code descent).
    if (d > 0)
    {
      uint32_t next[S::count];
      bool any = false;
#ifdef __CUDACC__
#pragma unroll
#endif
      for (int i = 0; i < S::count; ++i)
      {
        const int s = S::bits(i);
        next[i] = detail::childSlot<Blend>(tree, slotNode, (s & 1) ? ax.nbr : ax.own,
          (s & 2) ? ay.nbr : ay.own, (s & 4) ? az.nbr : az.own, ownPrev);
        any = any || next[i] != NoNode;
      }
      for (int i = 0; i < S::count; ++i)
        slotNode[i] = next[i];
      if (!any)
        break;
    }
    ownPrev[0] = ax.own;
    ownPrev[1] = ay.own;
    ownPrev[2] = az.own;
    if (d < minLevel)
      continue;
    if (cull && d > 0 && tree.tails && slotNode[0] != NoNode &&
      detail::tailMisses(tree, slotNode[0], value, *cull))
    {
      cull->culled = true;
      break;
    }

    detail::SlotWeights<Blend> w;
    detail::slotWeights<Blend>(ax, ay, az, w);
    const float cellSize = 1.0f / static_cast<float>(res);
    const detail::SlotSum sum = detail::pairwiseSlots<S::count>(0, [&](int i) {
      return grad ? detail::nodeSlot<Blend, true>(tree, slotNode[i], i, w, ax, ay, az, cellSize,
                      px, py, pz)
                  : detail::nodeSlot<Blend, false>(tree, slotNode[i], i, w, ax, ay, az,
                      cellSize, px, py, pz);
    });
    value += sum.v;
    if (grad)
    {
      gx += sum.gx;
      gy += sum.gy;
      gz += sum.gz;
    }
  }
  if (grad)
    *grad = make_vec3(gx, gy, gz);
  return value;
}

/**
 * Per-ray memory of the location-code descent (what consecutive samples of a ray share).
 * Slot nodes of depth d depend only on the sample's cell at depth d + 1 (own cell = its
 * parent, neighbour side = its octant bit), so one key, the cell at the deepest depth,
 * tells how many depths of the last descent still hold: those above the highest bit in
 * which the old and new keys differ. With Terms, the node constants (NodeTerm) are kept
 * too, so a sample that stays in the same cells reads no node and divides nothing.
 * evaluateBlendCached gives exactly evaluateBlend's value and gradient, bit for bit
 * (same nodes, same NodeTerm, same arithmetic in the same order).
 * Start every ray with reset(); octrees deeper than MaxDepth fall back to the plain
 * descent.
 */
template <int Blend, bool Terms>
struct SlotCache
{
  static constexpr int Count = detail::Slots<Blend>::count;
  static constexpr int MaxDepth = 12;
  int key[3];   // cell at depth `levels` of the last update
  int filled;   // depths [0, filled) hold the slot nodes (and terms) for key
  int empty;    // first depth (< filled) without any slot node, or MaxDepth
  uint32_t node[MaxDepth][Count];
  /// A depth's node constants by slot, one array per constant (NodeTerm's fields), so the
  /// slots of a depth are evaluated side by side (SIMD on the CPU); absent slots hold 0.
  struct DepthTerms
  {
    float mx[Count], my[Count], mz[Count], ix[Count], iy[Count], iz[Count], w0[Count], w1[Count];
  };
  DepthTerms term[Terms ? MaxDepth : 1];

  RBF_HOSTDEV void reset()
  {
    filled = 0;
    empty = MaxDepth;
    key[0] = key[1] = key[2] = 0;
  }

  /**
   * Make depths 0..depthTo valid for the clamped point p (depthTo <= levels - 1 <=
   * MaxDepth - 1). Returns how many depths carry nodes: depths [0, n) are evaluated, n <=
   * depthTo + 1.
   */
  RBF_HOSTDEV int update(const OctreeView& tree, float px, float py, float pz, int depthTo)
  {
    typedef detail::Slots<Blend> S;
    const int L = tree.levels;
    const float scale = static_cast<float>(1 << L);
    const int top = (1 << L) - 1;
    int k[3] = { static_cast<int>(px * scale), static_cast<int>(py * scale),
      static_cast<int>(pz * scale) };
    for (int a = 0; a < 3; ++a)
      k[a] = k[a] > top ? top : k[a];
    const unsigned diff = static_cast<unsigned>((k[0] ^ key[0]) | (k[1] ^ key[1]) | (k[2] ^ key[2]));
    if (diff)
    {
#if defined(__CUDA_ARCH__)
      const int h = 31 - __clz(diff);
#else
      const int h = 31 - __builtin_clz(diff);
#endif
      const int v = L - 1 - h; // depths < v keep their slot nodes
      if (v < filled)
        filled = v;
      if (empty >= filled)
        empty = MaxDepth;
      key[0] = k[0];
      key[1] = k[1];
      key[2] = k[2];
    }
    if (empty < filled)
      return empty < depthTo + 1 ? empty : depthTo + 1;
    const bool blend = Blend != 1;
    for (int d = filled; d <= depthTo; ++d)
    {
      // own / neighbour cells at depth d from the key (what axisState gives, exactly).
      int own[3], nbr[3], ownPrev[3];
      const int res = 1 << d;
      for (int a = 0; a < 3; ++a)
      {
        own[a] = k[a] >> (L - d);
        ownPrev[a] = own[a] >> 1;
        nbr[a] = -1;
        if (blend)
        {
          int n = ((k[a] >> (L - d - 1)) & 1) ? own[a] + 1 : own[a] - 1;
          nbr[a] = n >= 0 && n < res ? n : -1;
        }
      }
      bool any = false;
#ifdef __CUDACC__
#pragma unroll
#endif
      for (int i = 0; i < S::count; ++i)
      {
        const int s = S::bits(i);
        uint32_t nd;
        if (d == 0)
          nd = i == 0 ? 0u : NoNode;
        else
          nd = detail::childSlot<Blend>(tree, node[d - 1], (s & 1) ? nbr[0] : own[0],
            (s & 2) ? nbr[1] : own[1], (s & 4) ? nbr[2] : own[2], ownPrev);
        node[d][i] = nd;
        any = any || nd != NoNode;
        if (Terms)
        {
          NodeTerm t = { 0, 0, 0, 0, 0, 0, 0, 0 };
          if (nd != NoNode)
          {
            const float cellSize = 1.0f / static_cast<float>(res);
            const int cx = (s & 1) ? nbr[0] : own[0], cy = (s & 2) ? nbr[1] : own[1],
                      cz = (s & 4) ? nbr[2] : own[2];
            t = slotTerm(tree, nd, cx, cy, cz, cellSize);
          }
          DepthTerms& dt = term[Terms ? d : 0];
          dt.mx[i] = t.mx;
          dt.my[i] = t.my;
          dt.mz[i] = t.mz;
          dt.ix[i] = t.ix;
          dt.iy[i] = t.iy;
          dt.iz[i] = t.iz;
          dt.w0[i] = t.w0;
          dt.w1[i] = t.w1;
        }
      }
      filled = d + 1;
      if (!any)
      {
        empty = d;
        return d;
      }
    }
    return depthTo + 1;
  }
};

/**
 * evaluateBlend(tree, u, maxLevel, grad) through a ray's SlotCache: the same value and
 * gradient bit for bit, without repeating the descent (and with Terms the node reads) for
 * the depths whose cells have not changed since the cache's last point.
 */
namespace detail
{
template <int Blend, bool Terms, bool Grad>
RBF_HOSTDEV inline float evaluateCached(const OctreeView& tree, Vec3 u, int minLevel,
  int maxLevel, Vec3* grad, SlotCache<Blend, Terms>& cache, float start, TailCull* cull)
{
  typedef detail::Slots<Blend> S;
  float px = detail::clamp01(u.x), py = detail::clamp01(u.y), pz = detail::clamp01(u.z);
  float value = start, gx = 0.0f, gy = 0.0f, gz = 0.0f;
  int depthLimit = tree.levels - 1;
  if (maxLevel < depthLimit)
    depthLimit = maxLevel < 0 ? 0 : maxLevel;
  const int depths = cache.update(tree, px, py, pz, depthLimit);
  const bool blend = Blend != 1;
  if constexpr (Blend == 1 && Terms)
  {
    // One slot per depth, of weight 1 at every depth: the depths side by side instead
    // (the same weights slotWeights gives each depth, the same sums in the same order).
    const detail::AxisState a0 = detail::axisState(0.0f, 1, false);
    detail::SlotWeights<Blend> w;
    detail::slotWeights<Blend, Grad>(a0, a0, a0, w);
    float tv[SlotCache<Blend, Terms>::MaxDepth], tgx[SlotCache<Blend, Terms>::MaxDepth],
      tgy[SlotCache<Blend, Terms>::MaxDepth], tgz[SlotCache<Blend, Terms>::MaxDepth];
    const int d0 = minLevel < 0 ? 0 : minLevel;
    RBF_SIMD_LOOP
    for (int d = d0; d < depths; ++d)
    {
      const typename SlotCache<Blend, Terms>::DepthTerms& t = cache.term[Terms ? d : 0];
      float v = 0.0f, a = 0.0f, b = 0.0f, c = 0.0f;
      detail::slotContribution<Blend, Grad>(w, 0, t.mx[0], t.my[0], t.mz[0], t.ix[0], t.iy[0],
        t.iz[0], t.w0[0], t.w1[0], px, py, pz, v, a, b, c);
      const bool on = cache.node[d][0] != NoNode;
      tv[d] = detail::selectBits(on, v, 0.0f);
      tgx[d] = detail::selectBits(on, a, 0.0f);
      tgy[d] = detail::selectBits(on, b, 0.0f);
      tgz[d] = detail::selectBits(on, c, 0.0f);
    }
    for (int d = d0; d < depths; ++d)
    {
      value += tv[d];
      if (Grad)
      {
        gx += tgx[d];
        gy += tgy[d];
        gz += tgz[d];
      }
    }
    if (Grad)
      *grad = make_vec3(gx, gy, gz);
    return value;
  }
  else
  {
    for (int d = minLevel < 0 ? 0 : minLevel; d < depths; ++d)
    {
      if (!Grad && cull && d > 0 && tree.tails && cache.node[d][0] != NoNode &&
        detail::tailMisses(tree, cache.node[d][0], value, *cull))
      {
        cull->culled = true;
        break;
      }
      const int res = 1 << d;
      detail::AxisState ax = detail::axisState(px, res, blend);
      detail::AxisState ay = detail::axisState(py, res, blend);
      detail::AxisState az = detail::axisState(pz, res, blend);
      detail::SlotWeights<Blend> w;
      detail::slotWeights<Blend, Grad>(ax, ay, az, w);
      detail::SlotSum sum;
      if (Terms)
      {
        float tv[S::count], tgx[S::count], tgy[S::count], tgz[S::count];
        // Every slot at once, absent ones and those of weight 0 masked to +0 afterwards (the
        // same bits as skipping them): one vector pass of the depth's Gaussians on the CPU.
        const typename SlotCache<Blend, Terms>::DepthTerms& t = cache.term[Terms ? d : 0];
        // In groups of four slots (one SSE vector); 8-sample blending skips a group with no
        // node (the far z side of a coarse depth, or beyond a refinement boundary).
        constexpr int W = S::count < 4 ? S::count : 4;
        for (int i0 = 0; i0 < S::count; i0 += W)
        {
          bool any = false;
          for (int j = 0; j < W; ++j)
            any = any || cache.node[d][i0 + j] != NoNode;
          if (!any)
          {
            for (int j = 0; j < W; ++j)
              tv[i0 + j] = tgx[i0 + j] = tgy[i0 + j] = tgz[i0 + j] = 0.0f;
            continue;
          }
          RBF_SIMD_LOOP
          for (int j = 0; j < W; ++j)
          {
            const int i = i0 + j;
            float v = 0.0f, a = 0.0f, b = 0.0f, c = 0.0f;
            detail::slotContribution<Blend, Grad>(w, i, t.mx[i], t.my[i], t.mz[i], t.ix[i],
              t.iy[i], t.iz[i], t.w0[i], t.w1[i], px, py, pz, v, a, b, c);
            const bool on = (cache.node[d][i] != NoNode) & (w.wt[i] > 0.0f); // no branch
            tv[i] = detail::selectBits(on, v, 0.0f);
            tgx[i] = detail::selectBits(on, a, 0.0f);
            tgy[i] = detail::selectBits(on, b, 0.0f);
            tgz[i] = detail::selectBits(on, c, 0.0f);
          }
        }
        sum = detail::pairwiseSlots<S::count>(
          0, [&](int i) { return detail::SlotSum{ tv[i], tgx[i], tgy[i], tgz[i] }; });
      }
      else
      {
        const float cellSize = 1.0f / static_cast<float>(res);
        sum = detail::pairwiseSlots<S::count>(0, [&](int i) {
          return detail::nodeSlot<Blend, Grad>(
            tree, cache.node[d][i], i, w, ax, ay, az, cellSize, px, py, pz);
        });
      }
      value += sum.v;
      if (Grad)
      {
        gx += sum.gx;
        gy += sum.gy;
        gz += sum.gz;
      }
    }
  }
  if (Grad)
    *grad = make_vec3(gx, gy, gz);
  return value;
}
} // namespace detail

/// evaluateBlendRange(tree, u, minLevel, maxLevel, grad, start) through a SlotCache: the
/// same value bit for bit (what the fitter's error pass adds along a row of samples).
template <int Blend, bool Terms>
RBF_HOSTDEV inline float evaluateBlendRangeCached(const OctreeView& tree, Vec3 u, int minLevel,
  int maxLevel, Vec3* grad, SlotCache<Blend, Terms>& cache, float start = 0.0f,
  TailCull* cull = nullptr)
{
  if (tree.nodeCount == 0 || tree.levels > SlotCache<Blend, Terms>::MaxDepth)
    return evaluateBlendRange<Blend>(tree, u, minLevel, maxLevel, grad, start, grad ? nullptr : cull);
  return grad ? detail::evaluateCached<Blend, Terms, true>(
                  tree, u, minLevel, maxLevel, grad, cache, start, nullptr)
              : detail::evaluateCached<Blend, Terms, false>(
                  tree, u, minLevel, maxLevel, grad, cache, start, cull);
}

template <int Blend, bool Terms>
RBF_HOSTDEV inline float evaluateBlendCached(const OctreeView& tree, Vec3 u, int maxLevel,
  Vec3* grad, SlotCache<Blend, Terms>& cache, TailCull* cull = nullptr)
{
  return evaluateBlendRangeCached<Blend, Terms>(tree, u, 0, maxLevel, grad, cache, 0.0f, cull);
}

template <int Blend>
RBF_HOSTDEV RBF_INLINE float evaluateBlend(
  const OctreeView& tree, Vec3 u, int maxLevel, Vec3* grad, TailCull* cull = nullptr)
{
  return evaluateBlendRange<Blend>(tree, u, 0, maxLevel, grad, 0.0f, grad ? nullptr : cull);
}

/// Runtime blend dispatch: blend is 1, 4 or 8 (anything else is treated as 8).
RBF_HOSTDEV inline float evaluateRange(const OctreeView& tree, Vec3 u, int minLevel, int maxLevel,
  int blend, Vec3* grad, float start = 0.0f)
{
  if (blend == 1)
    return evaluateBlendRange<1>(tree, u, minLevel, maxLevel, grad, start);
  if (blend == 4)
    return evaluateBlendRange<4>(tree, u, minLevel, maxLevel, grad, start);
  return evaluateBlendRange<8>(tree, u, minLevel, maxLevel, grad, start);
}

RBF_HOSTDEV inline float evaluate(const OctreeView& tree, Vec3 u, int maxLevel, int blend, Vec3* grad)
{
  return evaluateRange(tree, u, 0, maxLevel, blend, grad);
}

/// The deepest node (<= maxLevel) whose cell contains u: what empty-space skipping reads.
struct CellHit
{
  uint32_t node;
  int depth;
  int cell[3]; // cell index at that depth
};

RBF_HOSTDEV inline CellHit locate(const OctreeView& tree, Vec3 u, int maxLevel)
{
  CellHit h;
  h.node = 0;
  h.depth = 0;
  h.cell[0] = h.cell[1] = h.cell[2] = 0;
  if (tree.nodeCount == 0)
  {
    h.node = NoNode;
    return h;
  }
  int depthLimit = tree.levels - 1;
  if (maxLevel < depthLimit)
    depthLimit = maxLevel < 0 ? 0 : maxLevel;
  float px = detail::clamp01(u.x), py = detail::clamp01(u.y), pz = detail::clamp01(u.z);
  for (int d = 1; d <= depthLimit; ++d)
  {
    uint32_t first = tree.nodes[h.node].firstChild;
    if (first == 0)
      break;
    const int res = 1 << d;
    int c[3];
    c[0] = static_cast<int>(floorf(px * res));
    c[1] = static_cast<int>(floorf(py * res));
    c[2] = static_cast<int>(floorf(pz * res));
    for (int a = 0; a < 3; ++a)
      c[a] = c[a] < 0 ? 0 : (c[a] > res - 1 ? res - 1 : c[a]);
    h.node = first + static_cast<uint32_t>((c[0] & 1) | ((c[1] & 1) << 1) | ((c[2] & 1) << 2));
    h.depth = d;
    h.cell[0] = c[0];
    h.cell[1] = c[1];
    h.cell[2] = c[2];
  }
  return h;
}

/// Dequantised conservative bounds of F over a node's cell.
RBF_HOSTDEV RBF_INLINE void nodeBounds(const OctreeView& tree, uint32_t node, float* lo, float* hi)
{
  const PackedNode& n = tree.nodes[node];
  *lo = tree.boundLo + static_cast<float>(n.vmin) * tree.boundScale;
  *hi = tree.boundLo + static_cast<float>(n.vmax) * tree.boundScale;
}

} // namespace rbf
