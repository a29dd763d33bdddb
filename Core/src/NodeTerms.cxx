// SPDX-License-Identifier: BSD-3-Clause
// computeNodeTerms: every node's NodeTerm, for a backend that keeps them beside the nodes
// (CudaOctreeBuffer). A node does not store its cell; the cell comes from the location-code
// traversal (children of cell k at depth d are cells 2k + bit at depth d + 1).
#include "rbf/Evaluate.h"

#include <vector>

namespace rbf
{

namespace
{
struct Visit
{
  uint32_t node;
  int depth, cx, cy, cz;
};

void visitChildren(const OctreeView& tree, const Visit& v, std::vector<Visit>& out)
{
  const uint32_t first = nodeFirstChild(tree, v.node);
  if (first == 0 || first > tree.nodeCount || tree.nodeCount - first < 8)
    return;
  for (int b = 0; b < 8; ++b)
    out.push_back(Visit{ first + static_cast<uint32_t>(b), v.depth + 1, 2 * v.cx + (b & 1),
      2 * v.cy + ((b >> 1) & 1), 2 * v.cz + ((b >> 2) & 1) });
}

void emit(const OctreeView& tree, const Visit& v, NodeTerm* out)
{
  const float cellSize = 1.0f / static_cast<float>(1 << v.depth);
  OctreeView plain = tree;
  plain.terms = nullptr;
  out[v.node] = slotTerm(plain, v.node, v.depth, v.cx, v.cy, v.cz, cellSize);
}
} // namespace

void computeNodeTerms(const OctreeView& tree, NodeTerm* out)
{
  if (tree.nodeCount == 0 || (!tree.nodes && !tree.compact) || !out)
    return;
  // Breadth-first to a frontier of a few thousand subtrees, then each subtree depth-first on
  // its own thread. Depth is bounded by the tree's levels (a corrupt child index that
  // points upwards would otherwise loop; such trees are rejected by the reader anyway).
  std::vector<Visit> frontier{ Visit{ 0, 0, 0, 0, 0 } };
  while (frontier.size() < 4096)
  {
    std::vector<Visit> next;
    bool grew = false;
    for (const Visit& v : frontier)
    {
      emit(tree, v, out);
      if (v.depth + 1 < tree.levels)
      {
        const size_t before = next.size();
        visitChildren(tree, v, next);
        grew = grew || next.size() > before;
      }
    }
    frontier.swap(next);
    if (!grew)
      return;
  }
  const long n = static_cast<long>(frontier.size());
#pragma omp parallel
  {
    std::vector<Visit> stack;
#pragma omp for schedule(dynamic, 16)
    for (long i = 0; i < n; ++i)
    {
      stack.assign(1, frontier[static_cast<size_t>(i)]);
      while (!stack.empty())
      {
        Visit v = stack.back();
        stack.pop_back();
        emit(tree, v, out);
        if (v.depth + 1 < tree.levels)
          visitChildren(tree, v, stack);
      }
    }
  }
}

} // namespace rbf
