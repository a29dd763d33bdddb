// SPDX-License-Identifier: BSD-3-Clause
// The compact node encoding (.rbf version 2): the lattice's decoders against their
// definitions (widths 2^(code/32 - 4) cells, weights code * 2^e, bounds code8 * 257), the
// file's bytes against Docs/FileFormat.md's table (decoded here by hand), bit-exact round
// trips and prefix reads, canonical re-serialisation, rejection of corrupt compact files
// (each made by editing a valid one and re-sealing its checksums), and the compact fit: its
// octree is on the lattice, reads back bit for bit, and the RMS it reports is the stored
// function's, recomputed here in float64 against the input.
#include "Check.h"
#include "ErrorBudget.h"
#include "FileBytes.h"
#include "FitTestUtil.h"
#include "HandBuilt.h"

#include "rbf/Bounds.h"
#include "rbf/CompactNode.h"
#include "rbf/Crc32.h"
#include "rbf/FileFormat.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

namespace
{

using rbftest::Bytes;
using rbftest::le32;
using rbftest::le64;
using rbftest::reseal;
using rbftest::set32;
using rbftest::set64;
namespace cp = rbf::compact;

int16_t le16s(const Bytes& b, size_t o)
{
  return static_cast<int16_t>(b[o] | (b[o + 1] << 8));
}
/// Level block sizes of a version-2 file from its header: mask bytes + 12 per node.
uint64_t blockBytes(uint64_t n)
{
  return (n + 7) / 8 + 12 * n;
}

void expectReject(const Bytes& b, const char* what, const char* needle, int maxLevels = 0)
{
  rbf::Octree t;
  std::string err;
  const bool ok = rbf::readOctreeFromMemory(b.data(), b.size(), t, maxLevels, &err);
  std::printf("%-34s -> %s\n", what, ok ? "ACCEPTED" : err.c_str());
  RBF_CHECK(!ok);
  RBF_CHECK(err.find(needle) != std::string::npos);
}

/// Offset of node i of level d in the file (after the level's mask).
size_t nodeOffset(const std::vector<uint64_t>& perLevel, int d, size_t i)
{
  uint64_t o = 576;
  for (int k = 0; k < d; ++k)
    o += blockBytes(perLevel[k]);
  return static_cast<size_t>(o + (perLevel[d] + 7) / 8 + 12 * i);
}

bool sameBits(const rbf::Octree& a, const rbf::Octree& b)
{
  return rbftest::sameNodes(a, b) && a.info.encoding == b.info.encoding &&
    a.info.boundLo == b.info.boundLo && a.info.boundHi == b.info.boundHi;
}

/// A smooth volume with detail at several scales, x fastest.
std::vector<float> testVolume(int n)
{
  std::vector<float> v(static_cast<size_t>(n) * n * n);
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x)
      {
        const double u = x / double(n), w = y / double(n), s = z / double(n);
        v[(static_cast<size_t>(z) * n + y) * n + x] = static_cast<float>(
          1000.0 * std::exp(-((u - 0.4) * (u - 0.4) + (w - 0.5) * (w - 0.5)) / 0.02) +
          300.0 * std::sin(9.0 * u + 4.0 * s) * std::cos(7.0 * w) + 40.0 * std::sin(31.0 * s));
      }
  return v;
}

} // namespace

int main()
{
  // 1. The lattice: every width code decodes to cell * 2^(code/32 - 4) (within float32
  //    rounding of the table), increasing, and encodes back to itself; the nearest code is
  //    within half a step (1.1 %); weight exponents are the smallest that hold the value.
  {
    int bad = 0;
    double worst = 0;
    for (int d = 0; d < 24; ++d)
      for (int c = 0; c < 256; ++c)
      {
        const float s = cp::widthValue(static_cast<uint8_t>(c), d);
        const double exact = std::ldexp(std::exp2(c / 32.0 - 4.0), -d);
        bad += std::fabs(s / exact - 1.0) > 1e-7;
        bad += c > 0 && !(s > cp::widthValue(static_cast<uint8_t>(c - 1), d));
        uint8_t back = 0;
        bad += !cp::widthCode(s, d, &back) || back != c;
        bad += cp::widthCode(std::nextafter(s, 2.0f * s), d, &back);
      }
    for (int i = 0; i < 20000; ++i)
    {
      const double s = std::ldexp(std::exp2(-3.0 + 5.0 * i / 20000.0), -5);
      worst =
        std::max(worst, std::fabs(std::log2(cp::widthValue(cp::nearestWidthCode(s, 5), 5) / s)));
    }
    std::printf("width lattice: %d bad codes, worst nearest-code error %.4f octaves\n", bad, worst);
    RBF_CHECK(bad == 0);
    RBF_CHECK(worst <= 0.5 / 32 + 1e-9);
    RBF_CHECK(cp::widthValue(cp::WidthCodeOfCell, 3) == 0.125f);
    for (double m : { 0.0, 1e-40, 1.0, 32767.0, 32767.5, 1e5, 1234.5678, 1.7e38 })
    {
      const int e = cp::weightExponent(m);
      RBF_CHECK(e >= cp::WeightExpMin && e <= cp::WeightExpMax);
      RBF_CHECK(m <= std::ldexp(32767.0, e));
      RBF_CHECK(e == cp::WeightExpMin || m > std::ldexp(32767.0, e - 1));
    }
    RBF_CHECK(cp::weightExponent(std::nan("")) > cp::WeightExpMax);
    RBF_CHECK(cp::weightExponent(3e38) > cp::WeightExpMax);
    RBF_CHECK(cp::weightValue(-32767, 3) == -32767.0f * 8.0f);
  }

  // 2. A hand-built octree is not on the lattice: compact writing refuses it with a message,
  //    quantizeOctree puts it there (lossy, results unknown), and then it writes.
  rbf::Octree tree = rbftest::randomTree(6, 11, 0.45);
  tree.info.dims[0] = tree.info.dims[1] = tree.info.dims[2] = 32;
  tree.info.results.rmsPercent = 1.5;
  rbf::computeConservativeBounds(tree);
  std::string err;
  RBF_CHECK(!cp::latticeProblem(tree).empty());
  RBF_CHECK(rbf::serializeOctree(tree, rbf::NodeEncoding::Compact, &err).empty());
  std::printf("compact write of a hand-built octree -> %s\n", err.c_str());
  RBF_CHECK(err.find("compact lattice") != std::string::npos);
  RBF_CHECK(rbf::quantizeOctree(tree, &err));
  RBF_CHECK(cp::latticeProblem(tree).empty() && tree.validate().empty());
  RBF_CHECK(tree.info.encoding == rbf::NodeEncoding::Compact && tree.info.results.rmsPercent < 0);
  std::printf("octree: %zu nodes, %d levels\n", tree.nodes.size(), tree.levels());

  // 3. The bytes against the documented layout.
  const Bytes file = rbf::serializeOctree(tree, &err);
  const std::vector<uint64_t> perLevel = tree.nodesPerLevel();
  const cp::LevelExponents exps = cp::levelExponents(tree);
  uint64_t size = 576;
  for (uint64_t n : perLevel)
    size += blockBytes(n);
  RBF_CHECK(file.size() == size && file.size() == rbf::fileSizeFor(tree));
  if (file.size() == size)
  {
    RBF_CHECK(le32(file, 8) == 2 && le32(file, 16) == 576 && le32(file, 20) == 12);
    RBF_CHECK(le64(file, 24) == tree.nodes.size());
    RBF_CHECK(le32(file, 572) == rbf::crc32(file.data(), 572));
    RBF_CHECK(le32(file, 508) == 0);
    int badNodes = 0;
    size_t index = 0, subdivided = 0;
    for (int d = 0; d < tree.levels(); ++d)
    {
      RBF_CHECK(static_cast<int8_t>(file[512 + d]) == exps.w0[d]);
      RBF_CHECK(static_cast<int8_t>(file[536 + d]) == exps.w1[d]);
      const size_t mask = nodeOffset(perLevel, d, 0) - (perLevel[d] + 7) / 8;
      for (size_t i = 0; i < perLevel[d]; ++i, ++index)
      {
        const rbf::PackedNode& n = tree.nodes[index];
        const size_t o = nodeOffset(perLevel, d, i);
        const bool bit = (file[mask + i / 8] >> (i % 8)) & 1;
        if (bit)
          ++subdivided;
        badNodes += bit != (n.firstChild != 0);
        badNodes += n.firstChild != 0 && n.firstChild != 1 + 8 * (subdivided - 1);
        badNodes += std::ldexp(double(le16s(file, o)), exps.w0[d]) != double(n.w0);
        badNodes += std::ldexp(double(le16s(file, o + 2)), exps.w1[d]) != double(n.w1);
        for (int a = 0; a < 3; ++a)
        {
          badNodes += file[o + 4 + a] != n.mu[a];
          badNodes +=
            std::fabs(n.sigma[a] / std::ldexp(std::exp2(file[o + 7 + a] / 32.0 - 4.0), -d) - 1) >
            1e-7;
        }
        badNodes += file[o + 10] * 257 != n.vmin || file[o + 11] * 257 != n.vmax;
      }
    }
    RBF_CHECK(badNodes == 0);
  }

  // 4. Round trip, canonical bytes, the 32-byte export of the same values, prefixes.
  {
    rbf::Octree back;
    RBF_CHECK(rbf::readOctreeFromMemory(file.data(), file.size(), back, 0, &err));
    RBF_CHECK(sameBits(back, tree));
    RBF_CHECK(rbf::serializeOctree(back) == file);
    const Bytes paper = rbf::serializeOctree(tree, rbf::NodeEncoding::Paper32, &err);
    RBF_CHECK(paper.size() == 512 + 32 * tree.nodes.size());
    rbf::Octree fromPaper;
    RBF_CHECK(rbf::readOctreeFromMemory(paper.data(), paper.size(), fromPaper, 0, &err));
    RBF_CHECK(
      rbftest::sameNodes(fromPaper, tree) && fromPaper.info.encoding == rbf::NodeEncoding::Paper32);
    std::printf("bytes: compact %zu (%.3f a node), 32-byte %zu\n", file.size(),
      double(file.size() - 576) / tree.nodes.size(), paper.size());
    for (int k = 1; k <= tree.levels(); ++k)
    {
      rbf::Octree want = tree, got;
      want.truncateLevels(k);
      size_t prefix = 576;
      for (int d = 0; d < k; ++d)
        prefix += blockBytes(perLevel[d]);
      RBF_CHECK(rbf::readOctreeFromMemory(file.data(), prefix, got, k, &err));
      RBF_CHECK(rbftest::sameNodes(got, want));
      if (k < tree.levels())
        RBF_CHECK(!rbf::readOctreeFromMemory(file.data(), prefix - 1, got, k, &err));
    }
  }

  // 5. Corrupt compact files are rejected with a message.
  {
    const size_t n1 = nodeOffset(perLevel, 1, 2), n2 = nodeOffset(perLevel, 2, 5);
    Bytes b = file;
    b.pop_back();
    expectReject(b, "truncated by one byte", "truncated");
    b.assign(file.begin(), file.begin() + 600);
    expectReject(b, "header and a little", "truncated");
    b.assign(file.begin(), file.begin() + 540);
    expectReject(b, "truncated inside the header", "truncated");
    b = file;
    b[n2] ^= 0x01;
    expectReject(b, "bad level CRC", "level 2 checksum");
    b = file;
    b[530] ^= 0x01;
    expectReject(b, "bad header CRC", "header checksum");
    b = file;
    b[n1] = 0x00;
    b[n1 + 1] = 0x80; // w0 code -32768
    reseal(b);
    expectReject(b, "weight code -32768", "-32768");
    b = file;
    b[n1 + 10] = 200;
    b[n1 + 11] = 100;
    reseal(b);
    expectReject(b, "vmin code above vmax", "bound codes");
    b = file;
    b[512 + 1] = static_cast<unsigned char>(exps.w0[1] + 1); // twice the scale, half the codes
    for (size_t i = 0; i < perLevel[1]; ++i)
    {
      const size_t o = nodeOffset(perLevel, 1, i);
      const uint16_t half = static_cast<uint16_t>(le16s(b, o) / 2);
      b[o] = static_cast<unsigned char>(half);
      b[o + 1] = static_cast<unsigned char>(half >> 8);
    }
    reseal(b);
    expectReject(b, "non-canonical weight scale", "not canonical");
    b = file;
    b[536 + 2] = static_cast<unsigned char>(static_cast<int8_t>(-125));
    reseal(b);
    expectReject(b, "weight scale out of range", "outside");
    b = file;
    b[512 + tree.levels()] = 1;
    reseal(b);
    expectReject(b, "scale beyond the level count", "beyond the level count");
    b = file;
    b[576] |= 0x02; // the root's level has one node: mask bits 1..7 must be zero
    reseal(b);
    expectReject(b, "mask bit past the last node", "child mask");
    b = file;
    b[nodeOffset(perLevel, tree.levels() - 1, 0) - (perLevel.back() + 7) / 8] |= 0x01;
    reseal(b);
    expectReject(b, "child bit in the last level", "invalid octree");
    b = file;
    b[565] = 1;
    reseal(b);
    expectReject(b, "reserved extension byte", "reserved");
    b = file;
    set32(b, 20, 32);
    reseal(b);
    expectReject(b, "version 2 with 32-byte nodes", "node size");
    // A header claiming 1.2e9 nodes in consistent levels, with nothing after it: refused
    // from the counts before anything is allocated.
    b.assign(file.begin(), file.begin() + 576);
    uint64_t c = 1, total = 1;
    set32(b, 32, 11);
    set32(b, 36, 11);
    for (int d = 0; d < 24; ++d)
    {
      set64(b, 192 + 8 * d, d < 11 ? c : 0);
      set32(b, 384 + 4 * d, 0);
      b[512 + d] = b[536 + d] = 0;
      if (d < 11 && d > 0)
        total += c;
      c = d < 11 ? c * 8 : 0;
    }
    set64(b, 24, total);
    reseal(b);
    expectReject(b, "1.2e9 nodes claimed", "truncated");
  }

  // 6. The compact fit: on the lattice, written and read bit for bit, its reported RMS that
  //    of the decoded octree against the input (float64 reference evaluation here), and the
  //    quantisation costs little against the same fit with float values.
  {
    const int n = 24;
    const std::vector<float> vol = testVolume(n);
    rbf::FitInput in;
    in.data = vol.data();
    in.dims[0] = in.dims[1] = in.dims[2] = n;
    rbf::FitParameters p;
    p.thresholdMode = rbf::ThresholdMode::NodeRMS;
    p.threshold = 0.01;
    rbftest::FitOutcome fc = rbftest::runFit(in, p, rbf::FitControl());
    p.encoding = rbf::NodeEncoding::Paper32;
    rbftest::FitOutcome fp = rbftest::runFit(in, p, rbf::FitControl());
    RBF_CHECK(fc.ok && fp.ok);
    if (fc.ok && fp.ok)
    {
      RBF_CHECK(fc.tree.info.encoding == rbf::NodeEncoding::Compact);
      RBF_CHECK(fp.tree.info.encoding == rbf::NodeEncoding::Paper32);
      RBF_CHECK(cp::latticeProblem(fc.tree).empty());
      const Bytes bytes = rbf::serializeOctree(fc.tree, &err);
      rbf::Octree back;
      RBF_CHECK(rbf::readOctreeFromMemory(bytes.data(), bytes.size(), back, 0, &err));
      RBF_CHECK(sameBits(back, fc.tree));
      RBF_CHECK(bytes.size() ==
        576 + 12 * back.nodes.size() +
          [&]
          {
            uint64_t m = 0;
            for (uint64_t k : back.nodesPerLevel())
              m += (k + 7) / 8;
            return m;
          }());
      double sse = 0, mx = 0, vmin = vol[0], vmax = vol[0];
      const double N = back.cubeSide();
      size_t i = 0;
      for (int z = 0; z < n; ++z)
        for (int y = 0; y < n; ++y)
          for (int x = 0; x < n; ++x, ++i)
          {
            const double u[3] = { (x + 0.5) / N, (y + 0.5) / N, (z + 0.5) / N };
            const double e = rbfbudget::referenceEvaluate(back, u, 99, 8) - vol[i];
            sse += e * e;
            mx = std::max(mx, std::fabs(e));
            vmin = std::min<double>(vmin, vol[i]);
            vmax = std::max<double>(vmax, vol[i]);
          }
      const double rms = 100.0 * std::sqrt(sse / double(i)) / (vmax - vmin);
      const double mxp = 100.0 * mx / (vmax - vmin);
      std::printf("compact fit: %zu nodes, RMS %.6f %% reported, %.6f %% float64 of the file; "
                  "max %.5f / %.5f %%; 32-byte fit: %zu nodes, RMS %.6f %%\n",
        back.nodes.size(), back.info.results.rmsPercent, rms, back.info.results.maxPercent, mxp,
        fp.tree.nodes.size(), fp.tree.info.results.rmsPercent);
      RBF_CHECK(std::fabs(back.info.results.rmsPercent - rms) <= 1e-4 * rms);
      RBF_CHECK(std::fabs(back.info.results.maxPercent - mxp) <= 1e-3 * mxp);
      // The file is the fit: no value changed between the fit's error pass and the bytes.
      RBF_CHECK(back.info.results.rmsPercent == fc.tree.info.results.rmsPercent);
      RBF_CHECK(rms <= 1.1 * fp.tree.info.results.rmsPercent);
      // The 32-byte fit is not on the lattice and is refused as compact.
      RBF_CHECK(rbf::serializeOctree(fp.tree, rbf::NodeEncoding::Compact, &err).empty());
    }
  }
  return RBF_TEST_RESULT();
}
