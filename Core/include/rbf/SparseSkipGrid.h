// SPDX-License-Identifier: BSD-3-Clause
// The skip grid's sparse form (OctreeView::skipGridSparse > 0), read by the ray casters on the
// host and the device: dense grids of depths 1..D - S, then for each of the S finest depths d
// an index over the cells of depth d - 1 and the 8-cell blocks of depth d kept under them
// (rbf::sparsifySkipGrid). A cell whose block is not kept takes its parent's bound, which
// holds for every sample of its depth too (grid d - 1 holds for truncations at d - 1 or
// deeper), so the form is as conservative as the dense one, only coarser where it drops blocks.
#pragma once

#include "rbf/CompactView.h"
#include "rbf/HostDevice.h"
#include "rbf/Octree.h"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace rbf
{

/// The index of a sparse depth d: per 32 cells of depth d - 1, six 16-bit words: the mask of
/// the cells whose blocks are kept, the mask of those whose blocks carry lo codes too (each
/// low half, high half) and the words of the group's blocks before it (low, high half).
/// 16-bit words keep every load aligned in the uint16_t buffer on the device.
RBF_HOSTDEV RBF_INLINE size_t sparseGridIndexWords(int d)
{
  return 6 * (((static_cast<size_t>(1) << (3 * (d - 1))) + 31) / 32);
}

/// A kept block: the eight cells' 8-bit hi codes (cell k = x | y << 1 | z << 2 in byte k),
/// four words, and where the block carries them, their lo codes, four more. Without, a cell's
/// lo code is its dense ancestor's: transfer functions start above the air, so the hi code is
/// what lets a ray jump most cells; the lo code lets it jump those above the visible range
/// or an isovalue, where that narrows enough to pay.
constexpr size_t SparseBlockWords = 4;

/// Where the sparse depth d (denseDepth < d) starts in the grid buffer: the header after the
/// dense depths holds each sparse depth's start (two words each, coarsest first).
RBF_HOSTDEV RBF_INLINE size_t sparseGridStart(const uint16_t* grid, int denseDepth, int d)
{
  const size_t h = skipGridOffset(denseDepth + 1) + 2 * static_cast<size_t>(d - denseDepth - 1);
  return grid[h] | (static_cast<size_t>(grid[h + 1]) << 16);
}

/// The 32-bit value of words w, w + 1 (low half first).
RBF_HOSTDEV RBF_INLINE uint32_t sparseGridWord32(const uint16_t* grid, size_t w)
{
  return grid[w] | (static_cast<uint32_t>(grid[w + 1]) << 16);
}

/// Block words of the sparse depth d whose index starts at `start`.
RBF_HOSTDEV RBF_INLINE size_t sparseGridBlockWords(const uint16_t* grid, size_t start, int d)
{
  const size_t last = start + sparseGridIndexWords(d) - 6;
  return sparseGridWord32(grid, last + 4) +
    SparseBlockWords *
    static_cast<size_t>(
      popcount64(sparseGridWord32(grid, last)) + popcount64(sparseGridWord32(grid, last + 2)));
}

/// Words (2 bytes each) of a grid buffer of finest depth `depth` with `sparse` sparse depths.
RBF_HOSTDEV RBF_INLINE size_t skipGridWords(const uint16_t* grid, int depth, int sparse)
{
  if (sparse <= 0)
    return skipGridOffset(depth + 1);
  const size_t start = sparseGridStart(grid, depth - sparse, depth);
  return start + sparseGridIndexWords(depth) + sparseGridBlockWords(grid, start, depth);
}

/// The 8-bit code pair (skipGridCodes) of cell c of depth d (1..tree.skipGridDepth) in either
/// form; *from: the depth whose cell it was stored at (d in the dense form; coarser where a
/// sparse depth kept no block there), whose cell contains c.
RBF_HOSTDEV RBF_INLINE uint32_t skipGridCell(
  const OctreeView& tree, int d, const int c[3], int* from)
{
  uint32_t x = static_cast<uint32_t>(c[0]), y = static_cast<uint32_t>(c[1]),
           z = static_cast<uint32_t>(c[2]);
  const uint16_t* grid = tree.skipGrid;
  const int dense = tree.skipGridDepth - tree.skipGridSparse;
  int s = d;
  uint32_t hi = 0x100u, lo = 0x100u; // none found
  for (; s > dense; --s)
  {
    const size_t start = sparseGridStart(grid, dense, s);
    const uint32_t pr = 1u << (s - 1);
    const uint32_t p = ((z >> 1) * pr + (y >> 1)) * pr + (x >> 1);
    const size_t g = start + 6 * static_cast<size_t>(p >> 5);
    const uint32_t kept = sparseGridWord32(grid, g), bit = 1u << (p & 31u);
    if (kept & bit)
    {
      const uint32_t full = sparseGridWord32(grid, g + 2), below = bit - 1u;
      const size_t b = start + sparseGridIndexWords(s) + sparseGridWord32(grid, g + 4) +
        SparseBlockWords * static_cast<size_t>(popcount64(kept & below) + popcount64(full & below));
      const uint32_t k = (z & 1u) << 2 | (y & 1u) << 1 | (x & 1u), byte = 8 * (k & 1u);
      hi = (grid[b + (k >> 1)] >> byte) & 0xFFu;
      if (full & bit)
        lo = (grid[b + SparseBlockWords + (k >> 1)] >> byte) & 0xFFu;
      break;
    }
    x >>= 1;
    y >>= 1;
    z >>= 1;
  }
  *from = s;
  const int shift = s - (s < dense ? s : dense);
  const size_t res = static_cast<size_t>(1) << (s - shift);
  const uint32_t q =
    grid[skipGridOffset(s - shift) + ((z >> shift) * res + (y >> shift)) * res + (x >> shift)];
  if (hi > 0xFFu)
    return q;
  return (lo > 0xFFu ? (q & 0xFFu) : lo) | (hi << 8);
}

#if !defined(__CUDACC__)
/// Whether grid is a complete sparse form of finest depth `depth` with `sparse` sparse depths
/// (1 <= sparse < depth, at most MaxSparseGridDepths): every index inside it, and its words
/// exactly what the index says.
bool sparseSkipGridValid(const std::vector<uint16_t>& grid, int depth, int sparse);

/// The sparse form keeps at most this many finest depths sparse (each has an index to read).
constexpr int MaxSparseGridDepths = 3;

/// The skip-grid bytes `fraction` of the node bytes a renderer holds for tree comes to
/// (plannedRenderMemory's nodes: 12 a node and the rank index in compact form, else 32).
std::size_t skipGridBudgetBytes(const Octree& tree, double fraction);

/**
 * Make tree's dense skip grid (computeSkipGrid, or the file's) sparse within budgetBytes
 * (OctreeView::skipGridSparse): the coarse depths stay dense, the finest one to three keep
 * the 8-cell blocks that narrow their parents' bounds the most per byte (the narrowing of the
 * 8-bit code pairs, weighted by the cells' volume: the samples a transfer function's range
 * lets a ray jump, over all ranges alike) until the budget is spent. Every kept cell is the
 * intersection of its own bound and its ancestors' (all hold for its samples). Leaves a grid
 * that fits already (or none) as it is; returns whether the grid is sparse afterwards.
 * Milliseconds: one pass over the cells and a sort of the blocks' gains.
 */
bool sparsifySkipGrid(Octree& tree, std::size_t budgetBytes);

/// The most bytes sparsifySkipGrid leaves a dense grid of finest depth `depth` in under
/// budgetBytes: the budget, or the index alone where even that does not fit, or the dense
/// bytes where they fit.
std::size_t sparseSkipGridMostBytes(int depth, std::size_t budgetBytes);

/// The bytes sparsifySkipGrid would leave tree's dense grid in (its dense bytes where it fits
/// already), without changing tree; 0 without a dense grid.
std::size_t sparseSkipGridBytes(const Octree& tree, std::size_t budgetBytes);
#endif

} // namespace rbf
