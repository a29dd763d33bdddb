// SPDX-License-Identifier: BSD-3-Clause
// The .rbf file's skip-grid section (Docs/FileFormat.md): what it saves a renderer at load
// and what it costs in bytes.
//
//   SkipGridFileBenchmark FILE.rbf [--reps N] [--work DIR]
//
// FILE's octree (its stored grid, else one made at the renderers' default depth) is written
// to DIR twice, with and without the section. Then, --reps times, interleaved: the time
// from opening each file to the grid being ready (readOctree, then rbf::ensureSkipGrid as
// vtkRBFVolumeMapper calls it: a no-op where the file had the grid), and the parts: reading
// the nodes alone, checking and decoding the section (decodeSkipGridSection, which includes
// the node key), the key alone (skipGridKey, what the mapper checks a carried grid with) and
// compressing the grid (packSkipGrid: the fitter's cost). Medians of wall and process CPU
// seconds. Last, the section's bytes against the node bytes (the file without the header
// and section) for the codecs measured: zlib and xz, the grid's 2-byte cells as they are or
// split into their lo and hi code planes (the file uses xz of the planes).
//
// Threads: OpenMP's default (OMP_NUM_THREADS). VTK-free.
#include "BenchmarkTiming.h"
#include "rbf/Bounds.h"
#include "rbf/FileFormat.h"

#include <lzma.h>
#include <zlib.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include <ctime>
#include <unistd.h>

namespace
{
using rbfbench::cpuSeconds;
using rbfbench::median;

struct Timing
{
  std::vector<double> wall, cpu;
  void add(const std::function<void()>& f)
  {
    const double c0 = cpuSeconds();
    const auto t0 = std::chrono::steady_clock::now();
    f();
    wall.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    cpu.push_back(cpuSeconds() - c0);
  }
};

bool die(const std::string& what)
{
  std::fprintf(stderr, "SkipGridFileBenchmark: %s\n", what.c_str());
  std::exit(1);
  return false;
}

std::vector<unsigned char> cellsOf(const std::vector<uint16_t>& grid, bool planes)
{
  std::vector<unsigned char> out(2 * grid.size());
  for (size_t i = 0; i < grid.size(); ++i)
  {
    const unsigned char lo = static_cast<unsigned char>(grid[i]), hi = grid[i] >> 8;
    out[planes ? i : 2 * i] = lo;
    out[planes ? grid.size() + i : 2 * i + 1] = hi;
  }
  return out;
}

size_t zlibBytes(const std::vector<unsigned char>& in)
{
  uLongf n = compressBound(static_cast<uLong>(in.size()));
  std::vector<unsigned char> out(n);
  if (compress2(out.data(), &n, in.data(), static_cast<uLong>(in.size()), 9) != Z_OK)
    die("zlib failed");
  return n;
}

size_t xzBytes(const std::vector<unsigned char>& in)
{
  lzma_options_lzma opt;
  lzma_lzma_preset(&opt, 9 | LZMA_PRESET_EXTREME);
  uint32_t dict = LZMA_DICT_SIZE_MIN;
  while (dict < in.size())
    dict <<= 1;
  opt.dict_size = dict;
  lzma_filter filters[2] = { { LZMA_FILTER_LZMA2, &opt }, { LZMA_VLI_UNKNOWN, nullptr } };
  std::vector<unsigned char> out(lzma_stream_buffer_bound(in.size()));
  size_t pos = 0;
  if (lzma_stream_buffer_encode(filters, LZMA_CHECK_NONE, nullptr, in.data(), in.size(), out.data(),
        &pos, out.size()) != LZMA_OK)
    die("xz failed");
  return pos;
}
} // namespace

int main(int argc, char** argv)
{
  std::string file, work = "/tmp";
  int reps = 5;
  for (int i = 1; i < argc; ++i)
  {
    if (!std::strcmp(argv[i], "--reps") && i + 1 < argc)
      reps = std::max(1, std::atoi(argv[++i]));
    else if (!std::strcmp(argv[i], "--work") && i + 1 < argc)
      work = argv[++i];
    else if (argv[i][0] != '-' && file.empty())
      file = argv[i];
    else
    {
      std::fprintf(stderr, "usage: %s FILE.rbf [--reps N] [--work DIR]\n", argv[0]);
      return 2;
    }
  }
  if (file.empty())
  {
    std::fprintf(stderr, "usage: %s FILE.rbf [--reps N] [--work DIR]\n", argv[0]);
    return 2;
  }
  if (::access(file.c_str(), R_OK) != 0)
  {
    std::printf("SkipGridFileBenchmark: %s not found, skipped\n", file.c_str());
    return 0;
  }
  std::string err;
  rbf::Octree tree;
  if (!rbf::readOctree(file, tree, 0, &err))
    die(err);
  const bool stored = rbf::hasSkipGrid(tree);
  if (!stored && (!rbf::ensureSkipGrid(tree) || !rbf::packSkipGrid(tree, &err)))
    die("cannot make the grid: " + err);
  const std::string with = work + "/skipgrid-with.rbf", without = work + "/skipgrid-without.rbf";
  rbf::Octree bare = tree;
  bare.skipGrid.clear();
  bare.skipGridDepth = -1;
  bare.skipGridSection.clear();
  if (!rbf::writeOctree(tree, with, &err) || !rbf::writeOctree(bare, without, &err))
    die(err);
  const uint64_t nodeBytes = rbf::fileSizeFor(tree) -
    (tree.info.encoding == rbf::NodeEncoding::Compact ? rbf::FileHeaderSizeCompact
                                                      : rbf::FileHeaderSize);
  std::printf("%s: %zu nodes, %s, node bytes %llu, grid depth %d (%s), %zu bytes decoded\n",
    file.c_str(), tree.nodes.size(),
    tree.info.encoding == rbf::NodeEncoding::Compact ? "compact" : "32-byte",
    static_cast<unsigned long long>(nodeBytes), tree.skipGridDepth,
    stored ? "stored in the file" : "made here", 2 * tree.skipGrid.size());

  Timing openBuild, openStored, readNodes, decode, key, pack;
  const std::vector<unsigned char> section = tree.skipGridSection;
  for (int r = 0; r < reps; ++r)
  {
    openBuild.add(
      [&]
      {
        rbf::Octree t;
        if (!rbf::readOctree(without, t, 0, &err) || !rbf::ensureSkipGrid(t) ||
          !rbf::hasSkipGrid(t))
          die(err);
      });
    openStored.add(
      [&]
      {
        rbf::Octree t;
        if (!rbf::readOctree(with, t, 0, &err) || !rbf::ensureSkipGrid(t) || !rbf::hasSkipGrid(t))
          die(err);
        if (t.skipGrid != tree.skipGrid)
          die("the stored grid differs from the one written");
      });
    rbf::Octree t;
    readNodes.add(
      [&]
      {
        if (!rbf::readOctree(without, t, 0, &err))
          die(err);
      });
    decode.add(
      [&]
      {
        if (!rbf::decodeSkipGridSection(section.data(), section.size(), t, &err))
          die(err);
      });
    volatile uint32_t k = 0;
    key.add([&] { k = rbf::skipGridKey(t); });
    t.skipGridSection.clear();
    pack.add(
      [&]
      {
        if (!rbf::packSkipGrid(t, &err) || t.skipGridSection != section)
          die("packing again gave other bytes: " + err);
      });
  }
  std::printf("\n| step | wall s | CPU s |\n|---|---|---|\n");
  auto row = [](const char* name, const Timing& t)
  { std::printf("| %s | %.4f | %.4f |\n", name, median(t.wall), median(t.cpu)); };
  row("open to grid ready, grid made at load", openBuild);
  row("open to grid ready, grid stored in the file", openStored);
  row("  read the nodes alone", readNodes);
  row("  check and decode the section (key included)", decode);
  row("  node key alone", key);
  row("compress the grid (the fitter, once)", pack);
  std::printf("\nopen to grid ready: stored / made = %.4f (wall), %.4f (CPU); %d reps\n",
    median(openStored.wall) / median(openBuild.wall),
    median(openStored.cpu) / median(openBuild.cpu), reps);

  std::printf("\n| codec | bytes | %% of the node bytes |\n|---|---|---|\n");
  const std::vector<unsigned char> cells = cellsOf(tree.skipGrid, false),
                                   planes = cellsOf(tree.skipGrid, true);
  auto codec = [&](const char* name, size_t bytes)
  { std::printf("| %s | %zu | %.1f |\n", name, bytes, 100.0 * double(bytes) / double(nodeBytes)); };
  codec("none (2-byte cells)", cells.size());
  codec("zlib 9, cells", zlibBytes(cells));
  codec("zlib 9, code planes", zlibBytes(planes));
  codec("xz 9e, cells", xzBytes(cells));
  codec("xz 9e, code planes", xzBytes(planes));
  codec("the file's section (xz 9e planes + 44-byte frame)", section.size());
  ::unlink(with.c_str());
  ::unlink(without.c_str());
  return 0;
}
