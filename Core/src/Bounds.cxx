// SPDX-License-Identifier: BSD-3-Clause
#include "rbf/Bounds.h"

#include <algorithm>
#include <cmath>
#include <vector>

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
};

Interval nodeInterval(const PackedNode& n)
{
  double a = n.w0, b = static_cast<double>(n.w0) + static_cast<double>(n.w1);
  return Interval{ std::min(a, b), std::max(a, b) };
}

constexpr uint32_t Outside = 0xFFFFFFFEu; // neighbour cell outside the domain

struct Frame
{
  uint32_t node;
  int depth;
  int cell[3];
  Interval above; // bound of depths < depth, over the parent's cell
  uint32_t nbr[27];
};

} // namespace

void computeConservativeBounds(Octree& tree)
{
  const size_t count = tree.nodes.size();
  if (count == 0)
    return;
  const std::vector<uint64_t> perLevel = tree.nodesPerLevel();
  const int levels = static_cast<int>(perLevel.size());

  // Depth of every node (BFS ranges).
  std::vector<uint8_t> depthOf(count);
  {
    uint64_t i = 0;
    for (int d = 0; d < levels; ++d)
      for (uint64_t k = 0; k < perLevel[d]; ++k)
        depthOf[i++] = static_cast<uint8_t>(d);
  }

  // Bottom-up per-depth hulls of each internal node's strict subtree (index 0 = children).
  std::vector<uint64_t> offset(count, 0);
  std::vector<uint8_t> span(count, 0);
  uint64_t total = 0;
  // span[n] = deepest subtree depth below n, computed bottom-up (children have larger indices).
  for (size_t i = count; i-- > 0;)
  {
    const PackedNode& n = tree.nodes[i];
    if (n.firstChild == 0)
      continue;
    uint8_t s = 1;
    for (int c = 0; c < 8; ++c)
      s = std::max<uint8_t>(s, static_cast<uint8_t>(1 + span[n.firstChild + c]));
    span[i] = s;
  }
  for (size_t i = 0; i < count; ++i)
  {
    offset[i] = total;
    total += span[i];
  }
  std::vector<Interval> hull(total, Interval{ 0.0, 0.0 });
  for (size_t i = count; i-- > 0;)
  {
    const PackedNode& n = tree.nodes[i];
    if (n.firstChild == 0)
      continue;
    Interval* h = &hull[offset[i]];
    for (int c = 0; c < 8; ++c)
    {
      uint32_t ci = n.firstChild + c;
      h[0].include(nodeInterval(tree.nodes[ci]));
      for (int j = 0; j < span[ci]; ++j)
        h[j + 1].include(hull[offset[ci] + j]);
    }
  }

  std::vector<Interval> bound(count);
  std::vector<Frame> stack;
  stack.reserve(8 * static_cast<size_t>(levels) + 8);
  Frame root;
  root.node = 0;
  root.depth = 0;
  root.cell[0] = root.cell[1] = root.cell[2] = 0;
  root.above = Interval{ 0.0, 0.0 };
  for (int k = 0; k < 27; ++k)
    root.nbr[k] = Outside;
  root.nbr[13] = 0;
  stack.push_back(root);
  std::vector<Interval> deeper;
  while (!stack.empty())
  {
    Frame f = stack.back();
    stack.pop_back();
    // This depth's term over the cell: hull of the 3x3x3 neighbourhood (0 where missing).
    Interval here{ 1e300, -1e300 };
    int maxSpan = 0;
    for (int k = 0; k < 27; ++k)
    {
      uint32_t m = f.nbr[k];
      if (m == Outside)
        continue;
      if (m == NoNode)
        here.include(0.0);
      else
      {
        here.include(nodeInterval(tree.nodes[m]));
        maxSpan = std::max<int>(maxSpan, span[m]);
      }
    }
    Interval upTo{ f.above.lo + here.lo, f.above.hi + here.hi };
    Interval total{ upTo.lo, upTo.hi };
    for (int j = 0; j < maxSpan; ++j)
    {
      Interval dj{ 0.0, 0.0 };
      for (int k = 0; k < 27; ++k)
      {
        uint32_t m = f.nbr[k];
        if (m != Outside && m != NoNode && j < span[m])
          dj.include(hull[offset[m] + j]);
      }
      total.lo += dj.lo;
      total.hi += dj.hi;
    }
    bound[f.node] = total;

    const PackedNode& n = tree.nodes[f.node];
    if (n.firstChild == 0)
      continue;
    const int res = 1 << (f.depth + 1);
    for (int c = 0; c < 8; ++c)
    {
      Frame ch;
      ch.node = n.firstChild + c;
      ch.depth = f.depth + 1;
      ch.cell[0] = 2 * f.cell[0] + (c & 1);
      ch.cell[1] = 2 * f.cell[1] + ((c >> 1) & 1);
      ch.cell[2] = 2 * f.cell[2] + ((c >> 2) & 1);
      ch.above = upTo;
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx)
          {
            int k = (dx + 1) + 3 * (dy + 1) + 9 * (dz + 1);
            int q[3] = { ch.cell[0] + dx, ch.cell[1] + dy, ch.cell[2] + dz };
            if (q[0] < 0 || q[1] < 0 || q[2] < 0 || q[0] >= res || q[1] >= res || q[2] >= res)
            {
              ch.nbr[k] = Outside;
              continue;
            }
            int pk = ((q[0] >> 1) - f.cell[0] + 1) + 3 * ((q[1] >> 1) - f.cell[1] + 1) +
              9 * ((q[2] >> 1) - f.cell[2] + 1);
            uint32_t p = f.nbr[pk];
            if (p == Outside || p == NoNode || tree.nodes[p].firstChild == 0)
            {
              ch.nbr[k] = NoNode;
              continue;
            }
            ch.nbr[k] =
              tree.nodes[p].firstChild + ((q[0] & 1) | ((q[1] & 1) << 1) | ((q[2] & 1) << 2));
          }
      stack.push_back(ch);
    }
  }

  double lo = 1e300, hi = -1e300;
  double mag = 0.0;
  for (size_t i = 0; i < count; ++i)
  {
    lo = std::min(lo, bound[i].lo);
    hi = std::max(hi, bound[i].hi);
  }
  mag = std::max(std::fabs(lo), std::fabs(hi));
  // Float evaluation and float dequantisation round; widen by far more than either can.
  const double margin = 1e-5 * std::max(mag, 1e-30) + 1e-30;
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
}

} // namespace rbf
