// SPDX-License-Identifier: BSD-3-Clause
// The descent from the root to the node that holds a point, by location codes: the cell of
// depth d holding coordinate p is floor(p 2^d) (clamped), and a node's children are stored
// together from firstChild on, child 2k + bit of cell k. The evaluator (rbf::locate and the
// slot descent of Evaluate.h), the ray caster's skip tests (RayMarch.h) and the bounds
// (Core/src/NodeBounds.cxx) all step down with these functions.
#pragma once

#include "rbf/NodeLoad.h"
#include "rbf/Octree.h"

#include <cmath>

namespace rbf
{

namespace detail
{
/// Clamp to [0, 1]; NaN goes to 0 (so cell indices stay defined for any input).
RBF_HOSTDEV RBF_INLINE float clamp01(float v) { return v > 0.0f ? (v < 1.0f ? v : 1.0f) : 0.0f; }
} // namespace detail

/// The index along one axis of the cell of a depth with res = 2^depth cells that holds p
/// (in [0, 1]; p = 1 falls in the last cell).
RBF_HOSTDEV RBF_INLINE int cellIndex(float p, int res)
{
  const int c = static_cast<int>(floorf(p * res));
  return c < 0 ? 0 : (c > res - 1 ? res - 1 : c);
}

/// The child of parent whose cell is cell (cx, cy, cz) of the next depth; NoNode where the
/// parent is a leaf.
RBF_HOSTDEV RBF_INLINE uint32_t childNode(
  const OctreeView& tree, uint32_t parent, int cx, int cy, int cz)
{
  const uint32_t first = loadFirstChild(tree.nodes + parent);
  if (first == 0)
    return NoNode;
  return first + static_cast<uint32_t>((cx & 1) | ((cy & 1) << 1) | ((cz & 1) << 2));
}

/**
 * Walk from the root towards u (clamped to the unit cube), one depth at a time down to
 * depthLimit or the leaf that holds u: visit(d, node, cell) at each depth d >= 0 with the
 * node of that depth and its cell index; visit returns false to stop there. Returns the
 * depth of the last node visited (-1 for an empty tree).
 */
template <typename Visit>
RBF_HOSTDEV RBF_INLINE int descend(const OctreeView& tree, Vec3 u, int depthLimit, Visit&& visit)
{
  if (tree.nodeCount == 0)
    return -1;
  const float px = detail::clamp01(u.x), py = detail::clamp01(u.y), pz = detail::clamp01(u.z);
  uint32_t node = 0;
  int cell[3] = { 0, 0, 0 };
  for (int d = 0;; ++d)
  {
    if (d > 0)
    {
      const int res = 1 << d;
      const int c[3] = { cellIndex(px, res), cellIndex(py, res), cellIndex(pz, res) };
      const uint32_t child = childNode(tree, node, c[0], c[1], c[2]);
      if (child == NoNode)
        return d - 1;
      node = child;
      cell[0] = c[0];
      cell[1] = c[1];
      cell[2] = c[2];
    }
    if (!visit(d, node, cell) || d >= depthLimit)
      return d;
  }
}

} // namespace rbf
