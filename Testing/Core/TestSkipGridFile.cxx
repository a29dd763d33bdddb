// SPDX-License-Identifier: BSD-3-Clause
// The .rbf file's skip-grid section (Docs/FileFormat.md, "Skip grid section"):
//  1. layout, read independently of the reader: after the last level, tag "GRID", its own
//     size, codec 1, depth, window, decoded size, and a CRC-32 of the section; the payload
//     decoded with liblzma here gives the grid's lo plane then hi plane, equal to the grid
//     computeSkipGrid made; for both node encodings;
//  2. round trip: readOctree / readOctreeFromMemory give that grid back, and the bytes
//     re-serialise to themselves (canonical), also after a write and a read of the file;
//  3. a prefix read of fewer levels has no grid (it was made for the deeper octree), from
//     memory and from the file, and otherwise equals the truncated octree;
//  4. corrupt, truncated and oversized sections, bad depth / window / codec / key, a section
//     of another octree and stray bytes are rejected with a message naming the section;
//  5. files without the section read as before, and the key changes with any node.
#include "Check.h"
#include "FileBytes.h"
#include "FitTestUtil.h"

#include "rbf/Bounds.h"
#include "rbf/Crc32.h"
#include "rbf/FileFormat.h"

#include <lzma.h>

#include <cstdio>
#include <string>
#include <unistd.h>
#include <vector>

namespace
{

using rbftest::Bytes;
using rbftest::le32;
using rbftest::le64;
using rbftest::set32;
using rbftest::set64;

/// Re-seal the section (starting at `start`) after an edit: its CRC in its last 4 bytes.
void resealSection(Bytes& b, size_t start)
{
  set32(b, b.size() - 4, rbf::crc32(b.data() + start, b.size() - 4 - start));
}

/// Reading b must fail, with a message that contains `what`.
void rejected(const Bytes& b, const char* what, int maxLevels = 0)
{
  rbf::Octree t;
  std::string err;
  const bool ok = rbf::readOctreeFromMemory(b.data(), b.size(), t, maxLevels, &err);
  RBF_CHECK(!ok);
  if (ok || err.find(what) == std::string::npos)
    std::printf("  expected a rejection with '%s', got %s: '%s'\n", what, ok ? "success" : "error",
      err.c_str());
  RBF_CHECK(err.find(what) != std::string::npos);
}

void layout(const Bytes& b, uint64_t fileBytes, const rbf::Octree& tree)
{
  RBF_CHECK(b.size() > fileBytes + 44);
  if (b.size() <= fileBytes + 44)
    return;
  const unsigned char* s = b.data() + fileBytes;
  const size_t size = b.size() - fileBytes;
  RBF_CHECK(std::string(reinterpret_cast<const char*>(s), 4) == "GRID");
  RBF_CHECK(le32(s + 4) == size);
  RBF_CHECK(le32(s + 8) == 1);
  const uint32_t depth = le32(s + 12);
  RBF_CHECK(static_cast<int>(depth) == tree.skipGridDepth);
  RBF_CHECK(le32(s + 16) == tree.skipGridWindow);
  RBF_CHECK(le32(s + 20) == rbf::skipGridKey(tree));
  const uint64_t cells = ((uint64_t(1) << (3 * (depth + 1))) - 8) / 7;
  RBF_CHECK(le64(s + 24) == 2 * cells);
  RBF_CHECK(le32(s + 36) == 0);
  RBF_CHECK(le32(s + size - 4) == rbf::crc32(s, size - 4));
  std::vector<unsigned char> planes(2 * cells);
  uint64_t memlimit = 1ull << 30;
  size_t in = 40, out = 0;
  RBF_CHECK(lzma_stream_buffer_decode(&memlimit, 0, nullptr, s, &in, size - 4, planes.data(), &out,
              planes.size()) == LZMA_OK);
  RBF_CHECK(out == planes.size() && in == size - 4);
  RBF_CHECK(le32(s + 32) == rbf::crc32(planes.data(), planes.size()));
  RBF_CHECK(tree.skipGrid.size() == cells);
  size_t wrong = 0;
  for (size_t i = 0; i < cells && i < tree.skipGrid.size(); ++i)
    wrong += planes[i] != (tree.skipGrid[i] & 0xFF) || planes[cells + i] != (tree.skipGrid[i] >> 8);
  RBF_CHECK(wrong == 0);
}

void roundTrip(const rbf::Octree& tree, rbf::NodeEncoding enc, const rbf::Octree& bare)
{
  std::string err;
  rbf::Octree t = tree;
  t.info.encoding = enc;
  const Bytes b = rbf::serializeOctree(t, &err);
  RBF_CHECK(!b.empty());
  const uint64_t fileBytes = rbf::fileSizeFor(t);
  layout(b, fileBytes, t);

  rbf::Octree r;
  RBF_CHECK(rbf::readOctreeFromMemory(b.data(), b.size(), r, 0, &err));
  RBF_CHECK(rbf::hasSkipGrid(r) && r.skipGrid == tree.skipGrid);
  RBF_CHECK(r.skipGridDepth == tree.skipGridDepth && r.skipGridWindow == tree.skipGridWindow);
  RBF_CHECK(rbf::serializeOctree(r) == b);

  // Through a file: the same bytes, the same grid.
  char path[] = "/tmp/rbf-skipgrid-XXXXXX";
  const int fd = mkstemp(path);
  RBF_CHECK(fd >= 0);
  close(fd);
  RBF_CHECK(rbf::writeOctree(r, path, &err));
  rbf::Octree f;
  RBF_CHECK(rbf::readOctree(path, f, 0, &err));
  RBF_CHECK(f.skipGrid == tree.skipGrid && rbf::serializeOctree(f) == b);
  // A prefix: no grid (one for the deeper octree does not bound the prefix's F), the nodes
  // of the truncated octree.
  const int levels = tree.levels();
  rbf::Octree trunc = t;
  trunc.truncateLevels(levels - 1);
  for (int fromFile = 0; fromFile < 2; ++fromFile)
  {
    rbf::Octree p;
    RBF_CHECK(fromFile ? rbf::readOctree(path, p, levels - 1, &err)
                       : rbf::readOctreeFromMemory(b.data(), b.size(), p, levels - 1, &err));
    RBF_CHECK(!rbf::hasSkipGrid(p) && p.skipGridSection.empty());
    RBF_CHECK(rbftest::sameNodes(p, trunc));
  }
  unlink(path);

  // Without the section: the same file as before the section existed, read as such.
  rbf::Octree plain = bare;
  plain.info.encoding = enc;
  const Bytes nb = rbf::serializeOctree(plain);
  RBF_CHECK(nb.size() == fileBytes && std::equal(nb.begin(), nb.end(), b.begin()));
  rbf::Octree pr;
  RBF_CHECK(rbf::readOctreeFromMemory(nb.data(), nb.size(), pr, 0, &err));
  RBF_CHECK(!rbf::hasSkipGrid(pr) && rbftest::sameNodes(pr, tree));

  // Corruptions, each reaching its own check.
  const size_t at = static_cast<size_t>(fileBytes);
  {
    Bytes c = b;
    c[at + 60] ^= 0x10;
    rejected(c, "skip grid section: checksum mismatch");
  }
  rejected(Bytes(b.begin(), b.end() - 9), "skip grid section: its size field");
  {
    Bytes c = nb;
    c.insert(c.end(), 20, 0);
    rejected(c, "unexpected bytes after the last node");
    rejected(c, "not a skip grid section", levels - 1);
  }
  {
    Bytes c = b;
    c[at] = 'X';
    rejected(c, "bad tag");
  }
  {
    Bytes c = b;
    set64(c, at + 24, 1ull << 40); // a decoded size no depth has: refused before allocating
    resealSection(c, at);
    rejected(c, "decoded size");
  }
  {
    Bytes c = b;
    set32(c, at + 12, t.info.log2N); // deeper than the octree's finest cells allow
    resealSection(c, at);
    rejected(c, "depth");
  }
  {
    Bytes c = b;
    set32(c, at + 16, le32(c, at + 16) + 1);
    resealSection(c, at);
    rejected(c, "code window");
  }
  {
    Bytes c = b;
    set32(c, at + 8, 2);
    resealSection(c, at);
    rejected(c, "unknown codec");
  }
  {
    Bytes c = b;
    set32(c, at + 36, 1);
    resealSection(c, at);
    rejected(c, "reserved");
  }
  {
    Bytes c = b;
    set32(c, at + 20, le32(c, at + 20) ^ 1u);
    resealSection(c, at);
    rejected(c, "made for other nodes");
  }
  {
    Bytes c = b;
    set32(c, at + 32, le32(c, at + 32) ^ 1u);
    resealSection(c, at);
    rejected(c, "checksum does not match");
  }
  {
    Bytes c = b;
    for (size_t i = at + 50; i < at + 80 && i + 4 < c.size(); ++i)
      c[i] ^= 0x5A;
    resealSection(c, at);
    rejected(c, "skip grid section:");
  }
  {
    // A valid section of another octree: a node's weight changed (on the lattice: one code).
    rbf::Octree other = plain;
    size_t k = 1;
    while (k + 1 < other.nodes.size() && other.nodes[k].w1 == 0.0f)
      ++k;
    other.nodes[k].w1 = -other.nodes[k].w1;
    Bytes c = rbf::serializeOctree(other, &err);
    RBF_CHECK(!c.empty());
    c.insert(c.end(), b.begin() + at, b.end());
    rejected(c, "made for other nodes");
  }
  {
    // A section too large for any grid is refused from its size alone.
    Bytes c = nb;
    c.resize(c.size() + rbf::MaxSkipGridSectionBytes + 1, 0);
    rejected(c, "unexpected bytes after the last node");
  }
}

} // namespace

int main()
{
  rbf::Octree tree;
  std::string err;
  RBF_CHECK(rbftest::fitTwoBlobs(tree, &err));
  if (tree.nodes.empty())
    return RBF_TEST_RESULT();
  rbf::Octree bare = tree;
  RBF_CHECK(rbf::ensureSkipGrid(tree) && rbf::hasSkipGrid(tree));
  RBF_CHECK(tree.skipGridSection.empty());
  // The section is made once and kept while it holds the grid; new nodes get a new key.
  RBF_CHECK(rbf::packSkipGrid(tree, &err) && !tree.skipGridSection.empty());
  const std::vector<unsigned char> packed = tree.skipGridSection;
  RBF_CHECK(rbf::encodeSkipGridSection(tree) == packed);
  {
    rbf::Octree moved = tree;
    moved.nodes.back().w0 += 1.0f;
    RBF_CHECK(rbf::skipGridKey(moved) != rbf::skipGridKey(tree));
    RBF_CHECK(rbf::encodeSkipGridSection(moved) != packed);
  }
  roundTrip(tree, rbf::NodeEncoding::Compact, bare);
  roundTrip(tree, rbf::NodeEncoding::Paper32, bare);
  return RBF_TEST_RESULT();
}
