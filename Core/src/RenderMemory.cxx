// SPDX-License-Identifier: BSD-3-Clause
#include "rbf/RenderMemory.h"

#include "rbf/Bounds.h"
#include "rbf/EvaluateCached.h"

namespace rbf
{

RenderMemory renderMemory(const Octree& tree)
{
  RenderMemory m;
  m.nodes = tree.nodes.size() * sizeof(PackedNode);
  m.tails = tree.tails.size() * sizeof(uint32_t);
  m.skipGrid = tree.skipGrid.size() * sizeof(uint16_t);
  return m;
}

RenderMemory plannedRenderMemory(const Octree& tree, int gridDepth, bool tails)
{
  RenderMemory m;
  m.nodes = tree.nodes.size() * sizeof(PackedNode);
  m.tails = tails ? tree.nodes.size() * sizeof(uint32_t) : 0;
  const int d = gridDepth > 0 && !tree.nodes.empty() ? skipGridDepthFor(tree, gridDepth) : 0;
  m.skipGrid = d >= 1 ? skipGridOffset(d + 1) * sizeof(uint16_t) : 0;
  return m;
}

bool tailBoundsWanted(bool cuda, int levels)
{
  return cuda || levels > SlotCache<4, true>::MaxDepth;
}

} // namespace rbf
