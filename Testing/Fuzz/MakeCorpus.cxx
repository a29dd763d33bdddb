// SPDX-License-Identifier: BSD-3-Clause
// Writes the hand-made part of the fuzz corpus: small valid files (good-*) and one file per
// kind of malformation (bad-*), each edited from a valid file and, where the edit targets a
// check behind the checksums, resealed so that check is the one reached.
// Usage: fuzzMakeCorpus OUTPUT_DIR
#include "FuzzHarness.h"
#include "HandBuilt.h"

#include "rbf/Bounds.h"
#include "rbf/CompactNode.h"
#include "rbf/Crc32.h"
#include "rbf/FileFormat.h"

#include <cmath>
#include <fstream>

namespace
{

using rbftest::Bytes;
std::string outDir;

void save(const std::string& name, const Bytes& b)
{
  std::ofstream f(outDir + "/" + name, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

using rbftest::set32;
using rbftest::set64;
void putF32(Bytes& b, size_t o, float f)
{
  uint32_t v;
  std::memcpy(&v, &f, 4);
  set32(b, o, v);
}
void sealed(const std::string& name, Bytes b)
{
  rbffuzz::reseal(b);
  save(name, b);
}

} // namespace

int main(int argc, char* argv[])
{
  if (argc < 2)
  {
    std::fprintf(stderr, "usage: %s OUTPUT_DIR\n", argv[0]);
    return 2;
  }
  outDir = argv[1];
  rbf::Octree root = rbftest::singleRoot(0.5f, 1.0f, 0.5f, 0.5f, 0.5f, 0.3f, 0.3f, 0.3f, 1);
  rbf::computeConservativeBounds(root);
  rbf::Octree t = rbftest::randomTree(/*levels*/ 3, /*seed*/ 3, /*p*/ 0.3);
  t.info.dims[0] = 7;
  t.info.dims[1] = 8;
  t.info.dims[2] = 5;
  rbf::computeConservativeBounds(t);
  const Bytes g = rbf::serializeOctree(t);
  const Bytes r = rbf::serializeOctree(root);
  save("good-root.rbf", r);
  save("good-3levels.rbf", g);
  {
    rbf::Octree p = t;
    p.truncateLevels(2);
    rbf::computeConservativeBounds(p);
    save("good-2levels.rbf", rbf::serializeOctree(p));
  }
  const std::vector<uint64_t> per = t.nodesPerLevel();
  const size_t node = 512 + 32 * 3; // a level-1 node

  save("bad-empty.rbf", Bytes());
  save("bad-truncated-header.rbf", Bytes(g.begin(), g.begin() + 200));
  save("bad-header-only.rbf", Bytes(g.begin(), g.begin() + 512));
  save("bad-truncated-nodes.rbf", Bytes(g.begin(), g.end() - 5));
  {
    Bytes b = g;
    b.insert(b.end(), 32, 0);
    save("bad-trailing-node.rbf", b);
  }
  {
    Bytes b = g;
    b[0] = 'R';
    save("bad-magic.rbf", b);
  }
  {
    Bytes b = g;
    set32(b, 8, 7);
    sealed("bad-version.rbf", b);
  }
  {
    Bytes b = g;
    set32(b, 12, 0x04030201u);
    sealed("bad-big-endian.rbf", b);
  }
  {
    Bytes b = g;
    set32(b, 16, 64);
    sealed("bad-header-size.rbf", b);
  }
  {
    Bytes b = g;
    b[100] ^= 0x20;
    save("bad-header-crc.rbf", b);
  }
  {
    Bytes b = g;
    b[512 + 32 * 2 + 14] ^= 0x01;
    save("bad-level-crc.rbf", b);
  }
  {
    Bytes b = g;
    set64(b, 24, 0xFFFFFFFFull);
    sealed("bad-huge-node-count.rbf", b);
  }
  {
    // Consistent counts for 1.2e9 nodes: must be refused from the file size, not allocated.
    Bytes b(g.begin(), g.begin() + 512);
    set32(b, 32, 11);
    set32(b, 36, 24);
    uint64_t total = 0, n = 1;
    for (int k = 0; k < 24; ++k)
    {
      set64(b, 192 + 8 * k, k < 11 ? n : 0);
      set32(b, 384 + 4 * k, 0);
      total += k < 11 ? n : 0;
      n *= 8;
    }
    set64(b, 24, total);
    sealed("bad-huge-consistent-counts.rbf", b);
  }
  {
    Bytes b = g;
    set64(b, 192 + 8, 16);
    sealed("bad-level-count-mismatch.rbf", b);
  }
  {
    Bytes b = g;
    set32(b, 32, 0);
    sealed("bad-zero-levels.rbf", b);
  }
  {
    Bytes b = g;
    set32(b, 512, 2);
    sealed("bad-child-offset.rbf", b);
  }
  {
    Bytes b = g;
    set32(b, 512 + 32 * (t.nodes.size() - 1), 1); // deepest node points back at level 1
    sealed("bad-cycle.rbf", b);
  }
  {
    Bytes b = g;
    set32(b, node, 0); // parent loses its children: the rest is orphaned
    sealed("bad-orphans.rbf", b);
  }
  {
    Bytes b = g;
    putF32(b, node + 8, std::nanf(""));
    sealed("bad-nan-w0.rbf", b);
  }
  {
    Bytes b = g;
    putF32(b, node + 12, -INFINITY);
    sealed("bad-inf-w1.rbf", b);
  }
  {
    Bytes b = g;
    putF32(b, node + 20, 0.0f);
    sealed("bad-zero-sigma.rbf", b);
  }
  {
    Bytes b = g;
    putF32(b, node + 24, -0.5f);
    sealed("bad-negative-sigma.rbf", b);
  }
  {
    Bytes b = g;
    putF32(b, node + 28, INFINITY);
    sealed("bad-inf-sigma.rbf", b);
  }
  {
    Bytes b = g;
    b[node + 19] = 1;
    sealed("bad-padding.rbf", b);
  }
  {
    Bytes b = g;
    set32(b, node + 4, 0x0000FFFFu); // vmax 65535 -> 0 and vmin 0 -> ... swapped order
    b[node + 4] = 0;
    b[node + 5] = 0;
    b[node + 6] = 1;
    sealed("bad-bounds-order.rbf", b);
  }
  {
    Bytes b = g;
    set64(b, 80, 0x7FF8000000000000ull);
    sealed("bad-nan-spacing.rbf", b);
  }
  {
    Bytes b = g;
    set32(b, 40, 1000);
    sealed("bad-dims.rbf", b);
  }
  {
    Bytes b = g;
    set32(b, 148, 5);
    sealed("bad-blend.rbf", b);
  }
  {
    Bytes b = g;
    b[500] = 9;
    sealed("bad-reserved.rbf", b);
  }
  {
    Bytes b = r;
    set32(b, 36, 0);
    sealed("bad-log2n-zero.rbf", b);
  }
  // Version 2 (compact nodes): valid files and one per kind of malformation of its own.
  {
    rbf::Octree c = t;
    rbf::quantizeOctree(c);
    const Bytes v = rbf::serializeOctree(c);
    save("good-compact-3levels.rbf", v);
    rbf::Octree cr = root;
    rbf::quantizeOctree(cr);
    save("good-compact-root.rbf", rbf::serializeOctree(cr));
    const size_t mask1 = 576 + 1 + 12, cnode = mask1 + (per[1] + 7) / 8; // level 1's mask, node 0
    save("bad-compact-truncated.rbf", Bytes(v.begin(), v.end() - 3));
    save("bad-compact-header-only.rbf", Bytes(v.begin(), v.begin() + 576));
    {
      Bytes b = v;
      b[cnode + 2] ^= 0x10;
      save("bad-compact-level-crc.rbf", b);
    }
    {
      Bytes b = v;
      b[cnode + 0] = 0x00;
      b[cnode + 1] = 0x80;
      sealed("bad-compact-weight-code.rbf", b);
    }
    {
      Bytes b = v;
      b[cnode + 10] = 9;
      b[cnode + 11] = 3;
      sealed("bad-compact-bounds-order.rbf", b);
    }
    {
      Bytes b = v;
      b[512] = static_cast<unsigned char>(static_cast<int8_t>(-121));
      sealed("bad-compact-scale-range.rbf", b);
    }
    {
      Bytes b = v;
      for (size_t i = 0; i < per[1]; ++i) // w1 codes of 1: the level's exponent is too large
      {
        b[cnode + 12 * i + 2] = 1;
        b[cnode + 12 * i + 3] = 0;
      }
      sealed("bad-compact-scale-canonical.rbf", b);
    }
    {
      Bytes b = v;
      b[576] |= 0x80;
      sealed("bad-compact-mask-tail.rbf", b);
    }
    {
      Bytes b = v;
      b[mask1] = 0xFF; // more subdivided nodes than level 2 holds
      sealed("bad-compact-mask-count.rbf", b);
    }
    {
      Bytes b = v;
      set32(b, 20, 32);
      sealed("bad-compact-node-size.rbf", b);
    }
    {
      Bytes b = v;
      b[568] = 1;
      sealed("bad-compact-reserved.rbf", b);
    }
  }
  // The skip-grid section after the last level (either version): valid files, and one
  // per check of the section; edits behind its CRC re-seal it.
  {
    rbf::Octree gt = t;
    rbf::ensureSkipGrid(gt);
    const Bytes v1 = rbf::serializeOctree(gt);
    save("good-grid-3levels.rbf", v1);
    rbf::Octree gc = t;
    rbf::quantizeOctree(gc);
    rbf::ensureSkipGrid(gc);
    save("good-grid-compact.rbf", rbf::serializeOctree(gc));
    const size_t at = g.size(); // the section starts where the file without it ends
    auto resealGrid = [at](Bytes& b) {
      set32(b, b.size() - 4, rbf::crc32(b.data() + at, b.size() - 4 - at));
    };
    auto gridCase = [&](const char* name, size_t offset, uint32_t value) {
      Bytes b = v1;
      set32(b, at + offset, value);
      resealGrid(b);
      save(name, b);
    };
    {
      Bytes b = v1;
      b[at + 46] ^= 0x04;
      save("bad-grid-crc.rbf", b);
    }
    save("bad-grid-truncated.rbf", Bytes(v1.begin(), v1.end() - 5));
    {
      Bytes b = g;
      b.insert(b.end(), 20, 0x47);
      save("bad-grid-short.rbf", b);
    }
    {
      Bytes b = v1;
      set64(b, at + 24, 1ull << 40);
      resealGrid(b);
      save("bad-grid-huge-decoded.rbf", b);
    }
    gridCase("bad-grid-tag.rbf", 0, 0x47524944u);
    gridCase("bad-grid-size-field.rbf", 4, static_cast<uint32_t>(v1.size() - at + 8));
    gridCase("bad-grid-codec.rbf", 8, 7);
    gridCase("bad-grid-depth.rbf", 12, gt.info.log2N);
    gridCase("bad-grid-window.rbf", 16, 0x00010000u);
    gridCase("bad-grid-key.rbf", 20, rbf::skipGridKey(gt) ^ 0x100u);
    gridCase("bad-grid-grid-crc.rbf", 32, 0x12345678u);
    gridCase("bad-grid-reserved.rbf", 36, 1);
    {
      Bytes b = v1;
      for (size_t i = at + 44; i + 4 < b.size(); i += 3)
        b[i] ^= 0xA5;
      resealGrid(b);
      save("bad-grid-payload.rbf", b);
    }
  }
  std::printf("wrote the hand-made corpus to %s (%zu levels in the 3-level file: %llu %llu %llu nodes)\n",
    outDir.c_str(), per.size(), (unsigned long long)per[0], (unsigned long long)(per.size() > 1 ? per[1] : 0),
    (unsigned long long)(per.size() > 2 ? per[2] : 0));
  return 0;
}
