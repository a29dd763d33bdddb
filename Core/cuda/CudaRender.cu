// SPDX-License-Identifier: BSD-3-Clause
// The CUDA backend of rbf::render: one thread per pixel runs rbf::castRay (RayCast.h), the
// same function body as the CPU backend; composite frames run the same march, shading and
// compositing functions as a wavefront instead (CudaWavefront.cu). The device octree stays in
// its owner's CudaRenderContext between frames; parameters (camera, transfer function) go up
// every frame, the outputs come back.
#include "rbf/CudaDevice.h"
#include "rbf/CudaLaunch.h"
#include "rbf/CudaRender.h"
#include "rbf/Render.h"

#include "CudaWavefront.h"

#include <cuda_runtime.h>

#include <chrono>
#include <cstring>
#include <mutex>

namespace rbf
{

using cudadetail::ok;

namespace
{

// castRay reads the frame's parameters through a pointer to a copy in device global memory
// (uniform loads hit L1). Passing the struct as a kernel argument was ruled out: castRay takes
// it by reference, so nvcc copied the 16 KB struct into each thread's stack frame. A __constant__
// copy serialises the transfer-function lookups, which differ across a warp. MinBlocksPerSM = 4
// caps registers at 64 with 256-thread blocks; the occupancy it buys outweighs the extra
// instructions (Docs/CUDA.md).
// One copy per node form (Mode: RayNodesPaper32 or RayNodesCompact; NodeForm in Octree.h).
template <int Mode>
struct RayFunctor
{
  static constexpr int MinBlocksPerSM = 4;
  const RenderParams* __restrict__ p;
  __device__ void operator()(int x, int y) const
  {
    castRay<detail::RayCacheNone | Mode>(*p, x, y);
  }
};

template <typename F>
bool launchRays(const RenderParams* dp, int w, int h, CudaKernelStats* ks, std::string* err)
{
  F f;
  f.p = dp;
  if (!cudadetail::parallelFor2D(f, w, h, 0, err))
    return false;
  *ks = cudadetail::statsFor<F>();
  return true;
}

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0)
{
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

/// Device buffers reused from frame to frame (they only grow).
struct FrameBuffers
{
  cudadetail::DeviceBuffer params, depthLimit, rgba, rgba8, depth;
  cudadetail::WavefrontBuffers wavefront;
  cudaEvent_t start = nullptr, stop = nullptr;
  bool events(std::string* err)
  {
    if (start)
      return true;
    if (!ok(cudaEventCreate(&start), "cudaEventCreate", err))
      return false;
    if (!ok(cudaEventCreate(&stop), "cudaEventCreate", err))
    {
      cudaEventDestroy(start);
      start = nullptr;
      return false;
    }
    return true;
  }
  std::size_t bytes() const
  {
    return params.bytes + depthLimit.bytes + rgba.bytes + rgba8.bytes + depth.bytes +
      wavefront.bytes();
  }
  void release()
  {
    params.release();
    depthLimit.release();
    rgba.release();
    rgba8.release();
    depth.release();
    wavefront.release();
    if (start)
      cudaEventDestroy(start);
    if (stop)
      cudaEventDestroy(stop);
    start = stop = nullptr;
  }
};

const std::string& probeReason()
{
  static const std::string r = [] {
    std::string why;
    return cudaProbe(0, nullptr, &why) ? std::string() : why;
  }();
  return r;
}

/// A stand-in for a data version when the caller has none: FNV-1a over the pointers, the
/// sizes and up to 4096 nodes spread over the buffer (including first and last).
uint64_t nodeFingerprint(const OctreeView& v)
{
  uint64_t h = 1469598103934665603ull;
  auto mix = [&h](const void* data, std::size_t n) {
    const unsigned char* c = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i)
    {
      h ^= c[i];
      h *= 1099511628211ull;
    }
  };
  const void* ptr[2] = { v.nodes, v.compact };
  mix(ptr, sizeof ptr);
  mix(&v.nodeCount, sizeof v.nodeCount);
  mix(&v.levels, sizeof v.levels);
  // The side buffers ride with the nodes: a remade skip grid (another depth) or tail bounds
  // that came later must reach the card too.
  const void* side[2] = { v.skipGrid, v.tails };
  mix(side, sizeof side);
  mix(&v.skipGridDepth, sizeof v.skipGridDepth);
  mix(&v.skipGridWindow, sizeof v.skipGridWindow);
  mix(&v.skipGridSparse, sizeof v.skipGridSparse);
  if (v.nodes && v.nodeCount)
  {
    const uint32_t samples = v.nodeCount < 4096u ? v.nodeCount : 4096u;
    for (uint32_t s = 0; s < samples; ++s)
    {
      uint64_t i = samples > 1 ? static_cast<uint64_t>(s) * (v.nodeCount - 1) / (samples - 1) : 0;
      mix(&v.nodes[i], sizeof(PackedNode));
    }
  }
  if (v.compact && v.nodeCount)
  {
    const uint32_t samples = v.nodeCount < 4096u ? v.nodeCount : 4096u;
    for (uint32_t s = 0; s < samples; ++s)
    {
      uint64_t i = samples > 1 ? static_cast<uint64_t>(s) * (v.nodeCount - 1) / (samples - 1) : 0;
      mix(&v.compact[i], sizeof(CompactNode));
    }
    mix(v.compactTable, sizeof(float) * compactTableSize(v.levels));
  }
  return h == 0 ? 1 : h; // 0 never matches a held buffer's "nothing"
}

bool renderImpl(const RenderParams& p, CudaOctreeBuffer& nodes, uint64_t version,
  FrameBuffers& fb, bool wavefrontOn, std::string* err, CudaRenderStats* stats)
{
  const Clock::time_point t0 = Clock::now();
  CudaRenderStats st;
  if (p.width <= 0 || p.height <= 0)
  {
    if (err)
      *err = "cudaRender: empty image";
    return false;
  }
  if (p.tree.nodeCount > 0 && !p.tree.nodes &&
    !(p.tree.compact && p.tree.childRank && p.tree.compactTable))
  {
    if (err)
      *err = "cudaRender: no node buffer";
    return false;
  }
  const int before = nodes.uploads();
  if (!nodes.ensure(p.tree, version, err))
    return false;
  st.nodesUploaded = nodes.uploads() != before;

  const std::size_t pixels = static_cast<std::size_t>(p.width) * p.height;
  RenderParams d = p;
  d.tree = nodes.deviceView();
  if (!p.tree.skipGrid) // this frame skips by node bounds only
  {
    d.tree.skipGrid = nullptr;
    d.tree.skipGridDepth = -1;
    d.tree.skipGridSparse = 0;
  }
  d.depthLimit = nullptr;
  d.rgbaOut = nullptr;
  d.rgba8Out = nullptr;
  d.depthOut = nullptr;
  if (p.depthLimit)
  {
    if (!fb.depthLimit.reserve(pixels * sizeof(float), "cudaMalloc(depth limit)", err) ||
      !ok(cudaMemcpyAsync(fb.depthLimit.ptr, p.depthLimit, pixels * sizeof(float),
            cudaMemcpyHostToDevice, 0),
        "cudaMemcpy(depth limit)", err))
      return false;
    d.depthLimit = static_cast<const float*>(fb.depthLimit.ptr);
  }
  if (p.rgbaOut)
  {
    if (!fb.rgba.reserve(pixels * 4 * sizeof(float), "cudaMalloc(RGBA)", err))
      return false;
    d.rgbaOut = static_cast<float*>(fb.rgba.ptr);
  }
  if (p.rgba8Out)
  {
    if (!fb.rgba8.reserve(pixels * 4, "cudaMalloc(RGBA8)", err))
      return false;
    d.rgba8Out = static_cast<uint8_t*>(fb.rgba8.ptr);
  }
  if (p.depthOut)
  {
    if (!fb.depth.reserve(pixels * sizeof(float), "cudaMalloc(depth)", err))
      return false;
    d.depthOut = static_cast<float*>(fb.depth.ptr);
  }
  if (!fb.events(err))
    return false;

  if (!fb.params.reserve(sizeof(RenderParams), "cudaMalloc(parameters)", err) ||
    !ok(cudaMemcpyAsync(fb.params.ptr, &d, sizeof(RenderParams), cudaMemcpyHostToDevice, 0),
      "cudaMemcpy(parameters)", err))
    return false;
  st.uploadMs = msSince(t0);

  if (!ok(cudaEventRecord(fb.start, 0), "cudaEventRecord", err))
    return false;
  const RenderParams* dp = static_cast<const RenderParams*>(fb.params.ptr);
  bool launched;
  const int w = p.width, h = p.height;
  CudaKernelStats* ks = &st.kernel;
  // Composite frames as a wavefront of rounds (CudaWavefront.cu): the same samples, shaded and
  // composited by the same functions (within float rounding: nvcc may contract differently).
  int wavefront = wavefrontOn ? cudadetail::wavefrontSamples(d) : 0;
  bool noMemory = false;
  if (wavefront > 0 &&
    !cudadetail::renderWavefront(d, dp, wavefront, fb.wavefront, ks, err, &noMemory))
  {
    if (!noMemory)
      return false;
    wavefront = 0; // its buffers did not fit beside the octree: the per-pixel kernel
  }
  st.wavefrontSamples = wavefront;
  if (wavefront > 0)
    launched = true;
  else
    launched = d.tree.compact
      ? launchRays<RayFunctor<detail::RayNodesCompact>>(dp, w, h, ks, err)
      : launchRays<RayFunctor<detail::RayNodesPaper32>>(dp, w, h, ks, err);
  if (!launched)
    return false;
  if (!ok(cudaEventRecord(fb.stop, 0), "cudaEventRecord", err) ||
    !ok(cudaEventSynchronize(fb.stop), "ray-cast kernel", err))
    return false;
  float kms = 0;
  cudaEventElapsedTime(&kms, fb.start, fb.stop);
  st.kernelMs = kms;

  const Clock::time_point t1 = Clock::now();
  if (p.rgbaOut &&
    !ok(cudaMemcpy(p.rgbaOut, fb.rgba.ptr, pixels * 4 * sizeof(float), cudaMemcpyDeviceToHost),
      "cudaMemcpy(RGBA)", err))
    return false;
  if (p.rgba8Out &&
    !ok(cudaMemcpy(p.rgba8Out, fb.rgba8.ptr, pixels * 4, cudaMemcpyDeviceToHost),
      "cudaMemcpy(RGBA8)", err))
    return false;
  if (p.depthOut &&
    !ok(cudaMemcpy(p.depthOut, fb.depth.ptr, pixels * sizeof(float), cudaMemcpyDeviceToHost),
      "cudaMemcpy(depth)", err))
    return false;
  st.downloadMs = msSince(t1);
  st.totalMs = msSince(t0);
  if (stats)
    *stats = st;
  return true;
}

} // namespace

struct CudaRenderContext::Impl
{
  std::mutex mutex;
  CudaOctreeBuffer nodes;
  FrameBuffers frames;
  CudaRenderStats stats;
  std::string error;
  bool wavefront = true;

  bool render(const RenderParams& p, uint64_t version, std::string* err, CudaRenderStats* out)
  {
    std::lock_guard<std::mutex> lock(this->mutex);
    std::string e;
    CudaRenderStats st;
    bool r = false;
    if (!probeReason().empty())
      e = probeReason();
    else
      r = renderImpl(p, this->nodes, version, this->frames, this->wavefront, &e, &st);
    this->stats = r ? st : CudaRenderStats{};
    this->error = r ? std::string() : e;
    if (err && !r)
      *err = e;
    if (out)
      *out = this->stats;
    return r;
  }
};

CudaRenderContext::CudaRenderContext()
  : State(new Impl)
{
}

CudaRenderContext::~CudaRenderContext() { this->release(); }

void CudaRenderContext::release()
{
  std::lock_guard<std::mutex> lock(this->State->mutex);
  this->State->nodes.release();
  this->State->frames.release();
}

bool CudaRenderContext::holdsDeviceData() const
{
  std::lock_guard<std::mutex> lock(this->State->mutex);
  return this->State->nodes.valid();
}

int CudaRenderContext::uploads() const
{
  std::lock_guard<std::mutex> lock(this->State->mutex);
  return this->State->nodes.uploads();
}

std::size_t CudaRenderContext::deviceBytes() const
{
  std::lock_guard<std::mutex> lock(this->State->mutex);
  const CudaOctreeBuffer& n = this->State->nodes;
  return n.bytes() + n.termBytes() + n.tailBytes() + n.skipGridBytes() +
    this->State->frames.bytes();
}

std::size_t CudaRenderContext::octreeDeviceBytes() const
{
  std::lock_guard<std::mutex> lock(this->State->mutex);
  const CudaOctreeBuffer& n = this->State->nodes;
  return n.bytes() + n.termBytes() + n.tailBytes() + n.skipGridBytes();
}

std::string CudaRenderContext::lastError() const
{
  std::lock_guard<std::mutex> lock(this->State->mutex);
  return this->State->error;
}

void CudaRenderContext::setCompositeWavefront(bool on)
{
  std::lock_guard<std::mutex> lock(this->State->mutex);
  this->State->wavefront = on;
}

bool CudaRenderContext::compositeWavefront() const
{
  std::lock_guard<std::mutex> lock(this->State->mutex);
  return this->State->wavefront;
}

bool cudaRender(const RenderParams& p, CudaRenderContext& gpu, uint64_t version,
  std::string* err, CudaRenderStats* stats)
{
  return gpu.impl()->render(p, version, err, stats);
}

bool cudaRender(const RenderParams& p, CudaRenderContext& gpu, std::string* err)
{
  return gpu.impl()->render(p, nodeFingerprint(p.tree), err, nullptr);
}

CudaRenderStats cudaLastRenderStats(const CudaRenderContext& gpu)
{
  std::lock_guard<std::mutex> lock(gpu.impl()->mutex);
  return gpu.impl()->stats;
}

// A device does not appear or vanish while a process runs; probe once.
bool cudaDeviceUsable() { return probeReason().empty(); }

std::string cudaUnavailableReason() { return probeReason(); }

} // namespace rbf
