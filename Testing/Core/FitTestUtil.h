// SPDX-License-Identifier: BSD-3-Clause
// What the fitter tests share: one fit with its outcome (subset-proved subdivisions on or
// off through RBF_FIT_NO_SUBSET), node-for-node comparison, and the independent error of a
// fitted octree against its input (float64, through the shared evaluator).
#pragma once

#include "rbf/Evaluate.h"
#include "rbf/Fit.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <string>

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
  if (subset)
    unsetenv("RBF_FIT_NO_SUBSET");
  else
    setenv("RBF_FIT_NO_SUBSET", "1", 1);
  FitOutcome o;
  o.ok = rbf::fitOctree(in, p, o.tree, &o.err, control, &o.report);
  unsetenv("RBF_FIT_NO_SUBSET");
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

} // namespace rbftest
