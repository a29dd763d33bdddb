// SPDX-License-Identifier: BSD-3-Clause
// The bounds' machinery shared by NodeBounds.cxx (node and tail bounds) and SkipGrid.cxx:
// intervals, the path frames of the post-order walk, a node's Gaussian over a box, the
// depth terms' bound forms and the Bounder, which
// bounds F over a node's cell or a virtual sub-box of it. The method and its derivation are
// in Docs/Reconstruction.md ("Bounds for empty-space skipping"). Private to Core/src.
#pragma once

#include "rbf/Bounds.h"

#include "rbf/Evaluate.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace rbf
{
namespace bounds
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

/// One axis of node n's Gaussian over [lo, hi] (the node's cell starts at cellLo, of size
/// cellSize): single precision, see NodeBounds.cxx.
AxisFactor axisFactor(
  const PackedNode& n, int a, double cellLo, double cellSize, double lo, double hi);

/// g = w0 + w1 phi over the box whose three axes' factors are f.
inline NodeOverBox combineAxes(const PackedNode& n, const AxisFactor f[3])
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

/// The slots of depth j on a box: their hull, the own node's range, derivative bounds, and
/// (boxes finer than depth j) each slot's range and neighbour axes (bits x, y, z).
struct SlotScan
{
  Interval hull = Empty, own = Empty;
  double slope[3] = { 0, 0, 0 }, ownSlope[3] = { 0, 0, 0 };
  double mag = 0.0;
  Interval slotValue[8];
  int slotAxes[8];
  int slots = 0;
};

/// Where a box lies against the cells of depth j: its half sizes, the farthest distance
/// tMax (in depth-j cells, at most 1/2) of its points from the own cell's centre per axis,
/// depth j's resolution, and whether the box is finer than depth j's cells.
struct DepthGeometry
{
  double half[3], tMax[3], res;
  bool finer;
};

/**
 * T_j over the box per blend mode (1, 4, 8) from its slots (scan) and geometry; centre(b)
 * gives T_j at the box centre for blend mode index b (called only where the mean-value form
 * can tighten the hull). The derivation is at Bounder::depthTerm (NodeBounds.cxx).
 */
template <typename Centre>
void finishDepthTerm(const SlotScan& sc, const DepthGeometry& geo, const Centre& centre,
  Interval out[3])
{
  const Interval hull = sc.hull, own = sc.own;
  const double* half = geo.half;
  const double* tMax = geo.tMax;
  out[0] = own;
  {
    double w = 0.0;
    for (int a = 0; a < 3; ++a)
      w += half[a] * sc.ownSlope[a];
    if (2.0 * w < own.width())
    {
      const double v = centre(0);
      out[0].intersect(Interval{ v - w, v + w });
    }
  }
  // Weighted form (box inside one half of the depth-j cell per axis): with the partition of
  // unity, T_j = g_own + sum_{s != own} b_s (g_s - g_own), and 0 <= b_s <= bmax_s on the box:
  // 8-sample b_s <= prod over s's neighbour axes of s(t_max), 4-sample (face slots only, the
  // weights' sum >= 1/2) b_s <= 2 s(t_max).
  Interval weighted[2] = { Empty, Empty };
  if (geo.finer && !own.empty())
  {
    double sMax[3];
    for (int a = 0; a < 3; ++a)
      sMax[a] = 2.0 * tMax[a] * tMax[a];
    for (int b = 0; b < 2; ++b)
    {
      Interval w = own;
      for (int k = 0; k < sc.slots; ++k)
      {
        const int axes = sc.slotAxes[k];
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
        const double dlo = sc.slotValue[k].lo - own.hi, dhi = sc.slotValue[k].hi - own.lo;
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
      w += half[a] * (factor * 4.0 * tMax[a] * geo.res * r + sc.slope[a]);
    if (2.0 * w < out[b].width())
    {
      const double v = centre(b);
      out[b].intersect(Interval{ v - w, v + w });
    }
  }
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

  /// The nodes deeper than the leaf path[depth] whose blending support meets its cell.
  void leafLeaks(const Frame* path, int depth, std::vector<LeakNode>* out) const
  {
    collectLeaks(path[depth], depth, out);
  }

private:
  void leakDepths(const Box& box, const std::vector<LeakNode>& leaks, Interval deeper[]) const;
  Interval refine(const Frame* path, int depth, const Box& box, const std::vector<LeakNode>& leaks,
    double* magnitude, int* budget) const;
  Interval boxBound(const Frame* path, int depth, const Box& box,
    const std::vector<LeakNode>& leaks, double* magnitude) const;
  void depthTerm(
    const Frame* path, const Box& box, int j, Interval out[3], double* magnitude) const;
  void collectLeaks(const Frame& own, int depth, std::vector<LeakNode>* out) const;

  void scanSlots(const Frame* path, const Box& box, int j, SlotScan* out) const;

  const Octree& Tree;
  OctreeView View;
  double RefineWidth;
  int MaxVirtualDepth;
};

/// The frame of child c (octant bits) of the node of frame f at depth `depth`.
void childFrame(const OctreeView& tree, const Frame& f, int depth, int c, Frame* out);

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
  const OctreeView view = tree.view();
  const int levels = view.levels;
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
          childFrame(view, f, d, c, &ch);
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
      childFrame(view, f, depth, c, &ch);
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

} // namespace bounds
} // namespace rbf
