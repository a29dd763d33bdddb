// SPDX-License-Identifier: BSD-3-Clause
// rbf::cudaEvaluateLikeRenderer: a ray-cast sample's evaluation at given points, built with
// the ray caster's compiler flags (Core/CMakeLists.txt), so the GPU error-budget test
// measures the arithmetic the frames use, not the IEEE sampler's.
#include "rbf/CudaLaunch.h"
#include "rbf/CudaRender.h"

namespace rbf
{

using cudadetail::ok;

namespace
{

template <int Blend>
struct PointFunctor
{
  OctreeView tree;
  const Vec3* points;
  float* values;
  Vec3* gradients;
  int count, level;
  __device__ void operator()(int x, int y) const
  {
    const long long i = static_cast<long long>(y) * cudadetail::TileWidth * 64 + x;
    if (i >= count)
      return;
    detail::RayEval<Blend, detail::RayCacheNone> ev;
    ev.reset();
    Vec3 g;
    values[i] = ev.value(tree, points[i], level, gradients ? &g : nullptr);
    if (gradients)
      gradients[i] = g;
  }
};

template <int Blend>
bool launchPoints(const CudaOctreeBuffer& tree, const Vec3* dp, float* dv, Vec3* dg, int n,
  int level, std::string* err)
{
  PointFunctor<Blend> f;
  f.tree = tree.deviceView();
  f.points = dp;
  f.values = dv;
  f.gradients = dg;
  f.count = n;
  f.level = level;
  const int width = cudadetail::TileWidth * 64;
  return cudadetail::parallelFor2D(f, width, (n + width - 1) / width, 0, err);
}

} // namespace

bool cudaEvaluateLikeRenderer(const CudaOctreeBuffer& tree, const Vec3* points, std::size_t count,
  int blend, int maxLevel, float* values, Vec3* gradients, std::string* err)
{
  if (!tree.valid())
  {
    if (err)
      *err = "cudaEvaluateLikeRenderer: octree not uploaded";
    return false;
  }
  if (count == 0)
    return true;
  if (!points || !values || count > (std::size_t(1) << 30))
  {
    if (err)
      *err = "cudaEvaluateLikeRenderer: no points/output, or more than 2^30 points";
    return false;
  }
  const int n = static_cast<int>(count);
  cudadetail::DeviceBuffer dp, dv, dg;
  if (!dp.reserve(count * sizeof(Vec3), "cudaMalloc(points)", err) ||
    !dv.reserve(count * sizeof(float), "cudaMalloc(values)", err) ||
    (gradients && !dg.reserve(count * sizeof(Vec3), "cudaMalloc(gradients)", err)))
    return false;
  if (!ok(cudaMemcpy(dp.ptr, points, count * sizeof(Vec3), cudaMemcpyHostToDevice),
        "cudaMemcpy(points)", err))
    return false;
  Vec3* g = gradients ? static_cast<Vec3*>(dg.ptr) : nullptr;
  const Vec3* p = static_cast<const Vec3*>(dp.ptr);
  float* v = static_cast<float*>(dv.ptr);
  const bool launched = blend == 1 ? launchPoints<1>(tree, p, v, g, n, maxLevel, err)
    : blend == 4                   ? launchPoints<4>(tree, p, v, g, n, maxLevel, err)
                                   : launchPoints<8>(tree, p, v, g, n, maxLevel, err);
  if (!launched || !ok(cudaDeviceSynchronize(), "point evaluation kernel", err))
    return false;
  if (!ok(cudaMemcpy(values, v, count * sizeof(float), cudaMemcpyDeviceToHost),
        "cudaMemcpy(values)", err))
    return false;
  return !gradients ||
    ok(cudaMemcpy(gradients, g, count * sizeof(Vec3), cudaMemcpyDeviceToHost),
      "cudaMemcpy(gradients)", err);
}

} // namespace rbf
