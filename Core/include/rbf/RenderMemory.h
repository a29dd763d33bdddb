// SPDX-License-Identifier: BSD-3-Clause
// Render-time memory: what a renderer holds for one octree on the host (the nodes and the
// acceleration structures the ray casters read, plus the caller's per-frame buffers). The
// device side is rbf::CudaRenderContext::deviceBytes() (RenderContext.h).
#pragma once

#include "rbf/Bounds.h"
#include "rbf/Octree.h"

#include <cstddef>

namespace rbf
{

struct RenderMemory
{
  /// The node buffer: 32 bytes a node, or the compact form (Octree::compact: 12 bytes a
  /// node, 16 per 64 nodes of child-rank index, the decode table) where the renderer holds
  /// that; both where it holds both.
  std::size_t nodes = 0;
  /// Tail bounds (computeTailBounds): 4 bytes a node, 4 a subdivided node in compact form.
  std::size_t tails = 0;
  std::size_t skipGrid = 0; // the skip grid (computeSkipGrid; sparse: sparsifySkipGrid)
  std::size_t frame = 0;    // per-frame buffers of the caller (image, depth), 0 if none
  /// Nodes and acceleration structures: what the renderer needs for the octree itself.
  std::size_t octree() const { return this->nodes + this->tails + this->skipGrid; }
  std::size_t total() const { return this->octree() + this->frame; }
};

/// What tree holds now: its nodes, tail bounds and skip grid (frame = 0).
RenderMemory renderMemory(const Octree& tree);

/**
 * What a renderer will hold for tree once it has made its structures, without making them:
 * the nodes in the form it renders from (compact where the octree lies on the compact
 * lattice, renderNodesCompact), the skip grid at skipGridDepthFor(tree, gridDepth) (0: none)
 * within gridBudget of the node bytes (ensureRenderSkipGrid: exact where tree holds the
 * dense grid of that depth, e.g. a file's; else an upper bound, sparseSkipGridMostBytes)
 * and, when `tails`, the tail bounds (the CUDA backend, or octrees deeper than the CPU's
 * descent cache; tailBoundsWanted). frame = 0.
 */
RenderMemory plannedRenderMemory(
  const Octree& tree, int gridDepth, bool tails, double gridBudget = preferredSkipGridBudget);

/// Whether renderers hold tree's nodes in compact form (compactOctreeNodes): the octree is
/// already compact, or it lies on the compact lattice (compact::latticeProblem empty).
bool renderNodesCompact(const Octree& tree);

/// Whether a renderer makes tail bounds for an octree of `levels` depths: always for the
/// CUDA backend; on the CPU only past the cached evaluation's 12 depths, whose
/// side-by-side sum never stops early.
bool tailBoundsWanted(bool cuda, int levels);

} // namespace rbf
