// SPDX-License-Identifier: BSD-3-Clause
// Throughput of the octree's file format and VTK layer on synthetic octrees of growing size
// (full trees of 6, 7 and 8 levels: 37K, 300K and 2.4M nodes): CRC-32, serialisation, the
// atomic writer (with fsync), full and progressive (first 4 levels) reads, HTG conversion
// both ways, and vtkRBFOctreeSampler samples/s at 128^3 for each blend mode.
// Usage: FormatBenchmark [FOLDER_FOR_TEMP_FILES] [--quick]
#include "vtkHyperTreeGrid.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkRBFOctreeConverter.h"
#include "vtkRBFOctreeSampler.h"

#include "rbf/Bounds.h"
#include "rbf/CompactNode.h"
#include "rbf/Crc32.h"
#include "rbf/FileFormat.h"

#include <chrono>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <unistd.h>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace
{

double now()
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Best of `reps` runs: the machine is shared, the minimum is the least disturbed figure.
template <class F>
double best(int reps, F&& f)
{
  double b = 1e300;
  for (int i = 0; i < reps; ++i)
  {
    double t0 = now();
    f();
    b = std::min(b, now() - t0);
  }
  return b;
}

rbf::Octree fullTree(int levels, unsigned seed)
{
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> W(-1.0f, 1.0f), S(0.3f, 1.0f);
  std::uniform_int_distribution<int> Q(0, 255);
  rbf::Octree t;
  t.info.log2N = static_cast<uint32_t>(levels);
  for (int a = 0; a < 3; ++a)
  {
    t.info.dims[a] = 1 << levels;
    t.info.origin[a] = 0;
    t.info.spacing[a] = 1;
  }
  t.info.valueMin = -2;
  t.info.valueMax = 2;
  uint64_t total = 0;
  for (int d = 0; d < levels; ++d)
    total += uint64_t(1) << (3 * d);
  t.nodes.resize(total);
  uint64_t next = 1, levelBegin = 0;
  for (int d = 0; d < levels; ++d)
  {
    const uint64_t count = uint64_t(1) << (3 * d);
    const float cell = 1.0f / float(1 << d);
    for (uint64_t i = levelBegin; i < levelBegin + count; ++i)
    {
      rbf::PackedNode& n = t.nodes[i];
      n = rbf::PackedNode{};
      n.w0 = d == 0 ? 0.2f : 0.0f;
      n.w1 = W(rng) / float(1 + d);
      for (int a = 0; a < 3; ++a)
      {
        n.mu[a] = static_cast<uint8_t>(Q(rng));
        n.sigma[a] = S(rng) * cell;
      }
      if (d + 1 < levels)
      {
        n.firstChild = static_cast<uint32_t>(next);
        next += 8;
      }
    }
    levelBegin += count;
  }
  rbf::computeConservativeBounds(t);
  return t;
}

/// One table row: serialise, write, read (all and 4 levels), HTG both ways, in the octree's
/// own encoding (info.encoding); false (with a message) if a step fails or a read differs.
bool measureRow(const rbf::Octree& t, int levels, const std::string& path)
{
  const double mb = rbf::fileSizeFor(t) / 1e6;
  std::vector<unsigned char> bytes;
  double tSer = best(3, [&] { bytes = rbf::serializeOctree(t); });
  volatile uint32_t sink = 0;
  double tCrc = best(3, [&] { sink = sink + rbf::crc32(bytes.data(), bytes.size()); });
  std::string err;
  bool ok = !bytes.empty();
  double tWrite = best(3, [&] { ok = ok && rbf::writeOctree(t, path, &err); });
  rbf::Octree back;
  double tRead = best(3, [&] { ok = ok && rbf::readOctree(path, back, 0, &err); });
  ok = ok && back.nodes.size() == t.nodes.size() &&
    std::memcmp(back.nodes.data(), t.nodes.data(), sizeof(rbf::PackedNode) * t.nodes.size()) == 0;
  double tPrefix = best(3, [&] { ok = ok && rbf::readOctree(path, back, 4, &err); });
  vtkNew<vtkHyperTreeGrid> htg;
  double tTo = best(3, [&] { ok = ok && vtkRBFOctreeConverter::ToHyperTreeGrid(t, htg, &err); });
  double tFrom =
    best(3, [&] { ok = ok && vtkRBFOctreeConverter::FromHyperTreeGrid(htg, back, &err); });
  if (!ok)
  {
    std::fprintf(stderr, "failed: %s\n", err.c_str());
    return false;
  }
  std::printf("| %d | %zu | %s | %.1f | %.2f | %.1f | %.1f | %.1f | %.2f | %.1f | %.1f |\n", levels,
    t.nodes.size(), t.info.encoding == rbf::NodeEncoding::Compact ? "compact" : "32-byte", mb,
    bytes.size() / tCrc / 1e9, 1e3 * tSer, 1e3 * tWrite, 1e3 * tRead, 1e3 * tPrefix, 1e3 * tTo,
    1e3 * tFrom);
  std::fflush(stdout);
  return true;
}

} // namespace

int main(int argc, char* argv[])
{
  std::string dir = "/tmp";
  bool quick = false;
  for (int i = 1; i < argc; ++i)
  {
    if (!std::strcmp(argv[i], "--quick"))
      quick = true;
    else
      dir = argv[i];
  }
  const std::string path = dir + "/FormatBenchmark-" + std::to_string(getpid()) + ".rbf";
  int threads = 1;
#ifdef _OPENMP
  threads = omp_get_max_threads();
#endif
  std::printf("RBFVolume format/VTK-layer benchmark (%d OpenMP threads; best of 3; temp files in %s)\n\n",
    threads, dir.c_str());
  std::printf("| levels | nodes | encoding | MB | CRC-32 GB/s | serialise ms | write+fsync ms "
              "| read ms | read 4 levels ms | to HTG ms | from HTG ms |\n");
  std::printf("|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  const int maxLevels = quick ? 7 : 8;
  rbf::Octree sampleTree;
  for (int levels = 6; levels <= maxLevels; ++levels)
  {
    rbf::Octree paper = fullTree(levels, 5), compact = paper;
    // The compact rows: the same octree put on the compact lattice (.rbf version 2).
    rbf::quantizeOctree(compact);
    for (const rbf::Octree* tp : { &paper, &compact })
      if (!measureRow(*tp, levels, path))
      {
        unlink(path.c_str());
        return 1;
      }
    if (levels == 7)
      sampleTree = paper;
  }
  unlink(path.c_str());

  // Sampler throughput: every sample is one rbf::evaluate (the reference of all error figures).
  const int side = quick ? 64 : 128;
  std::printf("\nvtkRBFOctreeSampler, %d^3 samples of the 7-level octree (%zu nodes), %d threads\n\n",
    side, sampleTree.nodes.size(), threads);
  std::printf("| blend | max level | seconds | Msamples/s |\n|---:|---:|---:|---:|\n");
  vtkNew<vtkHyperTreeGrid> htg;
  std::string err;
  vtkRBFOctreeConverter::ToHyperTreeGrid(sampleTree, htg, &err);
  vtkNew<vtkRBFOctreeSampler> sampler;
  sampler->SetInputData(htg);
  sampler->SetDimensions(side, side, side);
  for (int blend : { 1, 4, 8 })
    for (int level : { -1, 3 })
    {
      sampler->SetBlend(blend);
      sampler->SetMaximumLevel(level);
      double t = best(3, [&] {
        sampler->Modified();
        sampler->Update();
      });
      std::printf("| %d | %s | %.3f | %.2f |\n", blend, level < 0 ? "all" : "3", t,
        double(side) * side * side / t / 1e6);
      std::fflush(stdout);
    }
  return 0;
}
