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

/**
 * The blend weight of the neighbour on one axis at one depth and its derivative, from the
 * offset dc = c - own - 1/2 of u * res from the own cell's centre (in cells) and whether the
 * neighbour exists: the one body of this arithmetic (axisState and the depth-lane
 * evaluation of SlotCache both call it).
 */
RBF_HOSTDEV RBF_INLINE void neighbourWeight(float dc, bool exists, float resf, float* s, float* ds)
{
  float t = fabsf(dc);
  t = detail::selectBits(t > 0.5f, 0.5f, t);
  const float sv = 2.0f * t * t;
  const float dv = detail::selectBits(dc >= 0.0f, 4.0f, -4.0f) * t * resf;
  *s = detail::selectBits(exists, sv, 0.0f);
  *ds = detail::selectBits(exists, dv, 0.0f);
}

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
    const bool exists = n >= 0 && n < res;
    a.nbr = exists ? n : -1;
    neighbourWeight(d, exists, static_cast<float>(res), &a.s, &a.ds);
  }
  return a;
}

/// The blend slots a mode uses, numbered compactly: slot bits are x + 2y + 4z (bit set =
/// the neighbour on that axis). 1-sample: {0}; 4-sample: {0, 1, 2, 4}; 8-sample: all.
template <int Blend>
struct Slots
{
  enum : int { count = Blend == 1 ? 1 : (Blend == 4 ? 4 : 8) };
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

/// One slot's partition-of-unity product and its gradient from the per-axis neighbour
/// weights (s) and derivatives (ds); slot bits as in Slots. The one body of the weights.
template <bool Grad>
RBF_HOSTDEV RBF_INLINE void slotProduct(int bits, float sx, float dsx, float sy, float dsy,
  float sz, float dsz, float* wt, float* wgx, float* wgy, float* wgz)
{
  const float fx = (bits & 1) ? sx : 1.0f - sx;
  const float fy = (bits & 2) ? sy : 1.0f - sy;
  const float fz = (bits & 4) ? sz : 1.0f - sz;
  *wt = fx * fy * fz;
  if (Grad)
  {
    const float dfx = (bits & 1) ? dsx : -dsx, dfy = (bits & 2) ? dsy : -dsy,
                dfz = (bits & 4) ? dsz : -dsz;
    *wgx = dfx * fy * fz;
    *wgy = fx * dfy * fz;
    *wgz = fx * fy * dfz;
  }
}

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
    slotProduct<Grad>(Slots<Blend>::bits(i), ax.s, ax.ds, ay.s, ay.ds, az.s, az.ds, &w.wt[i],
      &w.wgx[i], &w.wgy[i], &w.wgz[i]);
    sum += w.wt[i];
    if (Grad)
    {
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
RBF_HOSTDEV RBF_INLINE void termContribution(float wt, float inv, float wgx, float wgy,
  float wgz, float sgx, float sgy, float sgz, float mx, float my, float mz, float ix, float iy,
  float iz, float w0, float w1, float px, float py, float pz, float& tv, float& tgx, float& tgy,
  float& tgz)
{
  const float dx = (px - mx) * ix, dy = (py - my) * iy, dz = (pz - mz) * iz;
  const float e = w1 * gaussExp(-0.5f * (dx * dx + dy * dy + dz * dz));
  const float g = w0 + e;
  const float b = wt * inv;
  tv = b * g;
  if (Grad)
  {
    float bgx = wgx, bgy = wgy, bgz = wgz;
    if (Blend == 4)
    {
      bgx = (wgx - wt * inv * sgx) * inv;
      bgy = (wgy - wt * inv * sgy) * inv;
      bgz = (wgz - wt * inv * sgz) * inv;
    }
    tgx = b * (-e * dx * ix) + g * bgx;
    tgy = b * (-e * dy * iy) + g * bgy;
    tgz = b * (-e * dz * iz) + g * bgz;
  }
}

template <int Blend, bool Grad>
RBF_HOSTDEV RBF_INLINE void slotContribution(const SlotWeights<Blend>& w, int i, float mx,
  float my, float mz, float ix, float iy, float iz, float w0, float w1, float px, float py,
  float pz, float& tv, float& tgx, float& tgy, float& tgz)
{
  termContribution<Blend, Grad>(w.wt[i], w.inv, Grad ? w.wgx[i] : 0.0f, Grad ? w.wgy[i] : 0.0f,
    Grad ? w.wgz[i] : 0.0f, w.sgx, w.sgy, w.sgz, mx, my, mz, ix, iy, iz, w0, w1, px, py, pz, tv,
    tgx, tgy, tgz);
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
 * minLevel). Evaluations that compute the depths side by side (the descent cache with node
 * terms) never stop early: they have every depth's term before the first test could fire.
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
  // Enumerators, not static constexpr members: the AVX2 copy of the ray caster is built with
  // -fno-weak, which GCC cannot honour for inline variables (RenderCPUAVX2.cxx).
  enum : int
  {
    Count = detail::Slots<Blend>::count,
    MaxDepth = 12
  };
  int key[3];   // cell at depth `levels` of the last update
  int filled;   // depths [0, filled) hold the slot nodes (and terms) for key
  int empty;    // first depth (< filled) without any slot node, or MaxDepth
  int partial;  // == filled: that depth's slots in `keep` still hold for key; else -1
  unsigned keep;
  uint32_t node[MaxDepth][Count];
  /// The node constants (NodeTerm's fields) by slot and depth, slot-major, so the depths of
  /// a slot are evaluated side by side (SIMD on the CPU: the depths are the lanes); absent
  /// slots hold 0, which makes their terms +-0 (see evaluateCached).
  enum : int { TermDepths = Terms ? MaxDepth : 1 };
  struct SlotTerms
  {
    float mx[Count][TermDepths], my[Count][TermDepths], mz[Count][TermDepths],
      ix[Count][TermDepths], iy[Count][TermDepths], iz[Count][TermDepths],
      w0[Count][TermDepths], w1[Count][TermDepths];
  };
  SlotTerms term;
  /// Bit d of liveDepths[i]: slot i has a node at depth d (with Terms; depths < filled), so
  /// a slot's presence over a range of depths is one mask test.
  uint32_t liveDepths[Count];

  RBF_HOSTDEV void reset()
  {
    filled = 0;
    empty = MaxDepth;
    partial = -1;
    keep = 0;
    key[0] = key[1] = key[2] = 0;
    if (Terms) // lanes never filled are computed (never summed): defined numbers, no subnormals
      memset(&term, 0, sizeof term);
    for (int i = 0; i < Count; ++i)
      liveDepths[i] = 0;
  }

  /**
   * Make depths 0..depthTo valid for the clamped point p (depthTo <= levels - 1 <=
   * MaxDepth - 1). Returns how many depths carry nodes: depths [0, n) are evaluated, n <=
   * depthTo + 1.
   */
  RBF_HOSTDEV RBF_INLINE int update(
    const OctreeView& tree, float px, float py, float pz, int depthTo)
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
      // Bit h is depth v's half-cell bit: its own cells stay, and so does every slot that
      // takes the own cell on each axis whose half flipped (1-sample: the one slot). Where
      // depth v is pending already (filled == v), the slots kept are those both changes
      // leave alone.
      unsigned same = 1u; // 1-sample: the own cell's slot
      if (Blend != 1)
      {
        unsigned flipped = 0;
        for (int a = 0; a < 3; ++a)
          flipped |= static_cast<unsigned>(((k[a] ^ key[a]) >> h) & 1) << a;
        same = 0;
        for (int i = 0; i < S::count; ++i)
          same |= (static_cast<unsigned>(S::bits(i)) & flipped) == 0 ? 1u << i : 0u;
      }
      if (v < filled)
      {
        filled = v;
        partial = v;
        keep = same;
      }
      else if (v == filled && partial == v)
        keep &= same;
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
      const unsigned kept = d == partial ? keep : 0u;
#ifdef __CUDACC__
#pragma unroll
#endif
      for (int i = 0; i < S::count; ++i)
      {
        if ((kept >> i) & 1u)
        {
          any = any || node[d][i] != NoNode;
          continue;
        }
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
          const int td = Terms ? d : 0;
          term.mx[i][td] = t.mx;
          term.my[i][td] = t.my;
          term.mz[i][td] = t.mz;
          term.ix[i][td] = t.ix;
          term.iy[i][td] = t.iy;
          term.iz[i][td] = t.iz;
          term.w0[i][td] = t.w0;
          term.w1[i][td] = t.w1;
          liveDepths[i] = (liveDepths[i] & ~(1u << d)) | (nd != NoNode ? 1u << d : 0u);
        }
      }
      filled = d + 1;
      if (d == partial)
        partial = -1;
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
RBF_HOSTDEV RBF_INLINE float evaluateCached(const OctreeView& tree, Vec3 u, int minLevel,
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
    // No mask: with one slot, update stops at the first depth without its node, so every
    // depth in [d0, depths) is live. Whole SSE vectors as in the blended path below: lanes
    // outside [d0, depths) hold finite constants (zeroed by reset, or a node's) and are
    // computed but never summed.
    const int lane0 = d0 & ~3;
    const int lanes = (depths + 3) & ~3;
    RBF_SIMD_LOOP
    for (int d = lane0; d < lanes; ++d)
    {
      const typename SlotCache<Blend, Terms>::SlotTerms& t = cache.term;
      detail::slotContribution<Blend, Grad>(w, 0, t.mx[0][d], t.my[0][d], t.mz[0][d],
        t.ix[0][d], t.iy[0][d], t.iz[0][d], t.w0[0][d], t.w1[0][d], px, py, pz, tv[d], tgx[d],
        tgy[d], tgz[d]);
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
  else if constexpr (Terms)
  {
    // 4- and 8-sample blending with the node constants cached: the depths side by side
    // (lanes), one pass per stage over all depths instead of one depth after the other. Every
    // lane computes what the per-depth loop below computes for its depth (the same shared
    // functions: neighbourWeight, slotProduct, termContribution, the same order of sums), so
    // the value and gradient are the plain descent's bit for bit.
    constexpr int M = SlotCache<Blend, Terms>::MaxDepth;
    constexpr int C = S::count;
    const typename SlotCache<Blend, Terms>::SlotTerms& t = cache.term;
    const int d0 = minLevel < 0 ? 0 : minLevel;
    // All stages run over the lanes [d0 rounded down to 4, depths rounded up to 4): whole
    // SSE vectors, no scalar remainder; lanes outside [d0, depths) compute finite numbers
    // that no sum reads. (The fitter's increments ask for one depth: d0 = depths - 1.)
    const int lane0 = d0 & ~3;
    const int lanes = (depths + 3) & ~3;
    // Stage 1: each axis's neighbour weight at every depth (axisState's arithmetic, in float:
    // cell indices below 2^12 are exact).
    float sx[M], dsx[M], sy[M], dsy[M], sz[M], dsz[M];
    const float pu[3] = { px, py, pz };
    float* sa[3] = { sx, sy, sz };
    float* dsa[3] = { dsx, dsy, dsz };
    for (int a = 0; a < 3; ++a)
    {
      float* sOut = sa[a];
      float* dsOut = dsa[a];
      const float ua = pu[a];
      RBF_SIMD_LOOP
      for (int d = lane0; d < lanes; ++d)
      {
        const float resf = detail::bitsAsFloat((127 + d) << 23); // 2^d
        const float c = ua * resf;
        float of = static_cast<float>(static_cast<int>(c));
        of = detail::selectBits(of > resf - 1.0f, resf - 1.0f, of);
        const float dc = c - of - 0.5f;
        const bool up = dc >= 0.0f; // the neighbour is own + 1 (else own - 1)
        const bool exists = (up & (of + 1.0f < resf)) | (!up & (of >= 1.0f));
        detail::neighbourWeight(dc, exists, resf, &sOut[d], &dsOut[d]);
      }
    }
    // Stage 2: the slots' weights (slotWeights' arithmetic and order of sums).
    float wt[C][M], wgx[C][M], wgy[C][M], wgz[C][M], inv[M], sgx[M], sgy[M], sgz[M];
    RBF_SIMD_LOOP
    for (int d = lane0; d < lanes; ++d)
    {
      float sum = 0.0f, ax = 0.0f, ay = 0.0f, az = 0.0f;
      for (int i = 0; i < C; ++i)
      {
        float a = 0.0f, b = 0.0f, c = 0.0f, w = 0.0f;
        detail::slotProduct<Grad>(S::bits(i), sx[d], dsx[d], sy[d], dsy[d], sz[d], dsz[d], &w,
          &a, &b, &c);
        wt[i][d] = w;
        wgx[i][d] = a;
        wgy[i][d] = b;
        wgz[i][d] = c;
        sum += w;
        ax += a;
        ay += b;
        az += c;
      }
      inv[d] = Blend == 4 ? 1.0f / sum : 1.0f;
      sgx[d] = ax;
      sgy[d] = ay;
      sgz[d] = az;
    }
    // Stage 3: every slot's term at every depth; absent slots and those of weight 0 give
    // terms of +-0 (the same sums as skipping them, see slotLane). Four slots per pass where
    // all four are present at some depth asked for: their exponentials are independent
    // chains of dependent multiplies and adds, and one slot per pass left the frame waiting
    // on one chain at a time (head 512^2 4-/8-sample frames ~11 % faster, Docs/Rendering.md
    // "Benchmark history", session 23). Otherwise one present slot per pass and absent ones
    // skipped (the fitter's one-depth increments, where neighbours are often absent).
    float tv[C][M], tgx[C][M], tgy[C][M], tgz[C][M];
    const auto slotLane = [&](int i, int d) {
      float v = 0.0f, a = 0.0f, b = 0.0f, c = 0.0f;
      detail::termContribution<Blend, Grad>(wt[i][d], inv[d], wgx[i][d], wgy[i][d], wgz[i][d],
        sgx[d], sgy[d], sgz[d], t.mx[i][d], t.my[i][d], t.mz[i][d], t.ix[i][d], t.iy[i][d],
        t.iz[i][d], t.w0[i][d], t.w1[i][d], px, py, pz, v, a, b, c);
      // No mask: lanes outside [d0, depths) are never summed, and an absent slot (its
      // constants zeroed by update) or one of weight 0 gives a term of +0 or -0 (0 x a number
      // that is finite for valid nodes: finite weights, widths >= FLT_MIN), which leaves the
      // sums below as skipping it would: x + -0 = x, and +0 + -0 = +0, so only a running
      // value of -0 could tell, which sums starting from +0 never reach. (The masks cost ~10 %
      // of this function; the bit-for-bit tests of the cache against the plain descent hold.)
      tv[i][d] = v;
      tgx[i][d] = a;
      tgy[i][d] = b;
      tgz[i][d] = c;
    };
    static_assert(C % 4 == 0, "slots are evaluated four at a time");
    // Depths [d0, depths) as a mask (depths <= MaxDepth = 12).
    const uint32_t asked = depths > d0 ? ((1u << depths) - 1u) & ~((1u << d0) - 1u) : 0u;
    for (int i = 0; i < C; i += 4)
    {
      unsigned present = 0;
      for (int j = 0; j < 4; ++j)
        present |= (cache.liveDepths[i + j] & asked) ? 1u << j : 0u;
      if (present == 0xFu)
      {
        RBF_SIMD_LOOP
        for (int d = lane0; d < lanes; ++d)
        {
          slotLane(i, d);
          slotLane(i + 1, d);
          slotLane(i + 2, d);
          slotLane(i + 3, d);
        }
        continue;
      }
      for (int j = i; j < i + 4; ++j)
      {
        if ((present >> (j - i)) & 1u)
        {
          RBF_SIMD_LOOP
          for (int d = lane0; d < lanes; ++d)
            slotLane(j, d);
        }
        else
          for (int d = lane0; d < lanes; ++d)
            tv[j][d] = tgx[j][d] = tgy[j][d] = tgz[j][d] = 0.0f;
      }
    }
    // Stage 4: each depth's slots added pairwise (pairwiseSlots' order), then the depths in
    // order. No early out between depths (the tail bounds' test): every depth is evaluated
    // already, so the test would only cost (7 % of the instructions of the head's 4-sample
    // frame). The full sum is what a caller would have got wherever the test lets a sample
    // through, and lies outside the window wherever the test would have stopped it.
    float dv[M], dgx[M], dgy[M], dgz[M];
    RBF_SIMD_LOOP
    for (int d = lane0; d < lanes; ++d)
    {
      const detail::SlotSum r = detail::pairwiseSlots<C>(
        0, [&](int i) { return detail::SlotSum{ tv[i][d], tgx[i][d], tgy[i][d], tgz[i][d] }; });
      dv[d] = r.v;
      dgx[d] = r.gx;
      dgy[d] = r.gy;
      dgz[d] = r.gz;
    }
    for (int d = d0; d < depths; ++d)
    {
      value += dv[d];
      if (Grad)
      {
        gx += dgx[d];
        gy += dgy[d];
        gz += dgz[d];
      }
    }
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
      // Node indices only (the node constants cached are evaluated above, by depth lanes).
      const float cellSize = 1.0f / static_cast<float>(res);
      const detail::SlotSum sum = detail::pairwiseSlots<S::count>(0, [&](int i) {
        return detail::nodeSlot<Blend, Grad>(
          tree, cache.node[d][i], i, w, ax, ay, az, cellSize, px, py, pz);
      });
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
