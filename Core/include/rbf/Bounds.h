// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include "rbf/CompactNode.h"
#include "rbf/Octree.h"
#include "rbf/SparseSkipGrid.h"

#include <functional>

namespace rbf
{

/**
 * Progress and abort of the bounds passes (seconds for a fit of a few hundred thousand
 * nodes, about a minute for 16M on two cores): progress is called from the calling thread
 * with the fraction done, first with 0, rising, last with 1 once the pass is complete; when
 * a call before that last one returns true, the pass stops, leaves the octree as it was and
 * returns false.
 */
struct BoundsControl
{
  std::function<bool(double fraction)> progress;
};

/**
 * Fill every node's vmin/vmax (and info.boundLo/boundHi) with conservative bounds of the
 * reconstructed function over the node's cell, for 1-, 4- and 8-sample blending and for F
 * truncated at the node's own depth or any deeper one (maxLevel >= depth): empty-space
 * skipping may jump over a cell whose interval misses the visible range, at a sample whose
 * level of detail reaches the node's depth, without ever changing the image.
 *
 * Tight where the fit's depths cancel each other: over the cell C of a node at depth d,
 * F_d is bounded by the intersection of (a) the sum over depths of each depth's hull (a
 * convex combination of the nodes' Gaussians over C) and (b) the coarse depths jointly by a
 * second-order Taylor bound about C's centre (value and gradient from the shared evaluator,
 * remainder from bounds of the Gaussians' and blend weights' second derivatives) plus the
 * hulls of the last one to three depths. Deeper truncations: the children's bounds (an
 * internal node's cell is covered by its children's), and for a leaf the hulls of the
 * deeper nodes whose blending support leaks into C. Docs/Reconstruction.md derives it.
 */
bool computeConservativeBounds(Octree& tree, const BoundsControl& control = BoundsControl());

/**
 * Fill tree.tails: per node at depth d, a conservative bound of what depth d and the depths
 * below it add to F over the node's cell (sum of T_j for j from d to any truncation L >= d)
 * for 1-, 4- and 8-sample blending, widened for the evaluator's float rounding. It is the
 * node's own depth term over its cell plus its tail: for a leaf the hull of 0 and of the
 * deeper nodes that leak into it (as for its node bound), for an internal node the hull of
 * 0 and of its children's stored bounds. A renderer's acceleration, not part of the file
 * or the fit: the mapper calls ensureTailBounds once per input (computeConservativeBounds
 * clears them). Cost: about a third of computeConservativeBounds.
 */
bool computeTailBounds(Octree& tree, const BoundsControl& control = BoundsControl());

/// pass() over tree's 32-byte nodes, which the bound passes read: a compact-only tree (a
/// renderer's) is decoded for it and put back in compact form after, keeping what the pass
/// made (its tail bounds, its grid).
template <typename Pass>
inline bool onPackedNodes(Octree& tree, Pass pass)
{
  if (!tree.nodes.empty() || tree.compact.nodes.empty())
    return pass();
  expandCompactNodes(tree);
  const bool ok = pass();
  compactOctreeNodes(tree, true);
  return ok;
}

/// computeTailBounds unless the tree already has one tail per node (in compact form: per
/// subdivided node).
inline bool ensureTailBounds(Octree& tree, const BoundsControl& control = BoundsControl())
{
  const bool compactOnly = tree.nodes.empty() && !tree.compact.nodes.empty();
  const bool held = compactOnly ? tree.compact.tails.size() == (tree.compact.nodes.size() - 1) / 8
                                : tree.tails.size() == tree.nodes.size();
  return held || onPackedNodes(tree, [&] { return computeTailBounds(tree, control); });
}

/**
 * Fill tree.skipGrid (OctreeView::skipGrid): for every depth d = 1..`depth` (`depth` in
 * 1..min(8, log2N - 1); 8/7 x 8^depth cells of 2 bytes in all, 8-bit codes in
 * skipGridWindowFor's window, tree.skipGridWindow), conservative bounds of F over every
 * cell of depth d, for 1-, 4- and 8-sample blending and F truncated at d or
 * deeper. Under an octree node of depth d the cell's bound is the node's; inside a
 * shallower leaf every box one depth below the finest grid (where the cube allows, at most
 * 8) is bounded on its own by the node bounds' forms (per depth the slots' hull, the
 * weighted and the mean-value forms, plus the deeper nodes that leak in) and intersected
 * with the leaf's bound, and each coarser cell inside the leaf keeps the hull of its eight
 * halves where that is tighter than the leaf's (8x the memory of the boxes stays unspent
 * for most of the gain). The boxes' Gaussian factors come from per-node tables over the
 * columns of the box lattice (each Gaussian is separable): no exponential per box. The
 * fitter makes it at the end of a fit and the .rbf file may store it (its skip-grid section,
 * rbf/FileFormat.h); the mapper calls ensureSkipGrid once per input, which makes it where
 * the input has none (computeConservativeBounds clears it). Progress and stop as
 * for the other passes; stopped, the tree has no grid. Work memory: 16 bytes per cell of
 * the pyramid down to the box depth (34 MiB for a grid of depth 6) and per column that a
 * node of depth j above the box depth reaches (6 x 2^(box depth - j) of them; 27 MiB for
 * the UNC head's 190.6K RBFs).
 */
bool computeSkipGrid(Octree& tree, int depth, const BoundsControl& control = BoundsControl());

/// The window (OctreeView::skipGridWindow) computeSkipGrid stores its codes in: the node
/// codes of the data's value range [valueMin, valueMax] in 254 steps (257 codes a step over
/// the whole code range where the value range is empty or not finite).
uint32_t skipGridWindowFor(const Octree& tree);

/// One cell's 8-bit codes under `window` for the node-code bound [lo, hi] (16-bit codes),
/// rounded outward: skipGridCodes gives back lo' <= lo and hi' >= hi.
uint16_t encodeSkipGridCell(uint32_t window, uint32_t lo, uint32_t hi);

/// The grid depth a renderer gets when it asks for `wanted`: clamped to 1..8 and to
/// log2N - 1 (the finest cells hold at least 2^3 samples), 0 where the tree is too shallow.
inline int skipGridDepthFor(const Octree& tree, int wanted)
{
  const int most = static_cast<int>(tree.info.log2N) - 1;
  int d = wanted < 1 ? 1 : (wanted > 8 ? 8 : wanted);
  d = d < most ? d : most;
  return d < 1 ? 0 : d;
}

/// The finest grid depth renderers ask for unless told otherwise (vtkRBFVolumeMapper's
/// SkipGridDepth): 64^3 cells, 585 KiB with the coarser grids (3.7 % of the UNC head's
/// 32-byte nodes at 499K RBFs, 9.8 % at 190.6K), bounded from 128^3 boxes
/// (Docs/Rendering.md, "Skip grid depth and code width").
constexpr int preferredSkipGridDepth = 6;

/// The finest grid depth renderers use by default: preferredSkipGridDepth, at most
/// log2N - 1, 0 = none.
inline int defaultSkipGridDepth(const Octree& tree)
{
  return skipGridDepthFor(tree, preferredSkipGridDepth);
}

/// computeSkipGrid at skipGridDepthFor(tree, depth) unless the tree already has that grid.
/// The finest depth trades memory and the time to make the grid for frame time: each step
/// down is 8x fewer cells (7: 4.6 MiB, 6: 585 KiB, 5: 73 KiB) made 4-6x faster
/// (Docs/Rendering.md has the times).
inline bool ensureSkipGrid(Octree& tree, int depth, const BoundsControl& control = BoundsControl())
{
  const int d = skipGridDepthFor(tree, depth);
  if (d < 1)
    return true;
  if (tree.skipGridDepth == d && tree.skipGrid.size() == skipGridOffset(d + 1))
    return true;
  return onPackedNodes(tree, [&] { return computeSkipGrid(tree, d, control); });
}

/// computeSkipGrid at defaultSkipGridDepth unless the tree already has that grid.
inline bool ensureSkipGrid(Octree& tree, const BoundsControl& control = BoundsControl())
{
  return ensureSkipGrid(tree, defaultSkipGridDepth(tree), control);
}

/// The skip grid's share of the node bytes renderers keep it within unless told otherwise
/// (vtkRBFVolumeMapper's SkipGridBudget; sparsifySkipGrid): the grid and the child-rank
/// index stay under 10 % of the compact node bytes, at 1.03-1.08x the dense grid's CPU frame
/// time on the head and R-M at their targets (Docs/Rendering.md, "Sparse skip grid").
constexpr double preferredSkipGridBudget = 0.075;

/**
 * The grid a renderer keeps: a grid of depth skipGridDepthFor(tree, depth) (ensureSkipGrid;
 * a sparse one of that depth is kept as it is), made sparse within `budget` times the node
 * bytes (sparsifySkipGrid, skipGridBudgetBytes; <= 0: dense, whatever it takes). A caller
 * that changes the budget clears the grid first.
 */
inline bool ensureRenderSkipGrid(
  Octree& tree, int depth, double budget, const BoundsControl& control = BoundsControl())
{
  const int d = skipGridDepthFor(tree, depth);
  if (d >= 1 && tree.skipGridDepth == d && tree.skipGridSparse > 0)
    return true;
  if (!ensureSkipGrid(tree, depth, control))
    return false;
  if (budget > 0.0)
    sparsifySkipGrid(tree, skipGridBudgetBytes(tree, budget));
  return true;
}

} // namespace rbf
