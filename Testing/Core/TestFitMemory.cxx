// SPDX-License-Identifier: BSD-3-Clause
// The fitter's two memory layouts (rbf::FitControl::Memory) must give the same fit: with a
// running float reconstruction of every sample (Reconstruction) or without any
// whole-volume array, every error pass evaluating F_{0..d} from scratch and a last pass
// evaluating F on every sample for the whole-volume error (Low). Checked here: the same
// nodes byte for byte, the same reported RMS and max (bit for bit), the same number of fits,
// for every threshold mode, blend 1/4/8, 1 and 2 threads, with and without the
// subset-proved subdivisions (FitControl::subsetProofs off); the reported RMS and max against an
// independent truth (F from the shared evaluator at every input sample, errors summed in
// double here); Auto keeping the reconstruction for small volumes; abort during the last
// pass.
#include "Check.h"
#include "FitTestUtil.h"

#include "rbf/Evaluate.h"
#include "rbf/Fit.h"
#include "rbf/Octree.h"

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

namespace
{

using rbftest::FitOutcome;
using rbftest::independentError;

FitOutcome run(const rbf::FitInput& in, const rbf::FitParameters& p, rbf::FitControl::Memory m,
  int threads, bool subset = true)
{
  rbf::FitControl c;
  c.threads = threads;
  c.memory = m;
  return rbftest::runFit(in, p, c, subset);
}

bool same(const FitOutcome& a, const FitOutcome& b)
{
  return a.ok == b.ok && rbftest::sameNodes(a.tree, b.tree) &&
    a.tree.info.results.rmsPercent == b.tree.info.results.rmsPercent &&
    a.tree.info.results.maxPercent == b.tree.info.results.maxPercent &&
    a.report.rmsAbsolute == b.report.rmsAbsolute && a.report.maxAbsolute == b.report.maxAbsolute &&
    a.report.passes == b.report.passes && a.tree.info.boundLo == b.tree.info.boundLo &&
    a.tree.info.boundHi == b.tree.info.boundHi;
}

template <class T>
void compare(const char* name, const std::vector<T>& v, rbf::ScalarKind kind, const int dims[3],
  rbf::ThresholdMode mode, double threshold, int blend)
{
  rbf::FitInput in;
  in.data = v.data();
  in.kind = kind;
  for (int a = 0; a < 3; ++a)
    in.dims[a] = dims[a];
  rbf::FitParameters p;
  p.thresholdMode = mode;
  p.threshold = threshold;
  p.blend = blend;
  typedef rbf::FitControl::Memory M;
  const FitOutcome rec = run(in, p, M::Reconstruction, 2);
  const FitOutcome low = run(in, p, M::Low, 2);
  const FitOutcome low1 = run(in, p, M::Low, 1);
  const FitOutcome lowFull = run(in, p, M::Low, 2, false);
  const FitOutcome aut = run(in, p, M::Auto, 2);
  RBF_CHECK(!rec.report.lowMemory);
  RBF_CHECK(low.report.lowMemory);
  // Auto: Low only from FitControl::AutoLowSamples samples on (these volumes are smaller).
  RBF_CHECK(!aut.report.lowMemory);
  const bool s = same(rec, low);
  RBF_CHECK(s);
  RBF_CHECK(same(low, low1));
  RBF_CHECK(same(low, lowFull));
  RBF_CHECK(same(low, aut));
  if (!rec.ok || !low.ok)
  {
    std::printf("%s: mode %d threshold %g blend %d: not fitted (%s / %s)\n", name,
      static_cast<int>(mode), threshold, blend, rec.err.c_str(), low.err.c_str());
    return;
  }
  double rms, mx;
  independentError(low.tree, v.data(), dims, blend, rms, mx);
  const double range = low.tree.info.valueMax - low.tree.info.valueMin;
  RBF_CHECK_NEAR(low.tree.info.results.rmsPercent, 100 * rms / range, 1e-6);
  RBF_CHECK_NEAR(low.report.rmsAbsolute, rms, 1e-6 * range);
  RBF_CHECK(low.report.maxAbsolute == mx); // a max: the same floats give the same value
  std::printf("%s: mode %d threshold %g blend %d: %zu RBFs, RMS %.4f%% (truth %.4f%%), "
              "max %.3f%%, %d fits, %s\n",
    name, static_cast<int>(mode), threshold, blend, low.tree.nodes.size(),
    low.tree.info.results.rmsPercent, 100 * rms / range, low.tree.info.results.maxPercent,
    low.report.passes, s ? "identical" : "DIFFERENT");
}

/// Smooth waves, blobs and a hard-edged ball on a non-cubic grid.
double field(int x, int y, int z, const int dims[3])
{
  const double u = (x + 0.5) / dims[0], w = (y + 0.5) / dims[1], t = (z + 0.5) / dims[2];
  double f = 40 * std::sin(6.1 * u) * std::cos(4.3 * w) + 25 * std::sin(5.0 * t + 0.4);
  f += 60 * std::exp(-((u - 0.3) * (u - 0.3) + (w - 0.6) * (w - 0.6) + (t - 0.5) * (t - 0.5)) / 0.004);
  f -= 45 * std::exp(-((u - 0.7) * (u - 0.7) + (w - 0.2) * (w - 0.2)) / 0.01 - (t - 0.3) * (t - 0.3) / 0.05);
  if ((u - 0.6) * (u - 0.6) + (w - 0.7) * (w - 0.7) + (t - 0.6) * (t - 0.6) < 0.02)
    f += 30;
  return f;
}

} // namespace

int main()
{
  // Small volumes: the test also runs under ASan/UBSan in a Debug build.
  // 8-bit input (the case the low-memory mode is for), non-cubic, with some noise.
  {
    const int dims[3] = { 46, 40, 34 };
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> U(-3, 3);
    std::vector<uint8_t> v(static_cast<size_t>(dims[0]) * dims[1] * dims[2]);
    size_t k = 0;
    for (int z = 0; z < dims[2]; ++z)
      for (int y = 0; y < dims[1]; ++y)
        for (int x = 0; x < dims[0]; ++x, ++k)
          v[k] = static_cast<uint8_t>(
            std::min(255.0, std::max(0.0, std::round(120 + field(x, y, z, dims) + U(rng)))));
    for (int blend : { 1, 4, 8 })
      compare("uint8", v, rbf::ScalarKind::UInt8, dims, rbf::ThresholdMode::NodeRMS, 0.025, blend);
    compare("uint8", v, rbf::ScalarKind::UInt8, dims, rbf::ThresholdMode::GlobalRMS, 0.015, 8);
    compare("uint8", v, rbf::ScalarKind::UInt8, dims, rbf::ThresholdMode::GlobalRMS, 0.02, 4);
    compare("uint8", v, rbf::ScalarKind::UInt8, dims, rbf::ThresholdMode::MaxAbsolute, 0.25, 8);
  }
  // Float input, a 32^3 cube.
  {
    const int dims[3] = { 32, 32, 32 };
    std::vector<float> v(static_cast<size_t>(dims[0]) * dims[1] * dims[2]);
    size_t k = 0;
    for (int z = 0; z < dims[2]; ++z)
      for (int y = 0; y < dims[1]; ++y)
        for (int x = 0; x < dims[0]; ++x, ++k)
          v[k] = static_cast<float>(field(x, y, z, dims));
    for (int blend : { 1, 4, 8 })
      compare("float", v, rbf::ScalarKind::Float32, dims, rbf::ThresholdMode::NodeRMS, 0.02, blend);
    compare("float", v, rbf::ScalarKind::Float32, dims, rbf::ThresholdMode::GlobalRMS, 0.01, 8);
    compare("float", v, rbf::ScalarKind::Float32, dims, rbf::ThresholdMode::MaxAbsolute, 0.2, 1);
  }
  // Abort during the low-memory mode's last pass (the whole-volume error): no octree.
  {
    const int dims[3] = { 32, 32, 32 };
    std::vector<uint8_t> v(32 * 32 * 32);
    for (size_t i = 0; i < v.size(); ++i)
      v[i] = static_cast<uint8_t>((i * 37) % 251);
    rbf::FitInput in;
    in.data = v.data();
    in.kind = rbf::ScalarKind::UInt8;
    std::memcpy(in.dims, dims, sizeof(dims));
    rbf::FitParameters p;
    std::atomic<bool> stop(false);
    bool sawError = false;
    rbf::FitControl c;
    c.memory = rbf::FitControl::Memory::Low;
    c.abort = &stop;
    c.progress = [&](double, const char* phase) {
      if (std::strcmp(phase, "error") == 0)
      {
        sawError = true;
        stop = true;
      }
    };
    rbf::Octree t;
    std::string err;
    RBF_CHECK(!rbf::fitOctree(in, p, t, &err, c));
    RBF_CHECK(sawError);
    RBF_CHECK(t.nodes.empty());
  }
  return RBF_TEST_RESULT();
}
