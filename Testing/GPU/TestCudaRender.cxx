// SPDX-License-Identifier: BSD-3-Clause
// The CUDA ray caster against the CPU backend (same castRay, so equal images up to float
// rounding: max channel difference <= 2/255 and RMSE <= 0.5/255, depth equal on nearly every
// pixel) on every scene of core.TestRayCast and more (all blend modes x 1/4/8 blending x LOD,
// jitter, shading, cropping, clipping, depth limit, 8-bit output, odd image sizes), plus
// the CUDA image against the closed-form MIP of a Gaussian, the node-buffer caching, and
// octrees in compact form (12-byte nodes) on both backends.
#include "Check.h"
#include "GpuTest.h"
#include "HandBuilt.h"

#include "rbf/Bounds.h"
#include "rbf/CompactNode.h"
#include "rbf/CudaRender.h"
#include "rbf/Render.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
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

void grayRamp(rbf::RenderParams& p, double lo, double hi, double a)
{
  rbf::fillTransferTable(p.tf, lo, hi, { { lo, 0, 0, 0 }, { hi, 1, 1, 1 } }, { { lo, a }, { hi, a } });
}

void topParallel(rbf::RenderParams& p, const rbf::Octree& t, int w, int h)
{
  double n = t.cubeSide(), c = (n - 1) * 0.5;
  double eye[3] = { c, c, c + 4 * n }, focal[3] = { c, c, c }, up[3] = { 0, 1, 0 };
  RBF_CHECK(rbf::setLookAtCamera(p, t, eye, focal, up, 30, true, (n - 1) * 0.5, 1.0, 10 * n, w, h));
}

/// The test's device resources, kept between its frames as a mapper keeps its own.
rbf::CudaRenderContext& gpu()
{
  static rbf::CudaRenderContext c;
  return c;
}

bool renderFrame(Frame& f, rbf::Backend b)
{
  const size_t n = size_t(f.p->width) * f.p->height;
  // Poisoned outputs: a pixel the backend does not write cannot match.
  f.rgba.assign(4 * n, -7.0f);
  f.depth.assign(n, -7.0f);
  f.rgba8.assign(4 * n, 0xCD);
  f.p->rgbaOut = f.rgba.data();
  f.p->depthOut = f.depth.data();
  f.p->rgba8Out = f.rgba8.data();
  std::string err;
  rbf::Backend used = rbf::Backend::Auto;
  bool ok = rbf::render(*f.p, b, &used, &err, nullptr, nullptr, &gpu());
  if (!ok)
    std::fprintf(stderr, "render (%s): %s\n", rbf::backendName(b), err.c_str());
  RBF_CHECK(ok);
  RBF_CHECK(used == b);
  return ok;
}

struct Compare
{
  double maxDiff = 0, rmse = 0, maxDiff8 = 0, depthMismatch = 0, covered = 0;
};

int scenes = 0;
double worstMax = 0, worstRmse = 0;
int wavefrontScenes = 0, wavefrontClose = 0;
double wavefrontWorst = 0;

/// Composite frames as the CUDA wavefront renders them (Core/cuda/CudaWavefront.cu, 32
/// samples a round) must be the per-pixel kernel's frames (which serve the composite frames
/// whose wavefront buffers do not fit) within float rounding, RGBA, RGBA8 and depth. f is
/// left holding the wavefront's frame.
void checkWavefront(Frame& f, const char* name)
{
  auto renderWith = [&](bool wavefront, int* samples) {
    gpu().setCompositeWavefront(wavefront);
    const bool ok = renderFrame(f, rbf::Backend::CUDA);
    *samples = rbf::cudaLastRenderStats(gpu()).wavefrontSamples;
    return ok;
  };
  int perPixelSamples = -1, samples = -1;
  const bool ok0 = renderWith(false, &perPixelSamples);
  std::vector<float> rgba = f.rgba, depth = f.depth;
  std::vector<uint8_t> rgba8 = f.rgba8;
  const bool ok1 = renderWith(true, &samples);
  RBF_CHECK(gpu().compositeWavefront());
  RBF_CHECK(perPixelSamples == 0);
  RBF_CHECK(samples == 32);
  if (!ok0 || !ok1)
    return;
  const bool same = std::memcmp(rgba.data(), f.rgba.data(), rgba.size() * sizeof(float)) == 0 &&
    std::memcmp(depth.data(), f.depth.data(), depth.size() * sizeof(float)) == 0 &&
    rgba8 == f.rgba8;
  // Bit for bit where nvcc rounds both kernels alike; it need not: its FMA contraction may
  // differ between the per-pixel kernel and the wavefront's shading kernel, and between a
  // one-pass value-and-gradient evaluation and a value-only one (the CPU build contracts
  // nothing). So: within float rounding (on an H100: <= 2.6e-6 of the CPU).
  double maxDiff = 0, maxDiff8 = 0;
  for (size_t i = 0; i < rgba.size(); ++i)
  {
    double d = std::fabs(double(f.rgba[i]) - rgba[i]);
    maxDiff = std::max(maxDiff, d == d ? d : 1e9);
    maxDiff8 = std::max(maxDiff8, std::fabs(double(f.rgba8[i]) - rgba8[i]));
  }
  size_t depthOff = 0;
  for (size_t i = 0; i < depth.size(); ++i)
    depthOff += !(std::fabs(depth[i] - f.depth[i]) <= 1e-3f * (1.0f + std::fabs(depth[i])));
  const bool close = maxDiff <= 1e-5 && maxDiff8 <= 1 && depthOff <= depth.size() / 100;
  if (!same)
    std::printf("%s: the wavefront (%d samples a round) is %s the per-pixel kernel's: max %.2e, "
                "8-bit max %g, %zu depths apart\n",
      name, samples, close ? "within float rounding of" : "NOT close to", maxDiff, maxDiff8,
      depthOff);
  RBF_CHECK(close);
  wavefrontScenes += same;
  wavefrontClose += close;
  wavefrontWorst = std::max(wavefrontWorst, maxDiff);
}

/// Render f on the CPU and on CUDA and check the image criteria; returns the CUDA frame.
Compare compareBackends(Frame& f, const char* name)
{
  Compare c;
  Frame& cpu = f;
  if (!renderFrame(cpu, rbf::Backend::CPU))
    return c;
  std::vector<float> rgbaCpu = cpu.rgba, depthCpu = cpu.depth;
  std::vector<uint8_t> rgba8Cpu = cpu.rgba8;
  if (!renderFrame(f, rbf::Backend::CUDA))
    return c;
  if (rbf::effectiveBlendMode(*f.p) == rbf::BlendMode::Composite)
    checkWavefront(f, name);
  // An isosurface ray that grazes the surface hits it or not by the last bit of the value
  // (the backends' sums differ within 1e-6 of the range: FMA contraction on the device), and
  // its pixel then differs wholly. Such pixels, found as depths apart, are kept out of the
  // colour criteria and counted: at most 0.2 % of the covered pixels (one pixel at least).
  const bool iso = rbf::effectiveBlendMode(*f.p) == rbf::BlendMode::Isosurface;
  auto depthApart = [&](size_t px)
  {
    const float a = depthCpu[px], b = f.depth[px];
    return !(std::fabs(a - b) <= 1e-3f * (1.0f + std::fabs(a)));
  };
  size_t grazing = 0;
  double sum2 = 0;
  for (size_t i = 0; i < rgbaCpu.size(); ++i)
  {
    if (iso && depthApart(i / 4))
    {
      grazing += i % 4 == 0;
      continue;
    }
    double d = std::fabs(double(f.rgba[i]) - rgbaCpu[i]);
    if (!(d == d))
      d = 1e9; // NaN
    c.maxDiff = std::max(c.maxDiff, d);
    sum2 += d * d;
    c.maxDiff8 = std::max(c.maxDiff8, std::fabs(double(f.rgba8[i]) - rgba8Cpu[i]));
  }
  c.rmse = std::sqrt(sum2 / rgbaCpu.size());
  size_t mismatch = 0;
  for (size_t i = 0; i < depthCpu.size(); ++i)
  {
    float a = depthCpu[i], b = f.depth[i];
    if (!(std::fabs(a - b) <= 1e-3f * (1.0f + std::fabs(a))))
      ++mismatch;
    c.covered += rgbaCpu[4 * i + 3] > 0.01f;
  }
  c.depthMismatch = double(mismatch) / depthCpu.size();
  ++scenes;
  worstMax = std::max(worstMax, c.maxDiff);
  worstRmse = std::max(worstRmse, c.rmse);
  std::printf("%-44s max %.2e  rmse %.2e  8-bit max %g  depth mismatch %.3f%%  covered %.0f px\n",
    name, c.maxDiff, c.rmse, c.maxDiff8, 100 * c.depthMismatch, c.covered);
  if (grazing)
    std::printf("%-44s %zu grazing pixel(s) apart (hit on one backend only), left out above\n",
      name, grazing);
  RBF_CHECK(static_cast<double>(grazing) <= std::max(1.0, 0.002 * c.covered));
  RBF_CHECK(c.maxDiff <= 2.0 / 255.0);
  RBF_CHECK(c.rmse <= 0.5 / 255.0);
  RBF_CHECK(c.maxDiff8 <= 2.0);
  RBF_CHECK(c.depthMismatch <= 0.01);
  return c;
}

void sceneMIPGaussian()
{
  const float w0 = 0.1f, w1 = 0.8f, sx = 0.15f, sy = 0.2f, sz = 0.1f;
  rbf::Octree t = rbftest::singleRoot(w0, w1, 0.5f, 0.5f, 0.5f, sx, sy, sz, 5);
  rbf::computeConservativeBounds(t);
  rbf::computeTailBounds(t); // the renderers' early out, on both backends
  rbf::ensureSkipGrid(t); // and the fine empty-space grid
  for (int skip = 0; skip < 2; ++skip)
  {
    Frame f;
    rbf::setDefaultParams(*f.p);
    rbf::setOctree(*f.p, t);
    f.p->blendMode = rbf::BlendMode::MaximumIntensity;
    f.p->sampleDistance = 0.05f;
    f.p->skipEmpty = skip;
    grayRamp(*f.p, 0.0, 1.0, 1.0);
    topParallel(*f.p, t, 31, 31);
    compareBackends(f, skip ? "MIP of a Gaussian, skipping" : "MIP of a Gaussian");
    // The CUDA image against the closed form (independent of the CPU backend).
    double worst = 0;
    const double n = t.cubeSide();
    for (int y = 0; y < 31; ++y)
      for (int x = 0; x < 31; ++x)
      {
        double wx = (x + 0.5) / 31.0 * (n - 1), wy = (y + 0.5) / 31.0 * (n - 1);
        double ux = (wx + 0.5) / n - 0.5, uy = (wy + 0.5) / n - 0.5;
        double truth = w0 + w1 * std::exp(-0.5 * (ux * ux / (sx * sx) + uy * uy / (sy * sy)));
        worst = std::max(worst, std::fabs(f.rgba[4 * (y * 31 + x)] - truth));
      }
    std::printf("  CUDA MIP vs analytic maximum: %.2e\n", worst);
    RBF_CHECK(worst < 2e-3);
  }
}

void sceneCompositeConstant()
{
  rbf::Octree t = rbftest::singleRoot(0.5f, 0.0f, 0.5f, 0.5f, 0.5f, 1, 1, 1, 4);
  rbf::computeConservativeBounds(t);
  rbf::computeTailBounds(t); // the renderers' early out, on both backends
  rbf::ensureSkipGrid(t); // and the fine empty-space grid
  Frame f;
  rbf::setDefaultParams(*f.p);
  rbf::setOctree(*f.p, t);
  const double a = 0.05, step = 0.01;
  f.p->sampleDistance = float(step);
  f.p->earlyTermination = 2.0f;
  grayRamp(*f.p, 0.0, 1.0, a);
  rbf::correctOpacity(f.p->tf, step, 1.0);
  rbf::updateVisibleInterval(*f.p);
  double eye[3] = { 7.5, 7.5, 40 }, focal[3] = { 7.5, 7.5, 7.5 }, up[3] = { 0, 1, 0 };
  RBF_CHECK(rbf::setLookAtCamera(*f.p, t, eye, focal, up, 40, false, 1, 0.5, 100, 41, 41));
  compareBackends(f, "composite of a constant field, perspective");
}

void sceneIsoBall()
{
  rbf::Octree t = rbftest::singleRoot(0.0f, 1.0f, 0.5f, 0.5f, 0.5f, 0.2f, 0.2f, 0.2f, 5);
  rbf::computeConservativeBounds(t);
  rbf::computeTailBounds(t); // the renderers' early out, on both backends
  rbf::ensureSkipGrid(t); // and the fine empty-space grid
  for (int skip = 0; skip < 2; ++skip)
  {
    Frame f;
    rbf::setDefaultParams(*f.p);
    rbf::setOctree(*f.p, t);
    f.p->blendMode = rbf::BlendMode::Isosurface;
    f.p->isoCount = 1;
    f.p->isoValues[0] = 0.5f;
    f.p->shade = 1;
    f.p->skipEmpty = skip;
    f.p->sampleDistance = 0.25f;
    grayRamp(*f.p, 0.0, 1.0, 1.0);
    topParallel(*f.p, t, 33, 33);
    compareBackends(f, skip ? "isosurface of a Gaussian ball, skipping" : "isosurface of a Gaussian ball");
  }
}

void setupRandomScene(Frame& f, const rbf::Octree& t, int blend, int lod, int mode, int w, int h)
{
  rbf::setDefaultParams(*f.p);
  rbf::setOctree(*f.p, t);
  f.p->blend = blend;
  f.p->blendMode = static_cast<rbf::BlendMode>(mode);
  f.p->shade = 1;
  f.p->sampleDistance = 0.2f;
  f.p->lod = lod;
  f.p->lodDistance = 6.0f;
  f.p->jitter = 1;
  f.p->jitterSeed = 3;
  f.p->isoCount = 2;
  f.p->isoValues[0] = 0.3f;
  f.p->isoValues[1] = -0.4f;
  rbf::fillTransferTable(f.p->tf, -2, 2, { { -2, 0, 0, 1 }, { 0, 0, 1, 0 }, { 2, 1, 0, 0 } },
    { { -2, 0 }, { 0.05, 0 }, { 0.3, 0.9 }, { 0.6, 0 }, { 2, 0 } });
  if (mode != 0)
    rbf::fillTransferTable(f.p->tf, -2, 2, { { -2, 1, 1, 1 } }, { { -2, 0.6 } });
  rbf::correctOpacity(f.p->tf, 0.2, 1.0);
  rbf::updateVisibleInterval(*f.p);
  double eye[3] = { 40, 22, 50 }, focal[3] = { 16, 15, 14 }, up[3] = { 0, 1, 0 };
  RBF_CHECK(rbf::setLookAtCamera(*f.p, t, eye, focal, up, 35, false, 1, 1, 200, w, h));
}

void sceneRandomTrees()
{
  static const char* modes[] = { "composite", "MIP", "MinIP", "isosurface" };
  rbf::Octree t = rbftest::randomTree(5, 12, 0.6);
  rbf::computeConservativeBounds(t);
  rbf::computeTailBounds(t); // the renderers' early out, on both backends
  rbf::ensureSkipGrid(t); // and the fine empty-space grid
  for (int blend : { 1, 4, 8 })
    for (int lod = 0; lod < 2; ++lod)
      for (int mode = 0; mode < 4; ++mode)
        for (int skip = 0; skip < 2; ++skip)
        {
          Frame f;
          setupRandomScene(f, t, blend, lod, mode, 48, 40);
          f.p->skipEmpty = skip;
          if (!skip)
            f.p->earlyTermination = 2.0f;
          char name[128];
          std::snprintf(name, sizeof name, "random tree, %s, blend %d, LOD %d, skip %d", modes[mode],
            blend, lod, skip);
          Compare c = compareBackends(f, name);
          RBF_CHECK(c.covered > 50);
        }
  // Gradient opacity (composite; the factor min(1, |grad| / 0.3) from the same table).
  for (int blend : { 1, 4, 8 })
  {
    Frame f;
    setupRandomScene(f, t, blend, 0, 0, 48, 40);
    f.p->gradientOpacity = 1;
    f.p->gradientScale = (rbf::GradientTableSize - 1) / 0.3f;
    for (int i = 0; i < rbf::GradientTableSize; ++i)
      f.p->gradientOpacityTable[i] = static_cast<float>(i) / (rbf::GradientTableSize - 1);
    char name[128];
    std::snprintf(name, sizeof name, "random tree, composite, gradient opacity, blend %d", blend);
    Compare c = compareBackends(f, name);
    RBF_CHECK(c.covered > 50);
  }
  // A larger, odd-sized image (partial blocks on both axes) of a deeper tree.
  rbf::Octree deep = rbftest::randomTree(6, 21, 0.45);
  rbf::computeConservativeBounds(deep);
  rbf::computeTailBounds(deep); // the renderers' early out, on both backends
  rbf::ensureSkipGrid(deep); // and the fine empty-space grid
  for (int blend : { 1, 4, 8 })
  {
    Frame f;
    setupRandomScene(f, deep, blend, 1, 0, 301, 203);
    double eye[3] = { 90, 70, 110 }, focal[3] = { 32, 30, 31 }, up[3] = { 0, 1, 0 };
    RBF_CHECK(rbf::setLookAtCamera(*f.p, deep, eye, focal, up, 40, false, 1, 1, 400, 301, 203));
    char name[128];
    std::snprintf(name, sizeof name, "deeper tree 301x203, blend %d", blend);
    compareBackends(f, name);
  }
}

/// Compact nodes (OctreeView::compact: what renderers read for octrees on the compact
/// lattice): the CUDA frame against the CPU frame of the same compact view, the CPU frame bit
/// for bit the 32-byte one, and the device copy smaller than the 32-byte one's.
void sceneCompactTrees()
{
  static const char* modes[] = { "composite", "MIP", "MinIP", "isosurface" };
  for (int k = 0; k < 2; ++k)
  {
    rbf::Octree t = k == 0 ? rbftest::randomTree(5, 12, 0.6) : rbftest::randomTree(6, 21, 0.45);
    std::string err;
    RBF_CHECK(rbf::quantizeOctree(t, &err));
    rbf::computeTailBounds(t);
    rbf::ensureSkipGrid(t);
    rbf::Octree c = t;
    RBF_CHECK(rbf::compactOctreeNodes(c, true, &err));
    RBF_CHECK(c.view().compact != nullptr && c.view().tails != nullptr);
    size_t bytes32 = 0, bytesCompact = 0;
    for (int blend : { 1, 4, 8 })
      for (int lod = 0; lod < 2; ++lod)
        for (int mode = 0; mode < 4; ++mode)
        {
          Frame f, g;
          setupRandomScene(f, c, blend, lod, mode, 48, 40);
          setupRandomScene(g, t, blend, lod, mode, 48, 40);
          if (k == 1)
            for (Frame* h : { &f, &g })
            {
              double eye[3] = { 90, 70, 110 }, focal[3] = { 32, 30, 31 }, up[3] = { 0, 1, 0 };
              RBF_CHECK(
                rbf::setLookAtCamera(*h->p, t, eye, focal, up, 40, false, 1, 1, 400, 48, 40));
              h->p->tree = h == &f ? c.view() : t.view();
            }
          char name[128];
          std::snprintf(name, sizeof name, "compact %s tree, %s, blend %d, LOD %d",
            k ? "deeper" : "random", modes[mode], blend, lod);
          compareBackends(f, name);
          bytesCompact = std::max(bytesCompact, gpu().deviceBytes());
          RBF_CHECK(renderFrame(f, rbf::Backend::CPU));
          RBF_CHECK(renderFrame(g, rbf::Backend::CPU));
          RBF_CHECK(f.rgba == g.rgba && f.depth == g.depth);
          RBF_CHECK(renderFrame(g, rbf::Backend::CUDA));
          bytes32 = std::max(bytes32, gpu().deviceBytes());
        }
    std::printf("compact %s tree (%zu nodes): device bytes %zu compact, %zu with 32-byte nodes\n",
      k ? "deeper" : "random", t.nodes.size(), bytesCompact, bytes32);
    RBF_CHECK(bytesCompact < bytes32);
  }
}

/// The sparse skip grid (sparsifySkipGrid, the renderers' default under SkipGridBudget): the
/// CUDA frame against the CPU frame of the same sparse grid, in both node forms, and the
/// device copy holding the sparse words only.
void sceneSparseGrid()
{
  static const char* modes[] = { "composite", "MIP", "MinIP", "isosurface" };
  rbf::Octree t = rbftest::randomTree(6, 21, 0.45);
  std::string err;
  RBF_CHECK(rbf::quantizeOctree(t, &err));
  rbf::computeTailBounds(t);
  rbf::ensureSkipGrid(t);
  const size_t dense = rbf::skipGridWords(t.skipGrid.data(), t.skipGridDepth, 0) * 2;
  RBF_CHECK(rbf::sparsifySkipGrid(t, dense / 4) && t.skipGridSparse > 0);
  const size_t sparse = rbf::skipGridWords(t.skipGrid.data(), t.skipGridDepth, t.skipGridSparse) * 2;
  RBF_CHECK(sparse <= dense / 4 + 64);
  rbf::Octree c = t;
  RBF_CHECK(rbf::compactOctreeNodes(c, true, &err));
  for (const rbf::Octree* tree : { &t, &c })
    for (int blend : { 4, 8 })
      for (int mode = 0; mode < 4; ++mode)
      {
        Frame f;
        setupRandomScene(f, *tree, blend, mode == 0 ? 1 : 0, mode, 48, 40);
        double eye[3] = { 90, 70, 110 }, focal[3] = { 32, 30, 31 }, up[3] = { 0, 1, 0 };
        RBF_CHECK(rbf::setLookAtCamera(*f.p, *tree, eye, focal, up, 40, false, 1, 1, 400, 48, 40));
        f.p->tree = tree->view();
        RBF_CHECK(f.p->tree.skipGridSparse == t.skipGridSparse);
        char name[128];
        std::snprintf(name, sizeof name, "sparse grid (%zu of %zu bytes), %s, %s, blend %d", sparse,
          dense, tree == &c ? "compact" : "32-byte", modes[mode], blend);
        compareBackends(f, name);
      }
}

void sceneClipCropDepthLimit()
{
  rbf::Octree t = rbftest::randomTree(5, 5, 0.5);
  rbf::computeConservativeBounds(t);
  rbf::computeTailBounds(t); // the renderers' early out, on both backends
  rbf::ensureSkipGrid(t); // and the fine empty-space grid
  const double n = t.cubeSide();
  for (int which = 0; which < 3; ++which)
  {
    Frame f;
    setupRandomScene(f, t, 4, 0, 0, 64, 48);
    std::vector<float> limit;
    if (which == 0)
    {
      f.p->clipCount = 2;
      float pl[2][4] = { { 1, 0, 0, -float(12.0 / n) }, { -0.3f, 0.2f, -0.9f, 0.8f } };
      for (int i = 0; i < 2; ++i)
        for (int k = 0; k < 4; ++k)
          f.p->clipPlanes[i][k] = pl[i][k];
    }
    else if (which == 1)
    {
      f.p->cropping = 1;
      float pl[6] = { 0.3f, 0.7f, 0.2f, 0.6f, 0.4f, 0.9f };
      for (int i = 0; i < 6; ++i)
        f.p->croppingPlanes[i] = pl[i];
      f.p->croppingFlags = 0x2AAAAAAu ^ (1u << 13); // a checkerboard of regions minus the centre
    }
    else
    {
      // Opaque geometry in front of part of the volume.
      limit.resize(64 * 48);
      for (int y = 0; y < 48; ++y)
        for (int x = 0; x < 64; ++x)
          limit[y * 64 + x] = x < 32 ? 30.0f + y * 0.5f : 1e30f;
      f.p->depthLimit = limit.data();
    }
    static const char* names[] = { "clipping planes", "cropping regions", "depth limit" };
    compareBackends(f, names[which]);
  }
}

void cachingAndErrors()
{
  rbf::Octree t = rbftest::randomTree(5, 8, 0.5);
  rbf::computeConservativeBounds(t);
  rbf::computeTailBounds(t); // the renderers' early out, on both backends
  rbf::ensureSkipGrid(t); // and the fine empty-space grid
  Frame f;
  setupRandomScene(f, t, 8, 0, 0, 40, 30);
  renderFrame(f, rbf::Backend::CUDA);
  renderFrame(f, rbf::Backend::CUDA);
  RBF_CHECK(!rbf::cudaLastRenderStats(gpu()).nodesUploaded); // same buffer: no second copy
  RBF_CHECK(gpu().lastError().empty());
  // Changed nodes (same pointer and count): the fingerprint notices the first node.
  t.nodes[0].w0 += 0.25f;
  renderFrame(f, rbf::Backend::CUDA);
  RBF_CHECK(rbf::cudaLastRenderStats(gpu()).nodesUploaded);
  std::vector<float> first = f.rgba;

  // The owner-versioned variant, in a context of its own.
  rbf::CudaRenderContext own;
  std::string err;
  rbf::CudaRenderStats st;
  std::vector<float> out(f.rgba.size(), -1.0f);
  rbf::RenderParams& p = *f.p;
  p.rgbaOut = out.data();
  p.rgba8Out = nullptr;
  p.depthOut = nullptr;
  RBF_CHECK(rbf::cudaRender(p, own, 42, &err, &st));
  RBF_CHECK(st.nodesUploaded);
  RBF_CHECK(rbf::cudaRender(p, own, 42, &err, &st));
  RBF_CHECK(!st.nodesUploaded);
  RBF_CHECK(own.uploads() == 1);
  RBF_CHECK(out == first);
  RBF_CHECK(rbf::cudaRender(p, own, 43, &err, &st));
  RBF_CHECK(st.nodesUploaded && own.uploads() == 2);
  own.release();
  RBF_CHECK(!own.holdsDeviceData());
  RBF_CHECK(gpu().holdsDeviceData()); // another context's release leaves this one's data

  // Bad input is refused with a message, before any launch.
  p.width = 0;
  err.clear();
  RBF_CHECK(!rbf::render(p, rbf::Backend::CUDA, nullptr, &err) && !err.empty());
  RBF_CHECK(!rbf::cudaRender(p, own, 44, &err, &st));
  RBF_CHECK(!own.lastError().empty());
  p.width = 40;
  gpu().release();
  RBF_CHECK(!gpu().holdsDeviceData());
  // Still renders after the context was freed.
  renderFrame(f, rbf::Backend::CUDA);
  const rbf::CudaRenderStats last = rbf::cudaLastRenderStats(gpu());
  RBF_CHECK(last.nodesUploaded);
  std::printf("last frame: kernel %.3f ms, %d registers, block %d, %d blocks/SM\n",
    last.kernelMs, last.kernel.registers, last.kernel.blockSize, last.kernel.activeBlocksPerSM);
}

} // namespace

int main()
{
  if (!rbftest::requireGpu())
  {
    // Without a device the Auto backend must fall back to the CPU and CUDA must refuse cleanly.
    rbf::Octree t = rbftest::singleRoot(0.5f, 0.0f, 0.5f, 0.5f, 0.5f, 1, 1, 1, 4);
    Frame f;
    rbf::setDefaultParams(*f.p);
    rbf::setOctree(*f.p, t);
    topParallel(*f.p, t, 8, 8);
    std::vector<float> out(4 * 64);
    f.p->rgbaOut = out.data();
    std::string err;
    rbf::Backend used = rbf::Backend::CUDA;
    bool autoOk = rbf::render(*f.p, rbf::Backend::Auto, &used, &err) && used == rbf::Backend::CPU;
    bool cudaRefused = !rbf::render(*f.p, rbf::Backend::CUDA, nullptr, &err) && !err.empty();
    std::printf("without a device: Auto fell back to the CPU: %s; CUDA refused with \"%s\"\n",
      autoOk ? "yes" : "NO", err.c_str());
    rbf::CudaRenderContext none;
    rbf::render(*f.p, rbf::Backend::Auto, nullptr, nullptr, nullptr, nullptr, &none);
    bool reasons = !rbf::cudaUnavailableReason().empty() && !none.lastError().empty();
    return autoOk && cudaRefused && reasons && !rbf::cudaAvailable() ? rbftest::SkipCode : 1;
  }
  RBF_CHECK(rbf::cudaAvailable());
  RBF_CHECK(rbf::cudaUnavailableReason().empty());
  sceneMIPGaussian();
  sceneCompositeConstant();
  sceneIsoBall();
  sceneRandomTrees();
  sceneCompactTrees();
  sceneSparseGrid();
  sceneClipCropDepthLimit();
  cachingAndErrors();
  std::printf("%d scenes: worst max channel difference %.2e (limit %.2e), worst RMSE %.2e (limit %.2e)\n",
    scenes, worstMax, 2.0 / 255, worstRmse, 0.5 / 255);
  std::printf(
    "wavefront: %d composite scenes within 1e-5 of the per-pixel kernel's (worst %.2e), %d of "
    "them bit for bit\n", wavefrontClose, wavefrontWorst, wavefrontScenes);
  return RBF_TEST_RESULT();
}
