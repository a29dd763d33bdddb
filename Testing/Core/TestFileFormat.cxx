// SPDX-License-Identifier: BSD-3-Clause
// The .rbf format: CRC-32 against its published check value, the header's bytes against the
// byte table of Docs/FileFormat.md (decoded here by hand, not by the reader), bit-exact round
// trips, prefix reads equal to Octree::truncateLevels, detection of corruption per level,
// rejection of malformed files (each one built by editing a valid file and re-sealing its
// checksums, so the check under test is the one that fires), and the atomic writer.
#include "Check.h"
#include "FileBytes.h"
#include "HandBuilt.h"

#include "rbf/Bounds.h"
#include "rbf/Crc32.h"
#include "rbf/FileFormat.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <dirent.h>
#include <fstream>
#include <string>
#include <sys/stat.h>
#include <unistd.h>

namespace
{

using rbftest::Bytes;
using rbftest::le32;
using rbftest::le64;
using rbftest::reseal;
using rbftest::set32;
using rbftest::set64;

double f64(const Bytes& b, size_t o)
{
  uint64_t v = le64(b, o);
  double d;
  std::memcpy(&d, &v, 8);
  return d;
}
void setF32(Bytes& b, size_t o, float f)
{
  uint32_t v;
  std::memcpy(&v, &f, 4);
  set32(b, o, v);
}

bool readBytes(const std::string& path, Bytes& out)
{
  std::ifstream f(path, std::ios::binary);
  if (!f)
    return false;
  out.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  return true;
}

bool sameOctree(const rbf::Octree& a, const rbf::Octree& b)
{
  if (a.nodes.size() != b.nodes.size() ||
    std::memcmp(a.nodes.data(), b.nodes.data(), a.nodes.size() * sizeof(rbf::PackedNode)) != 0)
    return false;
  const rbf::OctreeInfo &x = a.info, &y = b.info;
  bool ok = x.log2N == y.log2N && x.valueMin == y.valueMin && x.valueMax == y.valueMax &&
    x.boundLo == y.boundLo && x.boundHi == y.boundHi && x.fit.widthMethod == y.fit.widthMethod &&
    x.fit.thresholdMode == y.fit.thresholdMode && x.fit.constantMode == y.fit.constantMode &&
    x.fit.blend == y.fit.blend && x.fit.threshold == y.fit.threshold &&
    x.fit.maxLevels == y.fit.maxLevels && x.results.rmsPercent == y.results.rmsPercent &&
    x.results.maxPercent == y.results.maxPercent && x.results.seconds == y.results.seconds;
  for (int i = 0; i < 3; ++i)
    ok = ok && x.dims[i] == y.dims[i] && x.origin[i] == y.origin[i] && x.spacing[i] == y.spacing[i];
  return ok;
}

int countTempFiles(const std::string& dir, const std::string& base)
{
  int n = 0;
  DIR* d = opendir(dir.c_str());
  if (!d)
    return -1;
  const std::string prefix = "." + base + ".";
  while (dirent* e = readdir(d))
    if (std::strncmp(e->d_name, prefix.c_str(), prefix.size()) == 0)
      ++n;
  closedir(d);
  return n;
}

rbf::Octree makeTree()
{
  rbf::Octree t = rbftest::randomTree(/*levels*/ 6, /*seed*/ 5, /*p*/ 0.4);
  t.info.dims[0] = 50;
  t.info.dims[1] = 64;
  t.info.dims[2] = 33;
  t.info.origin[0] = 1.5;
  t.info.origin[1] = -20.0;
  t.info.origin[2] = 0.125;
  t.info.spacing[0] = 0.3;
  t.info.spacing[1] = -1.0; // flipped axis: allowed, must survive
  t.info.spacing[2] = 2.5;
  t.info.valueMin = -1.5;
  t.info.valueMax = 3.25;
  t.info.fit.widthMethod = rbf::WidthMethod::Isotropic;
  t.info.fit.thresholdMode = rbf::ThresholdMode::MaxAbsolute;
  t.info.fit.constantMode = rbf::ConstantMode::Minimum;
  t.info.fit.blend = 1;
  t.info.fit.threshold = 0.03;
  t.info.fit.maxLevels = 6;
  t.info.results.rmsPercent = 1.125;
  t.info.results.maxPercent = 12.5;
  t.info.results.seconds = 3.75;
  rbf::computeConservativeBounds(t);
  return t;
}

} // namespace

int main()
{
  // 1. CRC-32: the catalogue check value of "123456789" and incremental use.
  {
    const char* s = "123456789";
    RBF_CHECK(rbf::crc32(s, 9) == 0xCBF43926u);
    RBF_CHECK(rbf::crc32(s + 4, 5, rbf::crc32(s, 4)) == 0xCBF43926u);
    RBF_CHECK(rbf::crc32(nullptr, 0) == 0u);
  }

  const char* tmpEnv = std::getenv("TMPDIR");
  std::string dirTmpl = std::string(tmpEnv && *tmpEnv ? tmpEnv : "/tmp") + "/rbf-fileformat-XXXXXX";
  std::vector<char> dirBuf(dirTmpl.begin(), dirTmpl.end());
  dirBuf.push_back('\0');
  if (!mkdtemp(dirBuf.data()))
  {
    std::fprintf(stderr, "cannot create a temporary folder\n");
    return 1;
  }
  const std::string dir(dirBuf.data());
  const std::string path = dir + "/tree.rbf";

  const rbf::Octree tree = makeTree();
  RBF_CHECK(tree.validate().empty());
  const std::vector<uint64_t> perLevel = tree.nodesPerLevel();
  const int levels = tree.levels();
  std::printf("octree: %zu nodes, %d levels\n", tree.nodes.size(), levels);

  // 2. Write, then check the bytes against the documented layout by hand.
  std::string err;
  RBF_CHECK(rbf::writeOctree(tree, path, &err));
  Bytes file;
  RBF_CHECK(readBytes(path, file));
  RBF_CHECK(file.size() == 512 + 32 * tree.nodes.size());
  RBF_CHECK(file.size() == rbf::fileSizeFor(tree));
  RBF_CHECK(countTempFiles(dir, "tree.rbf") == 0);
  if (file.size() == 512 + 32 * tree.nodes.size())
  {
    const unsigned char magic[8] = { 0x89, 'R', 'B', 'F', '\r', '\n', 0x1a, '\n' };
    RBF_CHECK(std::memcmp(file.data(), magic, 8) == 0);
    RBF_CHECK(le32(file, 8) == 1);
    RBF_CHECK(file[12] == 4 && file[13] == 3 && file[14] == 2 && file[15] == 1);
    RBF_CHECK(le32(file, 16) == 512 && le32(file, 20) == 32);
    RBF_CHECK(le64(file, 24) == tree.nodes.size());
    RBF_CHECK(le32(file, 32) == static_cast<uint32_t>(levels));
    RBF_CHECK(le32(file, 36) == tree.info.log2N);
    for (int a = 0; a < 3; ++a)
    {
      RBF_CHECK(static_cast<int32_t>(le32(file, 40 + 4 * a)) == tree.info.dims[a]);
      RBF_CHECK(f64(file, 56 + 8 * a) == tree.info.origin[a]);
      RBF_CHECK(f64(file, 80 + 8 * a) == tree.info.spacing[a]);
    }
    RBF_CHECK(f64(file, 104) == tree.info.valueMin && f64(file, 112) == tree.info.valueMax);
    RBF_CHECK(f64(file, 120) == tree.info.boundLo && f64(file, 128) == tree.info.boundHi);
    RBF_CHECK(le32(file, 136) == 2 && le32(file, 140) == 2 && le32(file, 144) == 1);
    RBF_CHECK(le32(file, 148) == 1 && f64(file, 152) == 0.03 && le32(file, 160) == 6);
    RBF_CHECK(f64(file, 168) == 1.125 && f64(file, 176) == 12.5 && f64(file, 184) == 3.75);
    uint64_t begin = 0;
    for (int d = 0; d < 24; ++d)
    {
      uint64_t n = d < levels ? perLevel[d] : 0;
      RBF_CHECK(le64(file, 192 + 8 * d) == n);
      uint32_t crc = d < levels ? rbf::crc32(file.data() + 512 + 32 * begin, 32 * n) : 0;
      RBF_CHECK(le32(file, 384 + 4 * d) == crc);
      begin += n;
    }
    RBF_CHECK(le32(file, 508) == rbf::crc32(file.data(), 508));
    // Nodes: on this little-endian host the file bytes are the struct bytes (pad zero).
    RBF_CHECK(std::memcmp(file.data() + 512, tree.nodes.data(), 32 * tree.nodes.size()) == 0);
    Bytes ser = rbf::serializeOctree(tree);
    RBF_CHECK(ser == file);
  }

  // 3. Bit-exact round trip, from the file and from memory.
  {
    rbf::Octree back;
    RBF_CHECK(rbf::readOctree(path, back, 0, &err));
    RBF_CHECK(sameOctree(tree, back));
    rbf::Octree mem;
    RBF_CHECK(rbf::readOctreeFromMemory(file.data(), file.size(), mem, 0, &err));
    RBF_CHECK(sameOctree(tree, mem));
  }

  // 4. Progressive reads: the first k levels equal truncateLevels(k), from the whole file and
  //    from a buffer holding only the header and those levels; one byte less is truncated.
  {
    uint64_t prefix = 512;
    for (int k = 1; k <= levels + 1; ++k)
    {
      if (k <= levels)
        prefix += 32 * perLevel[k - 1];
      rbf::Octree expect = tree;
      expect.truncateLevels(k);
      rbf::Octree a, b;
      bool okA = rbf::readOctree(path, a, k, &err);
      bool okB = rbf::readOctreeFromMemory(file.data(), static_cast<size_t>(prefix), b, k, &err);
      RBF_CHECK(okA && sameOctree(expect, a));
      RBF_CHECK(okB && sameOctree(expect, b));
      RBF_CHECK(a.levels() == std::min(k, levels));
      std::string e;
      rbf::Octree c;
      RBF_CHECK(!rbf::readOctreeFromMemory(file.data(), static_cast<size_t>(prefix - 1), c, k, &e));
      RBF_CHECK(e.find("truncated") != std::string::npos);
      // A file on disk holding only the first k levels (a partial download) reads as well.
      if (k < levels)
      {
        const std::string part = dir + "/partial.rbf";
        std::ofstream(part, std::ios::binary)
          .write(reinterpret_cast<const char*>(file.data()), static_cast<std::streamsize>(prefix));
        rbf::Octree d;
        RBF_CHECK(rbf::readOctree(part, d, k, &e) && sameOctree(expect, d));
        RBF_CHECK(!rbf::readOctree(part, d, k + 1, &e) && e.find("truncated") != std::string::npos);
        RBF_CHECK(!rbf::readOctree(part, d, 0, &e) && e.find("truncated") != std::string::npos);
        unlink(part.c_str());
      }
    }
  }

  // 5. Corruption: a flipped bit in level 3 fails a full read and any read of 4+ levels,
  //    but the first 3 levels still read (and verify); a header bit fails everything.
  {
    uint64_t begin3 = perLevel[0] + perLevel[1] + perLevel[2];
    Bytes bad = file;
    bad[512 + 32 * begin3 + 9] ^= 0x10;
    rbf::Octree o;
    std::string e;
    RBF_CHECK(!rbf::readOctreeFromMemory(bad.data(), bad.size(), o, 0, &e));
    RBF_CHECK(e.find("level 3 checksum") != std::string::npos);
    RBF_CHECK(!rbf::readOctreeFromMemory(bad.data(), bad.size(), o, 4, &e));
    RBF_CHECK(rbf::readOctreeFromMemory(bad.data(), bad.size(), o, 3, &e));
    Bytes badH = file;
    badH[60] ^= 1;
    RBF_CHECK(!rbf::readOctreeFromMemory(badH.data(), badH.size(), o, 1, &e));
    RBF_CHECK(e.find("header checksum") != std::string::npos);
  }

  // 6. Malformed files: every one rejected with a message naming the problem.
  std::printf("malformed inputs:\n");
  auto expectReject = [&](const Bytes& b, const char* what, const char* keyword, int maxLevels = 0) {
    rbf::Octree o;
    std::string e;
    bool ok = rbf::readOctreeFromMemory(b.data(), b.size(), o, maxLevels, &e);
    std::printf("  %-30s -> %s\n", what, ok ? "ACCEPTED" : e.c_str());
    RBF_CHECK(!ok);
    if (!ok && e.find(keyword) == std::string::npos)
    {
      std::fprintf(stderr, "    message lacks '%s'\n", keyword);
      RBF_CHECK(false);
    }
    // The file reader (which reads nodes straight into the tree) must say the same.
    const std::string badPath = dir + "/malformed.rbf";
    std::ofstream(badPath, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
    std::string fe;
    bool fok = rbf::readOctree(badPath, o, maxLevels, &fe);
    RBF_CHECK(!fok);
    if (!fok && fe != badPath + ": " + e)
    {
      std::fprintf(stderr, "    file reader says '%s'\n", fe.c_str());
      RBF_CHECK(false);
    }
    unlink(badPath.c_str());
  };
  const size_t node5 = 512 + 32 * 5;
  {
    expectReject(Bytes(), "empty", "truncated");
    expectReject(Bytes(file.begin(), file.begin() + 100), "100 bytes", "truncated");
    expectReject(Bytes(file.begin(), file.end() - 1), "last byte missing", "truncated");
    Bytes b = file;
    b.push_back(0);
    expectReject(b, "one trailing byte", "unexpected bytes");
  }
  {
    Bytes b = file;
    b[1] = 'X';
    expectReject(b, "bad magic", "magic");
  }
  {
    Bytes b = file;
    set32(b, 8, 2);
    reseal(b);
    expectReject(b, "version 2", "version");
  }
  {
    Bytes b = file;
    set32(b, 12, 0x04030201u);
    reseal(b);
    expectReject(b, "big-endian tag", "big-endian");
  }
  {
    Bytes b = file;
    set32(b, 12, 0x12345678u);
    reseal(b);
    expectReject(b, "garbage endianness tag", "endianness");
  }
  {
    Bytes b = file;
    set32(b, 16, 1024);
    reseal(b);
    expectReject(b, "header size 1024", "header size");
  }
  {
    Bytes b = file;
    set32(b, 20, 48);
    reseal(b);
    expectReject(b, "node size 48", "node size");
  }
  {
    // Huge counts that would need terabytes: rejected from the header alone.
    Bytes b = file;
    set64(b, 24, 0xFFFFFFF0ull);
    reseal(b);
    expectReject(b, "node count 2^32-16", "node count");
    Bytes c = file;
    set64(c, 24, 4000000000ull);
    set64(c, 192 + 8 * 1, 8);
    set64(c, 192 + 8 * (levels - 1), 4000000000ull - (tree.nodes.size() - perLevel[levels - 1]));
    reseal(c);
    expectReject(c, "level of 4e9 nodes", "level");
    // A consistent header for 1.2e9 nodes (11 full levels of a 2^24 cube) and no body.
    Bytes d = Bytes(file.begin(), file.begin() + 512);
    uint64_t total = 0, n = 1;
    set32(d, 32, 11);
    set32(d, 36, 24);
    for (int k = 0; k < 24; ++k)
    {
      set64(d, 192 + 8 * k, k < 11 ? n : 0);
      set32(d, 384 + 4 * k, 0);
      total += k < 11 ? n : 0;
      n *= 8;
    }
    set64(d, 24, total);
    reseal(d);
    expectReject(d, "1.2e9 nodes, header only", "truncated");
    expectReject(d, "same, first 9 levels", "truncated", 9);
  }
  {
    Bytes b = file;
    set32(b, 32, 0);
    reseal(b);
    expectReject(b, "zero levels", "level count");
    Bytes c = file;
    set32(c, 32, 25);
    reseal(c);
    expectReject(c, "25 levels", "level count");
    Bytes d = file;
    set32(d, 36, 0);
    reseal(d);
    expectReject(d, "log2N 0", "log2N");
    Bytes e = file;
    set32(e, 36, 5); // 6 levels in a cube of 2^5
    reseal(e);
    expectReject(e, "more levels than log2N", "level count");
  }
  {
    Bytes b = file;
    set64(b, 192 + 8, 16); // level 1 claims 16 nodes, node total unchanged
    reseal(b);
    expectReject(b, "level 1 with 16 nodes", "level");
    Bytes c = file;
    set64(c, 192 + 8 * 2, perLevel[2] + 1); // not a multiple of 8
    set64(c, 24, tree.nodes.size() + 1);
    reseal(c);
    expectReject(c, "level count not 8k", "multiple of 8");
    Bytes d = file;
    set64(d, 192 + 8 * 23, 8); // entry beyond the level count
    reseal(d);
    expectReject(d, "entry beyond the levels", "beyond");
  }
  {
    Bytes b = file;
    set32(b, node5, 3); // child offset into the parent's level
    reseal(b);
    expectReject(b, "child offset backwards", "child");
    Bytes c = file;
    set32(c, 512, 0); // root a leaf: the rest is unreachable
    reseal(c);
    expectReject(c, "root without children", "");
    Bytes d = file;
    set32(d, 512 + 32 * 1, 0xFFFFFFF8u); // far beyond the node count
    reseal(d);
    expectReject(d, "child offset beyond the end", "");
    // A cycle: a deep node pointing back at the first level.
    uint64_t lastBegin = tree.nodes.size() - perLevel[levels - 1];
    Bytes e = file;
    set32(e, 512 + 32 * lastBegin, 1);
    reseal(e);
    expectReject(e, "cycle to level 1", "");
    // The same cycle seen by a prefix read that stops above it: the prefix is fine.
    rbf::Octree o;
    std::string msg;
    RBF_CHECK(rbf::readOctreeFromMemory(e.data(), e.size(), o, levels - 1, &msg));
  }
  {
    Bytes b = file;
    setF32(b, node5 + 8, std::nanf(""));
    reseal(b);
    expectReject(b, "NaN w0", "not finite");
    Bytes c = file;
    setF32(c, node5 + 12, INFINITY);
    reseal(c);
    expectReject(c, "Inf w1", "not finite");
    Bytes d = file;
    setF32(d, node5 + 24, 0.0f);
    reseal(d);
    expectReject(d, "zero width", "width");
    Bytes e = file;
    setF32(e, node5 + 28, -0.01f);
    reseal(e);
    expectReject(e, "negative width", "width");
    Bytes f = file;
    setF32(f, node5 + 20, std::nanf(""));
    reseal(f);
    expectReject(f, "NaN width", "width");
    Bytes fs = file; // subnormal: its reciprocal, the evaluator's, would be infinite
    setF32(fs, node5 + 24, 1e-39f);
    reseal(fs);
    expectReject(fs, "subnormal width", "width");
    Bytes g = file;
    g[node5 + 19] = 7;
    reseal(g);
    expectReject(g, "non-zero padding", "padding");
    Bytes h = file;
    h[node5 + 4] = 0;
    h[node5 + 5] = 0; // vmax 0 < vmin
    h[node5 + 6] = 0xFF;
    h[node5 + 7] = 0xFF;
    reseal(h);
    expectReject(h, "bound min above max", "bound");
  }
  {
    Bytes b = file;
    uint64_t nan = 0x7FF8000000000000ull;
    set64(b, 56, nan);
    reseal(b);
    expectReject(b, "NaN origin", "origin");
    Bytes c = file;
    set64(c, 80 + 8, 0);
    reseal(c);
    expectReject(c, "zero spacing", "spacing");
    Bytes d = file;
    set32(d, 40, 65);
    reseal(d);
    expectReject(d, "dims 65 > 2^6", "dimension");
    Bytes e = file;
    set32(e, 44, 0);
    reseal(e);
    expectReject(e, "dims 0", "dimension");
    Bytes f = file;
    set64(f, 120, 0x7FF0000000000000ull);
    reseal(f);
    expectReject(f, "Inf bound range", "range");
    Bytes g = file;
    set32(g, 136, 9);
    reseal(g);
    expectReject(g, "width method 9", "width method");
    Bytes h = file;
    set32(h, 148, 3);
    reseal(h);
    expectReject(h, "blend 3", "blend");
    Bytes i = file;
    i[490] = 1;
    reseal(i);
    expectReject(i, "reserved byte set", "reserved");
  }

  // 7. Atomic writer: a failing write leaves the previous file untouched and no temporary
  //    file behind; impossible targets fail with a message.
  {
    rbf::Octree bad = tree;
    bad.nodes[2].sigma[0] = -1.0f;
    std::string e;
    RBF_CHECK(!rbf::writeOctree(bad, path, &e));
    std::printf("write invalid octree -> %s\n", e.c_str());
    Bytes again;
    RBF_CHECK(readBytes(path, again) && again == file);
    RBF_CHECK(countTempFiles(dir, "tree.rbf") == 0);
    RBF_CHECK(!rbf::writeOctree(tree, dir + "/no/such/folder/x.rbf", &e));
    std::printf("write into a missing folder -> %s\n", e.c_str());
    const std::string sub = dir + "/sub";
    RBF_CHECK(mkdir(sub.c_str(), 0755) == 0);
    RBF_CHECK(!rbf::writeOctree(tree, sub, &e));
    std::printf("write onto a folder -> %s\n", e.c_str());
    RBF_CHECK(countTempFiles(dir, "sub") == 0);
    rmdir(sub.c_str());
    // Fit fields the reader would refuse are refused by the writer too.
    rbf::Octree badFit = tree;
    badFit.info.fit.blend = 0;
    RBF_CHECK(!rbf::writeOctree(badFit, path, &e) && e.find("blend") != std::string::npos);
    badFit = tree;
    badFit.info.results.rmsPercent = std::nan("");
    RBF_CHECK(!rbf::writeOctree(badFit, path, &e) && e.find("finite") != std::string::npos);
    RBF_CHECK(rbf::serializeOctree(badFit, &e).empty());
    RBF_CHECK(readBytes(path, again) && again == file);
    // Non-zero padding in memory is written as zero (the canonical file), and reads back.
    rbf::Octree padded = tree;
    for (size_t i = 0; i < padded.nodes.size(); i += 3)
      padded.nodes[i].pad = 0xAB;
    const std::string pp = dir + "/padded.rbf";
    RBF_CHECK(rbf::writeOctree(padded, pp, &e));
    RBF_CHECK(readBytes(pp, again) && again == file);
    unlink(pp.c_str());
    // Overwrite with a smaller octree: the file is replaced as a whole.
    rbf::Octree small = tree;
    small.truncateLevels(2);
    rbf::computeConservativeBounds(small);
    RBF_CHECK(rbf::writeOctree(small, path, &e));
    rbf::Octree back;
    RBF_CHECK(rbf::readOctree(path, back, 0, &e) && sameOctree(small, back));
    RBF_CHECK(!rbf::readOctree(dir + "/missing.rbf", back, 0, &e));
    std::printf("read a missing file -> %s\n", e.c_str());
    RBF_CHECK(!rbf::readOctree(dir, back, 0, &e));
    std::printf("read a folder -> %s\n", e.c_str());
  }
  unlink(path.c_str());
  rmdir(dir.c_str());
  return RBF_TEST_RESULT();
}
