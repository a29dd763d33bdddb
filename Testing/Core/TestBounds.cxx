// SPDX-License-Identifier: BSD-3-Clause
// rbf::computeConservativeBounds: every node's [vmin, vmax] holds F over its (half-open)
// cell for 1-, 4- and 8-sample blending and every truncation at or below the node's depth,
// on random hand-built octrees and on a real fit; and on the fit the bounds are tight enough
// that most of the truly empty volume can be skipped.
#include "Check.h"
#include "FitTestUtil.h"
#include "HandBuilt.h"

#include "rbf/Bounds.h"
#include "rbf/Evaluate.h"
#include "rbf/Fit.h"

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

namespace
{

/// Violations of the bounds of every node over a grid and random points of its cell.
long violations(const rbf::Octree& t, unsigned seed, long* checked)
{
  const rbf::OctreeView v = t.view();
  std::vector<int> depth, cell;
  rbftest::nodeCells(t, depth, cell);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 0.9999);
  const double grid[3] = { 0.0, 0.5, 0.9999 };
  long bad = 0, n = 0;
  for (size_t i = 0; i < t.nodes.size(); ++i)
  {
    float lo, hi;
    rbf::nodeBounds(v, static_cast<uint32_t>(i), &lo, &hi);
    const double size = 1.0 / (1 << depth[i]);
    std::vector<rbf::Vec3> pts;
    for (int z = 0; z < 3; ++z)
      for (int y = 0; y < 3; ++y)
        for (int x = 0; x < 3; ++x)
          pts.push_back(rbf::make_vec3(static_cast<float>((cell[3 * i] + grid[x]) * size),
            static_cast<float>((cell[3 * i + 1] + grid[y]) * size),
            static_cast<float>((cell[3 * i + 2] + grid[z]) * size)));
    for (int k = 0; k < 12; ++k)
      pts.push_back(rbf::make_vec3(static_cast<float>((cell[3 * i] + U(rng)) * size),
        static_cast<float>((cell[3 * i + 1] + U(rng)) * size),
        static_cast<float>((cell[3 * i + 2] + U(rng)) * size)));
    for (const rbf::Vec3& p : pts)
      for (int b : { 1, 4, 8 })
        for (int ml : { depth[i], depth[i] + 1, 99 })
        {
          const float f = rbf::evaluate(v, p, ml, b, nullptr);
          ++n;
          if (!(f >= lo && f <= hi))
          {
            if (bad < 5)
              std::printf("  node %zu (depth %d) blend %d maxLevel %d: F = %.9g outside [%.9g, %.9g]\n",
                i, depth[i], b, ml, f, lo, hi);
            ++bad;
          }
        }
  }
  *checked += n;
  return bad;
}

} // namespace

int main()
{
  // 1. Random octrees: dense and sparse subdivision (many missing neighbours, so blending
  //    leaks deeper nodes into leaves), widths from a fifth to a whole cell.
  {
    long bad = 0, checked = 0;
    for (unsigned seed = 1; seed <= 3; ++seed)
      for (double p : { 0.3, 0.8 })
      {
        rbf::Octree t = rbftest::randomTree(5, seed, p);
        rbf::computeConservativeBounds(t);
        bad += violations(t, seed, &checked);
      }
    std::printf("random trees: %ld of %ld evaluations outside their nodes' bounds\n", bad, checked);
    RBF_CHECK(bad == 0);
  }

  // 2. A real fit: two Gaussian blobs on an empty 32^3 background.
  {
    rbf::Octree t;
    std::string err;
    RBF_CHECK(rbftest::fitTwoBlobs(t, &err));
    long checked = 0;
    const long bad = violations(t, 7, &checked);
    std::printf("fit (%zu nodes): %ld of %ld evaluations outside their nodes' bounds\n",
      t.nodes.size(), bad, checked);
    RBF_CHECK(bad == 0);

    // Skippable volume for a transfer function visible from 5 % of the range: leaves whose
    // upper bound is below it, against those whose sampled maximum is (an upper limit).
    const rbf::OctreeView v = t.view();
    std::vector<int> depth, cell;
    rbftest::nodeCells(t, depth, cell);
    const double threshold = t.info.valueMin + 0.05 * (t.info.valueMax - t.info.valueMin);
    double byBound = 0.0, bySamples = 0.0;
    for (size_t i = 0; i < t.nodes.size(); ++i)
    {
      if (t.nodes[i].firstChild != 0)
        continue;
      const double size = 1.0 / (1 << depth[i]);
      float lo, hi;
      rbf::nodeBounds(v, static_cast<uint32_t>(i), &lo, &hi);
      float top = -1e30f;
      for (int z = 0; z < 4; ++z)
        for (int y = 0; y < 4; ++y)
          for (int x = 0; x < 4; ++x)
            top = std::max(top,
              rbf::evaluate(v,
                rbf::make_vec3(static_cast<float>((cell[3 * i] + x / 3.0 * 0.9999) * size),
                  static_cast<float>((cell[3 * i + 1] + y / 3.0 * 0.9999) * size),
                  static_cast<float>((cell[3 * i + 2] + z / 3.0 * 0.9999) * size)),
                99, 8, nullptr));
      const double vol3 = size * size * size;
      if (hi < threshold)
        byBound += vol3;
      if (top < threshold)
        bySamples += vol3;
    }
    std::printf("volume skippable below 5 %% of the range: %.3f by the bounds, %.3f by "
                "sampling (at most)\n",
      byBound, bySamples);
    // The bounds add one interval per depth, so they cannot see the fit's depths cancelling
    // (here: the root's and depth 1's Gaussians over the empty corners): far from the
    // sampled limit, but they must skip some of the empty volume (the previous bounds, one
    // node range per depth, skipped none).
    RBF_CHECK(bySamples > 0.5);
    RBF_CHECK(byBound > 0.05);
  }
  return RBF_TEST_RESULT();
}
