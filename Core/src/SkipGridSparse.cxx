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

// A block's lo codes count at this share of its hi codes' narrowing: they let a ray jump cells
// above an isovalue or a visible range that ends below the data's top, which transfer
// functions starting above the air never do.
constexpr double LoWeight = 0.25;

/// One choice of 8 bytes: a block's hi codes, or its lo codes (which need the hi codes too).
struct Item
{
  double gain;     // volume-weighted narrowing of the eight cells' codes against the parent's
  int depth;       // of its cells
  uint32_t parent; // linear index of the parent cell in depth - 1
  bool lo;
};

/// What a dense grid becomes: the tightened pyramid, the split (dense depths) and, per sparse
/// depth and parent cell, what its block keeps (0 nothing, 1 hi codes, 2 both).
struct Plan
{
  std::vector<uint16_t> tight; // the dense pyramid, each cell met with its ancestors
  int dense = 0;               // 0: keep the dense grid
  std::vector<std::vector<uint8_t>> keep;
  size_t bytes = 0;
};

size_t fixedBytes(int depth, int dense)
{
  size_t words = skipGridOffset(dense + 1) + 2 * static_cast<size_t>(depth - dense);
  for (int d = dense + 1; d <= depth; ++d)
    words += sparseGridIndexWords(d);
  return 2 * words;
}

/// The items by gain (highest first) of every block of depths 2..D of t.
std::vector<Item> itemsOf(const std::vector<uint16_t>& t, int D)
{
  std::vector<Item> items;
  for (int d = 2; d <= D; ++d)
  {
    const uint32_t pr = 1u << (d - 1);
    const double volume = std::ldexp(1.0, -3 * d);
    for (uint32_t z = 0; z < pr; ++z)
      for (uint32_t y = 0; y < pr; ++y)
        for (uint32_t x = 0; x < pr; ++x)
        {
          const uint16_t pq = t[cellOf(d - 1, x, y, z)];
          const uint32_t ph = pq >> 8, pl = pq & 0xFFu;
          uint32_t low = 0, all = 0, rise = 0;
          for (uint32_t c = 0; c < 8; ++c)
          {
            const uint16_t q =
              t[cellOf(d, 2 * x + (c & 1), 2 * y + ((c >> 1) & 1), 2 * z + (c >> 2))];
            const uint32_t ch = q >> 8;
            low += std::min(ph, GainCeiling) - std::min(ch, GainCeiling);
            all += ph - ch;
            rise += (q & 0xFFu) - pl;
          }
          const uint32_t parent = (z * pr + y) * pr + x;
          if (all > 0 || rise > 0)
            items.push_back({ volume * (low + all / 256.0), d, parent, false });
          if (rise > 0)
            items.push_back({ volume * LoWeight * rise, d, parent, true });
        }
  }
  std::stable_sort(
    items.begin(), items.end(), [](const Item& a, const Item& b) { return a.gain > b.gain; });
  return items;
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
  const std::vector<Item> items = itemsOf(t, D);
  // The split with the most gain within the budget: dense depths keep all their blocks'.
  double best = -1.0;
  const int coarsest = std::max(1, D - MaxSparseGridDepths);
  for (int dense = coarsest; dense < D; ++dense)
  {
    const size_t fixed = fixedBytes(D, dense);
    if (fixed > budget && dense > coarsest)
      continue;
    std::vector<std::vector<uint8_t>> keep(D + 1);
    for (int d = dense + 1; d <= D; ++d)
      keep[d].assign(size_t(1) << (3 * (d - 1)), 0);
    size_t used = fixed;
    double gain = 0.0;
    for (const Item& it : items)
    {
      if (it.depth <= dense)
      {
        gain += it.gain;
        continue;
      }
      uint8_t& k = keep[it.depth][it.parent];
      const size_t cost = 2 * SparseBlockWords * (it.lo ? (k == 0 ? 2 : 1) : (k == 0 ? 1 : 0));
      if (cost == 0 || used + cost > budget)
        continue;
      used += cost;
      gain += it.gain;
      k = it.lo ? 2 : std::max<uint8_t>(k, 1);
    }
    if (gain > best)
    {
      best = gain;
      plan.dense = dense;
      plan.keep.swap(keep);
      plan.bytes = used;
    }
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
    // Each group's offset must be the running sum of its blocks' words, lo codes only in kept
    // blocks, and no mask may name a parent past the depth's cells.
    const uint64_t parents = uint64_t(1) << (3 * (d - 1));
    uint64_t before = 0;
    for (size_t g = start; g < start + words; g += 6)
    {
      const uint32_t kept = sparseGridWord32(grid.data(), g);
      const uint32_t full = sparseGridWord32(grid.data(), g + 2);
      const uint64_t first = 32 * ((g - start) / 6);
      if (sparseGridWord32(grid.data(), g + 4) != before || (full & ~kept) != 0 ||
        (parents - first < 32 && (kept >> (parents - first)) != 0))
        return false;
      before += SparseBlockWords * static_cast<uint64_t>(popcount64(kept) + popcount64(full));
    }
    start += words + before;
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

std::size_t sparseSkipGridMostBytes(int depth, std::size_t budgetBytes)
{
  const size_t dense = 2 * skipGridOffset(depth + 1);
  if (depth < 2 || budgetBytes >= dense)
    return dense;
  const size_t index = fixedBytes(depth, std::max(1, depth - MaxSparseGridDepths));
  return std::min(dense, std::max(budgetBytes, index));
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
  std::vector<uint16_t> out(
    plan.tight.begin(), plan.tight.begin() + skipGridOffset(plan.dense + 1));
  out.reserve(plan.bytes / 2);
  const size_t header = out.size();
  out.resize(header + 2 * static_cast<size_t>(D - plan.dense), 0);
  auto put32 = [&](uint32_t v)
  {
    out.push_back(static_cast<uint16_t>(v & 0xFFFFu));
    out.push_back(static_cast<uint16_t>(v >> 16));
  };
  for (int d = plan.dense + 1; d <= D; ++d)
  {
    const size_t start = out.size(), h = header + 2 * static_cast<size_t>(d - plan.dense - 1);
    out[h] = static_cast<uint16_t>(start & 0xFFFFu);
    out[h + 1] = static_cast<uint16_t>(start >> 16);
    const std::vector<uint8_t>& keep = plan.keep[d];
    const uint32_t pr = 1u << (d - 1), parents = pr * pr * pr;
    uint32_t before = 0;
    for (uint32_t g = 0; g < (parents + 31) / 32; ++g)
    {
      uint32_t kept = 0, full = 0;
      for (uint32_t i = 0; i < 32 && 32 * g + i < parents; ++i)
      {
        kept |= (keep[32 * g + i] != 0 ? 1u : 0u) << i;
        full |= (keep[32 * g + i] == 2 ? 1u : 0u) << i;
      }
      put32(kept);
      put32(full);
      put32(before);
      before += static_cast<uint32_t>(SparseBlockWords * (popcount64(kept) + popcount64(full)));
    }
    for (uint32_t p = 0; p < parents; ++p)
    {
      if (!keep[p])
        continue;
      const uint32_t x = p % pr, y = (p / pr) % pr, z = p / (pr * pr);
      for (int part = 0; part < (keep[p] == 2 ? 2 : 1); ++part)
        for (uint32_t c = 0; c < 8; c += 2)
        {
          const uint16_t a = plan.tight[cellOf(d, 2 * x, 2 * y + ((c >> 1) & 1), 2 * z + (c >> 2))];
          const uint16_t b =
            plan.tight[cellOf(d, 2 * x + 1, 2 * y + ((c >> 1) & 1), 2 * z + (c >> 2))];
          out.push_back(part == 0 ? static_cast<uint16_t>((a >> 8) | (b & 0xFF00u))
                                  : static_cast<uint16_t>((a & 0xFFu) | ((b & 0xFFu) << 8)));
        }
    }
  }
  tree.skipGrid.swap(out);
  tree.skipGridSparse = D - plan.dense;
  tree.skipGridSection.clear(); // the file's section holds the dense grid, not this one
  return true;
}

} // namespace rbf
