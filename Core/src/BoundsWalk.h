// SPDX-License-Identifier: BSD-3-Clause
// The bounds' machinery shared by NodeBounds.cxx (node and tail bounds) and SkipGrid.cxx:
// intervals, the path frames of the post-order walk, the axis memo and the Bounder, which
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
