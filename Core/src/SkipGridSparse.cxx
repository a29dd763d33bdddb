// SPDX-License-Identifier: BSD-3-Clause
// The skip grid's sparse form (SparseSkipGrid.h): derived from the dense pyramid at load.
#include "rbf/SparseSkipGrid.h"

#include "rbf/RenderMemory.h"

#include <algorithm>
#include <cmath>

namespace rbf
{
namespace
{

// A block's gain counts the narrowing of its cells' hi codes below this code (a quarter of
// the data range: where the air and the soft tissue end and transfer functions start) in
// full, above it at 1/256: on the head's ct-skin frame the ceilings 255, 128 and 64 let a ray
// jump 43.0, 44.2 and 46.6 % of the finest cells at the same bytes (Docs/Rendering.md).
constexpr uint32_t GainCeiling = 64;

size_t cellOf(int d, uint32_t x, uint32_t y, uint32_t z)
{
  const size_t r = size_t(1) << d;
  return skipGridOffset(d) + (z * r + y) * r + x;
}

uint32_t codeWidth(uint16_t q)
{
  return static_cast<uint32_t>(q >> 8) - std::min<uint32_t>(q >> 8, q & 0xFFu);
}

/// The intersection of two code pairs that both hold (a where they do not meet: rounding).
uint16_t meet(uint16_t a, uint16_t b)
{
  const uint32_t lo = std::max(a & 0xFFu, b & 0xFFu), hi = std::min(a >> 8, b >> 8);
  return lo <= hi ? static_cast<uint16_t>(lo | (hi << 8)) : a;
}

struct Block
{
  double gain; // volume-weighted narrowing of its eight cells' hi codes against the parent's
  int depth;   // of its cells
  uint32_t parent; // linear index of the parent cell in depth - 1
};

/// What a dense grid becomes: the tightened pyramid, every block's gain, and the chosen
/// split (dense depths, kept blocks).
struct Plan
{
  std::vector<uint16_t> tight; // the dense pyramid, each cell met with its ancestors
  std::vector<Block> blocks;   // depths 2..D, by gain (highest first)
  int dense = 0;               // 0: keep the dense grid
  size_t keep = 0;             // blocks kept (the first `keep` of depth > dense, by gain)
  size_t bytes = 0;
};

size_t fixedBytes(int depth, int dense)
{
  size_t words = skipGridOffset(dense + 1) + 2 * static_cast<size_t>(depth - dense);
  for (int d = dense + 1; d <= depth; ++d)
    words += sparseGridIndexWords(d);
  return 2 * words;
}

bool planSparse(const Octree& tree, size_t budget, Plan& plan)
{
  const int D = tree.skipGridDepth;
  if (tree.skipGridSparse != 0 || D < 2 || D > 8 || tree.skipGrid.size() != skipGridOffset(D + 1))
    return false;
  plan.bytes = 2 * tree.skipGrid.size();
  plan.tight = tree.skipGrid;
  std::vector<uint16_t>& t = plan.tight;
  for (int d = 2; d <= D; ++d)
  {
    const uint32_t r = 1u << d;
    for (uint32_t z = 0; z < r; ++z)
      for (uint32_t y = 0; y < r; ++y)
        for (uint32_t x = 0; x < r; ++x)
        {
          uint16_t& q = t[cellOf(d, x, y, z)];
          q = meet(q, t[cellOf(d - 1, x >> 1, y >> 1, z >> 1)]);
        }
  }
  if (budget >= plan.bytes)
    return true; // fits dense
  for (int d = 2; d <= D; ++d)
  {
    const uint32_t pr = 1u << (d - 1);
    const double volume = std::ldexp(1.0, -3 * d);
    for (uint32_t z = 0; z < pr; ++z)
      for (uint32_t y = 0; y < pr; ++y)
        for (uint32_t x = 0; x < pr; ++x)
        {
          const uint32_t ph = t[cellOf(d - 1, x, y, z)] >> 8;
          uint32_t low = 0, all = 0;
          for (uint32_t c = 0; c < 8; ++c)
          {
            const uint32_t ch =
              t[cellOf(d, 2 * x + (c & 1), 2 * y + ((c >> 1) & 1), 2 * z + (c >> 2))] >> 8;
            low += std::min(ph, GainCeiling) - std::min(ch, GainCeiling);
            all += ph - ch;
          }
          if (all > 0)
            plan.blocks.push_back({ volume * (low + all / 256.0), d, (z * pr + y) * pr + x });
        }
  }
  std::stable_sort(plan.blocks.begin(), plan.blocks.end(),
    [](const Block& a, const Block& b) { return a.gain > b.gain; });
  // The split with the most gain within the budget: dense depths keep all their blocks'.
  double best = -1.0;
  for (int dense = std::max(1, D - MaxSparseGridDepths); dense < D; ++dense)
  {
    const size_t fixed = fixedBytes(D, dense);
    if (fixed > budget)
      continue;
    const size_t room = (budget - fixed) / (2 * SparseBlockWords);
    double gain = 0.0;
    size_t kept = 0;
    for (const Block& b : plan.blocks)
      if (b.depth <= dense)
        gain += b.gain;
      else if (kept < room)
      {
        gain += b.gain;
        ++kept;
      }
    if (gain > best)
    {
      best = gain;
      plan.dense = dense;
      plan.keep = kept;
      plan.bytes = fixed + 2 * SparseBlockWords * kept;
    }
  }
  if (plan.dense == 0) // not even the index fits: the coarsest sparse split, no blocks
  {
    plan.dense = std::max(1, D - MaxSparseGridDepths);
    plan.keep = 0;
    plan.bytes = fixedBytes(D, plan.dense);
  }
  return true;
}

} // namespace

bool sparseSkipGridValid(const std::vector<uint16_t>& grid, int depth, int sparse)
{
  if (depth < 2 || depth > 8 || sparse < 1 || sparse > MaxSparseGridDepths || sparse >= depth)
    return false;
  const int dense = depth - sparse;
  size_t start = skipGridOffset(dense + 1) + 2 * static_cast<size_t>(sparse);
  if (grid.size() < start)
    return false;
  for (int d = dense + 1; d <= depth; ++d)
  {
    const size_t words = sparseGridIndexWords(d);
    if (sparseGridStart(grid.data(), dense, d) != start || grid.size() < start + words)
      return false;
    // Each group's count of earlier blocks must be the running sum of the masks, and no mask
    // may name a parent past the depth's cells.
    const uint64_t parents = uint64_t(1) << (3 * (d - 1));
    uint32_t before = 0;
    for (size_t g = start; g < start + words; g += 4)
    {
      const uint32_t mask = grid[g] | (static_cast<uint32_t>(grid[g + 1]) << 16);
      const uint64_t first = 32 * ((g - start) / 4);
      if ((grid[g + 2] | (static_cast<uint32_t>(grid[g + 3]) << 16)) != before ||
        (parents - first < 32 && (mask >> (parents - first)) != 0))
        return false;
      before += static_cast<uint32_t>(popcount64(mask));
    }
    start += words + SparseBlockWords * static_cast<size_t>(before);
    if (grid.size() < start)
      return false;
  }
  return grid.size() == start;
}

std::size_t skipGridBudgetBytes(const Octree& tree, double fraction)
{
  if (!(fraction > 0.0))
    return 0;
  const double nodes = static_cast<double>(plannedRenderMemory(tree, 0, false).nodes);
  return static_cast<std::size_t>(std::min(nodes * fraction, 1e15));
}

std::size_t sparseSkipGridBytes(const Octree& tree, std::size_t budgetBytes)
{
  Plan plan;
  return planSparse(tree, budgetBytes, plan) ? plan.bytes : 0;
}

bool sparsifySkipGrid(Octree& tree, std::size_t budgetBytes)
{
  Plan plan;
  if (!planSparse(tree, budgetBytes, plan))
    return tree.skipGridSparse > 0;
  const int D = tree.skipGridDepth;
  if (plan.dense == 0)
    return false; // fits dense: kept as it is (and as the file's section holds it)
  // Kept blocks, per depth, as a mask over the parents.
  std::vector<std::vector<uint32_t>> masks(D + 1);
  for (int d = plan.dense + 1; d <= D; ++d)
    masks[d].assign((size_t(1) << (3 * (d - 1))) / 32 + 1, 0u);
  size_t kept = 0;
  for (const Block& b : plan.blocks)
    if (b.depth > plan.dense && kept < plan.keep)
    {
      masks[b.depth][b.parent >> 5] |= 1u << (b.parent & 31u);
      ++kept;
    }
  std::vector<uint16_t> out(plan.tight.begin(), plan.tight.begin() + skipGridOffset(plan.dense + 1));
  out.reserve(plan.bytes / 2);
  const size_t header = out.size();
  out.resize(header + 2 * static_cast<size_t>(D - plan.dense), 0);
  for (int d = plan.dense + 1; d <= D; ++d)
  {
    const size_t start = out.size(), h = header + 2 * static_cast<size_t>(d - plan.dense - 1);
    out[h] = static_cast<uint16_t>(start & 0xFFFFu);
    out[h + 1] = static_cast<uint16_t>(start >> 16);
    const uint32_t pr = 1u << (d - 1);
    const size_t groups = sparseGridIndexWords(d) / 4;
    uint32_t before = 0;
    for (size_t g = 0; g < groups; ++g)
    {
      const uint32_t m = masks[d][g];
      out.push_back(static_cast<uint16_t>(m & 0xFFFFu));
      out.push_back(static_cast<uint16_t>(m >> 16));
      out.push_back(static_cast<uint16_t>(before & 0xFFFFu));
      out.push_back(static_cast<uint16_t>(before >> 16));
      before += static_cast<uint32_t>(popcount64(m));
    }
    for (uint32_t p = 0; p < pr * pr * pr; ++p)
    {
      if (!((masks[d][p >> 5] >> (p & 31u)) & 1u))
        continue;
      const uint32_t x = p % pr, y = (p / pr) % pr, z = p / (pr * pr);
      for (uint32_t c = 0; c < 8; c += 2)
      {
        const uint32_t a =
          plan.tight[cellOf(d, 2 * x + (c & 1), 2 * y + ((c >> 1) & 1), 2 * z + (c >> 2))] >> 8;
        const uint32_t b =
          plan.tight[cellOf(d, 2 * x + 1, 2 * y + ((c >> 1) & 1), 2 * z + (c >> 2))] >> 8;
        out.push_back(static_cast<uint16_t>(a | (b << 8)));
      }
    }
  }
  tree.skipGrid.swap(out);
  tree.skipGridSparse = D - plan.dense;
  tree.skipGridSection.clear(); // the file's section holds the dense grid, not this one
  return true;
}

} // namespace rbf
