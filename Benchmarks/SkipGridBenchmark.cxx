// SPDX-License-Identifier: BSD-3-Clause
// The skip grid (rbf::computeSkipGrid) of fitted octrees: per finest depth, the median time
// to make it (from the node bounds stored in the file, as the mapper does once per input),
// its size against the node bytes, and how many of its finest cells are invisible for a
// visible range starting at 5, 10 and 20 % of the data range (the skipping it buys).
//
//   SkipGridBenchmark FILE.rbf... [--depths 5,6,7] [--reps N] [--scene REC.rbfscene]
//
// First, per file, what a renderer makes when it loads the octree (vtkRBFVolumeMapper's
// UpdateOctree and the first frame): reading the file (the compact nodes decoded), the skip
// grid at the default depth (both backends), and what the CUDA backend adds on the host: the
// tail bounds and the node terms it uploads (the CPU backend makes tails only for octrees
// deeper than its descent cache). Median wall and process CPU seconds of --reps runs.
//
// --scene: also render that recorded frame (RenderBenchmark --record DIR writes them; its
//      octree must be FILE.rbf's, the first file) on the CPU backend with the grid of each
//      depth (0: none), --reps times each, interleaved, and print the median wall and process
//      CPU ms per frame and the CPU ratio to the first depth, and the share of the finest
//      grid's cells that the frame's visible range lets a ray jump (composite frames; the
//      skipping the grid buys). The image must stay the same.
//
// FILE.rbf: e.g. RenderBenchmark's cached fits (/tmp/rbf-bench/unc256.rbf). Threads: OpenMP's
// default (OMP_NUM_THREADS). Prints the wall time and the process CPU time of each build.
// VTK-free.
#include "BenchmarkTiming.h"
#include "rbf/Bounds.h"
#include "rbf/Evaluate.h"
#include "rbf/FileFormat.h"
#include "rbf/RayMarch.h"
#include "rbf/Render.h"
#include "rbf/RenderMemory.h"
#include "rbf/SceneRecord.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include <ctime>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace
{
using rbfbench::cpuSeconds;
using rbfbench::median;
// The machine's load average over the last minute (the VM is shared): /proc/loadavg.
std::string loadAverage()
{
  std::string s = "unknown";
  if (FILE* f = std::fopen("/proc/loadavg", "r"))
  {
    char buf[64] = { 0 };
    if (std::fscanf(f, "%63s", buf) == 1)
      s = buf;
    std::fclose(f);
  }
  return s;
}

std::string budgetName(double b)
{
  char s[32];
  std::snprintf(s, sizeof s, b > 0.0 ? "%.3g" : "dense", b);
  return s;
}

/// Median wall and CPU seconds of reps runs of f (setup() before each, untimed).
void timeRuns(int reps, const std::function<void()>& setup, const std::function<bool()>& f,
  double* wall, double* cpu, bool* ok)
{
  std::vector<double> w, c;
  for (int r = 0; r < reps; ++r)
  {
    setup();
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = cpuSeconds();
    *ok = f() && *ok;
    c.push_back(cpuSeconds() - c0);
    w.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  *wall = median(w);
  *cpu = median(c);
}

/// The load table's rows for one file (see the header).
void loadTable(const std::string& path, int reps)
{
  const std::string name = path.substr(path.find_last_of('/') + 1);
  rbf::Octree tree;
  std::string err;
  bool ok = true;
  double rw, rc;
  timeRuns(reps, [&]() { tree = rbf::Octree(); },
    [&]() { return rbf::readOctree(path, tree, 0, &err); }, &rw, &rc, &ok);
  if (!ok)
  {
    std::printf("| %s | skipped: %s | | | |\n", name.c_str(), err.c_str());
    return;
  }
  const int levels = tree.levels();
  double gw, gc, tw, tc, nw, nc;
  rbf::Octree t = tree;
  timeRuns(reps, [&]() { t.skipGrid.clear(); t.skipGridDepth = -1; },
    [&]() { return rbf::ensureSkipGrid(t); }, &gw, &gc, &ok);
  timeRuns(reps, [&]() { t.tails.clear(); }, [&]() { return rbf::ensureTailBounds(t); }, &tw,
    &tc, &ok);
  std::vector<rbf::NodeTerm> terms(tree.nodes.size());
  const rbf::OctreeView view = t.view();
  timeRuns(reps, []() {}, [&]() { rbf::computeNodeTerms(view, terms.data()); return true; }, &nw,
    &nc, &ok);
  const bool cpuTails = rbf::tailBoundsWanted(false, levels);
  auto row = [&](const char* part, double w, double c) {
    std::printf("| %s | %s | %.3f | %.3f |\n", name.c_str(), part, w, c);
  };
  row("read (decode nodes)", rw, rc);
  char grid[64];
  std::snprintf(grid, sizeof grid, "skip grid, depth %d", t.skipGridDepth);
  row(grid, gw, gc);
  row(cpuTails ? "tail bounds (both backends)" : "tail bounds (CUDA only)", tw, tc);
  row("node terms (CUDA only)", nw, nc);
  row("CPU backend, in all", rw + gw + (cpuTails ? tw : 0.0), rc + gc + (cpuTails ? tc : 0.0));
  row("CUDA backend, host, in all", rw + gw + tw + nw, rc + gc + tc + nc);
  std::printf("(%zu nodes, %d levels, load average %s)\n", tree.nodes.size(), levels,
    loadAverage().c_str());
  if (!ok)
    std::printf("a pass failed: %s\n", err.c_str());
}

bool replayScene(const std::string& path, const std::string& rbfPath,
  const std::vector<int>& depths, const std::vector<double>& budgets, int reps)
{
  rbf::SceneRecord rec;
  rbf::Octree tree;
  std::string err;
  if (!rbf::readSceneRecord(path, rec, &err) || !rbf::readOctree(rbfPath, tree, 0, &err))
  {
    std::printf("scene skipped: %s\n", err.c_str());
    return false;
  }
  // The budgets are shares of the node bytes the mapper holds for the file's octree (compact
  // where its nodes lie on the lattice, as the file's read ones do).
  const rbf::Octree read = tree;
  // The mapper renders with the node bounds it recomputed (RenderBenchmark says "bounds
  // recomputed"): the same here, and the record's nodes must be those.
  if (!rbf::computeConservativeBounds(tree) || rec.nodes.size() != tree.nodes.size() ||
    !std::equal(tree.nodes.begin(), tree.nodes.end(), rec.nodes.begin(),
      [](const rbf::PackedNode& a, const rbf::PackedNode& b)
      { return a.firstChild == b.firstChild && a.vmin == b.vmin && a.vmax == b.vmax; }))
  {
    std::printf("scene skipped: %s is not a frame of %s\n", path.c_str(), rbfPath.c_str());
    return false;
  }
  std::vector<rbf::Octree> trees(depths.size(), tree);
  for (size_t i = 0; i < depths.size(); ++i)
  {
    if (depths[i] > 0 && !rbf::computeSkipGrid(trees[i], rbf::skipGridDepthFor(tree, depths[i])))
      return false;
    // A share of the node bytes the renderers hold (compact ones where they can).
    if (budgets[i] > 0.0)
      rbf::sparsifySkipGrid(trees[i], rbf::skipGridBudgetBytes(read, budgets[i]));
  }
  const size_t px = static_cast<size_t>(rec.params.width) * rec.params.height;
  std::vector<std::vector<double>> wall(depths.size()), cpu(depths.size());
  std::vector<uint8_t> first(4 * px), img(4 * px);
  bool same = true;
  for (int r = 0; r < reps; ++r)
    for (size_t i = 0; i < depths.size(); ++i)
    {
      rbf::RenderParams p = rec.params;
      p.tree = trees[i].view(); // the record's tail bounds, if any, stay out of this
      p.tree.tails = rec.params.tree.tails;
      p.tree.tailScale = rec.params.tree.tailScale;
      p.rgba8Out = i == 0 && r == 0 ? first.data() : img.data();
      p.depthOut = nullptr;
      const auto t0 = std::chrono::steady_clock::now();
      const double c0 = cpuSeconds();
      if (!rbf::render(p, rbf::Backend::CPU, nullptr, &err))
        return false;
      cpu[i].push_back(1e3 * (cpuSeconds() - c0));
      wall[i].push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      if (p.rgba8Out == img.data())
        same = same && img == first;
    }
  std::printf("\n# %s (%dx%d, blend %d), median of %d frames per grid, interleaved\n",
    path.substr(path.find_last_of('/') + 1).c_str(), rec.params.width, rec.params.height,
    rec.params.blend, reps);
  std::printf("| grid depth | budget | sparse depths | grid KiB | wall ms | CPU ms | CPU ratio | "
              "finest cells jumpable |\n|---|---|---|---|---|---|---|---|\n");
  const double base = median(cpu[0]);
  for (size_t i = 0; i < depths.size(); ++i)
  {
    const rbf::OctreeView v = trees[i].view();
    double jumpable = 0.0;
    if (v.skipGrid && rec.params.blendMode == rbf::BlendMode::Composite)
    {
      const int d = v.skipGridDepth, res = 1 << d;
      const rbf::detail::CompositeSkip skip{ rec.params.visibleLo, rec.params.visibleHi };
      long n = 0;
      for (int z = 0; z < res; ++z)
        for (int y = 0; y < res; ++y)
          for (int x = 0; x < res; ++x)
          {
            const int c[3] = { x, y, z };
            n += rbf::detail::gridCellSkippable(v, d, c, skip);
          }
      jumpable = static_cast<double>(n) / (static_cast<double>(res) * res * res);
    }
    std::printf("| %d | %s | %d | %.1f | %.0f | %.0f | %.3f | %.1f %% |\n", trees[i].skipGridDepth,
      budgetName(budgets[i]).c_str(), trees[i].skipGridSparse,
      trees[i].skipGrid.size() * sizeof(uint16_t) / 1024.0, median(wall[i]), median(cpu[i]),
      median(cpu[i]) / base, 100.0 * jumpable);
  }
  std::printf("images the same with every grid: %s\n", same ? "yes" : "NO");
  return same;
}

} // namespace

int main(int argc, char** argv)
{
  std::vector<std::string> files;
  std::string scene;
  std::vector<int> depths = { 5, 6, 7 };
  std::vector<double> budgets = { 0.0, 0.0, 0.0 }; // per depth: sparse within this share
  int reps = 3;
  for (int i = 1; i < argc; ++i)
  {
    if (!std::strcmp(argv[i], "--depths") && i + 1 < argc)
    {
      depths.clear();
      budgets.clear();
      for (const char* s = argv[++i]; *s;)
      {
        depths.push_back(std::atoi(s));
        budgets.push_back(0.0);
        while (*s && *s != ',' && *s != '@')
          ++s;
        if (*s == '@')
        {
          budgets.back() = std::atof(++s);
          while (*s && *s != ',')
            ++s;
        }
        if (*s == ',')
          ++s;
      }
    }
    else if (!std::strcmp(argv[i], "--scene") && i + 1 < argc)
      scene = argv[++i];
    else if (!std::strcmp(argv[i], "--reps") && i + 1 < argc)
      reps = std::max(1, std::min(50, std::atoi(argv[++i])));
    else if (argv[i][0] == '-')
    {
      std::fprintf(stderr, "usage: %s FILE.rbf... [--depths 5,6,7] [--reps N]\n", argv[0]);
      return 2;
    }
    else
      files.push_back(argv[i]);
  }
  if (files.empty())
  {
    std::fprintf(stderr, "usage: %s FILE.rbf... [--depths 5,6,7] [--reps N]\n", argv[0]);
    return 2;
  }
#ifdef _OPENMP
  const int threads = omp_get_max_threads();
#else
  const int threads = 1;
#endif
  std::printf("# SkipGridBenchmark: load, median of %d runs, %d threads\n", reps, threads);
  std::printf("| octree | part | wall s | CPU s |\n|---|---|---|---|\n");
  for (const std::string& path : files)
    loadTable(path, reps);
  std::printf("\n# grids: median of %d builds, %d threads\n", reps, threads);
  std::printf(
    "| octree | nodes | node MiB (renderer's) | depth | budget | sparse depths | build s (wall) | "
    "build CPU s | sparse CPU s | grid KiB | %% of nodes | finest cells invisible above 5 / 10 / "
    "20 %% |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  int ran = 0;
  for (const std::string& path : files)
  {
    rbf::Octree tree;
    std::string err;
    if (!rbf::readOctree(path, tree, 0, &err))
    {
      std::printf("| %s | skipped: %s | | | | | | |\n", path.c_str(), err.c_str());
      continue;
    }
    const double nodeMiB =
      static_cast<double>(rbf::plannedRenderMemory(tree, 0, false).nodes) / 1048576.0;
    for (size_t k = 0; k < depths.size(); ++k)
    {
      const int d = rbf::skipGridDepthFor(tree, depths[k]);
      if (d < 1)
        continue;
      std::vector<double> s, cpu, sparseCpu;
      rbf::Octree t = tree;
      for (int r = 0; r < reps; ++r)
      {
        t = tree;
        const auto t0 = std::chrono::steady_clock::now();
        const double c0 = cpuSeconds();
        if (!rbf::computeSkipGrid(t, d))
          return 1;
        cpu.push_back(cpuSeconds() - c0);
        s.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        const double c1 = cpuSeconds();
        if (budgets[k] > 0.0)
          rbf::sparsifySkipGrid(t, rbf::skipGridBudgetBytes(tree, budgets[k]));
        sparseCpu.push_back(cpuSeconds() - c1);
      }
      const double gridMiB = t.skipGrid.size() * sizeof(uint16_t) / 1048576.0;
      const rbf::OctreeView v = t.view();
      const int res = 1 << d;
      long invisible[3] = { 0, 0, 0 };
      const double fr[3] = { 0.05, 0.10, 0.20 };
      for (int z = 0; z < res; ++z)
        for (int y = 0; y < res; ++y)
          for (int x = 0; x < res; ++x)
          {
            const int c[3] = { x, y, z };
            int from;
            uint32_t clo, chi;
            rbf::skipGridCodes(v.skipGridWindow, rbf::skipGridCell(v, d, c, &from), &clo, &chi);
            const float hi = v.boundLo + static_cast<float>(chi) * v.boundScale;
            for (int j = 0; j < 3; ++j)
              invisible[j] +=
                hi < tree.info.valueMin + fr[j] * (tree.info.valueMax - tree.info.valueMin);
          }
      const double cells = static_cast<double>(res) * res * res;
      std::printf("| %s | %zu | %.2f | %d | %s | %d | %.3f | %.3f | %.4f | %.1f | %.2f | %.1f / "
                  "%.1f / %.1f %% |\n",
        path.substr(path.find_last_of('/') + 1).c_str(), tree.nodes.size(), nodeMiB, d,
        budgetName(budgets[k]).c_str(), t.skipGridSparse, median(s), median(cpu), median(sparseCpu),
        1024.0 * gridMiB, 100.0 * gridMiB / nodeMiB, 100.0 * invisible[0] / cells,
        100.0 * invisible[1] / cells, 100.0 * invisible[2] / cells);
      std::fflush(stdout);
      ++ran;
    }
  }
  if (!scene.empty() && ran > 0)
    return replayScene(scene, files[0], depths, budgets, reps) ? 0 : 1;
  return ran > 0 ? 0 : 1;
}
