// SPDX-License-Identifier: BSD-3-Clause
// The joint least-squares refit of the weights (FitParameters::refitIterations,
// rbf::refitOctree; Docs/Fitting.md "Joint refit"):
// - on a tiny octree its weights are those of a dense float64 solve of the same normal
//   equations, built here column by column from the documented function (no code shared
//   with the refit's separable passes or with rbf::evaluate);
// - it never raises the RMS over the samples, for any iteration count;
// - with the compact encoding the result lies on the lattice and the reported error is the
//   one the evaluator measures on the stored function (also after a write and read);
// - abort, blend 4 and a distributed fit are refused with a message; threads do not matter.
#include "Check.h"
#include "FileBytes.h"
#include "FitTestUtil.h"
#include "HandBuilt.h"

#include "rbf/CompactNode.h"
#include "rbf/FileFormat.h"
#include "rbf/Fit.h"

#include <atomic>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace
{

/// A smooth field with a ridge and a step, nx x ny x nz, x fastest.
std::vector<float> volume(int nx, int ny, int nz)
{
  std::vector<float> v(static_cast<size_t>(nx) * ny * nz);
  size_t i = 0;
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x, ++i)
      {
        const double r2 = (x - 6.3) * (x - 6.3) + (y - 8.1) * (y - 8.1) + (z - 4.2) * (z - 4.2);
        v[i] = static_cast<float>(80 * std::exp(-r2 / 18.0) + 30 * std::sin(0.4 * x + 0.2 * z) +
          (y > 12 ? 25.0 : 0.0) + 0.5 * x);
      }
  return v;
}

rbf::FitInput input(const std::vector<float>& v, int nx, int ny, int nz)
{
  rbf::FitInput in;
  in.data = v.data();
  in.kind = rbf::ScalarKind::Float32;
  in.dims[0] = nx;
  in.dims[1] = ny;
  in.dims[2] = nz;
  return in;
}

/// Column values of node j at octree point u (blend 1 or 8): B_j and B_j phi_j, float64,
/// from Docs/Reconstruction.md.
void basis(const rbf::Octree& t, const std::vector<int>& depth, const std::vector<int>& cell,
  size_t j, const double u[3], int blend, double& b, double& bphi)
{
  const int res = 1 << depth[j];
  b = 1;
  double r2 = 0;
  for (int a = 0; a < 3; ++a)
  {
    const double c = u[a] * res;
    const int o = std::min(res - 1, std::max(0, static_cast<int>(std::floor(c))));
    const double dd = c - o - 0.5;
    const int n = dd >= 0 ? o + 1 : o - 1;
    const double t2 = std::min(0.5, std::fabs(dd));
    const double s = (blend == 8 && n >= 0 && n < res) ? 2 * t2 * t2 : 0.0;
    const int k = cell[3 * j + a];
    b *= k == o ? 1 - s : (blend == 8 && k == n ? s : 0.0);
    const double m = (k + t.nodes[j].mu[a] / 256.0) / res;
    const double q = (u[a] - m) / t.nodes[j].sigma[a];
    r2 += q * q;
  }
  bphi = b * std::exp(-0.5 * r2);
}

/// Dense solve of (A^T A + R) x = A^T v + R x0 (R = ridge * diag(A^T A)) by Cholesky.
std::vector<double> denseSolve(const rbf::Octree& t, const std::vector<float>& v, const int dims[3],
  int blend, double ridge, double* sseOut)
{
  std::vector<int> depth, cell;
  rbftest::nodeCells(t, depth, cell);
  const size_t m = 2 * t.nodes.size();
  std::vector<double> M(m * m, 0.0), c(m, 0.0), row(m);
  const double N = t.cubeSide();
  size_t i = 0;
  for (int z = 0; z < dims[2]; ++z)
    for (int y = 0; y < dims[1]; ++y)
      for (int x = 0; x < dims[0]; ++x, ++i)
      {
        const double u[3] = { (x + 0.5) / N, (y + 0.5) / N, (z + 0.5) / N };
        for (size_t j = 0; j < t.nodes.size(); ++j)
          basis(t, depth, cell, j, u, blend, row[2 * j], row[2 * j + 1]);
        for (size_t a = 0; a < m; ++a)
        {
          if (row[a] == 0)
            continue;
          c[a] += row[a] * v[i];
          for (size_t b = 0; b < m; ++b)
            M[a * m + b] += row[a] * row[b];
        }
      }
  std::vector<double> x0(m);
  for (size_t j = 0; j < t.nodes.size(); ++j)
  {
    x0[2 * j] = t.nodes[j].w0;
    x0[2 * j + 1] = t.nodes[j].w1;
  }
  std::vector<double> rhs = c;
  for (size_t a = 0; a < m; ++a)
  {
    const double r = ridge * M[a * m + a];
    rhs[a] += r * x0[a];
    M[a * m + a] += r;
  }
  // A node that no sample sees (padding beyond the input) keeps its weights, as in the refit.
  for (size_t j = 0; j < t.nodes.size(); ++j)
    if (M[(2 * j) * m + 2 * j] == 0 || M[(2 * j + 1) * m + 2 * j + 1] == 0)
      for (size_t a = 2 * j; a < 2 * j + 2; ++a)
      {
        for (size_t b = 0; b < m; ++b)
          M[a * m + b] = M[b * m + a] = 0;
        M[a * m + a] = 1;
        rhs[a] = x0[a];
      }
  // Cholesky M = L L^T in place (lower triangle).
  for (size_t k = 0; k < m; ++k)
  {
    double d = M[k * m + k];
    for (size_t p = 0; p < k; ++p)
      d -= M[k * m + p] * M[k * m + p];
    d = std::sqrt(d);
    M[k * m + k] = d;
    for (size_t r = k + 1; r < m; ++r)
    {
      double s = M[r * m + k];
      for (size_t p = 0; p < k; ++p)
        s -= M[r * m + p] * M[k * m + p];
      M[r * m + k] = s / d;
    }
  }
  std::vector<double> y(m), x(m);
  for (size_t k = 0; k < m; ++k)
  {
    double s = rhs[k];
    for (size_t p = 0; p < k; ++p)
      s -= M[k * m + p] * y[p];
    y[k] = s / M[k * m + k];
  }
  for (size_t k = m; k-- > 0;)
  {
    double s = y[k];
    for (size_t p = k + 1; p < m; ++p)
      s -= M[p * m + k] * x[p];
    x[k] = s / M[k * m + k];
  }
  // The solution's squared error over the samples.
  double sse = 0;
  i = 0;
  for (int z = 0; z < dims[2]; ++z)
    for (int yy = 0; yy < dims[1]; ++yy)
      for (int xx = 0; xx < dims[0]; ++xx, ++i)
      {
        const double u[3] = { (xx + 0.5) / N, (yy + 0.5) / N, (z + 0.5) / N };
        double f = 0;
        for (size_t j = 0; j < t.nodes.size(); ++j)
        {
          double b, bp;
          basis(t, depth, cell, j, u, blend, b, bp);
          f += b * x[2 * j] + bp * x[2 * j + 1];
        }
        sse += (f - v[i]) * (f - v[i]);
      }
  *sseOut = sse;
  return x;
}

double rmsOf(const rbf::Octree& t, const std::vector<float>& v, const int dims[3], int blend)
{
  double rms, mx;
  rbftest::independentError(t, v.data(), dims, blend, rms, mx);
  return rms;
}

} // namespace

int main()
{
  const int dims[3] = { 18, 17, 12 };
  const std::vector<float> vol = volume(dims[0], dims[1], dims[2]);
  const rbf::FitInput in = input(vol, dims[0], dims[1], dims[2]);

  // 1. A tiny octree (3 levels, a few hundred weights), float32 weights: the refit run to
  //    convergence against the dense float64 solve, for blend 8 and blend 1.
  for (int blend : { 8, 1 })
  {
    rbf::FitParameters p;
    p.encoding = rbf::NodeEncoding::Paper32;
    p.thresholdMode = rbf::ThresholdMode::NodeRMS;
    p.threshold = 0.03;
    p.maxLevels = 4;
    p.blend = static_cast<uint32_t>(blend);
    rbf::Octree t;
    std::string err;
    RBF_CHECK(rbf::fitOctree(in, p, t, &err));
    const size_t weights = 2 * t.nodes.size();
    std::printf("blend %d: %zu nodes, %zu weights, level-by-level RMS %.6f\n", blend,
      t.nodes.size(), weights, rmsOf(t, vol, dims, blend));
    RBF_CHECK(weights >= 100 && weights <= 400);
    double denseSse = 0;
    const std::vector<double> ref = denseSolve(t, vol, dims, blend, 1e-6, &denseSse);
    rbf::Octree r = t;
    rbf::RefitStats st;
    RBF_CHECK(rbf::refitOctree(in, r, 2000, &err, rbf::FitControl(), &st));
    double maxW = 0, maxDiff = 0;
    for (size_t j = 0; j < r.nodes.size(); ++j)
    {
      maxW = std::max({ maxW, std::fabs(ref[2 * j]), std::fabs(ref[2 * j + 1]) });
      maxDiff = std::max({ maxDiff, std::fabs(r.nodes[j].w0 - ref[2 * j]),
        std::fabs(r.nodes[j].w1 - ref[2 * j + 1]) });
    }
    const double sse = st.sseAfter, rms = rmsOf(r, vol, dims, blend);
    const double count = static_cast<double>(vol.size());
    std::printf("  refit: %d iterations, residual %.3g -> %.3g; max |w - dense| %.3g of max |w| "
                "%.3g; SSE %.9g (dense %.9g); evaluator RMS %.6f (dense %.6f)\n",
      st.iterations, st.residual0, st.residual, maxDiff, maxW, sse, denseSse, rms,
      std::sqrt(denseSse / count));
    // The refit converges to float64 precision (residual 1e-14 of its start) and stores
    // float32 weights: their rounding is 2^-24 of max |w|, times the conditioning of the
    // few weights the samples barely determine (bounded by the 1e-6 ridge); 1e-5 of the
    // largest weight is far above that and far below any fitting difference (the
    // level-by-level weights differ from the dense solve by order 1 of max |w|).
    RBF_CHECK(maxDiff <= 1e-5 * maxW);
    RBF_CHECK(st.residual <= 1e-10 * st.residual0);
    // The same function: its squared error is the dense optimum's to float32 weight rounding.
    RBF_CHECK_NEAR(sse, denseSse, 1e-6 * denseSse);
    RBF_CHECK_NEAR(rms, std::sqrt(denseSse / count), 1e-4 * rms);
    RBF_CHECK(rms < rmsOf(t, vol, dims, blend));
    RBF_CHECK(r.info.results.rmsPercent < 0); // unknown after a refit of the weights alone
    RBF_CHECK(r.validate().empty());
  }

  // 2. The fitter's refit never raises the RMS over the samples (any iteration count), and
  //    with the compact encoding the result is on the lattice and the reported error is the
  //    evaluator's on the stored function (also after writing and reading the file).
  {
    rbf::FitParameters p;
    p.thresholdMode = rbf::ThresholdMode::NodeRMS;
    p.threshold = 0.01;
    double previous = 0;
    for (uint32_t it : { 0u, 1u, 4u, 10u })
    {
      p.refitIterations = it;
      rbf::FitControl c;
      const rbftest::FitOutcome o = rbftest::runFit(in, p, c);
      RBF_CHECK(o.ok);
      const double range = o.report.valueRange;
      const double rms = rmsOf(o.tree, vol, dims, 8);
      std::printf("compact, refit %u: %zu RBFs, reported RMS %.9f%%, evaluator %.9f%%, %d "
                  "iterations, kept %d, %zu bytes\n",
        it, o.tree.nodes.size(), o.tree.info.results.rmsPercent, 100 * rms / range,
        o.report.refitIterations, o.report.refitKept, o.report.refitBytes);
      RBF_CHECK(o.tree.info.fit.refitIterations == it);
      RBF_CHECK(rbf::compact::latticeProblem(o.tree).empty());
      RBF_CHECK_NEAR(o.tree.info.results.rmsPercent, 100 * rms / range, 1e-9);
      if (it == 0)
        previous = rms;
      else
      {
        RBF_CHECK(rms <= previous);
        RBF_CHECK(o.report.refitKept);
      }
      if (it == 10)
      {
        std::vector<unsigned char> bytes;
        std::string err;
        bytes = rbf::serializeOctree(o.tree, &err);
        RBF_CHECK(!bytes.empty());
        rbf::Octree back;
        RBF_CHECK(rbf::readOctreeFromMemory(bytes.data(), bytes.size(), back, 0, &err));
        RBF_CHECK(rbftest::sameNodes(back, o.tree));
        RBF_CHECK(back.info.fit.refitIterations == 10);
        // Header offset 164 holds the count (checked: at most 10000).
        RBF_CHECK(rbftest::le32(bytes.data() + 164) == 10);
        rbftest::Bytes badCount = bytes;
        rbftest::set32(badCount, 164, 10001);
        rbftest::reseal(badCount);
        RBF_CHECK(!rbf::readOctreeFromMemory(badCount.data(), badCount.size(), back, 0, &err) &&
          err.find("refit") != std::string::npos);
        RBF_CHECK_NEAR(
          100 * rmsOf(back, vol, dims, 8) / range, o.tree.info.results.rmsPercent, 1e-9);
        // Any thread count: the same octree.
        rbf::FitControl one;
        one.threads = 1;
        rbf::FitControl two;
        two.threads = 2;
        const rbftest::FitOutcome a = rbftest::runFit(in, p, one), b = rbftest::runFit(in, p, two);
        RBF_CHECK(
          a.ok && b.ok && rbftest::sameNodes(a.tree, b.tree) && rbftest::sameNodes(a.tree, o.tree));
      }
    }
    // Global RMS: the refit reaches the target with fewer RBFs.
    p.thresholdMode = rbf::ThresholdMode::GlobalRMS;
    p.threshold = 0.02;
    p.refitIterations = 0;
    const rbftest::FitOutcome g0 = rbftest::runFit(in, p, rbf::FitControl());
    p.refitIterations = 20;
    const rbftest::FitOutcome g1 = rbftest::runFit(in, p, rbf::FitControl());
    std::printf("global RMS 2%%: %zu RBFs at %.4f%% without, %zu at %.4f%% with the refit\n",
      g0.tree.nodes.size(), g0.tree.info.results.rmsPercent, g1.tree.nodes.size(),
      g1.tree.info.results.rmsPercent);
    RBF_CHECK(g0.ok && g1.ok);
    RBF_CHECK(g1.tree.info.results.rmsPercent <= 2.0);
    RBF_CHECK(g1.tree.nodes.size() <= g0.tree.nodes.size());
    RBF_CHECK_NEAR(g1.tree.info.results.rmsPercent,
      100 * rmsOf(g1.tree, vol, dims, 8) / g1.report.valueRange, 1e-9);
  }

  // 3. Abort inside the refit: the fit fails and leaves nothing; refitOctree leaves the tree.
  {
    rbf::FitParameters p;
    p.thresholdMode = rbf::ThresholdMode::NodeRMS;
    p.threshold = 0.01;
    p.refitIterations = 50;
    std::atomic<bool> stop{ false };
    rbf::FitControl c;
    c.abort = &stop;
    bool sawRefit = false;
    c.progress = [&](double, const char* phase)
    {
      if (std::string(phase) == "refit")
      {
        sawRefit = true;
        stop = true;
      }
    };
    const rbftest::FitOutcome o = rbftest::runFit(in, p, c);
    RBF_CHECK(sawRefit);
    RBF_CHECK(!o.ok && o.tree.nodes.empty() && o.err == "aborted");
    stop = false;
    rbf::Octree t;
    std::string err;
    p.refitIterations = 0;
    RBF_CHECK(rbf::fitOctree(in, p, t, &err));
    const rbf::Octree before = t;
    RBF_CHECK(!rbf::refitOctree(in, t, 50, &err, c));
    RBF_CHECK(err == "aborted" && rbftest::sameNodes(t, before));
  }

  // 4. Refused with a message: blend 4, a distributed fit, mismatched dims.
  {
    rbf::FitParameters p;
    p.refitIterations = 5;
    p.blend = 4;
    const rbftest::FitOutcome o = rbftest::runFit(in, p, rbf::FitControl());
    std::printf("blend 4: '%s'\n", o.err.c_str());
    RBF_CHECK(!o.ok && o.err.find("blend") != std::string::npos);
    p.blend = 8;
    rbf::FitInput piece = in;
    for (int a = 0; a < 3; ++a)
    {
      piece.wholeDims[a] = dims[a];
      piece.ownedHi[a] = dims[a];
    }
    rbf::FitControl c;
    c.reduce = [](double*, size_t, rbf::FitControl::ReduceOp) { return true; };
    const rbftest::FitOutcome d = rbftest::runFit(piece, p, c);
    std::printf("distributed: '%s'\n", d.err.c_str());
    RBF_CHECK(!d.ok && d.err.find("distributed") != std::string::npos);
    rbf::Octree t;
    std::string err;
    p.refitIterations = 0;
    RBF_CHECK(rbf::fitOctree(in, p, t, &err));
    rbf::FitInput other = input(vol, dims[0], dims[1] - 1, dims[2]);
    RBF_CHECK(!rbf::refitOctree(other, t, 5, &err) && err.find("dimensions") != std::string::npos);
  }

  if (rbftest::failures())
    std::fprintf(stderr, "%d failures\n", rbftest::failures());
  return rbftest::failures() ? 1 : 0;
}
