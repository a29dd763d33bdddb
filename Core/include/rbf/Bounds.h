// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include "rbf/Octree.h"

namespace rbf
{

/**
 * Fill every node's vmin/vmax (and info.boundLo/boundHi) with conservative bounds of the
 * reconstructed function F over the node's cell, valid for every blending mode and every
 * maximum depth (level of detail): empty-space skipping may then jump over a cell whose
 * interval misses the transfer function's visible range without ever changing the image.
 *
 * Over a cell C at depth d, F = (sum of depths <= d) + (sum of deeper depths). At each depth
 * F's term is a convex combination of g_m = w0 + w1 phi in [min(w0, w0+w1), max(...)] over
 * nodes m whose support (cell grown by half a cell) meets C, i.e. C's 3x3x3 neighbourhood,
 * with 0 for missing nodes. Depths above d reuse the parent's (larger) interval; deeper
 * depths use per-depth hulls of the neighbours' subtrees, always including 0 so truncating
 * the octree for level of detail stays inside the bound.
 */
void computeConservativeBounds(Octree& tree);

} // namespace rbf
