// SPDX-License-Identifier: BSD-3-Clause
// The compact node buffer of a renderer's octree (Octree::compact, CompactView.h): made from
// the 32-byte nodes of an octree on the compact lattice, and decoded back.
#include "rbf/CompactNode.h"
#include "rbf/Evaluate.h"

#include <cstring>
#include <sstream>

namespace rbf
{

namespace
{
bool fail(std::string* err, const std::string& m)
{
  if (err)
    *err = m;
  return false;
}
} // namespace

PackedNode compactToPacked(const OctreeView& view, uint32_t node, int depth)
{
  const CompactNode c = view.compact[node];
  PackedNode n;
  std::memset(&n, 0, sizeof n);
  n.firstChild = compactFirstChild(view.childRank, node);
  n.vmin = static_cast<uint16_t>(c.vmin * compact::BoundStep);
  n.vmax = static_cast<uint16_t>(c.vmax * compact::BoundStep);
  n.w0 = compactWeight(view.compactTable, c.w0, depth, 0);
  n.w1 = compactWeight(view.compactTable, c.w1, depth, 1);
  for (int a = 0; a < 3; ++a)
  {
    n.mu[a] = c.q[a];
    n.sigma[a] = compactWidth(view.compactTable, c.s[a], depth);
  }
  return n;
}

bool compactOctreeNodes(Octree& tree, bool dropNodes, std::string* err)
{
  const size_t n = tree.nodes.size();
  if (n == 0)
    return fail(err, "compact nodes: the octree has no 32-byte nodes to convert");
  if (n >= 0xFFFFFFF0ull)
    return fail(err, "compact nodes: too many nodes for 32-bit child indices");
  const std::string problem = compact::latticeProblem(tree);
  if (!problem.empty())
    return fail(err,
      "compact nodes: the octree is not on the compact lattice (" + problem +
        "); it renders from its 32-byte nodes");
  CompactNodes c;
  c.perLevel = tree.nodesPerLevel();
  if (c.perLevel.size() > static_cast<size_t>(MaxLevels))
    return fail(err, "compact nodes: more levels than MaxLevels");
  const compact::LevelExponents x = compact::levelExponents(tree);
  c.nodes.resize(n);
  c.rank.assign((n + 63) / 64, ChildRankBlock{ 0, 0, 0 });
  uint32_t subdivided = 0;
  size_t i = 0;
  for (size_t d = 0; d < c.perLevel.size(); ++d)
  {
    const int depth = static_cast<int>(d);
    for (uint64_t k = 0; k < c.perLevel[d] && i < n; ++k, ++i)
    {
      const PackedNode& p = tree.nodes[i];
      CompactNode& q = c.nodes[i];
      q.w0 = static_cast<int16_t>(compact::nearestWeightCode(p.w0, x.w0[d]));
      q.w1 = static_cast<int16_t>(compact::nearestWeightCode(p.w1, x.w1[d]));
      for (int a = 0; a < 3; ++a)
      {
        q.q[a] = p.mu[a];
        compact::widthCode(p.sigma[a], depth, &q.s[a]); // on the lattice: checked above
      }
      q.vmin = compact::lowerBoundCode(p.vmin);
      q.vmax = compact::upperBoundCode(p.vmax);
      if (p.firstChild)
      {
        if (p.firstChild != 1u + 8u * subdivided)
        {
          std::ostringstream m;
          m << "compact nodes: node " << i << " has first child " << p.firstChild
            << " where breadth-first order needs " << 1u + 8u * subdivided;
          return fail(err, m.str());
        }
        c.rank[i >> 6].mask |= 1ull << (i & 63);
        ++subdivided;
      }
    }
  }
  if (i != n || 1u + 8ull * subdivided != n)
    return fail(err, "compact nodes: the node count does not match the tree");
  uint32_t before = 0;
  for (ChildRankBlock& b : c.rank)
  {
    b.before = before;
    before += static_cast<uint32_t>(popcount64(b.mask));
  }
  c.table.resize(static_cast<size_t>(compactTableSize(static_cast<int>(c.perLevel.size()))));
  for (int k = 0; k < 32; ++k)
  {
    const float m = compact::widthMantissa(k);
    c.table[CompactTableMantissa + k] = m;
    c.table[CompactTableReciprocal + k] = 1.0f / m;
  }
  for (size_t d = 0; d < c.perLevel.size(); ++d)
  {
    c.table[CompactTableScales + 2 * d] = compact::weightValue(1, x.w0[d]);
    c.table[CompactTableScales + 2 * d + 1] = compact::weightValue(1, x.w1[d]);
  }
  if (tree.tails.size() == n)
  {
    c.tails.reserve(subdivided);
    for (size_t j = 0; j < n; ++j)
      if (tree.nodes[j].firstChild)
        c.tails.push_back(tree.tails[j]);
    c.tailScale = tree.tailScale;
  }
  else if (tree.compact.nodes.size() == n && tree.compact.tails.size() == subdivided)
  {
    // Made again from the nodes it was decoded into (ensureSkipGrid): its tails still hold
    // (every pass that changes the nodes clears the compact form).
    c.tails = std::move(tree.compact.tails);
    c.tailScale = tree.compact.tailScale;
  }
  tree.compact = std::move(c);
  if (dropNodes)
  {
    std::vector<PackedNode>().swap(tree.nodes);
    std::vector<uint32_t>().swap(tree.tails);
  }
  return true;
}

void expandCompactNodes(Octree& tree)
{
  if (!tree.nodes.empty() || tree.compact.nodes.empty())
    return;
  const OctreeView v = tree.view();
  if (!v.compact)
    return;
  tree.nodes.resize(tree.compact.nodes.size());
  size_t i = 0;
  for (size_t d = 0; d < tree.compact.perLevel.size(); ++d)
    for (uint64_t k = 0; k < tree.compact.perLevel[d]; ++k, ++i)
      tree.nodes[i] = compactToPacked(v, static_cast<uint32_t>(i), static_cast<int>(d));
  tree.tails.clear();
}

} // namespace rbf
