// SPDX-License-Identifier: BSD-3-Clause
// Render-time memory and CPU frame time of fitted octrees in the two node forms the
// renderers read (Docs/Rendering.md, "Render-time memory"): the 32-byte PackedNode and the
// compact 12-byte nodes with their child-rank index (OctreeView::compact), the same octree
// (on the compact lattice) in the same run.
//
//   CompactRenderBenchmark FILE.rbf... [--size 512] [--reps 5] [--blends 1,4,8]
//                          [--grid-depth 6] [--raw-bytes 2]
//
// Per file: the bytes each form makes a renderer hold (rbf::renderMemory after the mapper's
// structures: skip grid at --grid-depth; the CUDA backend's host copy adds tail bounds, 4
// bytes a node or a subdivided node) against the raw scalars (dims x bytes per sample of the
// fit's input: 2 for the head's uint16, 1 for uint8; give it with --raw-bytes B, default 2);
// then per blend count a shaded composite frame (a skin-like window over the value range,
// 1.5 samples per voxel) rendered by the CPU backend from each form in turn, --reps times after
// a warm-up, with the median ms of each, their ratio, and whether the images are equal (they
// must be: the compact decoders give the 32-byte floats bit for bit). Threads: OpenMP's
// default. VTK-free.
#include "rbf/Bounds.h"
#include "rbf/CompactNode.h"
#include "rbf/FileFormat.h"
#include "rbf/Render.h"
#include "rbf/RenderMemory.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace
{

double median(std::vector<double> v)
{
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

std::vector<int> parseList(const std::string& s)
{
  std::vector<int> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    out.push_back(std::atoi(item.c_str()));
  return out;
}

/// A shaded composite frame of tree: a skin-like window (opacity rising over 20-30 % of the
/// value range, a denser layer from 45 %), 1.5 samples per voxel, the volume filling ~80 %
/// of a 30-degree view from a diagonal.
void setupFrame(rbf::RenderParams& p, const rbf::Octree& tree, int size, int blend)
{
  rbf::setDefaultParams(p);
  rbf::setOctree(p, tree);
  const rbf::OctreeInfo& in = tree.info;
  double lo[3], hi[3], c[3];
  for (int a = 0; a < 3; ++a)
  {
    lo[a] = in.origin[a];
    hi[a] = in.origin[a] + (in.dims[a] - 1) * in.spacing[a];
    c[a] = 0.5 * (lo[a] + hi[a]);
  }
  const double minSpacing = std::min({ in.spacing[0], in.spacing[1], in.spacing[2] });
  const double step = minSpacing / 1.5;
  p.sampleDistance = float(step);
  p.blend = blend;
  p.shade = 1;
  const double v0 = in.valueMin, r = in.valueMax - in.valueMin;
  rbf::fillTransferTable(p.tf, v0, v0 + r,
    { { v0, 0, 0, 0 }, { v0 + 0.2 * r, 0.9, 0.6, 0.45 }, { v0 + 0.45 * r, 1, 1, 0.95 },
      { v0 + r, 1, 1, 1 } },
    { { v0, 0 }, { v0 + 0.17 * r, 0 }, { v0 + 0.22 * r, 0.04 }, { v0 + 0.32 * r, 0.04 },
      { v0 + 0.37 * r, 0 }, { v0 + 0.4 * r, 0 }, { v0 + 0.46 * r, 0.5 }, { v0 + r, 0.8 } });
  rbf::correctOpacity(p.tf, step, minSpacing);
  rbf::updateVisibleInterval(p);
  const double dir[3] = { 0.3, -1.0, 0.25 }, up[3] = { 0, 0, 1 };
  const double dl = std::sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
  double radius = 0;
  for (int a = 0; a < 3; ++a)
    radius += (hi[a] - lo[a]) * (hi[a] - lo[a]);
  radius = 0.5 * std::sqrt(radius);
  const double dist = radius / std::sin(0.8 * 15.0 * M_PI / 180.0) * 0.6;
  const double eye[3] = { c[0] + dir[0] / dl * dist, c[1] + dir[1] / dl * dist,
    c[2] + dir[2] / dl * dist };
  if (!rbf::setLookAtCamera(p, tree, eye, c, up, 30, false, 1, 1, dist + 2 * radius, size, size))
    std::fprintf(stderr, "camera setup failed\n");
}

double renderMs(rbf::RenderParams& p, std::vector<uint8_t>& img)
{
  p.rgba8Out = img.data();
  std::string err;
  const auto t0 = std::chrono::steady_clock::now();
  if (!rbf::render(p, rbf::Backend::CPU, nullptr, &err))
  {
    std::fprintf(stderr, "render failed: %s\n", err.c_str());
    std::exit(1);
  }
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

bool benchFile(const std::string& path, int size, int reps, const std::vector<int>& blends,
  int gridDepth, int rawBytes)
{
  rbf::Octree paper;
  std::string err;
  if (!rbf::readOctree(path, paper, 0, &err))
  {
    std::fprintf(stderr, "%s: %s\n", path.c_str(), err.c_str());
    return false;
  }
  rbf::ensureSkipGrid(paper, gridDepth);
  // The CPU backend's tail bounds only past its descent cache's depths (tailBoundsWanted).
  if (rbf::tailBoundsWanted(false, paper.levels()))
    rbf::ensureTailBounds(paper);
  rbf::Octree packed = paper;
  if (!rbf::compactOctreeNodes(packed, true, &err))
  {
    std::fprintf(stderr, "%s: %s\n", path.c_str(), err.c_str());
    return false;
  }
  const double mib = 1.0 / 1048576.0;
  const double raw =
    double(paper.info.dims[0]) * paper.info.dims[1] * paper.info.dims[2] * rawBytes * mib;
  const rbf::RenderMemory m32 = rbf::renderMemory(paper), mc = rbf::renderMemory(packed);
  const size_t n = paper.nodes.size();
  // The CUDA backend's host copy: the same plus its tail bounds (per node / per subdivided).
  const double cuda32 = (m32.octree() + (m32.tails ? 0 : 4 * n)) * mib;
  const double cudaC = (mc.octree() + (mc.tails ? 0 : 4 * ((n - 1) / 8))) * mib;
  std::printf("\n%s: %zu nodes, %d levels, raw %.2f MiB (%d byte(s) a sample)\n", path.c_str(), n,
    paper.levels(), raw, rawBytes);
  std::printf("| nodes | nodes MiB | skip grid MiB | tails MiB | render memory MiB (CPU) | x raw | "
              "with CUDA tails MiB | x raw |\n|---|---|---|---|---|---|---|---|\n");
  std::printf("| 32-byte | %.2f | %.2f | %.2f | %.2f | %.3f | %.2f | %.3f |\n", m32.nodes * mib,
    m32.skipGrid * mib, m32.tails * mib, m32.octree() * mib, m32.octree() * mib / raw, cuda32,
    cuda32 / raw);
  std::printf("| compact | %.2f | %.2f | %.2f | %.2f | %.3f | %.2f | %.3f |\n", mc.nodes * mib,
    mc.skipGrid * mib, mc.tails * mib, mc.octree() * mib, mc.octree() * mib / raw, cudaC,
    cudaC / raw);
  std::printf(
    "\n| blend | 32-byte ms (median of %d) | compact ms | compact / 32-byte | same image |\n"
    "|---|---|---|---|---|\n",
    reps);
  for (int blend : blends)
  {
    std::unique_ptr<rbf::RenderParams> a(new rbf::RenderParams), b(new rbf::RenderParams);
    setupFrame(*a, paper, size, blend);
    setupFrame(*b, packed, size, blend);
    std::vector<uint8_t> ia(4 * size_t(size) * size), ib(ia.size());
    renderMs(*a, ia); // warm-up
    renderMs(*b, ib);
    std::vector<double> ta, tb;
    for (int r = 0; r < reps; ++r)
    {
      ta.push_back(renderMs(*a, ia));
      tb.push_back(renderMs(*b, ib));
    }
    const double ma = median(ta), mb = median(tb);
    std::printf(
      "| %d | %.1f | %.1f | %.3f | %s |\n", blend, ma, mb, mb / ma, ia == ib ? "yes" : "NO");
    std::fflush(stdout);
  }
  return true;
}

} // namespace

int main(int argc, char** argv)
{
  std::vector<std::string> files;
  int size = 512, reps = 5, gridDepth = rbf::preferredSkipGridDepth, rawBytes = 2;
  std::vector<int> blends = { 1, 4, 8 };
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    const bool more = i + 1 < argc;
    if (a == "--size" && more)
      size = std::max(16, std::atoi(argv[++i]));
    else if (a == "--reps" && more)
      reps = std::max(1, std::atoi(argv[++i]));
    else if (a == "--blends" && more)
      blends = parseList(argv[++i]);
    else if (a == "--grid-depth" && more)
      gridDepth = std::atoi(argv[++i]);
    else if (a == "--raw-bytes" && more)
      rawBytes = std::max(1, std::atoi(argv[++i]));
    else if (!a.empty() && a[0] == '-')
    {
      std::fprintf(stderr,
        "unknown argument %s (see the comment at the top of "
        "CompactRenderBenchmark.cxx)\n",
        a.c_str());
      return 2;
    }
    else
      files.push_back(a);
  }
  if (files.empty())
  {
    std::fprintf(stderr,
      "usage: CompactRenderBenchmark FILE.rbf... [--size N] [--reps N] "
      "[--blends 1,4,8] [--grid-depth D] [--raw-bytes B]\n");
    return 2;
  }
  std::printf("CPU backend, %d^2 frames, skip grid depth %d\n", size, gridDepth);
  for (const std::string& f : files)
    if (!benchFile(f, size, reps, blends, gridDepth, rawBytes))
      return 1;
  return 0;
}
