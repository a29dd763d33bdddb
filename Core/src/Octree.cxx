// SPDX-License-Identifier: BSD-3-Clause
#include "rbf/Octree.h"

#include "rbf/CompactNode.h"
#include "rbf/SparseSkipGrid.h"

#include <cfloat>
#include <cmath>
#include <sstream>

namespace rbf
{

uint32_t cubeLog2ForDims(const int dims[3])
{
  int m = 1;
  for (int a = 0; a < 3; ++a)
    m = dims[a] > m ? dims[a] : m;
  uint32_t l = 1;
  while ((1u << l) < static_cast<uint32_t>(m) && l < 31)
    ++l;
  return l;
}

std::size_t CompactNodes::bytes() const
{
  return nodes.size() * sizeof(CompactNode) + rank.size() * sizeof(ChildRankBlock) +
    table.size() * sizeof(float) + tails.size() * sizeof(uint32_t);
}

int Octree::levels() const { return static_cast<int>(nodesPerLevel().size()); }

std::size_t Octree::nodeCount() const
{
  return nodes.empty() ? compact.nodes.size() : nodes.size();
}

std::vector<uint64_t> Octree::nodesPerLevel() const
{
  // BFS numbering: level d is a contiguous range; walk it by counting children.
  std::vector<uint64_t> counts;
  if (nodes.empty())
    return compact.perLevel;
  uint64_t begin = 0, end = 1;
  while (begin < end && end <= nodes.size())
  {
    counts.push_back(end - begin);
    uint64_t children = 0;
    for (uint64_t i = begin; i < end; ++i)
      if (nodes[i].firstChild != 0)
        children += 8;
    begin = end;
    end += children;
    if (children == 0)
      break;
  }
  return counts;
}

OctreeView Octree::view() const
{
  OctreeView v;
  const std::size_t cn = compact.nodes.size();
  const bool packed = cn > 0 && (nodes.empty() || nodes.size() == cn) &&
    compact.rank.size() == (cn + 63) / 64 &&
    compact.table.size() ==
      static_cast<std::size_t>(compactTableSize(static_cast<int>(compact.perLevel.size())));
  v.nodes = packed ? nullptr : nodes.data();
  v.nodeCount = static_cast<uint32_t>(packed ? cn : nodes.size());
  v.levels = packed ? static_cast<int32_t>(compact.perLevel.size()) : levels();
  v.boundLo = static_cast<float>(info.boundLo);
  v.boundScale = static_cast<float>((info.boundHi - info.boundLo) / 65535.0);
  v.terms = nullptr;
  // Compact: one tail bound per subdivided node ((n - 1) / 8 of them, strict BFS).
  const bool tailed = packed ? !compact.tails.empty() && compact.tails.size() == (cn - 1) / 8
                             : !tails.empty() && tails.size() == nodes.size();
  v.tails = tailed ? (packed ? compact.tails.data() : tails.data()) : nullptr;
  v.tailScale = tailed ? (packed ? compact.tailScale : tailScale) : 0.0f;
  v.compact = packed ? compact.nodes.data() : nullptr;
  v.childRank = packed ? compact.rank.data() : nullptr;
  v.compactTable = packed ? compact.table.data() : nullptr;
  const bool gridded = skipGridDepth >= 0 && skipGridDepth < 11 && skipGridDepth >= 1 &&
    (skipGridSparse > 0 ? sparseSkipGridValid(skipGrid, skipGridDepth, skipGridSparse)
                        : skipGrid.size() == skipGridOffset(skipGridDepth + 1)) &&
    skipGridWindowValid(skipGridWindow);
  v.skipGrid = gridded ? skipGrid.data() : nullptr;
  v.skipGridDepth = gridded ? skipGridDepth : -1;
  v.skipGridWindow = gridded ? skipGridWindow : 0u;
  v.skipGridSparse = gridded && skipGridSparse > 0 ? skipGridSparse : 0;
  return v;
}

void Octree::worldToOctree(const double world[3], double u[3]) const
{
  const double n = static_cast<double>(cubeSide());
  for (int a = 0; a < 3; ++a)
  {
    double idx = (world[a] - info.origin[a]) / info.spacing[a];
    u[a] = (idx + 0.5) / n;
  }
}

void Octree::octreeToWorld(const double u[3], double world[3]) const
{
  const double n = static_cast<double>(cubeSide());
  for (int a = 0; a < 3; ++a)
    world[a] = info.origin[a] + info.spacing[a] * (u[a] * n - 0.5);
}

void Octree::worldBounds(double bounds[6]) const
{
  for (int a = 0; a < 3; ++a)
  {
    double e0 = info.origin[a];
    double e1 = info.origin[a] + info.spacing[a] * (info.dims[a] > 0 ? info.dims[a] - 1 : 0);
    bounds[2 * a] = e0 < e1 ? e0 : e1;
    bounds[2 * a + 1] = e0 < e1 ? e1 : e0;
  }
}

std::string Octree::validate() const
{
  std::ostringstream err;
  if (info.log2N < 1 || info.log2N > static_cast<uint32_t>(MaxLevels))
  {
    err << "log2N " << info.log2N << " outside [1, " << MaxLevels << "]";
    return err.str();
  }
  for (int a = 0; a < 3; ++a)
  {
    if (info.dims[a] < 1 || static_cast<uint64_t>(info.dims[a]) > (1ull << info.log2N))
    {
      err << "dimension " << a << " = " << info.dims[a] << " does not fit a cube of side 2^"
          << info.log2N;
      return err.str();
    }
    if (!std::isfinite(info.origin[a]) || !std::isfinite(info.spacing[a]) || info.spacing[a] == 0.0)
    {
      err << "origin/spacing on axis " << a << " is not finite and non-zero";
      return err.str();
    }
  }
  if (!std::isfinite(info.valueMin) || !std::isfinite(info.valueMax) ||
    !std::isfinite(info.boundLo) || !std::isfinite(info.boundHi) || info.boundHi < info.boundLo)
    return "value range or bound range is not finite / ordered";
  if (nodes.empty())
    return "octree has no nodes";
  if (nodes.size() >= 0xFFFFFFF0ull)
    return "too many nodes for 32-bit child indices";
  // Strict BFS numbering: the k-th subdivided node has its children at 1 + 8k. This also
  // rules out cycles, shared children and out-of-range offsets.
  uint64_t next = 1;
  uint64_t levelEnd = 1;
  int depth = 0;
  for (uint64_t i = 0; i < nodes.size(); ++i)
  {
    if (i == levelEnd)
    {
      ++depth;
      levelEnd = next;
    }
    const PackedNode& n = nodes[i];
    if (n.firstChild != 0)
    {
      if (n.firstChild != next)
      {
        err << "node " << i << ": first child " << n.firstChild << " where breadth-first order needs "
            << next;
        return err.str();
      }
      if (depth + 1 >= static_cast<int>(info.log2N))
      {
        err << "node " << i << " at depth " << depth << " has children below the full resolution";
        return err.str();
      }
      next += 8;
      if (next > nodes.size())
      {
        err << "node " << i << ": children beyond the node count " << nodes.size();
        return err.str();
      }
    }
    if (!std::isfinite(n.w0) || !std::isfinite(n.w1))
    {
      err << "node " << i << ": weight is not finite";
      return err.str();
    }
    for (int a = 0; a < 3; ++a)
      // >= the smallest normal float: its reciprocal (the evaluator's) stays finite.
      if (!std::isfinite(n.sigma[a]) || !(n.sigma[a] >= FLT_MIN))
      {
        err << "node " << i << ": width " << a << " is not a finite, positive, normal float";
        return err.str();
      }
    if (n.vmin > n.vmax)
    {
      err << "node " << i << ": bound minimum above maximum";
      return err.str();
    }
  }
  if (next != nodes.size())
  {
    err << "node count " << nodes.size() << " does not match the tree (" << next << ")";
    return err.str();
  }
  return std::string();
}

void Octree::truncateLevels(int maxLevels)
{
  if (maxLevels < 1)
    maxLevels = 1;
  expandCompactNodes(*this); // where only the compact form is held
  std::vector<uint64_t> counts = nodesPerLevel();
  if (static_cast<int>(counts.size()) <= maxLevels)
    return;
  uint64_t keep = 0;
  for (int d = 0; d < maxLevels; ++d)
    keep += counts[d];
  uint64_t lastBegin = keep - counts[maxLevels - 1];
  compact = CompactNodes(); // renderers make it again from the truncated nodes
  nodes.resize(keep);
  for (uint64_t i = lastBegin; i < keep; ++i)
    nodes[i].firstChild = 0;
  // A kept node's tail bounds every truncation of the deeper depths, the new leaves' (0) too.
  if (tails.size() > keep)
    tails.resize(keep);
  // Grid d bounds every truncation at depth d or deeper: keep those at most maxLevels - 1.
  if (skipGridSparse > 0 && skipGridDepth > maxLevels - 1)
  {
    // A sparse grid's depths are not a prefix of its buffer: renderers make it again.
    skipGrid.clear();
    skipGridDepth = -1;
    skipGridSparse = 0;
  }
  if (skipGridDepth > maxLevels - 1)
  {
    skipGridDepth = maxLevels - 1;
    if (skipGridDepth >= 1)
      skipGrid.resize(skipGridOffset(skipGridDepth + 1));
    else
    {
      skipGrid.clear();
      skipGridDepth = -1;
    }
  }
}

} // namespace rbf
