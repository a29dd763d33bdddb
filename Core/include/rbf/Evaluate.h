// SPDX-License-Identifier: BSD-3-Clause
// The one evaluator of the RBF octree: value and analytic gradient at a point of octree
// space, with 1-, 4- or 8-sample blending (paper 4.3) and a maximum depth (level of
// detail). The fitter's error, the sampler and both ray casters call this code.
#pragma once

#include "rbf/Descent.h"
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
template <int Blend, bool Grad, bool Fast = false>
RBF_HOSTDEV RBF_INLINE void termContribution(float wt, float inv, float wgx, float wgy,
  float wgz, float sgx, float sgy, float sgz, float mx, float my, float mz, float ix, float iy,
  float iz, float w0, float w1, float px, float py, float pz, float& tv, float& tgx, float& tgy,
  float& tgz)
{
  const float dx = (px - mx) * ix, dy = (py - my) * iy, dz = (pz - mz) * iz;
  const float x = -0.5f * (dx * dx + dy * dy + dz * dz);
  const float e = w1 * (Fast ? gaussExpFast(x) : gaussExp(x));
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

template <int Blend, bool Grad, bool Fast = false>
RBF_HOSTDEV RBF_INLINE void slotContribution(const SlotWeights<Blend>& w, int i, float mx,
  float my, float mz, float ix, float iy, float iz, float w0, float w1, float px, float py,
  float pz, float& tv, float& tgx, float& tgy, float& tgz)
{
  termContribution<Blend, Grad, Fast>(w.wt[i], w.inv,
    Grad ? w.wgx[i] : 0.0f, Grad ? w.wgy[i] : 0.0f,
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
template <int Blend, NodeForm F = NodeForm::Either>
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
  return childNode<F>(tree, parent, cx, cy, cz);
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

/// nodeTerm of a compact node at its depth (CompactView.h): the same floats as nodeTerm of
/// the PackedNode the file reader decodes from it, bit for bit (1 / sigma through the
/// reciprocal table: compactInverseWidth).
RBF_HOSTDEV RBF_INLINE NodeTerm compactNodeTerm(const CompactNode& n, const float* table, int depth,
  float lox, float loy, float loz, float cellSize)
{
  NodeTerm t;
  t.mx = lox + dequantizeCentre(n.q[0]) * cellSize;
  t.my = loy + dequantizeCentre(n.q[1]) * cellSize;
  t.mz = loz + dequantizeCentre(n.q[2]) * cellSize;
  t.ix = compactInverseWidth(table, n.s[0], depth);
  t.iy = compactInverseWidth(table, n.s[1], depth);
  t.iz = compactInverseWidth(table, n.s[2], depth);
  t.w0 = compactWeight(table, n.w0, depth, 0);
  t.w1 = compactWeight(table, n.w1, depth, 1);
  return t;
}

/// The term of node nd at `depth`, whose cell there is (cx, cy, cz), cellSize = 2^-depth:
/// precomputed when the view carries terms, else from the node in either form (the same
/// bits: computeNodeTerms calls this). Compact views carry no terms (CudaOctreeBuffer).
template <NodeForm F = NodeForm::Either>
RBF_HOSTDEV RBF_INLINE NodeTerm slotTerm(
  const OctreeView& tree, uint32_t nd, int depth, int cx, int cy, int cz, float cellSize)
{
  if (F != NodeForm::Compact && tree.terms)
    return loadTerm(tree.terms + nd);
  if (readsCompact<F>(tree))
    return compactNodeTerm(loadCompactNode(tree.compact + nd), tree.compactTable, depth,
      cx * cellSize, cy * cellSize, cz * cellSize, cellSize);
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
template <int Blend, bool Grad, bool Fast = false, NodeForm F = NodeForm::Either>
RBF_HOSTDEV RBF_INLINE SlotSum nodeSlot(const OctreeView& tree, uint32_t node, int i,
  const SlotWeights<Blend>& w, const AxisState& ax, const AxisState& ay, const AxisState& az,
  int depth, float cellSize, float px, float py, float pz)
{
  SlotSum r{ 0.0f, 0.0f, 0.0f, 0.0f };
  if (node == NoNode || w.wt[i] <= 0.0f)
    return r;
  const int s = Slots<Blend>::bits(i);
  const int cx = (s & 1) ? ax.nbr : ax.own;
  const int cy = (s & 2) ? ay.nbr : ay.own;
  const int cz = (s & 4) ? az.nbr : az.own;
  const NodeTerm t = slotTerm<F>(tree, node, depth, cx, cy, cz, cellSize);
  slotContribution<Blend, Grad, Fast>(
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
/// Compact views bound the subdivided nodes only, by child rank: a leaf has no tail bound.
template <NodeForm F = NodeForm::Either>
RBF_HOSTDEV RBF_INLINE bool tailMisses(
  const OctreeView& tree, uint32_t node, float value, const TailCull& cull)
{
  uint32_t index = node;
  if (readsCompact<F>(tree))
  {
    bool subdivided;
    index = childRank(tree.childRank, node, &subdivided);
    if (!subdivided)
      return false;
  }
  const uint32_t q = tree.tails[index];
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
template <int Blend, bool Fast = false, NodeForm F = NodeForm::Either>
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
        next[i] = detail::childSlot<Blend, F>(tree, slotNode, (s & 1) ? ax.nbr : ax.own,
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
      detail::tailMisses<F>(tree, slotNode[0], value, *cull))
    {
      cull->culled = true;
      break;
    }

    detail::SlotWeights<Blend> w;
    detail::slotWeights<Blend>(ax, ay, az, w);
    const float cellSize = 1.0f / static_cast<float>(res);
    const detail::SlotSum sum = detail::pairwiseSlots<S::count>(0, [&](int i) {
      return grad ? detail::nodeSlot<Blend, true, Fast, F>(tree, slotNode[i], i, w, ax, ay, az,
                      d, cellSize, px, py, pz)
                  : detail::nodeSlot<Blend, false, Fast, F>(tree, slotNode[i], i, w, ax, ay, az,
                      d, cellSize, px, py, pz);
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

template <int Blend, NodeForm F = NodeForm::Either>
RBF_HOSTDEV RBF_INLINE float evaluateBlend(
  const OctreeView& tree, Vec3 u, int maxLevel, Vec3* grad, TailCull* cull = nullptr)
{
  return evaluateBlendRange<Blend, false, F>(tree, u, 0, maxLevel, grad, 0.0f, grad ? nullptr : cull);
}

/**
 * The renderer's fast evaluation of F (RenderParams::exactEvaluation off): evaluateBlend's
 * descent, weights and order of sums with the fast exponential (gaussExpFast: truncated
 * support, cheaper polynomial), within the error budget of Docs/Rendering.md ("Error
 * budget"; core.TestFastEvaluate). The fitter and the sampler use evaluateBlend.
 */
template <int Blend, NodeForm F = NodeForm::Either>
RBF_HOSTDEV RBF_INLINE float evaluateBlendFast(
  const OctreeView& tree, Vec3 u, int maxLevel, Vec3* grad, TailCull* cull = nullptr)
{
  return evaluateBlendRange<Blend, true, F>(tree, u, 0, maxLevel, grad, 0.0f, grad ? nullptr : cull);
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
  PointDescent at(u);
  while (at.depth < depthLimit && at.down(tree))
  {
    h.node = at.node;
    h.depth = at.depth;
    h.cell[0] = at.cell[0];
    h.cell[1] = at.cell[1];
    h.cell[2] = at.cell[2];
  }
  return h;
}

/// Dequantised conservative bounds of F over a node's cell. A compact node's 8-bit codes
/// count as their 16-bit equivalents times 257, as the file reader makes them.
template <NodeForm F = NodeForm::Either>
RBF_HOSTDEV RBF_INLINE void nodeBounds(const OctreeView& tree, uint32_t node, float* lo, float* hi)
{
  uint32_t vmin, vmax;
  if (readsCompact<F>(tree))
  {
    const CompactNode n = loadCompactNode(tree.compact + node);
    vmin = n.vmin * 257u;
    vmax = n.vmax * 257u;
  }
  else
  {
    const PackedNode& n = tree.nodes[node];
    vmin = n.vmin;
    vmax = n.vmax;
  }
  *lo = tree.boundLo + static_cast<float>(vmin) * tree.boundScale;
  *hi = tree.boundLo + static_cast<float>(vmax) * tree.boundScale;
}

} // namespace rbf

// The per-ray cached evaluator (SlotCache, evaluateBlendCached), which builds on the above.
#include "rbf/EvaluateCached.h"
