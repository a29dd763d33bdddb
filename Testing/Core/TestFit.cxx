// SPDX-License-Identifier: BSD-3-Clause
// The fitter against independent truths: analytic Gaussians (recovered parameters, fit
// accuracy), the reconstruction's RMS / max error recomputed here sample by sample with
// the shared evaluator and with the float64 reference of HandBuilt.h, constant and noise
// volumes, padding (non-cubic dims), every scalar type, determinism across thread counts,
// bad input and abort.
#include "Check.h"
#include "FitTestUtil.h"
#include "HandBuilt.h"

#include "rbf/Evaluate.h"
#include "rbf/Fit.h"

#include <array>
#include <atomic>
#include <limits>
#include <cstdlib>
#include <cstring>
#include <random>
#include <vector>

namespace
{

struct Blob
{
  double a, c[3], s[3];
};

/// Samples of sum of blobs at u = (i + 0.5) / N (the convention of Octree.h).
std::vector<float> blobs(const int dims[3], int N, const std::vector<Blob>& b, double offset = 0)
{
  std::vector<float> v(static_cast<size_t>(dims[0]) * dims[1] * dims[2]);
  size_t i = 0;
  for (int z = 0; z < dims[2]; ++z)
    for (int y = 0; y < dims[1]; ++y)
      for (int x = 0; x < dims[0]; ++x, ++i)
      {
        double u[3] = { (x + 0.5) / N, (y + 0.5) / N, (z + 0.5) / N };
        double f = offset;
        for (const Blob& g : b)
        {
          double r2 = 0;
          for (int a = 0; a < 3; ++a)
            r2 += (u[a] - g.c[a]) * (u[a] - g.c[a]) / (g.s[a] * g.s[a]);
          f += g.a * std::exp(-0.5 * r2);
        }
        v[i] = static_cast<float>(f);
      }
  return v;
}

rbf::FitInput inputOf(const std::vector<float>& v, const int dims[3])
{
  rbf::FitInput in;
  in.data = v.data();
  in.kind = rbf::ScalarKind::Float32;
  for (int a = 0; a < 3; ++a)
    in.dims[a] = dims[a];
  return in;
}

using rbftest::independentError;

bool sameTree(const rbf::Octree& a, const rbf::Octree& b)
{
  return rbftest::sameNodes(a, b) && a.info.results.rmsPercent == b.info.results.rmsPercent &&
    a.info.results.maxPercent == b.info.results.maxPercent && a.info.boundLo == b.info.boundLo &&
    a.info.boundHi == b.info.boundHi;
}

} // namespace

int main()
{
  // 1. One Gaussian on a 2^3 volume (the root's own level is the data): the root recovers
  //    the centre (to the sample), the widths (5 %) and the weight (2 %).
  {
    const int dims[3] = { 2, 2, 2 };
    Blob g{ 5.0, { 0.25, 0.75, 0.25 }, { 0.3, 0.45, 0.6 } };
    std::vector<float> v = blobs(dims, 2, { g });
    rbf::FitParameters p;
    p.threshold = 0.5;
    rbf::Octree t;
    std::string err;
    RBF_CHECK(rbf::fitOctree(inputOf(v, dims), p, t, &err));
    RBF_CHECK(t.nodes.size() == 1);
    const rbf::PackedNode& n = t.nodes[0];
    for (int a = 0; a < 3; ++a)
    {
      RBF_CHECK_NEAR(rbf::dequantizeCentre(n.mu[a]), g.c[a], 1e-9);
      RBF_CHECK_NEAR(n.sigma[a], g.s[a], 0.05 * g.s[a]);
    }
    RBF_CHECK_NEAR(n.w1, g.a, 0.02 * g.a);
    RBF_CHECK_NEAR(n.w0, 0.0, 0.02 * g.a);
    std::printf("root: w0 %.4g w1 %.4g sigma %.4g %.4g %.4g\n", n.w0, n.w1, n.sigma[0], n.sigma[1], n.sigma[2]);
  }

  // 3. A few separated Gaussians on 64^3 fitted under 0.5 % RMS (global RMS target), and
  //    the reported RMS / max equal the ones recomputed from the evaluator here.
  const int d64[3] = { 64, 64, 64 };
  const std::vector<Blob> four = { { 100, { 0.3, 0.3, 0.3 }, { 0.06, 0.08, 0.05 } },
    { -60, { 0.7, 0.35, 0.6 }, { 0.1, 0.05, 0.07 } }, { 80, { 0.4, 0.7, 0.7 }, { 0.04, 0.04, 0.09 } },
    { 50, { 0.75, 0.75, 0.25 }, { 0.07, 0.1, 0.06 } } };
  std::vector<float> v64 = blobs(d64, 64, four, 10.0);
  {
    rbf::FitParameters p;
    p.thresholdMode = rbf::ThresholdMode::GlobalRMS;
    p.threshold = 0.004;
    rbf::Octree t;
    rbf::FitReport rep;
    std::string err;
    RBF_CHECK(rbf::fitOctree(inputOf(v64, d64), p, t, &err, rbf::FitControl(), &rep));
    double rms, mx;
    independentError(t, v64.data(), d64, 8, rms, mx);
    const double range = t.info.valueMax - t.info.valueMin;
    std::printf("4 blobs 64^3: %zu RBFs, %d levels, %d passes, RMS %.4f%% (independent %.4f%%), max %.4f%%\n",
      t.nodes.size(), t.levels(), rep.passes, t.info.results.rmsPercent, 100 * rms / range,
      t.info.results.maxPercent);
    RBF_CHECK(t.info.results.rmsPercent < 0.5);
    RBF_CHECK(t.info.results.rmsPercent <= 0.4 + 1e-9);
    RBF_CHECK_NEAR(t.info.results.rmsPercent, 100 * rms / range, 1e-6);
    RBF_CHECK_NEAR(t.info.results.maxPercent, 100 * mx / range, 1e-5);
    RBF_CHECK(t.nodes.size() < 64 * 64 * 64 / 8); // far from full refinement
    RBF_CHECK(t.validate().empty());

    // Determinism: 1 and 2 threads give the same bits.
    rbf::Octree t1, t2;
    rbf::FitControl c1, c2;
    c1.threads = 1;
    c2.threads = 2;
    RBF_CHECK(rbf::fitOctree(inputOf(v64, d64), p, t1, nullptr, c1));
    RBF_CHECK(rbf::fitOctree(inputOf(v64, d64), p, t2, nullptr, c2));
    RBF_CHECK(sameTree(t1, t2));
    RBF_CHECK(sameTree(t, t1));
    // Later fits of the global-RMS search resume from a shared prefix: the same tree as
    // fitting every pass from the root.
    rbf::FitControl fromRoot;
    fromRoot.resumeSearch = false;
    rbf::Octree t3;
    RBF_CHECK(rbf::fitOctree(inputOf(v64, d64), p, t3, nullptr, fromRoot));
    RBF_CHECK(sameTree(t, t3));
  }

  // 4. Every blend mode and width method, on non-cubic dims with padding on every axis: the
  //    reported error is the evaluator's, and a float64 reference (HandBuilt.h, no shared
  //    code) agrees at a subset of samples.
  {
    const int dims[3] = { 37, 20, 9 };
    std::vector<float> v = blobs(dims, 64, { { 50, { 0.2, 0.15, 0.05 }, { 0.1, 0.05, 0.03 } },
                                             { 30, { 0.45, 0.2, 0.1 }, { 0.05, 0.1, 0.05 } } });
    for (int blend : { 1, 4, 8 })
      for (rbf::WidthMethod wm : { rbf::WidthMethod::MLE, rbf::WidthMethod::Iterative, rbf::WidthMethod::Isotropic })
      {
        rbf::FitParameters p;
        p.blend = static_cast<uint32_t>(blend);
        p.widthMethod = wm;
        p.threshold = 0.01;
        rbf::Octree t;
        std::string err;
        bool ok = rbf::fitOctree(inputOf(v, dims), p, t, &err);
        RBF_CHECK(ok);
        if (!ok)
          continue;
        double rms, mx;
        independentError(t, v.data(), dims, blend, rms, mx);
        const double range = t.info.valueMax - t.info.valueMin;
        std::printf("37x20x9 blend %d width %d: %zu RBFs, RMS %.4f%% (independent %.4f%%)\n", blend,
          static_cast<int>(wm), t.nodes.size(), t.info.results.rmsPercent, 100 * rms / range);
        RBF_CHECK_NEAR(t.info.results.rmsPercent, 100 * rms / range, 1e-6);
        RBF_CHECK_NEAR(t.info.results.maxPercent, 100 * mx / range, 1e-5);
        RBF_CHECK(t.info.results.rmsPercent < 3.5);
        // float64 reference at every 7th sample
        double worst = 0;
        const rbf::OctreeView view = t.view();
        for (size_t i = 0; i < v.size(); i += 7)
        {
          int x = static_cast<int>(i % dims[0]), y = static_cast<int>((i / dims[0]) % dims[1]),
              z = static_cast<int>(i / (dims[0] * dims[1]));
          double u[3] = { (x + 0.5) / 64, (y + 0.5) / 64, (z + 0.5) / 64 };
          double ref = rbftest::referenceValue(t, u, 99, blend);
          float f = rbf::evaluate(view, rbf::make_vec3(u[0], u[1], u[2]), 99, blend, nullptr);
          worst = std::max(worst, std::fabs(ref - f) / range);
        }
        RBF_CHECK(worst < 1e-5);
      }
  }

  // 5. Constant volume: one node, zero error, F equals the constant.
  {
    const int dims[3] = { 17, 9, 30 };
    std::vector<uint16_t> v(17 * 9 * 30, 1234);
    rbf::FitInput in;
    in.data = v.data();
    in.kind = rbf::ScalarKind::UInt16;
    std::memcpy(in.dims, dims, sizeof(dims));
    rbf::FitParameters p;
    p.threshold = 0.0;
    rbf::Octree t;
    RBF_CHECK(rbf::fitOctree(in, p, t, nullptr));
    RBF_CHECK(t.nodes.size() == 1);
    RBF_CHECK(t.info.results.rmsPercent == 0.0 && t.info.results.maxPercent == 0.0);
    double rms, mx;
    independentError(t, v.data(), dims, 8, rms, mx);
    RBF_CHECK(mx == 0.0);
  }

  // 6. Random noise subdivides down to full resolution and terminates.
  {
    const int dims[3] = { 16, 16, 16 };
    std::mt19937 rng(5);
    std::uniform_int_distribution<int> U(0, 255);
    std::vector<uint8_t> v(16 * 16 * 16);
    for (auto& x : v)
      x = static_cast<uint8_t>(U(rng));
    rbf::FitInput in;
    in.data = v.data();
    in.kind = rbf::ScalarKind::UInt8;
    std::memcpy(in.dims, dims, sizeof(dims));
    rbf::FitParameters p;
    p.threshold = 0.001;
    rbf::Octree t;
    RBF_CHECK(rbf::fitOctree(in, p, t, nullptr));
    std::vector<uint64_t> per = t.nodesPerLevel();
    RBF_CHECK(per.size() == 4); // log2(16) levels: the last is full resolution
    if (per.size() == 4)
      RBF_CHECK(per[3] == 8 * 8 * 8);
    double rms, mx;
    independentError(t, v.data(), dims, 8, rms, mx);
    RBF_CHECK_NEAR(t.info.results.rmsPercent, 100 * rms / 255.0 * 255.0 / (t.info.valueMax - t.info.valueMin), 1e-6);
  }

  // 7. Every scalar type reads the same values: identical trees. Multi-component input
  //    with a chosen component too.
  {
    const int dims[3] = { 12, 10, 8 };
    std::vector<float> f = blobs(dims, 16, { { 90, { 0.3, 0.3, 0.2 }, { 0.1, 0.2, 0.1 } } }, 20);
    for (auto& x : f)
      x = std::round(x);
    rbf::FitParameters p;
    p.threshold = 0.01;
    rbf::Octree ref;
    RBF_CHECK(rbf::fitOctree(inputOf(f, dims), p, ref, nullptr));
    auto check = [&](auto sample, rbf::ScalarKind kind, int comps) {
      using T = decltype(sample);
      std::vector<T> v(f.size() * comps, T(0));
      for (size_t i = 0; i < f.size(); ++i)
        v[i * comps + (comps - 1)] = static_cast<T>(f[i]);
      rbf::FitInput in;
      in.data = v.data();
      in.kind = kind;
      in.components = comps;
      in.component = comps - 1;
      std::memcpy(in.dims, dims, sizeof(dims));
      rbf::Octree t;
      RBF_CHECK(rbf::fitOctree(in, p, t, nullptr));
      RBF_CHECK(sameTree(t, ref));
    };
    check(int8_t(), rbf::ScalarKind::Int8, 1);
    check(uint8_t(), rbf::ScalarKind::UInt8, 2);
    check(int16_t(), rbf::ScalarKind::Int16, 1);
    check(uint16_t(), rbf::ScalarKind::UInt16, 3);
    check(int32_t(), rbf::ScalarKind::Int32, 1);
    check(uint32_t(), rbf::ScalarKind::UInt32, 1);
    check(int64_t(), rbf::ScalarKind::Int64, 1);
    check(uint64_t(), rbf::ScalarKind::UInt64, 2);
    check(double(), rbf::ScalarKind::Float64, 1);
  }

  // 8. Max-error mode: the max |error| over every sample (recomputed here) is within the bound.
  {
    rbf::FitParameters p;
    p.thresholdMode = rbf::ThresholdMode::MaxAbsolute;
    p.threshold = 0.08; // full refinement reaches about 6.5 %: a bound below is refused
    rbf::Octree t;
    std::string err;
    RBF_CHECK(rbf::fitOctree(inputOf(v64, d64), p, t, &err));
    double rms, mx;
    independentError(t, v64.data(), d64, 8, rms, mx);
    const double range = t.info.valueMax - t.info.valueMin;
    std::printf("max-error 8%%: %zu RBFs, max %.4f%% (independent %.4f%%), RMS %.4f%%\n",
      t.nodes.size(), t.info.results.maxPercent, 100 * mx / range, t.info.results.rmsPercent);
    RBF_CHECK(mx <= 0.08 * range);
    RBF_CHECK(t.info.results.maxPercent <= 8.0);
    // An unreachable bound is an error, not a silently broken promise.
    p.threshold = 0.01;
    RBF_CHECK(!rbf::fitOctree(inputOf(v64, d64), p, t, &err));
    RBF_CHECK(t.nodes.empty() && err.find("not reachable") != std::string::npos);
  }

  // 9. Thin inputs: one slice, one and two samples on an axis.
  for (const auto& dd : { std::array<int, 3>{ { 32, 24, 1 } }, std::array<int, 3>{ { 1, 1, 40 } },
         std::array<int, 3>{ { 2, 33, 1 } }, std::array<int, 3>{ { 1, 1, 1 } } })
  {
    const int dims[3] = { dd[0], dd[1], dd[2] };
    std::vector<float> v = blobs(dims, 64, { { 10, { 0.2, 0.2, 0.2 }, { 0.1, 0.1, 0.1 } } }, 1);
    rbf::FitParameters p;
    p.threshold = 0.01;
    rbf::Octree t;
    std::string err;
    RBF_CHECK(rbf::fitOctree(inputOf(v, dims), p, t, &err));
    double rms, mx;
    independentError(t, v.data(), dims, 8, rms, mx);
    const double range = std::max(1e-30, t.info.valueMax - t.info.valueMin);
    RBF_CHECK_NEAR(t.info.results.rmsPercent, t.info.valueMax > t.info.valueMin ? 100 * rms / range : 0.0, 1e-6);
    RBF_CHECK(t.info.results.rmsPercent <= 1.0 + 1e-9 || t.levels() == static_cast<int>(t.info.log2N));
  }

  // 10. Bad input and abort: clear errors, empty output.
  {
    const int dims[3] = { 8, 8, 8 };
    std::vector<float> v(512, 1.0f);
    v[77] = std::numeric_limits<float>::quiet_NaN();
    rbf::Octree t;
    std::string err;
    RBF_CHECK(!rbf::fitOctree(inputOf(v, dims), rbf::FitParameters(), t, &err));
    RBF_CHECK(err.find("NaN") != std::string::npos && t.nodes.empty());
    v[77] = std::numeric_limits<float>::infinity();
    RBF_CHECK(!rbf::fitOctree(inputOf(v, dims), rbf::FitParameters(), t, &err));
    const int empty[3] = { 8, 0, 8 };
    RBF_CHECK(!rbf::fitOctree(inputOf(v, empty), rbf::FitParameters(), t, &err));
    rbf::FitInput none;
    RBF_CHECK(!rbf::fitOctree(none, rbf::FitParameters(), t, &err));

    std::atomic<bool> stop(false);
    rbf::FitControl c;
    c.abort = &stop;
    int calls = 0;
    c.progress = [&](double, const char*) {
      if (++calls == 3)
        stop = true;
    };
    rbf::FitParameters p;
    p.threshold = 0.0001;
    RBF_CHECK(!rbf::fitOctree(inputOf(v64, d64), p, t, &err, c));
    RBF_CHECK(t.nodes.empty());
    std::printf("abort: '%s' after %d progress calls\n", err.c_str(), calls);
  }

  return RBF_TEST_RESULT();
}
