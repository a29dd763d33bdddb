// SPDX-License-Identifier: BSD-3-Clause
// One fuzz input through the .rbf reader, shared by the libFuzzer target and the corpus
// regression test. The reader must return cleanly: an error with a message, or an octree
// that validates, re-serialises to exactly the input bytes (the format is canonical), and
// evaluates everywhere without touching memory outside the node buffer (ASan watches).
// Random bytes almost never carry valid CRCs, so each input is also tried "resealed"
// (checksums recomputed from the header's own counts) to reach the structural checks.
#pragma once

#include "../Core/FileBytes.h"

#include "rbf/Crc32.h"
#include "rbf/Evaluate.h"
#include "rbf/FileFormat.h"

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace rbffuzz
{

using rbftest::reseal;

[[noreturn]] inline void failure(const char* what)
{
  std::fprintf(stderr, "fuzz harness: %s\n", what);
  std::abort();
}

inline void checkOne(const unsigned char* data, size_t size, int maxLevels)
{
  rbf::Octree tree;
  std::string err;
  const bool ok = rbf::readOctreeFromMemory(data, size, tree, maxLevels, &err);
  if (!ok)
  {
    if (err.empty())
      failure("rejected without a message");
    return;
  }
  if (!tree.validate().empty())
    failure("accepted an octree that does not validate");
  if (maxLevels <= 0)
  {
    std::vector<unsigned char> again = rbf::serializeOctree(tree);
    if (again.size() != size || std::memcmp(again.data(), data, size) != 0)
      failure("accepted bytes that do not re-serialise to themselves");
  }
  const rbf::OctreeView view = tree.view();
  static const float pts[6][3] = { { 0.5f, 0.5f, 0.5f }, { 0.0f, 0.0f, 0.0f }, { 1.0f, 1.0f, 1.0f },
    { 0.26f, 0.74f, 0.01f }, { 0.999f, 0.4f, 0.6f }, { -3.0f, 7.0f, 0.5f } };
  for (const auto& p : pts)
    for (int blend : { 1, 4, 8 })
    {
      rbf::Vec3 g;
      (void)rbf::evaluate(view, rbf::make_vec3(p[0], p[1], p[2]), 99, blend, &g);
      rbf::CellHit h = rbf::locate(view, rbf::make_vec3(p[0], p[1], p[2]), 99);
      float lo, hi;
      if (h.node < view.nodeCount)
        rbf::nodeBounds(view, h.node, &lo, &hi);
    }
}

inline void fuzzOne(const unsigned char* data, size_t size)
{
  for (int maxLevels : { 0, 1, 2, 5 })
    checkOne(data, size, maxLevels);
  std::vector<unsigned char> sealed(data, data + size);
  reseal(sealed);
  for (int maxLevels : { 0, 1, 3 })
    checkOne(sealed.data(), sealed.size(), maxLevels);
}

} // namespace rbffuzz
