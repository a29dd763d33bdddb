// SPDX-License-Identifier: BSD-3-Clause
// GPU resources per owner: two octrees rendered with CUDA through two CudaRenderContexts (two
// mappers' worth), one context released and then destroyed in the middle (a volume removed
// from the scene), and the other re-rendered: its device octree must still be there (no new
// upload), its frame the same as before and within the CPU comparison's criteria of
// gpu.TestCudaRender (max channel difference <= 2/255, RMSE <= 0.5/255, 8-bit max <= 2,
// depth equal on >= 99 % of the pixels).
#include "Check.h"
#include "GpuTest.h"
#include "HandBuilt.h"

#include "rbf/Bounds.h"
#include "rbf/CudaRender.h"
#include "rbf/Render.h"
#include "rbf/RenderMemory.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

namespace
{

struct Frame
{
  std::unique_ptr<rbf::RenderParams> p{ new rbf::RenderParams };
  std::vector<float> rgba, depth;
  std::vector<uint8_t> rgba8;
};

rbf::Octree prepared(int levels, unsigned seed, double split)
{
  rbf::Octree t = rbftest::randomTree(levels, seed, split);
  rbf::computeConservativeBounds(t);
  rbf::computeTailBounds(t);
  rbf::ensureSkipGrid(t);
  return t;
}

void setup(Frame& f, const rbf::Octree& t, int blend, rbf::BlendMode mode, int w, int h)
{
  rbf::setDefaultParams(*f.p);
  rbf::setOctree(*f.p, t);
  f.p->blend = blend;
  f.p->blendMode = mode;
  f.p->shade = 1;
  f.p->sampleDistance = 0.2f;
  rbf::fillTransferTable(f.p->tf, -2, 2, { { -2, 0, 0, 1 }, { 0, 0, 1, 0 }, { 2, 1, 0, 0 } },
    { { -2, 0 }, { 0.05, 0 }, { 0.3, 0.9 }, { 0.6, 0 }, { 2, 0 } });
  rbf::correctOpacity(f.p->tf, 0.2, 1.0);
  rbf::updateVisibleInterval(*f.p);
  const double c = 0.5 * (t.cubeSide() - 1);
  double eye[3] = { c + 2.5 * c, c + 0.8 * c, c + 3 * c }, focal[3] = { c, c, c };
  double up[3] = { 0, 1, 0 };
  RBF_CHECK(rbf::setLookAtCamera(*f.p, t, eye, focal, up, 35, false, 1, 1, 40 * c, w, h));
}

bool renderFrame(Frame& f, rbf::Backend b, rbf::CudaRenderContext* gpu)
{
  const size_t n = size_t(f.p->width) * f.p->height;
  f.rgba.assign(4 * n, -7.0f);
  f.depth.assign(n, -7.0f);
  f.rgba8.assign(4 * n, 0xCD);
  f.p->rgbaOut = f.rgba.data();
  f.p->depthOut = f.depth.data();
  f.p->rgba8Out = f.rgba8.data();
  std::string err;
  rbf::Backend used = rbf::Backend::Auto;
  const bool ok = rbf::render(*f.p, b, &used, &err, nullptr, nullptr, gpu);
  if (!ok)
    std::fprintf(stderr, "render (%s): %s\n", rbf::backendName(b), err.c_str());
  RBF_CHECK(ok);
  RBF_CHECK(used == b);
  return ok;
}

/// The CUDA frame in f against the CPU frame of the same parameters.
void checkAgainstCPU(Frame& f, const char* name)
{
  const std::vector<float> rgba = f.rgba, depth = f.depth;
  const std::vector<uint8_t> rgba8 = f.rgba8;
  if (!renderFrame(f, rbf::Backend::CPU, nullptr))
    return;
  double maxDiff = 0, sum2 = 0, maxDiff8 = 0, covered = 0;
  for (size_t i = 0; i < rgba.size(); ++i)
  {
    double d = std::fabs(double(rgba[i]) - f.rgba[i]);
    if (!(d == d))
      d = 1e9;
    maxDiff = std::max(maxDiff, d);
    sum2 += d * d;
    maxDiff8 = std::max(maxDiff8, std::fabs(double(rgba8[i]) - f.rgba8[i]));
  }
  size_t mismatch = 0;
  for (size_t i = 0; i < depth.size(); ++i)
  {
    mismatch += !(std::fabs(depth[i] - f.depth[i]) <= 1e-3f * (1.0f + std::fabs(f.depth[i])));
    covered += f.rgba[4 * i + 3] > 0.01f;
  }
  const double rmse = std::sqrt(sum2 / rgba.size());
  const double depthOff = double(mismatch) / depth.size();
  std::printf("%-40s max %.2e  rmse %.2e  8-bit max %g  depth mismatch %.3f%%  covered %.0f px\n",
    name, maxDiff, rmse, maxDiff8, 100 * depthOff, covered);
  RBF_CHECK(maxDiff <= 2.0 / 255.0);
  RBF_CHECK(rmse <= 0.5 / 255.0);
  RBF_CHECK(maxDiff8 <= 2.0);
  RBF_CHECK(depthOff <= 0.01);
  RBF_CHECK(covered > 50);
}

void twoVolumes(rbf::BlendMode mode, const char* modeName)
{
  const rbf::Octree a = prepared(5, 12, 0.6), b = prepared(6, 21, 0.45);
  RBF_CHECK(a.nodes.size() != b.nodes.size());
  Frame fa, fb;
  setup(fa, a, 8, mode, 64, 48);
  setup(fb, b, 4, mode, 72, 56);

  std::unique_ptr<rbf::CudaRenderContext> ga(new rbf::CudaRenderContext);
  rbf::CudaRenderContext gb;
  RBF_CHECK(renderFrame(fa, rbf::Backend::CUDA, ga.get()));
  RBF_CHECK(renderFrame(fb, rbf::Backend::CUDA, &gb));
  RBF_CHECK(ga->holdsDeviceData() && gb.holdsDeviceData());
  RBF_CHECK(ga->uploads() == 1 && gb.uploads() == 1);
  // Device memory: the octree's copy (its host bytes, rbf::renderMemory, plus the 32-byte
  // node constants) and at least the RGBA8 image of the frame; nothing after release().
  const size_t pixA = 64 * 48, pixB = 72 * 56;
  const size_t minA = rbf::renderMemory(a).octree() + 32 * a.nodes.size() + 4 * pixA;
  const size_t minB = rbf::renderMemory(b).octree() + 32 * b.nodes.size() + 4 * pixB;
  std::printf("%s: device bytes A %zu (>= %zu), B %zu (>= %zu)\n", modeName, ga->deviceBytes(),
    minA, gb.deviceBytes(), minB);
  RBF_CHECK(ga->deviceBytes() >= minA && gb.deviceBytes() >= minB);
  const std::vector<float> firstB = fb.rgba, firstDepthB = fb.depth;

  // Both volumes in one frame loop, then volume A goes: its mapper releases its resources
  // (ReleaseGraphicsResources) and is destroyed.
  RBF_CHECK(renderFrame(fa, rbf::Backend::CUDA, ga.get()));
  RBF_CHECK(renderFrame(fb, rbf::Backend::CUDA, &gb));
  ga->release();
  RBF_CHECK(!ga->holdsDeviceData());
  RBF_CHECK(ga->deviceBytes() == 0 && gb.deviceBytes() >= minB);
  RBF_CHECK(gb.holdsDeviceData());
  ga.reset();
  RBF_CHECK(gb.holdsDeviceData());

  // Volume B renders on from the device data it kept.
  RBF_CHECK(renderFrame(fb, rbf::Backend::CUDA, &gb));
  RBF_CHECK(!rbf::cudaLastRenderStats(gb).nodesUploaded);
  RBF_CHECK(gb.uploads() == 1);
  RBF_CHECK(gb.lastError().empty());
  RBF_CHECK(std::memcmp(firstB.data(), fb.rgba.data(), firstB.size() * sizeof(float)) == 0);
  RBF_CHECK(std::memcmp(firstDepthB.data(), fb.depth.data(), firstDepthB.size() * 4) == 0);
  char name[96];
  std::snprintf(name, sizeof name, "%s: volume B after A was removed", modeName);
  checkAgainstCPU(fb, name);

  // A volume added again gets a context of its own and renders as A did.
  rbf::CudaRenderContext gc;
  RBF_CHECK(renderFrame(fa, rbf::Backend::CUDA, &gc));
  RBF_CHECK(gc.uploads() == 1 && gb.uploads() == 1);
  std::snprintf(name, sizeof name, "%s: volume A in a new context", modeName);
  checkAgainstCPU(fa, name);
}

} // namespace

int main()
{
  if (!rbftest::requireGpu())
    return rbftest::SkipCode;
  twoVolumes(rbf::BlendMode::Composite, "composite");
  twoVolumes(rbf::BlendMode::MaximumIntensity, "MIP");
  return RBF_TEST_RESULT();
}
