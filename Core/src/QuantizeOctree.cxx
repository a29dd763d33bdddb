// SPDX-License-Identifier: BSD-3-Clause
// rbf::quantizeOctree (rbf/CompactNode.h): apart from the lattice itself because it needs the
// bounds pass, which the file reader (and the fuzz target built from it) does not.
#include "rbf/Bounds.h"
#include "rbf/CompactNode.h"

namespace rbf
{

bool quantizeOctree(Octree& tree, std::string* err)
{
  Octree q = tree;
  expandCompactNodes(q);
  q.compact = CompactNodes(); // the values change
  std::vector<uint64_t> perLevel = q.nodesPerLevel();
  size_t begin = 0;
  for (size_t d = 0; d < perLevel.size(); ++d)
  {
    const size_t end = begin + static_cast<size_t>(perLevel[d]);
    for (size_t i = begin; i < end; ++i)
      for (int a = 0; a < 3; ++a)
        q.nodes[i].sigma[a] = compact::widthValue(
          compact::nearestWidthCode(q.nodes[i].sigma[a], static_cast<int>(d)), static_cast<int>(d));
    if (!compact::quantizeLevelWeights(q.nodes.data() + begin, end - begin))
    {
      if (err)
        *err = "cannot quantise: level " + std::to_string(d) +
          " has weights beyond the compact "
          "lattice's range (32767 * 2^112)";
      return false;
    }
    begin = end;
  }
  computeConservativeBounds(q);
  compact::coarsenBounds(q);
  q.info.results.rmsPercent = -1.0;
  q.info.results.maxPercent = -1.0;
  q.info.encoding = NodeEncoding::Compact;
  q.info.fit.encoding = NodeEncoding::Compact;
  tree = std::move(q);
  return true;
}

} // namespace rbf
