// SPDX-License-Identifier: BSD-3-Clause
// The value budget of the GPU ray caster: f as a ray-cast sample evaluates it (the kernels'
// code and compiler flags, rbf::cudaEvaluateLikeRenderer) against a float64 reference
// (Reference64.h, itself checked against the brute-force sum of HandBuilt.h), at 1e6 random
// points per octree and blend (a third of them on faces of the finest cells, where the
// blend's cells change): |f~ - f| <= 1e-4 of the octree's value range (Docs/Rendering.md,
// "Error budget").
#include "Check.h"
#include "FitTestUtil.h"
#include "GpuTest.h"
#include "Reference64.h"

#include "rbf/Bounds.h"
#include "rbf/CudaRender.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

namespace
{

constexpr double Budget = 1e-4; // of the value range
constexpr int Points = 1000000;

/// Worst |f~ - f| / range over Points points for one blend.
double worstError(const rbf::Octree& t, const rbftest::Reference64& ref, int blend, unsigned seed)
{
  rbf::CudaOctreeBuffer buf;
  std::string err;
  RBF_CHECK(buf.ensure(t.view(), 1, &err));
  const std::vector<rbf::Vec3> pts = rbftest::samplePoints(t, seed, Points, static_cast<int>(seed % 3));
  std::vector<float> gpu(pts.size());
  if (!rbf::cudaEvaluateLikeRenderer(buf, pts.data(), pts.size(), blend, 99, gpu.data(), nullptr, &err))
  {
    std::printf("FAIL: %s\n", err.c_str());
    std::exit(1);
  }
  const double range = t.info.valueMax - t.info.valueMin;
  double worst = 0;
#pragma omp parallel for reduction(max : worst)
  for (long long i = 0; i < static_cast<long long>(pts.size()); ++i)
  {
    const double u[3] = { pts[i].x, pts[i].y, pts[i].z };
    worst = std::max(worst, std::fabs(gpu[i] - ref.value(u, 99, blend)) / range);
  }
  return worst;
}

void checkOctree(const char* name, const rbf::Octree& t)
{
  const rbftest::Reference64 ref(t);
  const double agree = ref.agreeWithBruteForce(200, 7, 8);
  std::printf("%s: %zu nodes, %d levels; float64 reference vs brute force %.2e\n", name,
    t.nodes.size(), t.levels(), agree);
  RBF_CHECK(agree < 1e-9);
  for (int blend : { 1, 4, 8 })
  {
    const double w = worstError(t, ref, blend, 100u + blend);
    std::printf("  blend %d: max |f~ - f| = %.3e of the range over %d points (budget %.0e)\n",
      blend, w, Points, Budget);
    RBF_CHECK(w <= Budget);
  }
}

} // namespace

int main()
{
  if (!rbftest::requireGpu())
    return rbftest::SkipCode;
  rbf::Octree a = rbftest::randomTree(/*levels*/ 6, /*seed*/ 5, /*refineProbability*/ 0.5);
  checkOctree("random octree", a);
  rbf::Octree b;
  std::string err;
  RBF_CHECK(rbftest::fitTwoBlobs(b, &err));
  checkOctree("fitted two-blob volume", b);
  return RBF_TEST_RESULT();
}
