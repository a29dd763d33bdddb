// SPDX-License-Identifier: BSD-3-Clause
// What the fitter tests share: one fit with its outcome (subset-proved subdivisions on or
// off through FitControl::subsetProofs), node-for-node comparison, and the independent error of a
// fitted octree against its input (float64, through the shared evaluator).
#pragma once

#include "rbf/Evaluate.h"
#include "rbf/Fit.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace rbftest
{

struct FitOutcome
{
  bool ok = false;
  rbf::Octree tree;
  rbf::FitReport report;
  std::string err;
};

inline FitOutcome runFit(const rbf::FitInput& in, const rbf::FitParameters& p,
  const rbf::FitControl& control, bool subset = true)
{
  rbf::FitControl c = control;
  c.subsetProofs = subset;
  FitOutcome o;
  o.ok = rbf::fitOctree(in, p, o.tree, &o.err, c, &o.report);
  return o;
}

/// The same nodes, byte for byte.
inline bool sameNodes(const rbf::Octree& a, const rbf::Octree& b)
{
  return a.nodes.size() == b.nodes.size() &&
    (a.nodes.empty() ||
      std::memcmp(a.nodes.data(), b.nodes.data(), a.nodes.size() * sizeof(rbf::PackedNode)) == 0);
}

/// RMS and max |F - input| over the input samples, F from the shared evaluator (what the
/// sampler computes), accumulated in double here.
template <class T>
void independentError(const rbf::Octree& t, const T* v, const int dims[3], int blend,
  double& rms, double& mx)
{
  const rbf::OctreeView view = t.view();
  const double N = t.cubeSide();
  double sse = 0;
  mx = 0;
  size_t i = 0;
  for (int z = 0; z < dims[2]; ++z)
    for (int y = 0; y < dims[1]; ++y)
      for (int x = 0; x < dims[0]; ++x, ++i)
      {
        rbf::Vec3 u = rbf::make_vec3(static_cast<float>((x + 0.5) / N),
          static_cast<float>((y + 0.5) / N), static_cast<float>((z + 0.5) / N));
        double e = static_cast<double>(rbf::evaluate(view, u, 99, blend, nullptr)) -
          static_cast<double>(v[i]);
        sse += e * e;
        mx = std::max(mx, std::fabs(e));
      }
  rms = std::sqrt(sse / static_cast<double>(i));
}

/// Two Gaussian blobs (peaks 100 and 60) on an empty n^3 background, x fastest: a small
/// real fit with empty space around it (what the bounds tests fit).
inline std::vector<float> twoBlobVolume(int n = 32)
{
  std::vector<float> vol(static_cast<size_t>(n) * n * n);
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x)
      {
        auto g = [&](double cx, double cy, double cz, double s) {
          const double dx = x - cx, dy = y - cy, dz = z - cz;
          return std::exp(-(dx * dx + dy * dy + dz * dz) / (2 * s * s));
        };
        vol[(static_cast<size_t>(z) * n + y) * n + x] =
          static_cast<float>(100.0 * g(11, 12, 14, 3.5) + 60.0 * g(21, 20, 18, 2.5));
      }
  return vol;
}

/// twoBlobVolume(32) fitted to a per-node error of 1 %; false (and err) if the fit fails.
inline bool fitTwoBlobs(rbf::Octree& t, std::string* err)
{
  const int n = 32;
  const std::vector<float> vol = twoBlobVolume(n);
  rbf::FitInput in;
  in.data = vol.data();
  in.kind = rbf::ScalarKind::Float32;
  in.dims[0] = in.dims[1] = in.dims[2] = n;
  rbf::FitParameters par;
  par.threshold = 0.01;
  return rbf::fitOctree(in, par, t, err);
}

} // namespace rbftest
