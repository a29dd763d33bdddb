// SPDX-License-Identifier: BSD-3-Clause
// The GPU sampler against the CPU evaluator (same function, so equal within float rounding:
// the GPU contracts multiply-adds and its expf differs by an ulp or two) and against the
// float64 brute-force reference of Testing/Core/HandBuilt.h, on hand-built random octrees,
// every blend mode and several maximum depths, values and gradients. Also the caching of
// the device node buffer and the error paths.
#include "Check.h"
#include "GpuTest.h"
#include "HandBuilt.h"

#include "rbf/Bounds.h"
#include "rbf/CudaDevice.h"
#include "rbf/Evaluate.h"

#include <algorithm>
#include <cmath>
#include <vector>

int main()
{
  if (!rbftest::requireGpu())
    return rbftest::SkipCode;

  rbf::Octree t = rbftest::randomTree(/*levels*/ 5, /*seed*/ 11, /*refineProbability*/ 0.6);
  rbf::computeConservativeBounds(t);
  std::printf("random octree: %zu nodes, %d levels\n", t.nodes.size(), t.levels());

  // Caching keyed by the owner's data version: same version, no second copy.
  rbf::CudaOctreeBuffer buf;
  std::string err;
  RBF_CHECK(!buf.valid());
  RBF_CHECK(buf.ensure(t.view(), 1, &err));
  RBF_CHECK(buf.ensure(t.view(), 1, &err));
  RBF_CHECK(buf.uploads() == 1);
  RBF_CHECK(buf.bytes() == t.nodes.size() * sizeof(rbf::PackedNode));
  RBF_CHECK(buf.ensure(t.view(), 2, &err));
  RBF_CHECK(buf.uploads() == 2);

  // Positions that are exact in float whether or not the multiply-add is fused (step 3/128,
  // origin -1/256: odd multiples of 1/256), so CPU and GPU sample the very same points; none
  // lies on a cell face (multiples of 1/32), where 1-sample blending jumps. The lattice
  // reaches outside [0, 1] to cover the clamping.
  rbf::CudaSampleGrid g;
  g.dims[0] = 45;
  g.dims[1] = 44;
  g.dims[2] = 43;
  for (int a = 0; a < 3; ++a)
  {
    g.origin[a] = -1.0f / 256.0f;
    g.step[a] = 3.0f / 128.0f;
  }
  const size_t n = size_t(g.dims[0]) * g.dims[1] * g.dims[2];
  std::vector<float> values(n), grads(3 * n);

  double worstCpu = 0, worstRef = 0, worstGrad = 0;
  for (int blend : { 1, 4, 8 })
    for (int maxLevel : { 0, 2, 99 })
    {
      g.blend = blend;
      g.maxLevel = maxLevel;
      // Poison the outputs so an unwritten sample cannot pass.
      std::fill(values.begin(), values.end(), std::nanf(""));
      std::fill(grads.begin(), grads.end(), std::nanf(""));
      bool ok = rbf::cudaSampleGrid(buf, g, values.data(), grads.data(), &err);
      RBF_CHECK(ok);
      if (!ok)
      {
        std::fprintf(stderr, "cudaSampleGrid: %s\n", err.c_str());
        continue;
      }
      double gradScale = 1.0;
      std::vector<float> cpuGrad(3 * n);
      std::vector<float> cpuVal(n);
      for (int k = 0; k < g.dims[2]; ++k)
        for (int j = 0; j < g.dims[1]; ++j)
          for (int i = 0; i < g.dims[0]; ++i)
          {
            size_t id = (size_t(k) * g.dims[1] + j) * g.dims[0] + i;
            rbf::Vec3 u = rbf::make_vec3(g.origin[0] + i * g.step[0],
              g.origin[1] + j * g.step[1], g.origin[2] + k * g.step[2]);
            rbf::Vec3 gr;
            cpuVal[id] = rbf::evaluate(t.view(), u, maxLevel, blend, &gr);
            cpuGrad[3 * id] = gr.x;
            cpuGrad[3 * id + 1] = gr.y;
            cpuGrad[3 * id + 2] = gr.z;
            gradScale = std::max({ gradScale, double(std::fabs(gr.x)), double(std::fabs(gr.y)),
              double(std::fabs(gr.z)) });
          }
      int nanCount = 0;
      for (size_t id = 0; id < n; ++id)
      {
        if (!std::isfinite(values[id]))
        {
          ++nanCount;
          continue;
        }
        worstCpu = std::max(worstCpu,
          std::fabs(values[id] - cpuVal[id]) / std::max(1.0, double(std::fabs(cpuVal[id]))));
        for (int a = 0; a < 3; ++a)
          worstGrad = std::max(worstGrad, std::fabs(grads[3 * id + a] - cpuGrad[3 * id + a]) / gradScale);
      }
      RBF_CHECK(nanCount == 0);
      // The float64 reference on a subset (it scans every node per point).
      for (size_t id = 0; id < n; id += 37)
      {
        size_t i = id % g.dims[0], j = (id / g.dims[0]) % g.dims[1], k = id / (size_t(g.dims[0]) * g.dims[1]);
        double u[3] = { double(g.origin[0]) + i * double(g.step[0]),
          double(g.origin[1]) + j * double(g.step[1]), double(g.origin[2]) + k * double(g.step[2]) };
        double ref = rbftest::referenceValue(t, u, maxLevel, blend);
        worstRef = std::max(worstRef, std::fabs(values[id] - ref) / std::max(1.0, std::fabs(ref)));
      }
    }
  std::printf("GPU vs CPU evaluate: max relative value difference %.3g, gradient %.3g (of the "
              "largest component); GPU vs float64 reference: %.3g\n",
    worstCpu, worstGrad, worstRef);
  RBF_CHECK(worstCpu < 1e-5);
  RBF_CHECK(worstGrad < 1e-5);
  RBF_CHECK(worstRef < 1e-5);

  // Values only (no gradient buffer) give the same values up to rounding (the compiler
  // contracts the two code paths into different multiply-adds, so not bit for bit).
  {
    g.blend = 8;
    g.maxLevel = 99;
    std::vector<float> a(n, std::nanf("")), b(n, std::nanf(""));
    RBF_CHECK(rbf::cudaSampleGrid(buf, g, a.data(), nullptr, &err));
    RBF_CHECK(rbf::cudaSampleGrid(buf, g, b.data(), grads.data(), &err));
    double worst = 0;
    for (size_t i = 0; i < n; ++i)
      worst = std::max(worst, std::fabs(double(a[i]) - b[i]) / std::max(1.0, double(std::fabs(b[i]))));
    std::printf("values without vs with gradients: max relative difference %.3g\n", worst);
    RBF_CHECK(worst < 1e-6);
  }

  // An empty octree is F = 0; errors are reported, not crashed on.
  {
    rbf::Octree empty;
    rbftest::setCube(empty, 3);
    rbf::CudaOctreeBuffer eb;
    RBF_CHECK(eb.ensure(empty.view(), 7, &err));
    RBF_CHECK(eb.valid());
    std::vector<float> v(n, 5.0f);
    RBF_CHECK(rbf::cudaSampleGrid(eb, g, v.data(), nullptr, &err));
    RBF_CHECK(std::all_of(v.begin(), v.end(), [](float x) { return x == 0.0f; }));

    rbf::CudaOctreeBuffer none;
    err.clear();
    RBF_CHECK(!rbf::cudaSampleGrid(none, g, v.data(), nullptr, &err));
    RBF_CHECK(!err.empty());
    rbf::CudaSampleGrid bad = g;
    bad.dims[1] = 0;
    err.clear();
    RBF_CHECK(!rbf::cudaSampleGrid(buf, bad, v.data(), nullptr, &err));
    RBF_CHECK(!err.empty());
    // More memory than the card has: the probe refuses with a reason.
    rbf::CudaDeviceInfo info;
    RBF_CHECK(rbf::cudaProbe(0, &info, &err));
    err.clear();
    RBF_CHECK(!rbf::cudaProbe(info.totalBytes + 1, nullptr, &err));
    RBF_CHECK(err.find("not enough device memory") != std::string::npos);
    std::printf("probe for too much memory: %s\n", err.c_str());
  }

  buf.release();
  RBF_CHECK(!buf.valid());
  rbf::CudaKernelStats st = rbf::cudaSamplerStats();
  std::printf("sampler kernel: block %d, %d registers, %d bytes local, %d blocks/SM\n",
    st.blockSize, st.registers, st.localBytes, st.activeBlocksPerSM);
  return RBF_TEST_RESULT();
}
