// SPDX-License-Identifier: BSD-3-Clause
// The evaluator of Evaluate.h through a per-ray (or per-row) memory of the descent: what
// consecutive samples of a ray share. The same value and gradient bit for bit. Included by
// Evaluate.h; include that.
#pragma once

#include "rbf/Evaluate.h"

#include <cstring>

namespace rbf
{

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
            t = slotTerm(tree, nd, d, cx, cy, cz, cellSize);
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

namespace detail
{

/// A sum of value and gradient over depths.
struct DepthSum
{
  float v, gx, gy, gz;
};

/**
 * 1-sample blending with the node constants cached: one slot per depth, of weight 1 at every
 * depth, so the depths side by side instead (the same weights slotWeights gives each depth,
 * the same sums in the same order). Adds depths [d0, depths) onto *s.
 */
template <int Blend, bool Grad, bool Fast>
RBF_HOSTDEV RBF_INLINE void cachedSingleSlot(
  const SlotCache<Blend, true>& cache, float px, float py, float pz, int d0, int depths, DepthSum* s)
{
  constexpr int M = SlotCache<Blend, true>::MaxDepth;
  const detail::AxisState a0 = detail::axisState(0.0f, 1, false);
  detail::SlotWeights<Blend> w;
  detail::slotWeights<Blend, Grad>(a0, a0, a0, w);
  float tv[M], tgx[M], tgy[M], tgz[M];
  // No mask: with one slot, update stops at the first depth without its node, so every
  // depth in [d0, depths) is live. Whole SSE vectors as in the blended path: lanes outside
  // [d0, depths) hold finite constants (zeroed by reset, or a node's) and are computed but
  // never summed.
  const int lane0 = d0 & ~3;
  const int lanes = (depths + 3) & ~3;
  RBF_SIMD_LOOP
  for (int d = lane0; d < lanes; ++d)
  {
    const typename SlotCache<Blend, true>::SlotTerms& t = cache.term;
    detail::slotContribution<Blend, Grad, Fast>(w, 0,
      t.mx[0][d], t.my[0][d], t.mz[0][d], t.ix[0][d],
      t.iy[0][d], t.iz[0][d], t.w0[0][d], t.w1[0][d], px, py, pz, tv[d], tgx[d], tgy[d], tgz[d]);
  }
  for (int d = d0; d < depths; ++d)
  {
    s->v += tv[d];
    if (Grad)
    {
      s->gx += tgx[d];
      s->gy += tgy[d];
      s->gz += tgz[d];
    }
  }
}

/// The slot weights of every depth lane (stages 1 and 2 of cachedLanes), in the caller's
/// arrays.
template <int Blend>
struct LaneWeights
{
  enum : int
  {
    M = SlotCache<Blend, true>::MaxDepth,
    C = Slots<Blend>::count
  };
  float (&wt)[C][M];
  float (&wgx)[C][M];
  float (&wgy)[C][M];
  float (&wgz)[C][M];
  float (&inv)[M];
  float (&sgx)[M];
  float (&sgy)[M];
  float (&sgz)[M];
};

/**
 * Stages 1 and 2 of cachedLanes over lanes [lane0, lanes): each axis's neighbour weight at
 * every depth (axisState's arithmetic, in float: cell indices below 2^12 are exact), then the
 * slots' weights (slotWeights' arithmetic and order of sums).
 */
template <int Blend, bool Grad>
RBF_HOSTDEV RBF_INLINE void laneWeights(
  float px, float py, float pz, int lane0, int lanes, const LaneWeights<Blend>& L)
{
  typedef detail::Slots<Blend> S;
  constexpr int M = LaneWeights<Blend>::M;
  constexpr int C = LaneWeights<Blend>::C;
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
  RBF_SIMD_LOOP
  for (int d = lane0; d < lanes; ++d)
  {
    float sum = 0.0f, ax = 0.0f, ay = 0.0f, az = 0.0f;
    for (int i = 0; i < C; ++i)
    {
      float a = 0.0f, b = 0.0f, c = 0.0f, w = 0.0f;
      detail::slotProduct<Grad>(S::bits(i), sx[d], dsx[d], sy[d], dsy[d], sz[d], dsz[d], &w,
        &a, &b, &c);
      L.wt[i][d] = w;
      L.wgx[i][d] = a;
      L.wgy[i][d] = b;
      L.wgz[i][d] = c;
      sum += w;
      ax += a;
      ay += b;
      az += c;
    }
    L.inv[d] = Blend == 4 ? 1.0f / sum : 1.0f;
    L.sgx[d] = ax;
    L.sgy[d] = ay;
    L.sgz[d] = az;
  }
}

/**
 * 4- and 8-sample blending with the node constants cached: the depths side by side (lanes),
 * one pass per stage over all depths instead of one depth after the other. Every lane
 * computes what the per-depth loop of cachedNodes computes for its depth (the same shared
 * functions: neighbourWeight, slotProduct, termContribution, the same order of sums), so the
 * value and gradient are the plain descent's bit for bit. Adds depths [d0, depths) onto *s.
 */
template <int Blend, bool Grad, bool Fast>
RBF_HOSTDEV RBF_INLINE void cachedLanes(
  const SlotCache<Blend, true>& cache, float px, float py, float pz, int d0, int depths, DepthSum* s)
{
  constexpr int M = LaneWeights<Blend>::M;
  constexpr int C = LaneWeights<Blend>::C;
  const typename SlotCache<Blend, true>::SlotTerms& t = cache.term;
  // All stages run over the lanes [d0 rounded down to 4, depths rounded up to 4): whole
  // SSE vectors, no scalar remainder; lanes outside [d0, depths) compute finite numbers
  // that no sum reads. (The fitter's increments ask for one depth: d0 = depths - 1.)
  const int lane0 = d0 & ~3;
  const int lanes = (depths + 3) & ~3;
  float value = s->v, gx = s->gx, gy = s->gy, gz = s->gz;
  float wt[C][M], wgx[C][M], wgy[C][M], wgz[C][M], inv[M], sgx[M], sgy[M], sgz[M];
  laneWeights<Blend, Grad>(
    px, py, pz, lane0, lanes, LaneWeights<Blend>{ wt, wgx, wgy, wgz, inv, sgx, sgy, sgz });
  // Stage 3: every slot's term at every depth; absent slots and those of weight 0 give
  // terms of +-0 (the same sums as skipping them, see slotLane). Four slots per pass where
  // all four are present at some depth asked for: their exponentials are independent
  // chains of dependent multiplies and adds, and one slot per pass left the frame waiting
  // on one chain at a time (head 512^2 4-/8-sample frames ~11 % faster, Docs/Rendering.md).
  // Otherwise one present slot per pass and absent ones skipped (the fitter's one-depth
  // increments, where neighbours are often absent).
  float tv[C][M], tgx[C][M], tgy[C][M], tgz[C][M];
  const auto slotLane = [&](int i, int d) {
    float v = 0.0f, a = 0.0f, b = 0.0f, c = 0.0f;
    detail::termContribution<Blend, Grad, Fast>(wt[i][d], inv[d], wgx[i][d], wgy[i][d], wgz[i][d],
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
  *s = DepthSum{ value, gx, gy, gz };
}

/// Node indices cached only: depth after depth as evaluateBlendRange, with its tail test.
template <int Blend, bool Terms, bool Grad, bool Fast>
RBF_HOSTDEV RBF_INLINE void cachedNodes(const OctreeView& tree, const SlotCache<Blend, Terms>& cache,
  float px, float py, float pz, int d0, int depths, TailCull* cull, DepthSum* s)
{
  typedef detail::Slots<Blend> S;
  const bool blend = Blend != 1;
  for (int d = d0; d < depths; ++d)
  {
    if (!Grad && cull && d > 0 && tree.tails && cache.node[d][0] != NoNode &&
      detail::tailMisses(tree, cache.node[d][0], s->v, *cull))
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
    const float cellSize = 1.0f / static_cast<float>(res);
    const detail::SlotSum sum = detail::pairwiseSlots<S::count>(0, [&](int i) {
      return detail::nodeSlot<Blend, Grad, Fast>(
        tree, cache.node[d][i], i, w, ax, ay, az, d, cellSize, px, py, pz);
    });
    s->v += sum.v;
    if (Grad)
    {
      s->gx += sum.gx;
      s->gy += sum.gy;
      s->gz += sum.gz;
    }
  }
}

/**
 * evaluateBlend(tree, u, maxLevel, grad) through a ray's SlotCache: the same value and
 * gradient bit for bit, without repeating the descent (and with Terms the node reads) for
 * the depths whose cells have not changed since the cache's last point.
 */
template <int Blend, bool Terms, bool Grad, bool Fast>
RBF_HOSTDEV RBF_INLINE float evaluateCached(const OctreeView& tree, Vec3 u, int minLevel,
  int maxLevel, Vec3* grad, SlotCache<Blend, Terms>& cache, float start, TailCull* cull)
{
  float px = detail::clamp01(u.x), py = detail::clamp01(u.y), pz = detail::clamp01(u.z);
  DepthSum s{ start, 0.0f, 0.0f, 0.0f };
  int depthLimit = tree.levels - 1;
  if (maxLevel < depthLimit)
    depthLimit = maxLevel < 0 ? 0 : maxLevel;
  const int depths = cache.update(tree, px, py, pz, depthLimit);
  const int d0 = minLevel < 0 ? 0 : minLevel;
  if constexpr (Blend == 1 && Terms)
    cachedSingleSlot<Blend, Grad, Fast>(cache, px, py, pz, d0, depths, &s);
  else if constexpr (Terms)
    cachedLanes<Blend, Grad, Fast>(cache, px, py, pz, d0, depths, &s);
  else
    cachedNodes<Blend, Terms, Grad, Fast>(tree, cache, px, py, pz, d0, depths, cull, &s);
  if (Grad)
    *grad = make_vec3(s.gx, s.gy, s.gz);
  return s.v;
}
} // namespace detail

/// evaluateBlendRange(tree, u, minLevel, maxLevel, grad, start) through a SlotCache: the
/// same value bit for bit (what the fitter's error pass adds along a row of samples).
template <int Blend, bool Terms, bool Fast = false>
RBF_HOSTDEV inline float evaluateBlendRangeCached(const OctreeView& tree, Vec3 u, int minLevel,
  int maxLevel, Vec3* grad, SlotCache<Blend, Terms>& cache, float start = 0.0f,
  TailCull* cull = nullptr)
{
  if (tree.nodeCount == 0 || tree.levels > SlotCache<Blend, Terms>::MaxDepth)
    return evaluateBlendRange<Blend, Fast>(
      tree, u, minLevel, maxLevel, grad, start, grad ? nullptr : cull);
  return grad ? detail::evaluateCached<Blend, Terms, true, Fast>(
                  tree, u, minLevel, maxLevel, grad, cache, start, nullptr)
              : detail::evaluateCached<Blend, Terms, false, Fast>(
                  tree, u, minLevel, maxLevel, grad, cache, start, cull);
}

template <int Blend, bool Terms>
RBF_HOSTDEV inline float evaluateBlendCached(const OctreeView& tree, Vec3 u, int maxLevel,
  Vec3* grad, SlotCache<Blend, Terms>& cache, TailCull* cull = nullptr)
{
  return evaluateBlendRangeCached<Blend, Terms>(tree, u, 0, maxLevel, grad, cache, 0.0f, cull);
}

/// evaluateBlendFast through a SlotCache (the CPU ray caster's fast evaluation): the same
/// value and gradient as evaluateBlendFast bit for bit.
template <int Blend, bool Terms>
RBF_HOSTDEV inline float evaluateBlendCachedFast(const OctreeView& tree, Vec3 u, int maxLevel,
  Vec3* grad, SlotCache<Blend, Terms>& cache, TailCull* cull = nullptr)
{
  return evaluateBlendRangeCached<Blend, Terms, true>(
    tree, u, 0, maxLevel, grad, cache, 0.0f, cull);
}

} // namespace rbf
