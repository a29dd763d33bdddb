// SPDX-License-Identifier: BSD-3-Clause
// Conservative bounds of the reconstructed function over every node's cell, and the tail
// bounds (what the depths below a node can add). The method and its derivation are in
// Docs/Reconstruction.md ("Bounds for empty-space skipping").
#include "BoundsWalk.h"

#include <memory>

namespace rbf
{
namespace bounds
{

namespace
{

// Single precision (the exponentials dominate the cost); every rounding here, the
// exponential's 2 ulp included, is far below the relative margin computeConservativeBounds
// widens all bounds by. The exponentials are the evaluator's branch-free exp: exp(-0) = 1
// exactly; below exp(-87) it returns 0, a valid lower bound, and an upper one is raised to
// 1.7e-38 > exp(-87). axisFactor is one axis; nodeOverBox takes the three axes' six
// exponentials in one loop (a vector pass), with the same arithmetic on either side of it.

/// Before the exponentials: the offsets |t| of the interval's nearest and farthest points
/// from the centre (in widths), the exponents of the factor there and the inverse width.
struct AxisArgs
{
  float near, far, inv, argNear, argFar;
};

AxisArgs axisArgs(const PackedNode& n, int a, double cellLo, double cellSize, double lo, double hi)
{
  const double mu = cellLo + static_cast<double>(dequantizeCentre(n.mu[a])) * cellSize;
  const double iv = 1.0 / static_cast<double>(n.sigma[a]);
  const float p = static_cast<float>((lo - mu) * iv), q = static_cast<float>((hi - mu) * iv);
  AxisArgs r;
  r.near = (p <= 0.0f && q >= 0.0f) ? 0.0f : std::min(std::fabs(p), std::fabs(q));
  r.far = std::max(std::fabs(p), std::fabs(q));
  r.inv = static_cast<float>(iv);
  r.argNear = -0.5f * r.near * r.near;
  r.argFar = -0.5f * r.far * r.far;
  return r;
}

/// After them: expNear = exp(argNear), expFar = exp(argFar).
AxisFactor axisFinish(const AxisArgs& x, float expNear, float expFar)
{
  AxisFactor f;
  f.eMax = std::max(expNear, 1.7e-38f);
  f.eMin = expFar;
  // sup of |t| e^{-t^2/2} over |t| in [near, far]: unimodal, peak at |t| = 1.
  float h;
  if (x.near >= 1.0f)
    h = x.near * f.eMax;
  else if (x.far <= 1.0f)
    h = x.far * f.eMin;
  else
    h = 0.60653066f; // e^{-1/2}
  f.e1 = h * x.inv;
  return f;
}

NodeOverBox nodeOverBox(const PackedNode& n, const double cellLo[3], double cellSize,
  const double lo[3], const double hi[3])
{
  AxisArgs x[3];
  float arg[6], e[6];
  for (int a = 0; a < 3; ++a)
  {
    x[a] = axisArgs(n, a, cellLo[a], cellSize, lo[a], hi[a]);
    arg[a] = x[a].argNear;
    arg[3 + a] = x[a].argFar;
  }
  for (int i = 0; i < 6; ++i)
    e[i] = detail::expNonPositive(arg[i]);
  AxisFactor f[3];
  for (int a = 0; a < 3; ++a)
    f[a] = axisFinish(x[a], e[a], e[3 + a]);
  return combineAxes(n, f);
}

} // namespace

AxisFactor axisFactor(
  const PackedNode& n, int a, double cellLo, double cellSize, double lo, double hi)
{
  const AxisArgs x = axisArgs(n, a, cellLo, cellSize, lo, hi);
  return axisFinish(x, detail::expNonPositive(x.argNear), detail::expNonPositive(x.argFar));
}

/**
 * Depth j's term T_j (j <= the node's depth) over a box, per blend mode (1, 4, 8).
 * T_j = sum_s b_s g_s with a partition of unity b (missing nodes are slots with g = 0), so
 * T_j lies in the hull of the slots' g over the box. Often tighter when the box is small
 * against depth j's cells: the mean-value form T_j(c) +- sum_k h_k sup|dT_j/du_k|, T_j(c) from
 * the shared evaluator at the box centre and, since sum_s db_s = 0,
 *   |dT_j/du_k| <= (sum_s |db_s/du_k|) * R + max_s sup|dg_s/du_k|,
 * R half the hull's width. The 8-sample weights give sum_s |db_s/du_k| = 2|s'_k|, the
 * renormalised 4-sample ones at most 8|s'_k| (their sum is >= 1/2), with |s'_k| = 4 t res_j at
 * distance t (in depth-j cells) from the cell centre; 1-sample has the own node only.
 */
void Bounder::scanSlots(const Frame* path, const Box& box, int j, SlotScan* out) const
{
  const Frame& at = path[j];
  const double size = 1.0 / static_cast<double>(1 << box.vd);
  const double cellSize = 1.0 / static_cast<double>(1 << j);
  double lo[3], hi[3];
  int from[3], to[3];
  for (int a = 0; a < 3; ++a)
  {
    lo[a] = box.cell[a] * size;
    hi[a] = lo[a] + size;
    const bool upper = j < box.vd && ((box.cell[a] >> (box.vd - j - 1)) & 1) != 0;
    from[a] = j == box.vd ? -1 : (upper ? 0 : -1);
    to[a] = j == box.vd ? 1 : (upper ? 1 : 0);
  }
  SlotScan& r = *out;
  Interval& hull = r.hull;
  Interval& own = r.own;
  double* slope = r.slope;
  double* ownSlope = r.ownSlope;
  double& mag = r.mag;
  Interval* slotValue = r.slotValue;
  int* slotAxes = r.slotAxes;
  int& slots = r.slots;
  for (int dz = from[2]; dz <= to[2]; ++dz)
    for (int dy = from[1]; dy <= to[1]; ++dy)
      for (int dx = from[0]; dx <= to[0]; ++dx)
      {
        const uint32_t m = at.nbr[(dx + 1) + 3 * (dy + 1) + 9 * (dz + 1)];
        if (m == Outside)
          continue;
        const int axes = (dx != 0 ? 1 : 0) | (dy != 0 ? 2 : 0) | (dz != 0 ? 4 : 0);
        if (m == NoNode)
        {
          hull.include(0.0);
          if (j < box.vd && axes != 0)
          {
            slotValue[slots] = Interval{ 0.0, 0.0 };
            slotAxes[slots++] = axes;
          }
          continue;
        }
        const double cl[3] = { (at.cell[0] + dx) * cellSize, (at.cell[1] + dy) * cellSize,
          (at.cell[2] + dz) * cellSize };
        const NodeOverBox g = nodeOverBox(Tree.nodes[m], cl, cellSize, lo, hi);
        hull.include(g.value);
        if (j < box.vd && axes != 0)
        {
          slotValue[slots] = g.value;
          slotAxes[slots++] = axes;
        }
        mag = std::max(mag, std::max(std::fabs(g.value.lo), std::fabs(g.value.hi)));
        for (int a = 0; a < 3; ++a)
          slope[a] = std::max(slope[a], g.d1[a]);
        if (dx == 0 && dy == 0 && dz == 0)
        {
          own = g.value;
          for (int a = 0; a < 3; ++a)
            ownSlope[a] = g.d1[a];
        }
      }
}

void Bounder::depthTerm(
  const Frame* path, const Box& box, int j, Interval out[3], double* magnitude) const
{
  const Frame& at = path[j];
  const double res = static_cast<double>(1 << j);
  const double size = 1.0 / static_cast<double>(1 << box.vd);
  const double cellSize = 1.0 / res;
  DepthGeometry geo;
  geo.res = res;
  geo.finer = j < box.vd;
  double centre[3];
  for (int a = 0; a < 3; ++a)
  {
    const double lo = box.cell[a] * size, hi = lo + size;
    centre[a] = lo + 0.5 * size;
    geo.half[a] = 0.5 * size;
    // Slots that can carry weight on the box: the own cell and, per axis, the neighbour on
    // the box's side of the depth-j cell centre; both sides when the box is the depth-j cell.
    const double c0 = (at.cell[a] + 0.5) * cellSize;
    geo.tMax[a] = j == box.vd
      ? 0.5
      : std::min(0.5, std::max(std::fabs(lo - c0), std::fabs(hi - c0)) * res);
  }
  const Vec3 u = make_vec3(
    static_cast<float>(centre[0]), static_cast<float>(centre[1]), static_cast<float>(centre[2]));
  SlotScan sc;
  scanSlots(path, box, j, &sc);
  *magnitude += sc.mag;
  auto centreValue = [&](int b)
  { return static_cast<double>(evaluateRange(View, u, j, j, BlendModes[b], nullptr)); };
  finishDepthTerm(sc, geo, centreValue, out);
}

/**
 * Deeper depths on a leaf's cell: nodes of depths > the leaf's whose blending support (their
 * cell grown by half a cell) meets the cell leak into it from subdivided neighbours.
 */
void Bounder::collectLeaks(const Frame& own, int depth, std::vector<LeakNode>* out) const
{
  const double size = 1.0 / static_cast<double>(1 << depth);
  double lo[3], hi[3];
  for (int a = 0; a < 3; ++a)
  {
    lo[a] = own.cell[a] * size;
    hi[a] = lo[a] + size;
  }
  std::vector<LeakNode> work;
  for (int k = 0; k < 27; ++k)
  {
    const uint32_t m = own.nbr[k];
    if (k == 13 || m == Outside || m == NoNode || Tree.nodes[m].firstChild == 0)
      continue;
    work.push_back(LeakNode{ m, depth,
      { own.cell[0] + (k % 3) - 1, own.cell[1] + (k / 3) % 3 - 1, own.cell[2] + k / 9 - 1 } });
  }
  while (!work.empty())
  {
    const LeakNode it = work.back();
    work.pop_back();
    const uint32_t first = Tree.nodes[it.node].firstChild;
    const int cd = it.depth + 1;
    if (first == 0 || cd >= View.levels)
      continue;
    const double cs = 1.0 / static_cast<double>(1 << cd);
    for (int c = 0; c < 8; ++c)
    {
      LeakNode ch{ first + static_cast<uint32_t>(c), cd,
        { 2 * it.cell[0] + (c & 1), 2 * it.cell[1] + ((c >> 1) & 1),
          2 * it.cell[2] + ((c >> 2) & 1) } };
      bool meets = true;
      for (int a = 0; a < 3; ++a)
        meets = meets && std::max(lo[a], (ch.cell[a] - 0.5) * cs) < std::min(hi[a], (ch.cell[a] + 1.5) * cs);
      if (!meets)
        continue;
      out->push_back(ch);
      work.push_back(ch);
    }
  }
}

/// Per depth below a leaf, the hull of 0 and the leaking nodes' g over the box: the box's
/// own slot is missing there, so each deeper T_j lies in it.
void Bounder::leakDepths(
  const Box& box, const std::vector<LeakNode>& leaks, Interval deeper[]) const
{
  const double size = 1.0 / static_cast<double>(1 << box.vd);
  double lo[3], hi[3];
  for (int a = 0; a < 3; ++a)
  {
    lo[a] = box.cell[a] * size;
    hi[a] = lo[a] + size;
  }
  for (int j = 0; j < MaxLevels; ++j)
    deeper[j] = Empty;
  for (const LeakNode& m : leaks)
  {
    const double cs = 1.0 / static_cast<double>(1 << m.depth);
    double slo[3], shi[3], cl[3];
    bool meets = true;
    for (int a = 0; a < 3; ++a)
    {
      cl[a] = m.cell[a] * cs;
      slo[a] = std::max(lo[a], cl[a] - 0.5 * cs);
      shi[a] = std::min(hi[a], cl[a] + 1.5 * cs);
      meets = meets && slo[a] < shi[a];
    }
    if (!meets)
      continue;
    const NodeOverBox g = nodeOverBox(Tree.nodes[m.node], cl, cs, slo, shi);
    deeper[m.depth].include(g.value);
    deeper[m.depth].include(0.0);
  }
}

/**
 * Every truncation L >= depth of F over the box, all blend modes: the depths <= depth by
 * depthTerm, summed; for L > depth (a leaf's cell only) the leaking nodes: the box's own
 * slot is missing there, so each deeper T_j lies in the hull of 0 and their g over the box.
 */
Interval Bounder::boxBound(const Frame* path, int depth, const Box& box,
  const std::vector<LeakNode>& leaks, double* magnitude) const
{
  Interval sum[3] = { { 0, 0 }, { 0, 0 }, { 0, 0 } };
  double mag = 0.0;
  for (int j = 0; j <= depth; ++j)
  {
    Interval t[3];
    depthTerm(path, box, j, t, &mag);
    for (int b = 0; b < 3; ++b)
    {
      sum[b].lo += t[b].lo;
      sum[b].hi += t[b].hi;
    }
  }
  Interval all = Empty;
  for (int b = 0; b < 3; ++b)
    all.include(sum[b]);
  if (!leaks.empty())
  {
    Interval deeper[MaxLevels];
    leakDepths(box, leaks, deeper);
    for (int b = 1; b < 3; ++b)
    {
      Interval s = sum[b];
      for (int j = depth + 1; j < View.levels; ++j)
      {
        if (deeper[j].empty())
          continue;
        s.lo += deeper[j].lo;
        s.hi += deeper[j].hi;
        mag += std::max(std::fabs(deeper[j].lo), std::fabs(deeper[j].hi));
        all.include(s);
      }
    }
  }
  *magnitude = std::max(*magnitude, mag);
  return all;
}

/// Where a box's bound is wide, the hull of its eight halves' bounds (each rigorous, and
/// tighter: the mean-value widths shrink with the box) narrows it.
Interval Bounder::refine(const Frame* path, int depth, const Box& box,
  const std::vector<LeakNode>& leaks, double* magnitude, int* budget) const
{
  Interval b = boxBound(path, depth, box, leaks, magnitude);
  if (!(b.width() > RefineWidth) || box.vd >= MaxVirtualDepth || *budget < 8)
    return b;
  *budget -= 8;
  Interval h = Empty;
  for (int c = 0; c < 8; ++c)
  {
    Box sub{ box.vd + 1,
      { 2 * box.cell[0] + (c & 1), 2 * box.cell[1] + ((c >> 1) & 1), 2 * box.cell[2] + ((c >> 2) & 1) } };
    h.include(refine(path, depth, sub, leaks, magnitude, budget));
  }
  b.intersect(h);
  return b;
}

void childFrame(const OctreeView& tree, const Frame& f, int depth, int c, Frame* out)
{
  Frame& ch = *out;
  ch.cell[0] = 2 * f.cell[0] + (c & 1);
  ch.cell[1] = 2 * f.cell[1] + ((c >> 1) & 1);
  ch.cell[2] = 2 * f.cell[2] + ((c >> 2) & 1);
  ch.node = childNode(tree, f.node, ch.cell[0], ch.cell[1], ch.cell[2]);
  const int res = 1 << (depth + 1);
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx)
      {
        const int k = (dx + 1) + 3 * (dy + 1) + 9 * (dz + 1);
        const int q[3] = { ch.cell[0] + dx, ch.cell[1] + dy, ch.cell[2] + dz };
        if (q[0] < 0 || q[1] < 0 || q[2] < 0 || q[0] >= res || q[1] >= res || q[2] >= res)
        {
          ch.nbr[k] = Outside;
          continue;
        }
        const int pk = ((q[0] >> 1) - f.cell[0] + 1) + 3 * ((q[1] >> 1) - f.cell[1] + 1) +
          9 * ((q[2] >> 1) - f.cell[2] + 1);
        const uint32_t p = f.nbr[pk];
        ch.nbr[k] = p == Outside || p == NoNode ? NoNode : childNode(tree, p, q[0], q[1], q[2]);
      }
}

} // namespace bounds

using namespace bounds;

bool computeConservativeBounds(Octree& tree, const BoundsControl& control)
{
  const size_t count = tree.nodes.size();
  if (count == 0)
    return true;
  std::vector<Interval> bound(count, Empty);
  std::vector<double> magnitude(count, 0.0);
  // Cells whose bound is wider than 2 % of the data range are refined (virtual sub-cells).
  const double range = tree.info.valueMax - tree.info.valueMin;
  const Bounder bounder(tree, range > 0.0 && std::isfinite(range) ? 0.02 * range : 1e300);
  if (!visitPostOrder(tree, [&](const Frame* path, int depth) {
    const uint32_t node = path[depth].node;
    const PackedNode& n = tree.nodes[node];
    double mag = 0.0;
    Interval b = bounder.nodeBound(path, depth, n.firstChild == 0, &mag);
    if (n.firstChild != 0)
    {
      // F_L for L > d over C: the children's cells cover C.
      for (int k = 0; k < 8; ++k)
      {
        b.include(bound[n.firstChild + k]);
        mag = std::max(mag, magnitude[n.firstChild + k]);
      }
    }
    bound[node] = b;
    magnitude[node] = mag;
  }, control))
    return false;

  double lo = 1e300, hi = -1e300, magAll = 0.0;
  for (size_t i = 0; i < count; ++i)
  {
    lo = std::min(lo, bound[i].lo);
    hi = std::max(hi, bound[i].hi);
    magAll = std::max(magAll, magnitude[i]);
  }
  // The renderer sums the terms in float and dequantises the bounds in float: widen by far
  // more than the rounding of a sum of that many terms of that size can reach.
  // (The evaluator's differences u - mu of numbers near 1, divided by widths down to a
  // fraction of a finest cell, cost the most: about 1e-5 of a Gaussian's weight.)
  const double margin = 1e-4 * std::max({ magAll, std::fabs(lo), std::fabs(hi), 1e-30 });
  lo -= 2 * margin;
  hi += 2 * margin;
  if (!(hi > lo))
    hi = lo + 1.0;
  tree.info.boundLo = lo;
  tree.info.boundHi = hi;
  for (size_t i = 0; i < count; ++i)
  {
    tree.nodes[i].vmin = quantizeLower(bound[i].lo - margin, lo, hi);
    tree.nodes[i].vmax = quantizeUpper(bound[i].hi + margin, lo, hi);
  }
  // New node bounds make any tail bounds and skip grid stale (they share the margin's scale),
  // and the compact form's bound codes.
  tree.compact = CompactNodes();
  tree.tails.clear();
  tree.tailScale = 0.0f;
  tree.skipGrid.clear();
  tree.skipGridDepth = -1;
  tree.skipGridSparse = 0;
  if (control.progress)
    control.progress(1.0);
  return true;
}

bool computeTailBounds(Octree& tree, const BoundsControl& control)
{
  const size_t count = tree.nodes.size();
  tree.tails.clear();
  tree.tailScale = 0.0f;
  if (count == 0)
    return true;
  // No refinement: a node's own term over its cell is one depthTerm (the mean-value forms
  // already tighten it where the cell is small against the slots' Gaussians).
  const Bounder bounder(tree, 1e300);
  std::vector<Interval> own(count, Empty), tail(count, Empty);
  std::vector<double> magnitude(count, 0.0);
  if (!visitPostOrder(tree, [&](const Frame* path, int depth) {
    const uint32_t node = path[depth].node;
    const PackedNode& n = tree.nodes[node];
    double mag = 0.0;
    own[node] = bounder.ownTerm(path, depth, &mag);
    Interval t{ 0.0, 0.0 }; // truncated at the node's own depth: nothing added
    if (n.firstChild == 0)
      t = bounder.leafTail(path, depth, &mag);
    else
      // The children's cells cover the node's: below it, a sample adds its child's depth
      // term and then what lies below that child.
      for (int k = 0; k < 8; ++k)
      {
        const uint32_t c = n.firstChild + static_cast<uint32_t>(k);
        t.include(Interval{ own[c].lo + tail[c].lo, own[c].hi + tail[c].hi });
      }
    tail[node] = t;
    magnitude[node] = mag;
  }, control))
    return false;
  double magAll = 0.0, extent = 0.0;
  for (size_t i = 0; i < count; ++i)
  {
    magAll = std::max(magAll, magnitude[i]);
    extent = std::max(
      { extent, std::fabs(own[i].lo + tail[i].lo), std::fabs(own[i].hi + tail[i].hi) });
  }
  // The same float-rounding margin as the node bounds, for a sum of up to `levels` depths
  // (each depth's magnitude at most magAll) compared against a float partial sum.
  const double levels = static_cast<double>(tree.view().levels);
  const double margin = 1e-4 *
    std::max({ levels * magAll, std::fabs(tree.info.boundLo), std::fabs(tree.info.boundHi),
      tree.info.valueMax - tree.info.valueMin, 1e-30 });
  const double scale = (extent + 4.0 * margin) / 32000.0;
  if (!(scale > 0.0) || !std::isfinite(scale))
    return true; // no tails: the renderer evaluates every sample in full
  tree.tails.resize(count);
  const float fscale = static_cast<float>(scale);
  const double dscale = static_cast<double>(fscale);
  for (size_t i = 0; i < count; ++i)
  {
    // Stored: the node's own depth and everything below it (the evaluator tests a sample
    // before it spends the node's depth on it).
    const double lo = std::floor((own[i].lo + tail[i].lo - margin) / dscale) - 1.0;
    const double hi = std::ceil((own[i].hi + tail[i].hi + margin) / dscale) + 1.0;
    const uint32_t qlo = static_cast<uint32_t>(std::max(0.0, std::min(65535.0, lo + 32768.0)));
    const uint32_t qhi = static_cast<uint32_t>(std::max(0.0, std::min(65535.0, hi + 32768.0)));
    tree.tails[i] = qlo | (qhi << 16);
  }
  tree.tailScale = fscale;
  if (control.progress)
    control.progress(1.0);
  return true;
}

} // namespace rbf
