// SPDX-License-Identifier: BSD-3-Clause
// Inputs the .rbf format (float32 weights, a float32 reconstruction) cannot represent are
// refused up front with the reason, not fitted into a misleading result: float64 values
// beyond float32's range, and a variation below float32's resolution at the values'
// magnitude. Values just inside both limits are fitted, and their reported error is the one
// measured against the float64 input.
#include "Check.h"
#include "FitTestUtil.h"

#include "rbf/Fit.h"

#include <cfloat>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace
{

/// A smooth field g in [0, 1] on n^3 samples, mapped to offset + scale * g.
std::vector<double> field(int n, double offset, double scale)
{
  std::vector<double> v(static_cast<size_t>(n) * n * n);
  size_t i = 0;
  for (int z = 0; z < n; ++z)
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x, ++i)
      {
        const double g = 0.5 + 0.5 * std::sin(0.4 * x) * std::cos(0.3 * y + 0.2 * z);
        v[i] = offset + scale * g;
      }
  return v;
}

rbf::FitInput inputOf(const std::vector<double>& v, int n)
{
  rbf::FitInput in;
  in.data = v.data();
  in.kind = rbf::ScalarKind::Float64;
  in.dims[0] = in.dims[1] = in.dims[2] = n;
  return in;
}

rbftest::FitOutcome fit(const std::vector<double>& v, int n)
{
  rbf::FitParameters p;
  p.thresholdMode = rbf::ThresholdMode::GlobalRMS;
  p.threshold = 0.02;
  return rbftest::runFit(inputOf(v, n), p, rbf::FitControl());
}

} // namespace

int main()
{
  const int n = 16;
  // 1. Values near 1e300: beyond float32's largest value.
  {
    const rbftest::FitOutcome o = fit(field(n, 0.0, 1e300), n);
    std::printf("1e300: ok %d, '%s'\n", o.ok, o.err.c_str());
    RBF_CHECK(!o.ok);
    RBF_CHECK(o.err.find("float32") != std::string::npos);
    RBF_CHECK(o.err.find("exceed") != std::string::npos);
    RBF_CHECK(o.tree.nodes.empty());
    const rbftest::FitOutcome neg = fit(field(n, -1e300, 1.0), n);
    RBF_CHECK(!neg.ok && neg.err.find("float32") != std::string::npos);
  }
  // 2. Variation below float32's resolution at the values' magnitude (1 + 1e-12 g: distinct
  //    float64 values, one float32 value).
  {
    const rbftest::FitOutcome o = fit(field(n, 1.0, 1e-12), n);
    std::printf("1 + 1e-12 g: ok %d, '%s'\n", o.ok, o.err.c_str());
    RBF_CHECK(!o.ok);
    RBF_CHECK(o.err.find("float32") != std::string::npos);
    RBF_CHECK(o.err.find("resolution") != std::string::npos);
  }
  // 2b. 1 + 1e-30 g is 1.0 in float64 already: a constant volume, reproduced exactly by one
  //     node (its true error against the input is 0).
  {
    const std::vector<double> v = field(n, 1.0, 1e-30);
    const rbftest::FitOutcome o = fit(v, n);
    RBF_CHECK(o.ok && o.tree.nodes.size() == 1);
    if (o.ok)
    {
      double rms, mx;
      const int dims[3] = { n, n, n };
      rbftest::independentError(o.tree, v.data(), dims, 8, rms, mx);
      std::printf("1 + 1e-30 g: %zu RBF, RMS %g %%, independent max |error| %g\n",
        o.tree.nodes.size(), o.tree.info.results.rmsPercent, mx);
      RBF_CHECK(mx == 0.0);
      RBF_CHECK(o.tree.info.results.rmsPercent == 0.0);
    }
  }
  // 3. Just inside: large values (1e37) and a variation of a few hundred float32 steps
  //    (1 + 1e-5 g) are fitted; the reported RMS is the error against the float64 input.
  const double cases[2][2] = { { 0.0, 1e37 }, { 1.0, 1e-5 } };
  for (const auto& c : cases)
  {
    const std::vector<double> v = field(n, c[0], c[1]);
    const rbftest::FitOutcome o = fit(v, n);
    RBF_CHECK(o.ok);
    if (!o.ok)
    {
      std::printf("offset %g scale %g: %s\n", c[0], c[1], o.err.c_str());
      continue;
    }
    double rms, mx;
    const int dims[3] = { n, n, n };
    rbftest::independentError(o.tree, v.data(), dims, 8, rms, mx);
    const double range = o.tree.info.valueMax - o.tree.info.valueMin;
    std::printf("offset %g scale %g: %zu RBFs, RMS %.4f %% (independent %.4f %%)\n", c[0], c[1],
      o.tree.nodes.size(), o.tree.info.results.rmsPercent, 100.0 * rms / range);
    RBF_CHECK(std::isfinite(o.tree.info.results.rmsPercent));
    RBF_CHECK_NEAR(o.tree.info.results.rmsPercent, 100.0 * rms / range,
      1e-6 * std::max(1.0, o.tree.info.results.rmsPercent));
  }
  return RBF_TEST_RESULT();
}
