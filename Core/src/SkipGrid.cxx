// SPDX-License-Identifier: BSD-3-Clause
// The skip grid: per depth 1..g a bound of F over every cell, finer than the node bounds
// inside leaves shallower than g (their cells bounded piecewise by the Bounder, one depth
// finer than the grid keeps: the hull of the eight halves' bounds is tighter than a cell's
// own bound, while storing the halves would cost 8x the memory).
#include "BoundsWalk.h"

#include <memory>

namespace rbf
{

using namespace bounds;

uint32_t skipGridWindowFor(const Octree& tree)
{
  const double lo = tree.info.boundLo, hi = tree.info.boundHi;
  const double vmin = tree.info.valueMin, vmax = tree.info.valueMax;
  if (!(vmax > vmin) || !std::isfinite(vmin) || !std::isfinite(vmax) || !(hi > lo))
    return 257u << 16; // the whole code range, 257 codes a step
  const uint32_t base = quantizeLower(vmin, lo, hi), top = quantizeUpper(vmax, lo, hi);
  uint32_t step = std::max<uint32_t>(1u, (top - std::min(top, base) + 253u) / 254u);
  step = std::min(step, 257u);
  const uint32_t b = std::min(base, 65535u - 255u * step);
  return b | (step << 16);
}

uint16_t encodeSkipGridCell(uint32_t window, uint32_t lo, uint32_t hi)
{
  const uint32_t base = window & 0xFFFFu, step = window >> 16;
  // lo: the largest code whose node code is <= lo (0 is node code 0, always below);
  // hi: the smallest code whose node code is >= hi (255 is 65535, always above).
  const uint32_t l = lo >= base ? std::min(255u, (lo - base) / step) : 0u;
  const uint32_t h = hi <= base ? 0u : std::min(255u, (hi - base + step - 1u) / step);
  return static_cast<uint16_t>(l | (h << 8));
}

bool computeSkipGrid(Octree& tree, int depth, const BoundsControl& control)
{
  tree.skipGrid.clear();
  tree.skipGridDepth = -1;
  const size_t count = tree.nodes.size();
  const int maxDepth = std::min(8, static_cast<int>(tree.info.log2N) - 1);
  if (count == 0 || depth < 1 || depth > maxDepth || !(tree.info.boundHi > tree.info.boundLo))
    return true; // no grid: skipping by node bounds only
  // Boxes are bounded down to depth + 1 where the cube allows (a leaf's virtual sub-boxes
  // stop at log2N - 1, as the node bounds' do; the work grid at 8 at most); grids 1..depth
  // are kept.
  const int g = std::min(depth + 1, maxDepth);
  // Cells of grid d under a node of depth d take its stored codes; cells inside a shallower
  // leaf get an interval here, quantised once the rounding margin (from every box's
  // magnitude) is known.
  std::vector<uint32_t> grid(skipGridOffset(g + 1), 0u);
  std::vector<float> boxLo(grid.size(), 0.0f), boxHi(grid.size(), 0.0f);
  std::vector<uint32_t> owner(grid.size(), NoNode); // the leaf of a cell bounded here
  std::vector<double> magnitude(count, 0.0);
  const double range = tree.info.valueMax - tree.info.valueMin;
  const double refineWidth = range > 0.0 && std::isfinite(range) ? 0.02 * range : 1e300;
  const double qLo = tree.info.boundLo, qHi = tree.info.boundHi;
  const double qScale = (qHi - qLo) / 65535.0;
  const Bounder bounder(tree, refineWidth);
  auto gridCell = [&](int d, size_t x, size_t y, size_t z) {
    const size_t r = size_t(1) << d;
    return skipGridOffset(d) + (z * r + y) * r + x;
  };
  // One memo per thread, freed with this call (the head's largest table: 32K entries).
#ifdef _OPENMP
  std::vector<AxisMemo> memos(static_cast<size_t>(std::max(1, omp_get_max_threads())));
#else
  std::vector<AxisMemo> memos(1);
#endif
  if (!visitPostOrder(tree, [&](const Frame* path, int d) {
    const uint32_t node = path[d].node;
    const PackedNode& n = tree.nodes[node];
    if (d >= 1 && d <= g)
      grid[gridCell(d, path[d].cell[0], path[d].cell[1], path[d].cell[2])] =
        static_cast<uint32_t>(n.vmin) | (static_cast<uint32_t>(n.vmax) << 16);
    if (d >= g || n.firstChild != 0)
      return;
    // A leaf shallower than the grid: bound its cell piecewise, intersected with its own
    // (stored, outward-rounded) bound, which holds for the same truncations.
    auto leaks = std::make_shared<std::vector<LeakNode>>();
    bounder.leafLeaks(path, d, leaks.get());
#ifdef _OPENMP
    AxisMemo* memo = &memos[static_cast<size_t>(omp_get_thread_num())];
#else
    AxisMemo* memo = &memos[0];
#endif
    memo->reset();
    if (!control.memoise)
      memo = nullptr;
    const Interval own{ qLo + n.vmin * qScale, qLo + n.vmax * qScale };
    double mag = 0.0;
    // Each box carries the leaks that meet its parent (a sub-box meets a subset of them).
    struct Work
    {
      Box box;
      std::shared_ptr<const std::vector<LeakNode>> leaks;
    };
    std::vector<Work> work(
      1, Work{ Box{ d, { path[d].cell[0], path[d].cell[1], path[d].cell[2] } }, leaks });
    while (!work.empty())
    {
      const Box box = work.back().box;
      std::shared_ptr<const std::vector<LeakNode>> boxLeaks = std::move(work.back().leaks);
      work.pop_back();
      std::vector<LeakNode> meeting; // filled for sub-boxes; the leaf's cell passes all on
      Interval b = own;
      if (box.vd != d)
        b = bounder.leafBoxBound(path, d, box, *boxLeaks, &mag, memo, &meeting);
      b.intersect(own);
      if (b.empty())
        b = own; // rounding of two rigorous bounds that barely meet
      // A box bounds F truncated at d or deeper over itself: the grid of its own depth (the
      // leaf's cell itself is the leaf's code, above), and every finer grid under it once
      // it is narrow.
      const bool split = box.vd < g && b.width() > refineWidth;
      for (int gd = box.vd > d ? box.vd : d + 1; gd <= (split ? box.vd : g); ++gd)
      {
        const size_t span = size_t(1) << (gd - box.vd);
        for (size_t z = 0; z < span; ++z)
          for (size_t y = 0; y < span; ++y)
            for (size_t x = 0; x < span; ++x)
            {
              const size_t i = gridCell(gd, box.cell[0] * span + x, box.cell[1] * span + y,
                box.cell[2] * span + z);
              boxLo[i] = static_cast<float>(b.lo);
              boxHi[i] = static_cast<float>(b.hi);
              owner[i] = node;
            }
      }
      if (split)
      {
        // Shared by the eight children; made only here (most boxes do not split).
        const std::shared_ptr<const std::vector<LeakNode>> childLeaks = box.vd == d
          ? boxLeaks
          : std::make_shared<const std::vector<LeakNode>>(std::move(meeting));
        for (int c = 0; c < 8; ++c)
          work.push_back(Work{ Box{ box.vd + 1,
                                 { 2 * box.cell[0] + (c & 1), 2 * box.cell[1] + ((c >> 1) & 1),
                                   2 * box.cell[2] + ((c >> 2) & 1) } },
            childLeaks });
      }
    }
    magnitude[node] = mag;
  }, control))
    return false;
  double magAll = 0.0;
  for (size_t i = 0; i < count; ++i)
    magAll = std::max(magAll, magnitude[i]);
  // The node bounds' float-rounding margin, plus the float storage of the box intervals.
  const double margin = 1e-4 * std::max({ magAll, std::fabs(qLo), std::fabs(qHi), 1e-30 });
  for (size_t i = 0; i < grid.size(); ++i)
  {
    if (owner[i] == NoNode)
      continue;
    const double lo = static_cast<double>(boxLo[i]), hi = static_cast<double>(boxHi[i]);
    const double slack = margin + 1e-6 * std::max(std::fabs(lo), std::fabs(hi));
    // Never wider than the leaf's own codes (both bounds hold: so does their intersection).
    const PackedNode& n = tree.nodes[owner[i]];
    const uint16_t cl = std::max(quantizeLower(lo - slack, qLo, qHi), n.vmin);
    const uint16_t ch = std::min(quantizeUpper(hi + slack, qLo, qHi), n.vmax);
    grid[i] = cl <= ch ? static_cast<uint32_t>(cl) | (static_cast<uint32_t>(ch) << 16)
                       : static_cast<uint32_t>(n.vmin) | (static_cast<uint32_t>(n.vmax) << 16);
  }
  // A cell inside a leaf shallower than its depth: its eight halves (grid d + 1) are boxes
  // of the same leaf, bounded for every truncation at the leaf's depth or deeper, so their
  // hull bounds the cell for those truncations too. Cells whose halves are octree nodes are
  // left alone: a node's codes hold only from its own depth on, one deeper than the cell.
  for (int d = std::min(depth, g - 1); d >= 1; --d)
  {
    const size_t r = size_t(1) << d;
    for (size_t z = 0; z < r; ++z)
      for (size_t y = 0; y < r; ++y)
        for (size_t x = 0; x < r; ++x)
        {
          if (owner[gridCell(d + 1, 2 * x, 2 * y, 2 * z)] == NoNode)
            continue;
          uint32_t lo = 0xFFFFu, hi = 0u;
          for (int c = 0; c < 8; ++c)
          {
            const uint32_t q =
              grid[gridCell(d + 1, 2 * x + (c & 1), 2 * y + ((c >> 1) & 1), 2 * z + (c >> 2))];
            lo = std::min(lo, q & 0xFFFFu);
            hi = std::max(hi, q >> 16);
          }
          uint32_t& cell = grid[gridCell(d, x, y, z)];
          lo = std::max(lo, cell & 0xFFFFu);
          hi = std::min(hi, cell >> 16);
          if (lo <= hi)
            cell = lo | (hi << 16);
        }
  }
  // Stored as 8-bit codes, rounded outward: half the memory of 16-bit ones. Their 254 steps
  // span the data's value range, which is what transfer functions, iso values and extrema
  // are compared against (the bound range of the nodes is 3-5x wider on fits; bounds beyond
  // the window go to its sentinels, the bound range's ends).
  const uint32_t window = skipGridWindowFor(tree);
  std::vector<uint16_t> codes(skipGridOffset(depth + 1));
  for (size_t i = 0; i < codes.size(); ++i)
    codes[i] = encodeSkipGridCell(window, grid[i] & 0xFFFFu, grid[i] >> 16);
  tree.skipGrid.swap(codes);
  tree.skipGridWindow = window;
  tree.skipGridDepth = depth;
  if (control.progress)
    control.progress(1.0);
  return true;
}

} // namespace rbf
