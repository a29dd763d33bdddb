// SPDX-License-Identifier: BSD-3-Clause
// A float64 evaluation of the octree's function for many points: the definition of
// HandBuilt.h's referenceValue (every node tested against the point), but visiting only the
// nodes that can contribute (at each depth the point's own cell and, blending, its neighbour
// on each axis), found through a (depth, cell) table. It shares no code with rbf::evaluate;
// agreeWithBruteForce checks it against referenceValue itself.
#pragma once

#include "HandBuilt.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>
#include <vector>

namespace rbftest
{

class Reference64
{
public:
  explicit Reference64(const rbf::Octree& t)
    : tree_(t)
  {
    nodeCells(t, depth_, cell_);
    for (size_t i = 0; i < t.nodes.size(); ++i)
      index_[key(depth_[i], &cell_[3 * i])] = i;
    levels_ = t.levels();
  }

  /// f at u (clamped to the unit cube), depths 0..maxLevel, blend 1, 4 or 8.
  double value(const double u0[3], int maxLevel, int blend) const
  {
    double u[3];
    for (int a = 0; a < 3; ++a)
      u[a] = std::min(1.0, std::max(0.0, u0[a]));
    double sum = 0;
    for (int d = 0; d < levels_ && d <= maxLevel; ++d)
      sum += depthValue(u, d, blend);
    return sum;
  }

  /// Largest |value - referenceValue| over n random points (should be ~1e-12).
  double agreeWithBruteForce(int n, unsigned seed, int blend) const
  {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> U(0.0, 1.0);
    double worst = 0;
    for (int i = 0; i < n; ++i)
    {
      double u[3] = { U(rng), U(rng), U(rng) };
      worst = std::max(worst, std::fabs(value(u, 99, blend) - referenceValue(tree_, u, 99, blend)));
    }
    return worst;
  }

private:
  static unsigned long long key(int d, const int c[3])
  {
    return (static_cast<unsigned long long>(d) << 60) | (static_cast<unsigned long long>(c[0]) << 40) |
      (static_cast<unsigned long long>(c[1]) << 20) | static_cast<unsigned long long>(c[2]);
  }

  double depthValue(const double u[3], int d, int blend) const
  {
    const int res = 1 << d;
    int own[3], nbr[3];
    double ownW[3], nbrW[3];
    for (int a = 0; a < 3; ++a)
    {
      const double c = u[a] * res;
      own[a] = std::min(res - 1, std::max(0, static_cast<int>(std::floor(c))));
      const double dd = c - own[a] - 0.5;
      nbr[a] = dd >= 0 ? own[a] + 1 : own[a] - 1;
      const double h = std::min(0.5, std::fabs(dd));
      const double s = (blend != 1 && nbr[a] >= 0 && nbr[a] < res) ? 2 * h * h : 0.0;
      ownW[a] = 1 - s;
      nbrW[a] = s;
    }
    double sum = 0;
    for (int m = 0; m < 8; ++m)
    {
      int c[3], nbrAxes = 0;
      double w = 1;
      bool usable = true;
      for (int a = 0; a < 3; ++a)
      {
        const bool side = (m >> a) & 1;
        if (side && !(nbrW[a] > 0))
          usable = false;
        c[a] = side ? nbr[a] : own[a];
        w *= side ? nbrW[a] : ownW[a];
        nbrAxes += side;
      }
      if (!usable)
        continue;
      auto it = index_.find(key(d, c));
      if (it == index_.end())
        continue;
      if (blend == 1)
        w = 1;
      if (blend == 4)
      {
        if (nbrAxes > 1)
          continue;
        w /= ownW[0] * ownW[1] * ownW[2] + nbrW[0] * ownW[1] * ownW[2] +
          ownW[0] * nbrW[1] * ownW[2] + ownW[0] * ownW[1] * nbrW[2];
      }
      const size_t i = it->second;
      const rbf::PackedNode& nd = tree_.nodes[i];
      double r2 = 0;
      for (int a = 0; a < 3; ++a)
      {
        const double mu = (cell_[3 * i + a] + nd.mu[a] / 256.0) / res;
        const double q = (u[a] - mu) / nd.sigma[a];
        r2 += q * q;
      }
      sum += w * (nd.w0 + nd.w1 * std::exp(-0.5 * r2));
    }
    return sum;
  }

  const rbf::Octree& tree_;
  std::vector<int> depth_, cell_;
  std::unordered_map<unsigned long long, size_t> index_;
  int levels_ = 0;
};

} // namespace rbftest
