// SPDX-License-Identifier: BSD-3-Clause
// The one evaluator of the RBF octree: value and analytic gradient at a point of octree
// space, with 1-, 4- or 8-sample blending (paper 4.3) and a maximum depth (level of
// detail). The fitter's error, the sampler and both ray casters call this code.
#pragma once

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

RBF_HOSTDEV RBF_INLINE float clamp01(float v) { return v < 0.0f ? 0.0f : (v > 1.0f ? 1.0f : v); }

/// Per-axis position relative to the cells at one depth.
struct AxisState
{
  int own;      // cell index containing u
  int nbr;      // nearest neighbouring cell index, or -1 when outside the domain
  float s;      // neighbour weight in [0, 1/2]
  float ds;     // d s / d u (octree units)
};

RBF_HOSTDEV RBF_INLINE AxisState axisState(float u, int res, bool blend)
{
  AxisState a;
  float c = u * static_cast<float>(res);
  int o = static_cast<int>(floorf(c));
  if (o < 0)
    o = 0;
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

template <int Blend>
RBF_HOSTDEV RBF_INLINE bool slotUsed(int s)
{
  return Blend == 8 ? true : (Blend == 4 ? (s == 0 || s == 1 || s == 2 || s == 4) : s == 0);
}

} // namespace detail

/// Gaussian of one node and its gradient at u; cellLo/cellSize locate the node's cell.
RBF_HOSTDEV RBF_INLINE float nodeValue(const PackedNode& n, float ux, float uy, float uz, float lox,
  float loy, float loz, float cellSize, float* gx, float* gy, float* gz)
{
  float mx = lox + dequantizeCentre(n.mu[0]) * cellSize;
  float my = loy + dequantizeCentre(n.mu[1]) * cellSize;
  float mz = loz + dequantizeCentre(n.mu[2]) * cellSize;
  float ix = 1.0f / n.sigma[0], iy = 1.0f / n.sigma[1], iz = 1.0f / n.sigma[2];
  float dx = (ux - mx) * ix, dy = (uy - my) * iy, dz = (uz - mz) * iz;
  float e = n.w1 * expf(-0.5f * (dx * dx + dy * dy + dz * dz));
  if (gx)
  {
    *gx = -e * dx * ix;
    *gy = -e * dy * iy;
    *gz = -e * dz * iz;
  }
  return n.w0 + e;
}

/**
 * The terms of F(u) from depths minLevel..maxLevel and, if grad is non-null, their gradient
 * (octree units). u is clamped to the unit cube. maxLevel: deepest depth used (0 = root
 * only); values >= levels use the whole octree. minLevel > 0 gives one level's increment
 * (what the fitter adds level by level); the full F is minLevel = 0.
 * `start` is the value the terms are added onto, in the same order and float arithmetic
 * as the full evaluation: a fitter that keeps evaluateRange(0..d-1) per sample and passes
 * it here gets exactly evaluate(0..d), bit for bit.
 */
template <int Blend>
RBF_HOSTDEV inline float evaluateBlendRange(
  const OctreeView& tree, Vec3 u, int minLevel, int maxLevel, Vec3* grad, float start = 0.0f)
{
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
  uint32_t slotNode[8];
  int ownPrev[3] = { 0, 0, 0 };
  for (int s = 0; s < 8; ++s)
    slotNode[s] = NoNode;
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
      uint32_t next[8];
#ifdef __CUDACC__
#pragma unroll
#endif
      for (int s = 0; s < 8; ++s)
      {
        next[s] = NoNode;
        if (!detail::slotUsed<Blend>(s))
          continue;
        int cx = (s & 1) ? ax.nbr : ax.own;
        int cy = (s & 2) ? ay.nbr : ay.own;
        int cz = (s & 4) ? az.nbr : az.own;
        if (cx < 0 || cy < 0 || cz < 0)
          continue;
        int ps = ((cx >> 1) != ownPrev[0] ? 1 : 0) | ((cy >> 1) != ownPrev[1] ? 2 : 0) |
          ((cz >> 1) != ownPrev[2] ? 4 : 0);
        uint32_t parent = slotNode[ps];
        if (parent == NoNode)
          continue;
        uint32_t first = tree.nodes[parent].firstChild;
        if (first == 0)
          continue;
        next[s] = first + static_cast<uint32_t>((cx & 1) | ((cy & 1) << 1) | ((cz & 1) << 2));
      }
      bool any = false;
      for (int s = 0; s < 8; ++s)
      {
        slotNode[s] = next[s];
        any = any || next[s] != NoNode;
      }
      if (!any)
        break;
    }
    ownPrev[0] = ax.own;
    ownPrev[1] = ay.own;
    ownPrev[2] = az.own;
    if (d < minLevel)
      continue;

    // Partition-of-unity weights of the slots and their gradients.
    float wt[8], wgx[8], wgy[8], wgz[8];
    float sum = 0.0f, sgx = 0.0f, sgy = 0.0f, sgz = 0.0f;
#ifdef __CUDACC__
#pragma unroll
#endif
    for (int s = 0; s < 8; ++s)
    {
      wt[s] = wgx[s] = wgy[s] = wgz[s] = 0.0f;
      if (!detail::slotUsed<Blend>(s))
        continue;
      float fx = (s & 1) ? ax.s : 1.0f - ax.s, dfx = (s & 1) ? ax.ds : -ax.ds;
      float fy = (s & 2) ? ay.s : 1.0f - ay.s, dfy = (s & 2) ? ay.ds : -ay.ds;
      float fz = (s & 4) ? az.s : 1.0f - az.s, dfz = (s & 4) ? az.ds : -az.ds;
      wt[s] = fx * fy * fz;
      wgx[s] = dfx * fy * fz;
      wgy[s] = fx * dfy * fz;
      wgz[s] = fx * fy * dfz;
      sum += wt[s];
      sgx += wgx[s];
      sgy += wgy[s];
      sgz += wgz[s];
    }
    // 8-sample weights sum to one by construction; 4-sample ones are renormalised.
    float inv = Blend == 4 ? 1.0f / sum : 1.0f;

    const float cellSize = 1.0f / static_cast<float>(res);
#ifdef __CUDACC__
#pragma unroll
#endif
    for (int s = 0; s < 8; ++s)
    {
      if (!detail::slotUsed<Blend>(s) || slotNode[s] == NoNode || wt[s] <= 0.0f)
        continue;
      const PackedNode n = loadNode(tree.nodes + slotNode[s]); // two 128-bit loads on the GPU
      int cx = (s & 1) ? ax.nbr : ax.own;
      int cy = (s & 2) ? ay.nbr : ay.own;
      int cz = (s & 4) ? az.nbr : az.own;
      float ngx, ngy, ngz;
      float g = nodeValue(n, px, py, pz, cx * cellSize, cy * cellSize, cz * cellSize, cellSize,
        grad ? &ngx : nullptr, &ngy, &ngz);
      float b = wt[s] * inv;
      value += b * g;
      if (grad)
      {
        float bgx = wgx[s], bgy = wgy[s], bgz = wgz[s];
        if (Blend == 4)
        {
          bgx = (wgx[s] - wt[s] * inv * sgx) * inv;
          bgy = (wgy[s] - wt[s] * inv * sgy) * inv;
          bgz = (wgz[s] - wt[s] * inv * sgz) * inv;
        }
        gx += b * ngx + g * bgx;
        gy += b * ngy + g * bgy;
        gz += b * ngz + g * bgz;
      }
    }
  }
  if (grad)
    *grad = make_vec3(gx, gy, gz);
  return value;
}

template <int Blend>
RBF_HOSTDEV RBF_INLINE float evaluateBlend(const OctreeView& tree, Vec3 u, int maxLevel, Vec3* grad)
{
  return evaluateBlendRange<Blend>(tree, u, 0, maxLevel, grad);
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
