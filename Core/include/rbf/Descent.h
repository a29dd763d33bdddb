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
template <NodeForm F = NodeForm::Either>
RBF_HOSTDEV RBF_INLINE uint32_t childNode(
  const OctreeView& tree, uint32_t parent, int cx, int cy, int cz)
{
  const uint32_t first = nodeFirstChild<F>(tree, parent);
  if (first == 0)
    return NoNode;
  return first + static_cast<uint32_t>((cx & 1) | ((cy & 1) << 1) | ((cz & 1) << 2));
}

/**
 * The descent from the root towards a point u (clamped to the unit cube) of a tree with
 * nodes: it starts at the root (depth 0, cell 0) and down() steps to the child that holds u,
 * one depth at a time, until a leaf. rbf::locate and the ray caster's node skip test
 * (skippableCell) walk with it; the slot descent of the evaluator and the bounds' frames step
 * with childNode.
 */
struct PointDescent
{
  float px, py, pz;
  uint32_t node;
  int depth;
  int cell[3];

  RBF_HOSTDEV RBF_INLINE explicit PointDescent(Vec3 u)
    : px(detail::clamp01(u.x))
    , py(detail::clamp01(u.y))
    , pz(detail::clamp01(u.z))
    , node(0)
    , depth(0)
  {
    cell[0] = cell[1] = cell[2] = 0;
  }

  /// One depth down to the child that holds the point; false (and nothing changed) at a leaf.
  template <NodeForm F = NodeForm::Either>
  RBF_HOSTDEV RBF_INLINE bool down(const OctreeView& tree)
  {
    const int res = 1 << (depth + 1);
    const int c[3] = { cellIndex(px, res), cellIndex(py, res), cellIndex(pz, res) };
    const uint32_t child = childNode<F>(tree, node, c[0], c[1], c[2]);
    if (child == NoNode)
      return false;
    node = child;
    ++depth;
    cell[0] = c[0];
    cell[1] = c[1];
    cell[2] = c[2];
    return true;
  }
};

} // namespace rbf
