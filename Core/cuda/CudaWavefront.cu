// SPDX-License-Identifier: BSD-3-Clause
// Composite frames as a wavefront of rounds. The per-pixel kernel runs castRay's whole march
// in one thread, and the lanes of a warp part ways: one skips a cell with one load while
// its neighbour evaluates a sample, another has terminated (Nsight Compute: 10-12 of 32
// lanes active, Docs/CUDA.md). Here each round has three passes over the rays still going:
//   march:     each ray walks its lattice (skip grid, node bounds, cropping: marchComposite)
//              and records its next n visited samples, then stops where it is;
//   shade:     one thread per recorded sample evaluates and shades it (shadeCompositeSample):
//              a warp takes 32 samples of one ray, close together, through the same nodes;
//   composite: each ray composites its samples in order (compositeSample), stops on early
//              termination or at its end (and writes its pixel), else stays for the next round.
// A stable compaction keeps the rays that go on in their first order (8x4 pixel tiles).
#include "CudaWavefront.h"

#include <cub/device/device_select.cuh>

#include <utility>

namespace rbf
{
namespace cudadetail
{
namespace
{

/// What a ray carries from round to round.
struct WfRay
{
  detail::RaySetup s;
  detail::CompositeMarch m;
  detail::CompositeAccum c;
  int ended; // the march reached the ray's end
};

/// Slot i of the first round's list -> pixel (x, y) in 8x4 tiles (as the per-pixel kernel's
/// warps), or false for the padding of partial tiles.
__device__ inline bool tilePixel(int i, int w, int h, int* x, int* y)
{
  const int tilesX = (w + TileWidth - 1) / TileWidth;
  const int tile = i / 32, lane = i % 32;
  *x = (tile % tilesX) * TileWidth + lane % TileWidth;
  *y = (tile / tilesX) * 4 + lane / TileWidth;
  return *x < w && *y < h;
}

struct InitRays
{
  const RenderParams* __restrict__ p;
  WfRay* rays;
  int* ids;
  int* flags;
  __device__ void operator()(int i) const
  {
    const RenderParams& q = *p;
    int x, y;
    flags[i] = 0;
    if (!tilePixel(i, q.width, q.height, &x, &y))
      return;
    const int pix = y * q.width + x;
    ids[i] = pix;
    WfRay r;
    if (q.tree.nodeCount == 0 || !detail::setupRay(q, x, y, &r.s))
    {
      detail::writePixel(q, pix, 0, 0, 0, 0, -1.0f);
      return;
    }
    r.m = detail::compositeMarchStart(q, r.s);
    r.c = detail::CompositeAccum{ 0.0f, 0.0f, 0.0f, 0.0f, -1.0f };
    r.ended = 0;
    rays[pix] = r;
    flags[i] = 1;
  }
};

/// RayCacheMode bits of the kernels' evaluator for a node form (their only one).
constexpr int formMode(NodeForm f)
{
  return f == NodeForm::Compact ? detail::RayNodesCompact : detail::RayNodesPaper32;
}

template <int Blend, NodeForm Form>
struct MarchRays
{
  const RenderParams* __restrict__ p;
  const int* active;
  WfRay* rays;
  float4* samples; // u and (as int bits) the level
  int2* steps;     // k, next: the base steps a sample stands for
  int* counts;
  int n;
  __device__ void operator()(int slot) const
  {
    const RenderParams& q = *p;
    WfRay& r = rays[active[slot]];
    const detail::RaySetup s = r.s;
    detail::CompositeMarch m = r.m;
    detail::RayEval<Blend, detail::RayCacheNone | formMode(Form)> ev;
    float4* out = samples + static_cast<size_t>(slot) * n;
    int2* st = steps + static_cast<size_t>(slot) * n;
    int c = 0;
    const bool ended =
      detail::marchComposite(q, s, ev, m, [&](Vec3 u, float, int k, int next, int level, bool) {
        out[c] = make_float4(u.x, u.y, u.z, __int_as_float(level));
        st[c] = make_int2(k, next);
        ++c;
        return c < n;
      });
    counts[slot] = c;
    r.m = m;
    r.ended = ended ? 1 : 0;
  }
};

template <int Blend, NodeForm Form>
struct ShadeSamples
{
  // The per-pixel kernel's register budget (Docs/CUDA.md: 64 registers, 4 blocks of 256).
  static constexpr int MinBlocksPerSM = 4;
  const RenderParams* __restrict__ p;
  const int* active;
  const WfRay* rays;
  const float4* samples;
  const int* counts;
  float4* shaded;
  int n;
  __device__ void operator()(int i) const
  {
    const int slot = i / n;
    if (i - slot * n >= counts[slot])
      return;
    const RenderParams& q = *p;
    const float4 in = samples[i];
    const Vec3 u = make_vec3(in.x, in.y, in.z);
    const int level = __float_as_int(in.w);
    const Vec3 view = rays[active[slot]].s.viewWorld;
    // Value and gradient in one pass where the sample is likely visible: its skip-grid cell's
    // bound of F lies inside the visible range (the per-pixel kernel asks whether the ray's
    // previous sample was visible, which a sample shaded on its own cannot know). Only the
    // speed depends on it.
    bool withGrad = false;
    const int gd = level < q.tree.skipGridDepth ? level : q.tree.skipGridDepth;
    if (q.shade && q.tree.skipGrid && gd >= 1)
    {
      int cell[3];
      const float lo = q.visibleLo, hi = q.visibleHi;
      withGrad = detail::gridSkippable(
        q.tree, gd, u, cell, [lo, hi](float a, float b) { return a >= lo && b <= hi; });
    }
    detail::RayEval<Blend, detail::RayCacheNone | formMode(Form)> ev;
    float r = 0.0f, g = 0.0f, b = 0.0f;
    const float a = detail::shadeCompositeSample(q, ev, u, level, view, withGrad, &r, &g, &b);
    shaded[i] = make_float4(r, g, b, a);
  }
};

struct CompositeRays
{
  const RenderParams* __restrict__ p;
  const int* active;
  WfRay* rays;
  const int2* steps;
  const float4* shaded;
  const int* counts;
  int* flags;
  int n;
  __device__ void operator()(int slot) const
  {
    const RenderParams& q = *p;
    const int pix = active[slot];
    WfRay& r = rays[pix];
    detail::CompositeAccum c = r.c;
    const int m = counts[slot];
    const size_t base = static_cast<size_t>(slot) * n;
    bool done = false;
    for (int j = 0; j < m && !done; ++j)
    {
      const float4 o = shaded[base + j];
      if (o.w > 0.0f)
      {
        const int2 kn = steps[base + j];
        // The march's own t of that sample (same expression, same bits).
        const float t = (static_cast<float>(kn.x) + r.s.jit) * q.sampleDistance;
        done = detail::compositeSample(q, c, o.x, o.y, o.z, o.w, kn.x, kn.y, t);
      }
    }
    if (done || r.ended)
    {
      detail::writePixel(q, pix, c.r, c.g, c.b, c.a, c.depth);
      flags[slot] = 0;
    }
    else
    {
      r.c = c;
      flags[slot] = 1;
    }
  }
};

// 32 samples a round: one warp shades one ray's round. On an H100 at 1024^2 the wavefront
// renders the head's 4-/8-sample frame in 19.6 / 28.5 ms against the per-pixel kernel's
// 26.2 / 48.9 ms, within 2.6e-6 of the CPU on every test scene (Docs/CUDA.md).
constexpr int WavefrontSamples = 32;
constexpr std::size_t SampleBytes = sizeof(float4) + sizeof(int2) + sizeof(float4);
constexpr std::size_t SampleBudget = std::size_t(2) << 30;

template <int Blend, NodeForm Form>
bool renderBlend(const RenderParams& d, const RenderParams* dp, int n, WavefrontBuffers& b,
  CudaKernelStats* ks, std::string* err, bool* noMemory)
{
  const int w = d.width, h = d.height;
  const std::size_t pixels = static_cast<std::size_t>(w) * h;
  const int tilesX = (w + TileWidth - 1) / TileWidth, tilesY = (h + 3) / 4;
  const std::size_t padded = static_cast<std::size_t>(tilesX) * tilesY * 32;
  if (padded > static_cast<std::size_t>(1) << 30)
  {
    if (err)
      *err = "wavefront: image too large";
    return false;
  }
  const int slots = static_cast<int>(padded);
  std::size_t scratchBytes = 0;
  if (!ok(cub::DeviceSelect::Flagged(nullptr, scratchBytes, static_cast<int*>(nullptr),
            static_cast<int*>(nullptr), static_cast<int*>(nullptr), static_cast<int*>(nullptr),
            slots, 0),
        "cub::DeviceSelect (size)", err))
    return false;
  if (noMemory)
    *noMemory = false;
  if (!b.rays.reserve(pixels * sizeof(WfRay), "cudaMalloc(wavefront rays)", err) ||
    !b.listA.reserve(padded * sizeof(int), "cudaMalloc(wavefront list)", err) ||
    !b.listB.reserve(padded * sizeof(int), "cudaMalloc(wavefront list)", err) ||
    !b.flags.reserve(padded * sizeof(int), "cudaMalloc(wavefront flags)", err) ||
    !b.counts.reserve(pixels * sizeof(int), "cudaMalloc(wavefront counts)", err) ||
    !b.samplesIn.reserve(pixels * n * sizeof(float4), "cudaMalloc(wavefront samples)", err) ||
    !b.samplesSteps.reserve(pixels * n * sizeof(int2), "cudaMalloc(wavefront samples)", err) ||
    !b.samplesOut.reserve(pixels * n * sizeof(float4), "cudaMalloc(wavefront samples)", err) ||
    !b.selected.reserve(sizeof(int), "cudaMalloc(wavefront count)", err) ||
    !b.scratch.reserve(scratchBytes, "cudaMalloc(wavefront scratch)", err))
  {
    if (noMemory)
      *noMemory = true;
    b.release();
    return false;
  }
  int* active = static_cast<int*>(b.listA.ptr);
  int* spare = static_cast<int*>(b.listB.ptr);
  int* flags = static_cast<int*>(b.flags.ptr);
  int* counts = static_cast<int*>(b.counts.ptr);
  int* selected = static_cast<int*>(b.selected.ptr);
  WfRay* rays = static_cast<WfRay*>(b.rays.ptr);
  float4* samples = static_cast<float4*>(b.samplesIn.ptr);
  int2* steps = static_cast<int2*>(b.samplesSteps.ptr);
  float4* shaded = static_cast<float4*>(b.samplesOut.ptr);

  InitRays init{ dp, rays, spare, flags };
  if (!parallelFor1D(init, slots, 0, err))
    return false;
  if (!ok(cub::DeviceSelect::Flagged(
            b.scratch.ptr, scratchBytes, spare, flags, active, selected, slots, 0),
        "cub::DeviceSelect", err))
    return false;
  int count = 0;
  if (!ok(cudaMemcpy(&count, selected, sizeof(int), cudaMemcpyDeviceToHost), "wavefront count",
        err))
    return false;
  while (count > 0)
  {
    MarchRays<Blend, Form> march{ dp, active, rays, samples, steps, counts, n };
    ShadeSamples<Blend, Form> shade{ dp, active, rays, samples, counts, shaded, n };
    CompositeRays comp{ dp, active, rays, steps, shaded, counts, flags, n };
    if (!parallelFor1D(march, count, 0, err) || !parallelFor1D(shade, count * n, 0, err) ||
      !parallelFor1D(comp, count, 0, err))
      return false;
    if (!ok(cub::DeviceSelect::Flagged(
              b.scratch.ptr, scratchBytes, active, flags, spare, selected, count, 0),
          "cub::DeviceSelect", err))
      return false;
    if (!ok(cudaMemcpy(&count, selected, sizeof(int), cudaMemcpyDeviceToHost),
          "wavefront round", err))
      return false;
    std::swap(active, spare);
  }
  *ks = statsFor1D<ShadeSamples<Blend, Form>>();
  return true;
}

/// withFrameKind's view of a wavefront frame: the blend becomes renderBlend's template
/// argument there, as it becomes castRay's and the CPU tile table's; only composite frames
/// have a wavefront (wavefrontSamples gives 0 for the others, so this error means a caller bug).
struct WavefrontKind
{
  const RenderParams& d;
  const RenderParams* dp;
  int n;
  WavefrontBuffers& b;
  CudaKernelStats* ks;
  std::string* err;
  bool* noMemory;
  template <int Blend, BlendMode BM>
  bool run() const
  {
    if (BM != BlendMode::Composite)
    {
      if (err)
        *err = "wavefront: only composite frames";
      return false;
    }
    return d.tree.compact ? renderBlend<Blend, NodeForm::Compact>(d, dp, n, b, ks, err, noMemory)
                          : renderBlend<Blend, NodeForm::Paper32>(d, dp, n, b, ks, err, noMemory);
  }
};

} // namespace

int wavefrontSamples(const RenderParams& p)
{
  if (effectiveBlendMode(p) != BlendMode::Composite)
    return 0;
  int n = WavefrontSamples;
  const std::size_t pixels = static_cast<std::size_t>(p.width) * p.height;
  while (n > 4 && pixels * n * SampleBytes > SampleBudget)
    n /= 2;
  return pixels * n * SampleBytes > SampleBudget ? 0 : n;
}

bool renderWavefront(const RenderParams& d, const RenderParams* dp, int n, WavefrontBuffers& b,
  CudaKernelStats* ks, std::string* err, bool* noMemory)
{
  if (n <= 0 || d.width <= 0 || d.height <= 0)
  {
    if (err)
      *err = "wavefront: nothing to render";
    return false;
  }
  return withFrameKind(d, WavefrontKind{ d, dp, n, b, ks, err, noMemory });
}

} // namespace cudadetail
} // namespace rbf
