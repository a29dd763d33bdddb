// SPDX-License-Identifier: BSD-3-Clause
// The distributed fit's own steps (Docs/Fitting.md "Distributed fit"): the check of a piece's
// geometry, the per-level compact exponents and the end-of-depth reduction shared by the
// pieces, and the pruning of a piece's octree to its input.
#include "FitInternal.h"

#include "rbf/CompactNode.h"

namespace rbf
{
namespace fit
{

/// Puts the depth's weights on the compact lattice: each level's exponents are those of
/// its largest weights (a distributed piece reduces them over the nodes the pieces count,
/// so that every piece uses the whole fit's). False when they are beyond the lattice.
bool quantizeLevel(const Setup& S, int d, Octree& tree, const PassState& ps, bool failed)
{
  PackedNode* nodes = tree.nodes.data() + ps.levelBegin;
  const size_t count = ps.cells.size();
  if (!S.dist || d < S.firstLocal)
    return failed || compact::quantizeLevelWeights(nodes, count);
  double m[2] = { 0, 0 };
  for (size_t i = 0; i < count && !failed; ++i)
    if (anchoredHere(S, ps.cells[i], d))
    {
      m[0] = std::max(m[0], std::fabs(static_cast<double>(nodes[i].w0)));
      m[1] = std::max(m[1], std::fabs(static_cast<double>(nodes[i].w1)));
    }
  if (!reduce(S, m, 2, FitControl::ReduceOp::Max))
    return false;
  return failed || compact::quantizeLevelWeights(nodes, count, m[0], m[1]);
}

/**
 * The end of a distributed piece's depth d: one reduction of whether any piece failed,
 * whether any decision depended on lambda's place in the bracket, the new depth's nodes
 * and whether a node could still have been subdivided; false (with *err) when any failed.
 */
bool syncDepth(const Setup& S, int d, const PassState& ps, bool failed, bool unstable,
  bool& stable, PassResult& out, std::string* err)
{
  const bool shared = d + 1 < S.firstLocal; // every piece has all the new nodes
  double v[4] = { failed ? 1.0 : 0.0, unstable ? 1.0 : 0.0, 0.0, out.saturated ? 0.0 : 1.0 };
  for (size_t i = 0; i < ps.cells.size() && !shared; ++i)
    v[2] += anchoredHere(S, ps.cells[i], d + 1) ? 1.0 : 0.0;
  if (!reduce(S, v, 4, FitControl::ReduceOp::Sum) || v[0] > 0)
  {
    if (err && err->empty())
      *err = failed ? "aborted" : "another piece of the distributed fit failed";
    return false;
  }
  stable = stable && v[1] == 0;
  out.nodes += shared ? ps.cells.size() : static_cast<uint64_t>(v[2]);
  out.saturated = v[3] == 0;
  return true;
}

/// Why a piece of a distributed fit (FitInput::wholeDims) is inconsistent; empty when not.
std::string checkPiece(const FitInput& in)
{
  bool ownedEmpty = false;
  for (int a = 0; a < 3; ++a)
  {
    if (in.wholeDims[a] < 1)
      return "a piece's whole dimensions must be >= 1";
    ownedEmpty = ownedEmpty || in.ownedLo[a] >= in.ownedHi[a];
  }
  if (ownedEmpty)
    return std::string(); // takes part in the reductions only
  if (!in.data)
    return "no input samples";
  for (int a = 0; a < 3; ++a)
  {
    if (in.dims[a] < 1 || in.offset[a] < 0 || in.offset[a] + in.dims[a] > in.wholeDims[a])
      return "the piece's samples lie outside the whole volume";
    if (in.ownedLo[a] < 0 || in.ownedHi[a] > in.wholeDims[a])
      return "the piece's owned box lies outside the whole volume";
    // The ghost samples the piece's fine depths read beyond each inner face.
    const int lo = in.ownedLo[a] > 0 ? in.ownedLo[a] - DistributedGhostWidth : 0;
    const int hi = in.ownedHi[a] < in.wholeDims[a]
      ? in.ownedHi[a] + DistributedGhostWidth
      : in.wholeDims[a];
    if (in.offset[a] > std::max(lo, 0) || in.offset[a] + in.dims[a] < std::min(hi, in.wholeDims[a]))
      return "the piece's samples must cover its owned box plus " +
        std::to_string(DistributedGhostWidth) + " ghost samples beyond every inner face";
  }
  return std::string();
}

/**
 * A distributed piece's octree without the fine depths' nodes beyond its input: children
 * of depth firstLocal whose parent's cell does not meet the input are dropped (the
 * parent becomes a leaf). Neither the nodes that reach the owned box nor their function
 * there change; BFS order is kept.
 */
void pruneToData(const Setup& S, Octree& tree)
{
  if (tree.nodes.empty())
    return;
  struct Item
  {
    uint32_t old;
    Cell c;
    int d;
  };
  std::vector<Item> queue;
  std::vector<PackedNode> kept;
  queue.push_back(Item{ 0, Cell{ 0, 0, 0 }, 0 });
  kept.push_back(tree.nodes[0]);
  for (size_t q = 0; q < queue.size(); ++q)
  {
    const Item it = queue[q];
    const uint32_t fc = tree.nodes[it.old].firstChild;
    const int cs = S.N >> it.d;
    const int p[3] = { static_cast<int>(it.c.x) * cs, static_cast<int>(it.c.y) * cs,
      static_cast<int>(it.c.z) * cs };
    const bool keep =
      fc != 0 && (it.d + 1 < S.firstLocal || boxesMeet(p, cs, S.dataLo, S.dataHi));
    kept[q].firstChild = keep ? static_cast<uint32_t>(kept.size()) : 0u;
    for (int k = 0; keep && k < 8; ++k)
    {
      queue.push_back(Item{ fc + k,
        Cell{ 2 * it.c.x + (k & 1), 2 * it.c.y + ((k >> 1) & 1), 2 * it.c.z + (k >> 2) },
        it.d + 1 });
      kept.push_back(tree.nodes[fc + k]);
    }
  }
  tree.nodes.swap(kept);
}

} // namespace fit
} // namespace rbf
