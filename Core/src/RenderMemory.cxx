// SPDX-License-Identifier: BSD-3-Clause
#include "rbf/RenderMemory.h"

#include "rbf/Bounds.h"
#include "rbf/CompactNode.h"
#include "rbf/EvaluateCached.h"
#include "rbf/SparseSkipGrid.h"

#include <algorithm>

namespace rbf
{

RenderMemory renderMemory(const Octree& tree)
{
  RenderMemory m;
  const std::size_t compactTails = tree.compact.tails.size() * sizeof(uint32_t);
  m.nodes = tree.nodes.size() * sizeof(PackedNode) + tree.compact.bytes() - compactTails;
  m.tails = tree.tails.size() * sizeof(uint32_t) + compactTails;
  m.skipGrid = tree.skipGrid.size() * sizeof(uint16_t);
  return m;
}

bool renderNodesCompact(const Octree& tree)
{
  if (tree.nodes.empty())
    return !tree.compact.nodes.empty();
  return compact::latticeProblem(tree).empty();
}

RenderMemory plannedRenderMemory(const Octree& tree, int gridDepth, bool tails, double gridBudget)
{
  RenderMemory m;
  const std::size_t n = tree.nodeCount();
  const bool packed = n > 0 && renderNodesCompact(tree);
  m.nodes = packed ? n * sizeof(CompactNode) + (n + 63) / 64 * sizeof(ChildRankBlock) +
      sizeof(float) * static_cast<std::size_t>(compactTableSize(tree.levels()))
                   : n * sizeof(PackedNode);
  m.tails = tails && n > 0 ? (packed ? (n - 1) / 8 : n) * sizeof(uint32_t) : 0;
  const int d = gridDepth > 0 && n > 0 ? skipGridDepthFor(tree, gridDepth) : 0;
  m.skipGrid = d >= 1 ? skipGridOffset(d + 1) * sizeof(uint16_t) : 0;
  if (d >= 1 && gridBudget > 0.0)
  {
    const std::size_t budget =
      static_cast<std::size_t>(std::min(static_cast<double>(m.nodes) * gridBudget, 1e15));
    const bool held = tree.skipGridDepth == d && tree.skipGridSparse == 0 &&
      tree.skipGrid.size() == skipGridOffset(d + 1);
    m.skipGrid = held ? sparseSkipGridBytes(tree, budget) : sparseSkipGridMostBytes(d, budget);
  }
  return m;
}

bool tailBoundsWanted(bool cuda, int levels)
{
  return cuda || levels > SlotCache<4, true>::MaxDepth;
}

} // namespace rbf
