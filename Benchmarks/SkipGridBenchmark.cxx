// SPDX-License-Identifier: BSD-3-Clause
// The skip grid (rbf::computeSkipGrid) of fitted octrees: per finest depth, the median time
// to make it (from the node bounds stored in the file, as the mapper does once per input),
// its size against the node bytes, and how many of its finest cells are invisible for a
// visible range starting at 5, 10 and 20 % of the data range (the skipping it buys).
//
//   SkipGridBenchmark FILE.rbf... [--depths 5,6,7] [--reps N]
//
// FILE.rbf: e.g. RenderBenchmark's cached fits (/tmp/rbf-bench/unc256.rbf). Threads: OpenMP's
// default (OMP_NUM_THREADS). VTK-free.
#include "rbf/Bounds.h"
#include "rbf/FileFormat.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

int main(int argc, char** argv)
{
  std::vector<std::string> files;
  std::vector<int> depths = { 5, 6, 7 };
  int reps = 3;
  for (int i = 1; i < argc; ++i)
  {
    if (!std::strcmp(argv[i], "--depths") && i + 1 < argc)
    {
      depths.clear();
      for (const char* s = argv[++i]; *s;)
      {
        depths.push_back(std::atoi(s));
        while (*s && *s != ',')
          ++s;
        if (*s == ',')
          ++s;
      }
    }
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
  std::printf("# SkipGridBenchmark: median of %d builds, %d threads\n", reps, threads);
  std::printf("| octree | nodes | node MiB | depth | build s | grid MiB | %% of nodes | "
              "finest cells invisible above 5 / 10 / 20 %% |\n|---|---|---|---|---|---|---|---|\n");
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
    const double nodeMiB = tree.nodes.size() * sizeof(rbf::PackedNode) / 1048576.0;
    for (int wanted : depths)
    {
      const int d = rbf::skipGridDepthFor(tree, wanted);
      if (d < 1)
        continue;
      std::vector<double> s;
      rbf::Octree t = tree;
      for (int r = 0; r < reps; ++r)
      {
        t.skipGrid.clear();
        t.skipGridDepth = -1;
        const auto t0 = std::chrono::steady_clock::now();
        if (!rbf::computeSkipGrid(t, d))
          return 1;
        s.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      }
      std::sort(s.begin(), s.end());
      const double gridMiB = t.skipGrid.size() * sizeof(uint32_t) / 1048576.0;
      const rbf::OctreeView v = t.view();
      const size_t first = rbf::skipGridOffset(d), cells = rbf::skipGridOffset(d + 1) - first;
      long invisible[3] = { 0, 0, 0 };
      const double fr[3] = { 0.05, 0.10, 0.20 };
      for (size_t c = 0; c < cells; ++c)
      {
        const float hi = v.boundLo + static_cast<float>(t.skipGrid[first + c] >> 16) * v.boundScale;
        for (int k = 0; k < 3; ++k)
          invisible[k] += hi < tree.info.valueMin + fr[k] * (tree.info.valueMax - tree.info.valueMin);
      }
      std::printf("| %s | %zu | %.2f | %d | %.3f | %.2f | %.1f | %.1f / %.1f / %.1f %% |\n",
        path.substr(path.find_last_of('/') + 1).c_str(), tree.nodes.size(), nodeMiB, d,
        s[s.size() / 2], gridMiB, 100.0 * gridMiB / nodeMiB, 100.0 * invisible[0] / cells,
        100.0 * invisible[1] / cells, 100.0 * invisible[2] / cells);
      std::fflush(stdout);
      ++ran;
    }
  }
  return ran > 0 ? 0 : 1;
}
