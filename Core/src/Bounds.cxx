// SPDX-License-Identifier: BSD-3-Clause
// Conservative bounds of the reconstructed function over every node's cell. The method and
// its derivation are in Docs/Reconstruction.md ("Bounds for empty-space skipping").
#include "rbf/Bounds.h"

#include "rbf/Evaluate.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <memory>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace rbf
{
namespace
{

struct Interval
{
  double lo, hi;
  void include(double v)
  {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  void include(const Interval& o)
  {
    lo = std::min(lo, o.lo);
    hi = std::max(hi, o.hi);
  }
  void intersect(const Interval& o)
  {
    lo = std::max(lo, o.lo);
    hi = std::min(hi, o.hi);
  }
  bool empty() const { return lo > hi; }
  double width() const { return hi - lo; }
};

constexpr Interval Empty{ 1e300, -1e300 };
constexpr uint32_t Outside = 0xFFFFFFFEu; // neighbour cell outside the domain
constexpr int BlendModes[3] = { 1, 4, 8 };

/// One depth of the path from the root to a node: the node, its cell and its 3x3x3
/// neighbourhood at that depth (NoNode: missing, Outside: beyond the domain).
struct Frame
{
  uint32_t node;
  int cell[3];
  uint32_t nbr[27];
};


/// A node's g = w0 + w1 phi over a box: its range and per-axis bounds of |dg/du_k|, from
/// the exact per-axis extrema of the separable Gaussian.
struct NodeOverBox
{
  Interval value;
  double d1[3];
};

/// One axis of the separable Gaussian over [lo, hi]: the extrema of its factor and the
/// sup of the factor's derivative.
struct AxisFactor
{
  float eMin, eMax, e1;
};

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

AxisFactor axisFactor(const PackedNode& n, int a, double cellLo, double cellSize, double lo, double hi)
{
  const AxisArgs x = axisArgs(n, a, cellLo, cellSize, lo, hi);
  return axisFinish(x, detail::expNonPositive(x.argNear), detail::expNonPositive(x.argFar));
}

NodeOverBox combineAxes(const PackedNode& n, const AxisFactor f[3])
{
  NodeOverBox r;
  const double w0 = n.w0, w1 = n.w1, aw = std::fabs(w1);
  const double phiLo = static_cast<double>(f[0].eMin) * f[1].eMin * f[2].eMin;
  const double phiHi = static_cast<double>(f[0].eMax) * f[1].eMax * f[2].eMax;
  r.value =
    Interval{ w0 + std::min(w1 * phiLo, w1 * phiHi), w0 + std::max(w1 * phiLo, w1 * phiHi) };
  r.d1[0] = aw * f[0].e1 * f[1].eMax * f[2].eMax;
  r.d1[1] = aw * f[0].eMax * f[1].e1 * f[2].eMax;
  r.d1[2] = aw * f[0].eMax * f[1].eMax * f[2].e1;
  return r;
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

/**
 * The axis factors of the nodes met while one leaf's virtual sub-boxes are bounded: boxes of
 * one depth in a row share their intervals on two axes, so most factors repeat (7x on the
 * UNC head). Keyed by node, axis, box depth and the box's cell on that axis (what the
 * interval is made of), valid for one leaf (reset between leaves; the generation stamp
 * makes that O(1)).
 */
class AxisMemo
{
public:
  void reset()
  {
    if (++Gen == 0)
    {
      for (Entry& e : Table)
        e.gen = 0;
      Gen = 1;
    }
    Used = 0;
  }
  /// The entry of key: found true with its factor, or a fresh one to fill in.
  AxisFactor* find(uint64_t key, bool* found)
  {
    if (2 * (Used + 1) > Table.size())
      grow();
    const size_t mask = Table.size() - 1;
    for (size_t i = hash(key) & mask;; i = (i + 1) & mask)
    {
      Entry& e = Table[i];
      if (e.gen != Gen)
      {
        e.gen = Gen;
        e.key = key;
        ++Used;
        *found = false;
        return &e.f;
      }
      if (e.key == key)
      {
        *found = true;
        return &e.f;
      }
    }
  }
  /// leak: the interval is the box's clipped to a leaking node's support (leakDepths).
  /// vd < MaxLevels = 24, so a cell index (< 2^vd) fits its 24 bits.
  static uint64_t key(uint32_t node, int axis, int vd, int cell, bool leak)
  {
    return (static_cast<uint64_t>(node) << 32) | (static_cast<uint64_t>(axis) << 30) |
      (static_cast<uint64_t>(leak) << 29) | (static_cast<uint64_t>(vd) << 24) |
      static_cast<uint64_t>(cell);
  }

private:
  struct Entry
  {
    uint64_t key;
    uint32_t gen;
    AxisFactor f;
  };
  static size_t hash(uint64_t k) { return static_cast<size_t>((k * 0x9E3779B97F4A7C15ull) >> 20); }
  void grow()
  {
    std::vector<Entry> old;
    old.swap(Table);
    Table.assign(std::max<size_t>(1024, 2 * old.size()), Entry{ 0, 0, {} });
    const size_t mask = Table.size() - 1;
    for (const Entry& e : old)
      if (e.gen == Gen)
        for (size_t i = hash(e.key) & mask;; i = (i + 1) & mask)
          if (Table[i].gen != Gen)
          {
            Table[i] = e;
            break;
          }
  }
  std::vector<Entry> Table;
  uint32_t Gen = 1;
  size_t Used = 0;
};

/// nodeOverBox through the memo (if any) of the box (vd, cell) it is bounded on.
NodeOverBox nodeOverBoxMemo(AxisMemo* memo, uint32_t node, const PackedNode& n,
  const double cellLo[3], double cellSize, const double lo[3], const double hi[3], int vd,
  const int cell[3], bool leak)
{
  if (!memo)
    return nodeOverBox(n, cellLo, cellSize, lo, hi);
  AxisFactor f[3];
  for (int a = 0; a < 3; ++a)
  {
    bool found;
    AxisFactor* e = memo->find(AxisMemo::key(node, a, vd, cell[a], leak), &found);
    if (!found)
      *e = axisFactor(n, a, cellLo[a], cellSize, lo[a], hi[a]);
    f[a] = *e;
  }
  return combineAxes(n, f);
}

/// A box inside a node's cell: the cell itself (vd == the node's depth) or one of its
/// virtual sub-cells at depth vd, refined where the cell's bound is still wide.
struct Box
{
  int vd;
  int cell[3];
};

/// A node deeper than a leaf whose blending support meets the leaf's cell.
struct LeakNode
{
  uint32_t node;
  int depth;
  int cell[3];
};

struct SlotScan;

class Bounder
{
public:
  Bounder(const Octree& tree, double refineWidth)
    : Tree(tree)
    , View(tree.view())
    , RefineWidth(refineWidth)
  {
    MaxVirtualDepth = static_cast<int>(tree.info.log2N) - 1;
  }

  /// The node's bound: F truncated at its depth or deeper, over its cell, all blend modes.
  Interval nodeBound(const Frame* path, int depth, bool leaf, double* magnitude) const
  {
    std::vector<LeakNode> leaks;
    if (leaf)
      collectLeaks(path[depth], depth, &leaks);
    Box box{ depth, { path[depth].cell[0], path[depth].cell[1], path[depth].cell[2] } };
    // Large leaves cover most of the volume and are few: refine those.
    int budget = leaf && depth + 4 <= MaxVirtualDepth ? 64 : 0;
    return refine(path, depth, box, leaks, magnitude, &budget);
  }

  /// T_depth (the node's own depth's term) over its cell, all blend modes.
  Interval ownTerm(const Frame* path, int depth, double* magnitude) const
  {
    const Box box{ depth, { path[depth].cell[0], path[depth].cell[1], path[depth].cell[2] } };
    Interval t[3];
    depthTerm(path, box, depth, t, magnitude);
    Interval all = Empty;
    for (int b = 0; b < 3; ++b)
      all.include(t[b]);
    return all;
  }

  /// What the depths below a leaf add over its cell (the leaking neighbours' descendants;
  /// nothing with 1-sample blending), for every truncation: 0 included.
  Interval leafTail(const Frame* path, int depth, double* magnitude) const
  {
    std::vector<LeakNode> leaks;
    collectLeaks(path[depth], depth, &leaks);
    const Box box{ depth, { path[depth].cell[0], path[depth].cell[1], path[depth].cell[2] } };
    Interval deeper[MaxLevels];
    leakDepths(box, leaks, deeper);
    Interval all{ 0.0, 0.0 }, s{ 0.0, 0.0 };
    for (int j = depth + 1; j < View.levels; ++j)
    {
      if (deeper[j].empty())
        continue;
      s.lo += deeper[j].lo;
      s.hi += deeper[j].hi;
      *magnitude += std::max(std::fabs(deeper[j].lo), std::fabs(deeper[j].hi));
      all.include(s);
    }
    return all;
  }

  /// Every truncation L >= depth of F over a virtual sub-box of the leaf path[depth] (all
  /// blend modes); leaks from leafLeaks.
  /// meeting (if non-null) gets the leaks whose support meets the box: all its sub-boxes
  /// need (the bounds take the hull of what meets, so a subset that holds those is exact).
  Interval leafBoxBound(const Frame* path, int depth, const Box& box,
    const std::vector<LeakNode>& leaks, double* magnitude, AxisMemo* memo,
    std::vector<LeakNode>* meeting) const
  {
    return boxBound(path, depth, box, leaks, magnitude, memo, meeting);
  }
  void leafLeaks(const Frame* path, int depth, std::vector<LeakNode>* out) const
  {
    collectLeaks(path[depth], depth, out);
  }

private:
  void leakDepths(const Box& box, const std::vector<LeakNode>& leaks, Interval deeper[],
    AxisMemo* memo = nullptr, std::vector<LeakNode>* meeting = nullptr) const;
  Interval refine(const Frame* path, int depth, const Box& box, const std::vector<LeakNode>& leaks,
    double* magnitude, int* budget) const;
  Interval boxBound(const Frame* path, int depth, const Box& box,
    const std::vector<LeakNode>& leaks, double* magnitude, AxisMemo* memo = nullptr,
    std::vector<LeakNode>* meeting = nullptr) const;
  void depthTerm(const Frame* path, const Box& box, int j, Interval out[3], double* magnitude,
    AxisMemo* memo = nullptr) const;
  void collectLeaks(const Frame& own, int depth, std::vector<LeakNode>* out) const;

  void scanSlots(const Frame* path, const Box& box, int j, SlotScan* out, AxisMemo* memo) const;

  const Octree& Tree;
  OctreeView View;
  double RefineWidth;
  int MaxVirtualDepth;
};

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
/// The slots of depth j on a box: their hull, the own node's range, derivative bounds.
struct SlotScan
{
  Interval hull = Empty, own = Empty;
  double slope[3] = { 0, 0, 0 }, ownSlope[3] = { 0, 0, 0 };
  double mag = 0.0;
  Interval slotValue[8];
  int slotAxes[8];
  int slots = 0;
};

void Bounder::scanSlots(
  const Frame* path, const Box& box, int j, SlotScan* out, AxisMemo* memo) const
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
        const NodeOverBox g =
          nodeOverBoxMemo(memo, m, Tree.nodes[m], cl, cellSize, lo, hi, box.vd, box.cell, false);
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

void Bounder::depthTerm(const Frame* path, const Box& box, int j, Interval out[3],
  double* magnitude, AxisMemo* memo) const
{
  const Frame& at = path[j];
  const double res = static_cast<double>(1 << j);
  const double size = 1.0 / static_cast<double>(1 << box.vd);
  const double cellSize = 1.0 / res;
  double lo[3], hi[3], centre[3], half[3];
  for (int a = 0; a < 3; ++a)
  {
    lo[a] = box.cell[a] * size;
    hi[a] = lo[a] + size;
    centre[a] = lo[a] + 0.5 * size;
    half[a] = 0.5 * size;
  }
  // Slots that can carry weight on the box: the own cell and, per axis, the neighbour on the
  // box's side of the depth-j cell centre; both sides when the box is the depth-j cell.
  double tMax[3];
  for (int a = 0; a < 3; ++a)
  {
    const double c0 = (at.cell[a] + 0.5) * cellSize;
    tMax[a] = j == box.vd
      ? 0.5
      : std::min(0.5, std::max(std::fabs(lo[a] - c0), std::fabs(hi[a] - c0)) * res);
  }
  const Vec3 u = make_vec3(
    static_cast<float>(centre[0]), static_cast<float>(centre[1]), static_cast<float>(centre[2]));
  SlotScan sc;
  scanSlots(path, box, j, &sc, memo);
  const Interval hull = sc.hull, own = sc.own;
  const double* slope = sc.slope;
  const double* ownSlope = sc.ownSlope;
  const double mag = sc.mag;
  const Interval* slotValue = sc.slotValue;
  const int* slotAxes = sc.slotAxes;
  const int slots = sc.slots;
  *magnitude += mag;
  out[0] = own;
  {
    double w = 0.0;
    for (int a = 0; a < 3; ++a)
      w += half[a] * ownSlope[a];
    if (2.0 * w < own.width())
    {
      const double v = evaluateRange(View, u, j, j, 1, nullptr);
      out[0].intersect(Interval{ v - w, v + w });
    }
  }
  // Weighted form (box inside one half of the depth-j cell per axis): with the partition of
  // unity, T_j = g_own + sum_{s != own} b_s (g_s - g_own), and 0 <= b_s <= bmax_s on the box:
  // 8-sample b_s <= prod over s's neighbour axes of s(t_max), 4-sample (face slots only, the
  // weights' sum >= 1/2) b_s <= 2 s(t_max).
  Interval weighted[2] = { Empty, Empty };
  if (j < box.vd && !own.empty())
  {
    double sMax[3];
    for (int a = 0; a < 3; ++a)
      sMax[a] = 2.0 * tMax[a] * tMax[a];
    for (int b = 0; b < 2; ++b)
    {
      Interval w = own;
      for (int k = 0; k < slots; ++k)
      {
        const int axes = slotAxes[k];
        const int count = (axes & 1) + ((axes >> 1) & 1) + ((axes >> 2) & 1);
        double bmax;
        if (b == 0)
        {
          if (count != 1)
            continue; // not a slot of the 4-sample scheme
          bmax = std::min(1.0, 2.0 * sMax[axes == 1 ? 0 : (axes == 2 ? 1 : 2)]);
        }
        else
        {
          bmax = 1.0;
          for (int a = 0; a < 3; ++a)
            if (axes & (1 << a))
              bmax *= sMax[a];
        }
        const double dlo = slotValue[k].lo - own.hi, dhi = slotValue[k].hi - own.lo;
        w.lo += std::min(0.0, bmax * dlo);
        w.hi += std::max(0.0, bmax * dhi);
      }
      weighted[b] = w;
    }
  }
  const double r = 0.5 * hull.width();
  for (int b = 1; b < 3; ++b)
  {
    out[b] = hull;
    if (!weighted[b - 1].empty())
      out[b].intersect(weighted[b - 1]);
    const double factor = BlendModes[b] == 8 ? 2.0 : 8.0;
    double w = 0.0;
    for (int a = 0; a < 3; ++a)
      w += half[a] * (factor * 4.0 * tMax[a] * res * r + slope[a]);
    if (2.0 * w < out[b].width())
    {
      const double v = evaluateRange(View, u, j, j, BlendModes[b], nullptr);
      out[b].intersect(Interval{ v - w, v + w });
    }
  }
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
void Bounder::leakDepths(const Box& box, const std::vector<LeakNode>& leaks, Interval deeper[],
  AxisMemo* memo, std::vector<LeakNode>* meeting) const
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
    if (meeting)
      meeting->push_back(m);
    const NodeOverBox g =
      nodeOverBoxMemo(memo, m.node, Tree.nodes[m.node], cl, cs, slo, shi, box.vd, box.cell, true);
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
  const std::vector<LeakNode>& leaks, double* magnitude, AxisMemo* memo,
  std::vector<LeakNode>* meeting) const
{
  Interval sum[3] = { { 0, 0 }, { 0, 0 }, { 0, 0 } };
  double mag = 0.0;
  for (int j = 0; j <= depth; ++j)
  {
    Interval t[3];
    depthTerm(path, box, j, t, &mag, memo);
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
    leakDepths(box, leaks, deeper, memo, meeting);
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

void childFrame(const Octree& tree, const Frame& f, int depth, int c, Frame* out)
{
  const PackedNode& n = tree.nodes[f.node];
  Frame& ch = *out;
  ch.node = n.firstChild + static_cast<uint32_t>(c);
  ch.cell[0] = 2 * f.cell[0] + (c & 1);
  ch.cell[1] = 2 * f.cell[1] + ((c >> 1) & 1);
  ch.cell[2] = 2 * f.cell[2] + ((c >> 2) & 1);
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
        if (p == Outside || p == NoNode || tree.nodes[p].firstChild == 0)
        {
          ch.nbr[k] = NoNode;
          continue;
        }
        ch.nbr[k] =
          tree.nodes[p].firstChild + ((q[0] & 1) | ((q[1] & 1) << 1) | ((q[2] & 1) << 2));
      }
}

/**
 * visit(path, depth) for every node, children before their parent: path[0..depth] are the
 * frames from the root to the node. Subtrees below depth 2 run in parallel (a visit may
 * write its own node's entries and read its children's), the few nodes above them after.
 * Progress by finished subtrees, reported from the calling thread; false once it asked to
 * stop (then not every node was visited).
 */
template <typename Visit>
bool visitPostOrder(const Octree& tree, const Visit& visit, const BoundsControl& control)
{
  const int levels = tree.view().levels;
  // Path frames down to a split depth (serial), then one task per subtree there.
  Frame root;
  root.node = 0;
  root.cell[0] = root.cell[1] = root.cell[2] = 0;
  for (int k = 0; k < 27; ++k)
    root.nbr[k] = Outside;
  root.nbr[13] = 0;
  std::vector<std::vector<Frame>> tasks;
  const int split = std::min(2, levels - 1);
  {
    std::vector<std::vector<Frame>> cur(1, std::vector<Frame>(1, root));
    for (int d = 0; d < split; ++d)
    {
      std::vector<std::vector<Frame>> next;
      for (const std::vector<Frame>& t : cur)
      {
        const Frame& f = t.back();
        if (tree.nodes[f.node].firstChild == 0)
        {
          tasks.push_back(t);
          continue;
        }
        for (int c = 0; c < 8; ++c)
        {
          std::vector<Frame> n = t;
          Frame ch;
          childFrame(tree, f, d, c, &ch);
          n.push_back(ch);
          next.push_back(std::move(n));
        }
      }
      cur.swap(next);
    }
    for (std::vector<Frame>& t : cur)
      tasks.push_back(std::move(t));
  }
  // Nodes above the split depth (the tasks' paths, minus their last frames).
  std::vector<std::vector<Frame>> above;
  {
    std::vector<char> seen(tree.nodes.size(), 0);
    for (const std::vector<Frame>& t : tasks)
      for (size_t k = 0; k + 1 < t.size(); ++k)
        if (!seen[t[k].node])
        {
          seen[t[k].node] = 1;
          above.emplace_back(t.begin(), t.begin() + static_cast<long>(k) + 1);
        }
  }

  const long long taskCount = static_cast<long long>(tasks.size());
  std::atomic<long long> finished(0);
  std::atomic<bool> stop(false);
  if (control.progress && control.progress(0.0))
    return false;
#pragma omp parallel for schedule(dynamic, 1)
  for (long long ti = 0; ti < taskCount; ++ti)
  {
    if (stop.load(std::memory_order_relaxed))
      continue;
#ifdef _OPENMP
    const bool caller = omp_get_thread_num() == 0;
#else
    const bool caller = true;
#endif
    // Only the calling thread reports; it polls inside its subtrees too (a subtree below
    // depth 2 of a 16M-node octree is 250K nodes), the others stop at the flag.
    auto poll = [&]() {
      if (caller && control.progress &&
        control.progress(0.98 * static_cast<double>(finished.load()) / static_cast<double>(taskCount)))
        stop.store(true);
      return stop.load(std::memory_order_relaxed);
    };
    std::vector<Frame> path = tasks[static_cast<size_t>(ti)];
    path.reserve(static_cast<size_t>(levels) + 1);
    const int base = static_cast<int>(path.size()) - 1;
    std::vector<int> next(static_cast<size_t>(levels) + 1, 0);
    int depth = base;
    unsigned visits = 0;
    while (depth >= base)
    {
      const Frame& f = path[static_cast<size_t>(depth)];
      const PackedNode& n = tree.nodes[f.node];
      int& c = next[static_cast<size_t>(depth)];
      if (n.firstChild == 0 || c == 8)
      {
        visit(path.data(), depth);
        c = 0;
        path.pop_back();
        --depth;
        if ((++visits & 8191u) == 0 && poll())
          break;
        continue;
      }
      Frame ch;
      childFrame(tree, f, depth, c, &ch);
      ++c;
      path.push_back(ch);
      ++depth;
    }
    finished.fetch_add(1);
    poll();
  }
  // Once more after the subtrees, on the calling thread whatever the schedule gave it: a stop
  // asked for at any call before the last (1.0, which only reports completion) is honoured.
  if (stop.load() || (control.progress && control.progress(0.99)))
    return false;
  // Above the split, deepest first (children have larger indices than their parents).
  std::sort(above.begin(), above.end(),
    [](const std::vector<Frame>& a, const std::vector<Frame>& b) { return a.size() > b.size(); });
  for (const std::vector<Frame>& p : above)
    visit(p.data(), static_cast<int>(p.size()) - 1);
  return true;
}

} // namespace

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
  // New node bounds make any tail bounds and skip grid stale (they share the margin's scale).
  tree.tails.clear();
  tree.tailScale = 0.0f;
  tree.skipGrid.clear();
  tree.skipGridDepth = -1;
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

bool computeSkipGrid(Octree& tree, int depth, const BoundsControl& control)
{
  tree.skipGrid.clear();
  tree.skipGridDepth = -1;
  const size_t count = tree.nodes.size();
  const int maxDepth = std::min(8, static_cast<int>(tree.info.log2N) - 1);
  if (count == 0 || depth < 1 || depth > maxDepth || !(tree.info.boundHi > tree.info.boundLo))
    return true; // no grid: skipping by node bounds only
  const int g = depth;
  // Cells of grid d under a node of depth d take its stored codes; cells inside a shallower
  // leaf get an interval here, quantised once the rounding margin (from every box's
  // magnitude) is known.
  std::vector<uint32_t> grid(skipGridOffset(g + 1), 0u);
  std::vector<float> boxLo(grid.size(), 0.0f), boxHi(grid.size(), 0.0f);
  std::vector<uint32_t> owner(grid.size(), NoNode); // the leaf of a cell bounded here
  std::vector<double> magnitude(count, 0.0);
  const double range = tree.info.valueMax - tree.info.valueMin;
  const double refineWidth = range > 0.0 && std::isfinite(range) ? 0.02 * range : 1e300;
  const double qLo = tree.info.boundLo, qHi = tree.info.boundHi;
  const double qScale = (qHi - qLo) / 65535.0;
  const Bounder bounder(tree, refineWidth);
  auto cellIndex = [&](int d, size_t x, size_t y, size_t z) {
    const size_t r = size_t(1) << d;
    return skipGridOffset(d) + (z * r + y) * r + x;
  };
  // One memo per thread, freed with this call (the head's largest table: 32K entries).
#ifdef _OPENMP
  std::vector<AxisMemo> memos(static_cast<size_t>(std::max(1, omp_get_max_threads())));
#else
  std::vector<AxisMemo> memos(1);
#endif
  if (!visitPostOrder(tree, [&](const Frame* path, int d) {
    const uint32_t node = path[d].node;
    const PackedNode& n = tree.nodes[node];
    if (d >= 1 && d <= g)
      grid[cellIndex(d, path[d].cell[0], path[d].cell[1], path[d].cell[2])] =
        static_cast<uint32_t>(n.vmin) | (static_cast<uint32_t>(n.vmax) << 16);
    if (d >= g || n.firstChild != 0)
      return;
    // A leaf shallower than the grid: bound its cell piecewise, intersected with its own
    // (stored, outward-rounded) bound, which holds for the same truncations.
    auto leaks = std::make_shared<std::vector<LeakNode>>();
    bounder.leafLeaks(path, d, leaks.get());
#ifdef _OPENMP
    AxisMemo* memo = &memos[static_cast<size_t>(omp_get_thread_num())];
#else
    AxisMemo* memo = &memos[0];
#endif
    memo->reset();
    if (!control.memoise)
      memo = nullptr;
    const Interval own{ qLo + n.vmin * qScale, qLo + n.vmax * qScale };
    double mag = 0.0;
    // Each box carries the leaks that meet its parent (a sub-box meets a subset of them).
    struct Work
    {
      Box box;
      std::shared_ptr<const std::vector<LeakNode>> leaks;
    };
    std::vector<Work> work(
      1, Work{ Box{ d, { path[d].cell[0], path[d].cell[1], path[d].cell[2] } }, leaks });
    while (!work.empty())
    {
      const Box box = work.back().box;
      std::shared_ptr<const std::vector<LeakNode>> boxLeaks = std::move(work.back().leaks);
      work.pop_back();
      std::vector<LeakNode> meeting; // filled for sub-boxes; the leaf's cell passes all on
      Interval b = own;
      if (box.vd != d)
        b = bounder.leafBoxBound(path, d, box, *boxLeaks, &mag, memo, &meeting);
      b.intersect(own);
      if (b.empty())
        b = own; // rounding of two rigorous bounds that barely meet
      // A box bounds F truncated at d or deeper over itself: the grid of its own depth (the
      // leaf's cell itself is the leaf's code, above), and every finer grid under it once
      // it is narrow.
      const bool split = box.vd < g && b.width() > refineWidth;
      for (int gd = box.vd > d ? box.vd : d + 1; gd <= (split ? box.vd : g); ++gd)
      {
        const size_t span = size_t(1) << (gd - box.vd);
        for (size_t z = 0; z < span; ++z)
          for (size_t y = 0; y < span; ++y)
            for (size_t x = 0; x < span; ++x)
            {
              const size_t i = cellIndex(gd, box.cell[0] * span + x, box.cell[1] * span + y,
                box.cell[2] * span + z);
              boxLo[i] = static_cast<float>(b.lo);
              boxHi[i] = static_cast<float>(b.hi);
              owner[i] = node;
            }
      }
      if (split)
      {
        // Shared by the eight children; made only here (most boxes do not split).
        const std::shared_ptr<const std::vector<LeakNode>> childLeaks = box.vd == d
          ? boxLeaks
          : std::make_shared<const std::vector<LeakNode>>(std::move(meeting));
        for (int c = 0; c < 8; ++c)
          work.push_back(Work{ Box{ box.vd + 1,
                                 { 2 * box.cell[0] + (c & 1), 2 * box.cell[1] + ((c >> 1) & 1),
                                   2 * box.cell[2] + ((c >> 2) & 1) } },
            childLeaks });
      }
    }
    magnitude[node] = mag;
  }, control))
    return false;
  double magAll = 0.0;
  for (size_t i = 0; i < count; ++i)
    magAll = std::max(magAll, magnitude[i]);
  // The node bounds' float-rounding margin, plus the float storage of the box intervals.
  const double margin = 1e-4 * std::max({ magAll, std::fabs(qLo), std::fabs(qHi), 1e-30 });
  for (size_t i = 0; i < grid.size(); ++i)
  {
    if (owner[i] == NoNode)
      continue;
    const double lo = static_cast<double>(boxLo[i]), hi = static_cast<double>(boxHi[i]);
    const double slack = margin + 1e-6 * std::max(std::fabs(lo), std::fabs(hi));
    // Never wider than the leaf's own codes (both bounds hold: so does their intersection).
    const PackedNode& n = tree.nodes[owner[i]];
    const uint16_t cl = std::max(quantizeLower(lo - slack, qLo, qHi), n.vmin);
    const uint16_t ch = std::min(quantizeUpper(hi + slack, qLo, qHi), n.vmax);
    grid[i] = cl <= ch ? static_cast<uint32_t>(cl) | (static_cast<uint32_t>(ch) << 16)
                       : static_cast<uint32_t>(n.vmin) | (static_cast<uint32_t>(n.vmax) << 16);
  }
  tree.skipGrid.swap(grid);
  tree.skipGridDepth = g;
  if (control.progress)
    control.progress(1.0);
  return true;
}

} // namespace rbf
