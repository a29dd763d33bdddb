// SPDX-License-Identifier: BSD-3-Clause
// The CPU backend and the one dispatch point between backends.
#include "rbf/Render.h"
#include "rbf/Blend.h"

#include "rbf/Octree.h"

#include "RenderTiles.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <iterator>
#include <memory>
#include <sstream>

#include <omp.h>

namespace rbf
{

const char* backendName(Backend b)
{
  switch (b)
  {
    case Backend::CPU:
      return "CPU";
    case Backend::CUDA:
      return "CUDA";
    default:
      return "Auto";
  }
}

void setDefaultParams(RenderParams& p)
{
  p = RenderParams{};
  p.blend = static_cast<uint32_t>(kDefaultBlend);
  p.maxLevel = MaxLevels;
  p.blendMode = BlendMode::Composite;
  p.isoCount = 0;
  p.shade = 0;
  p.ambient = 0.1f;
  p.diffuse = 0.7f;
  p.specular = 0.2f;
  p.specularPower = 10.0f;
  p.lightDirection = make_vec3(0, 0, 1);
  p.earlyTermination = 0.998f;
  p.skipEmpty = 1;
  p.visibleLo = -3.0e38f;
  p.visibleHi = 3.0e38f;
  p.lod = 0;
  p.lodDistance = 0.0f;
  p.lodMaxReduction = 3;
  p.lodMinLevel = 0;
  p.jitter = 0;
  p.jitterSeed = 0;
  p.cropping = 0;
  p.croppingFlags = 1u << 13; // the central region, VTK_CROP_SUBVOLUME
  p.clipCount = 0;
  p.sampleDistance = 1.0f;
  p.tf.rangeLo = 0.0f;
  p.tf.rangeHi = 1.0f;
  p.gradientOpacity = 0;
  p.gradientScale = 0.0f;
  for (float& e : p.gradientOpacityTable)
    e = 1.0f;
  p.normal = NormalMode::CentralDifference;
  p.normalStep = make_vec3(1.0f, 1.0f, 1.0f);
  p.lightAmbient = make_vec3(1.0f, 1.0f, 1.0f);
  p.lightDiffuse = make_vec3(1.0f, 1.0f, 1.0f);
  p.lightSpecular = make_vec3(1.0f, 1.0f, 1.0f);
  p.moreLightCount = 0;
}

void setOctree(RenderParams& p, const Octree& tree)
{
  p.tree = tree.view();
  const double n = static_cast<double>(tree.cubeSide());
  float lo[3], hi[3], sc[3];
  for (int a = 0; a < 3; ++a)
  {
    lo[a] = static_cast<float>(0.5 / n);
    hi[a] = static_cast<float>((std::max(tree.info.dims[a], 1) - 0.5) / n);
    sc[a] = static_cast<float>(1.0 / (tree.info.spacing[a] * n));
  }
  p.volumeLo = make_vec3(lo[0], lo[1], lo[2]);
  p.volumeHi = make_vec3(hi[0], hi[1], hi[2]);
  p.octreeScale = make_vec3(sc[0], sc[1], sc[2]);
  // One voxel: the input's sample spacing in octree units (the same on every axis).
  const float voxel = static_cast<float>(1.0 / n);
  p.normalStep = make_vec3(voxel, voxel, voxel);
}

void setFrustumCorners(RenderParams& p, const Octree& tree, const double nearLL[3],
  const double nearLR[3], const double nearUL[3], const double farLL[3], const double farLR[3],
  const double farUL[3], int width, int height)
{
  double uNLL[3], uNLR[3], uNUL[3], uFLL[3], uFLR[3], uFUL[3];
  tree.worldToOctree(nearLL, uNLL);
  tree.worldToOctree(nearLR, uNLR);
  tree.worldToOctree(nearUL, uNUL);
  tree.worldToOctree(farLL, uFLL);
  tree.worldToOctree(farLR, uFLR);
  tree.worldToOctree(farUL, uFUL);
  const double w = width > 0 ? width : 1, h = height > 0 ? height : 1;
  auto v = [](double x, double y, double z) {
    return make_vec3(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
  };
  p.width = width;
  p.height = height;
  p.rayOrigin = v(uNLL[0], uNLL[1], uNLL[2]);
  p.rayOriginDx = v((uNLR[0] - uNLL[0]) / w, (uNLR[1] - uNLL[1]) / w, (uNLR[2] - uNLL[2]) / w);
  p.rayOriginDy = v((uNUL[0] - uNLL[0]) / h, (uNUL[1] - uNLL[1]) / h, (uNUL[2] - uNLL[2]) / h);
  double s0[3], sx[3], sy[3];
  for (int a = 0; a < 3; ++a)
  {
    s0[a] = uFLL[a] - uNLL[a];
    sx[a] = ((uFLR[a] - uNLR[a]) - s0[a]) / w;
    sy[a] = ((uFUL[a] - uNUL[a]) - s0[a]) / h;
  }
  p.rayDir = v(s0[0], s0[1], s0[2]);
  p.rayDirDx = v(sx[0], sx[1], sx[2]);
  p.rayDirDy = v(sy[0], sy[1], sy[2]);
}

bool setLookAtCamera(RenderParams& p, const Octree& tree, const double eye[3],
  const double focal[3], const double up[3], double viewAngle, bool parallel,
  double parallelScale, double nearDist, double farDist, int width, int height)
{
  double d[3] = { focal[0] - eye[0], focal[1] - eye[1], focal[2] - eye[2] };
  double dl = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  if (!(dl > 0.0) || width <= 0 || height <= 0 || !(farDist > nearDist) || !(nearDist >= 0.0))
    return false;
  for (double& c : d)
    c /= dl;
  double r[3] = { d[1] * up[2] - d[2] * up[1], d[2] * up[0] - d[0] * up[2],
    d[0] * up[1] - d[1] * up[0] };
  double rl = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
  if (!(rl > 0.0))
    return false;
  for (double& c : r)
    c /= rl;
  double u[3] = { r[1] * d[2] - r[2] * d[1], r[2] * d[0] - r[0] * d[2], r[0] * d[1] - r[1] * d[0] };
  const double aspect = double(width) / double(height);
  double corner[2][3][3]; // [near/far][LL, LR, UL][xyz]
  const double ndc[3][2] = { { -1, -1 }, { 1, -1 }, { -1, 1 } };
  for (int f = 0; f < 2; ++f)
  {
    double dist = f == 0 ? nearDist : farDist;
    for (int c = 0; c < 3; ++c)
    {
      double hx, hy;
      if (parallel)
      {
        hx = ndc[c][0] * parallelScale * aspect;
        hy = ndc[c][1] * parallelScale;
      }
      else
      {
        double t = std::tan(viewAngle * 0.5 * 3.14159265358979323846 / 180.0);
        hx = ndc[c][0] * t * aspect * dist;
        hy = ndc[c][1] * t * dist;
      }
      for (int a = 0; a < 3; ++a)
        corner[f][c][a] = eye[a] + dist * d[a] + hx * r[a] + hy * u[a];
    }
  }
  setFrustumCorners(p, tree, corner[0][0], corner[0][1], corner[0][2], corner[1][0], corner[1][1],
    corner[1][2], width, height);
  return true;
}

void updateVisibleInterval(RenderParams& p)
{
  float lo, hi;
  visibleInterval(p.tf, &lo, &hi);
  p.visibleLo = lo;
  p.visibleHi = hi;
}

std::string validateParams(const RenderParams& p)
{
  std::ostringstream s;
  if (p.width <= 0 || p.height <= 0 || p.width > 32768 || p.height > 32768)
    s << "image size " << p.width << "x" << p.height << " is not in 1..32768";
  else if (!p.rgbaOut && !p.rgba8Out && !p.depthOut)
    s << "no output buffer";
  else if (p.tree.nodeCount > 0 && !p.tree.nodes &&
    !(p.tree.compact && p.tree.childRank && p.tree.compactTable))
    s << "octree has nodes but no node buffer";
  else if (p.blend != 1 && p.blend != 4 && p.blend != 8)
    s << "blend must be 1, 4 or 8 (got " << p.blend << ")";
  else if (!(p.sampleDistance > 0.0f) || !std::isfinite(p.sampleDistance))
    s << "sample distance must be positive";
  else if (!(p.octreeScale.x != 0.0f && p.octreeScale.y != 0.0f && p.octreeScale.z != 0.0f))
    s << "octree scale is zero (setOctree not called?)";
  else if (p.clipCount < 0 || p.clipCount > MaxClipPlanes)
    s << "clip plane count " << p.clipCount << " is not in 0.." << MaxClipPlanes;
  else if (p.blendMode == BlendMode::Isosurface && (p.isoCount < 0 || p.isoCount > MaxIsoValues))
    s << "iso value count " << p.isoCount << " is not in 0.." << MaxIsoValues;
  else if (p.lod && p.lodDistance > 0.0f && (p.lodMaxReduction < 0 || p.lodMaxReduction > 20))
    s << "LOD max reduction must be in 0..20";
  else if (p.gradientOpacity && !(p.gradientScale >= 0.0f && std::isfinite(p.gradientScale)))
    s << "gradient-opacity scale must be finite and >= 0";
  else if (p.normal != NormalMode::Analytic && p.normal != NormalMode::CentralDifference)
    s << "unknown shading normal " << static_cast<int>(p.normal);
  else if (p.normal != NormalMode::Analytic &&
    !(p.normalStep.x > 0.0f && p.normalStep.y > 0.0f && p.normalStep.z > 0.0f &&
      std::isfinite(p.normalStep.x) && std::isfinite(p.normalStep.y) &&
      std::isfinite(p.normalStep.z)))
    s << "shading-normal step must be finite and > 0";
  else if (p.gradientOpacity &&
    !std::all_of(std::begin(p.gradientOpacityTable), std::end(p.gradientOpacityTable),
      [](float e) { return e >= 0.0f && e <= 1.0f; }))
    s << "gradient-opacity table entries must be in [0, 1]";
  else
  {
    // The sample index is an int: bound the steps per ray.
    double span = 0.0;
    for (int a = 0; a < 3; ++a)
    {
      double e = (get(p.volumeHi, a) - get(p.volumeLo, a)) / get(p.octreeScale, a);
      span += e * e;
    }
    if (std::sqrt(span) / p.sampleDistance > 1.0e8)
      s << "sample distance too small for the volume (more than 1e8 steps per ray)";
  }
  return s.str();
}

#ifndef RBF_HAVE_CUDA
bool cudaAvailable() { return false; }

// Without CUDA a context holds nothing but its one setting.
struct CudaRenderContext::Impl
{
  bool wavefront = true;
};
CudaRenderContext::CudaRenderContext()
  : State(new Impl)
{
}
CudaRenderContext::~CudaRenderContext() = default;
void CudaRenderContext::release() {}
bool CudaRenderContext::holdsDeviceData() const { return false; }
int CudaRenderContext::uploads() const { return 0; }
std::size_t CudaRenderContext::deviceBytes() const { return 0; }
std::size_t CudaRenderContext::octreeDeviceBytes() const { return 0; }
std::string CudaRenderContext::lastError() const { return std::string(); }
void CudaRenderContext::setCompositeWavefront(bool on) { this->State->wavefront = on; }
bool CudaRenderContext::compositeWavefront() const { return this->State->wavefront; }
#else
bool cudaAvailable() { return cudaDeviceUsable(); }
#endif

namespace
{
// Which copy of the ray caster runs (RenderTiles.h): the AVX2 one where the CPU has AVX2
// and the build has it, else the baseline one (core.TestRayCast compares the library's copy
// with its own baseline copy: the same bits).
bool cpuHasAVX2()
{
#if (defined(__x86_64__) || defined(__i386__)) && (defined(__GNUC__) || defined(__clang__))
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") != 0;
#else
  return false;
#endif
}

detail::TileFunction tileFunction(const RenderParams& p)
{
  static const bool avx2 = cpuHasAVX2();
  detail::TileFunction f = avx2 ? detail::tileFunctionAVX2(p) : nullptr;
  return f ? f : detail::tileFunctionHere(p);
}

bool renderCPU(const RenderParams& p, RenderProgress progress, void* user)
{
  const detail::TileFunction cast = tileFunction(p);
  constexpr int Tile = 16;
  const int tx = (p.width + Tile - 1) / Tile, ty = (p.height + Tile - 1) / Tile;
  // Bands of tile rows let the caller see progress and abort between them.
  const int bandRows = progress ? std::max(1, ty / 16) : ty;
  for (int band = 0; band < ty; band += bandRows)
  {
    const int rows = std::min(bandRows, ty - band);
    const int tiles = rows * tx;
#pragma omp parallel for schedule(dynamic, 1)
    for (int i = 0; i < tiles; ++i)
    {
      const int x0 = (i % tx) * Tile, y0 = (band + i / tx) * Tile;
      const int x1 = std::min(x0 + Tile, p.width), y1 = std::min(y0 + Tile, p.height);
      cast(p, x0, y0, x1, y1);
    }
    if (progress && progress(double(band + rows) / double(ty), user))
      return false;
  }
  return true;
}
} // namespace

bool render(const RenderParams& p, Backend backend, Backend* used, std::string* err,
  RenderProgress progress, void* user, CudaRenderContext* gpu)
{
  std::string problem = validateParams(p);
  if (!problem.empty())
  {
    if (err)
      *err = problem;
    return false;
  }
  if (backend == Backend::CUDA || backend == Backend::Auto)
  {
#ifdef RBF_HAVE_CUDA
    std::string cerr;
    std::unique_ptr<CudaRenderContext> own;
    if (!gpu)
    {
      own.reset(new CudaRenderContext);
      gpu = own.get();
    }
    if (cudaRender(p, *gpu, &cerr))
    {
      if (used)
        *used = Backend::CUDA;
      return true;
    }
    if (backend == Backend::CUDA)
    {
      if (err)
        *err = "CUDA backend failed: " + cerr;
      return false;
    }
#else
    (void)gpu;
    if (backend == Backend::CUDA)
    {
      if (err)
        *err = "this build has no CUDA backend (configure with -DRBF_ENABLE_CUDA=ON)";
      return false;
    }
#endif
  }
  if (used)
    *used = Backend::CPU;
  if (!renderCPU(p, progress, user))
  {
    if (err)
      *err = "aborted";
    return false;
  }
  return true;
}

} // namespace rbf
