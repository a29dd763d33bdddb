// SPDX-License-Identifier: BSD-3-Clause
// Device management of the CUDA backend: probing, the persistent node buffer, and the grid
// sampler (rbf::evaluate on the GPU; the same function the CPU sampler calls).
#include "rbf/CudaDevice.h"
#include "rbf/CudaLaunch.h"
#include "rbf/Evaluate.h"
#include "rbf/SparseSkipGrid.h"

#include <cuda_runtime.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

namespace rbf
{

using cudadetail::ok;

bool cudaProbe(std::size_t requiredBytes, CudaDeviceInfo* info, std::string* reason)
{
  CudaDeviceInfo local;
  CudaDeviceInfo& in = info ? *info : local;
  in = CudaDeviceInfo();
  cudaDriverGetVersion(&in.driverVersion); // 0 when no driver is installed
  cudaRuntimeGetVersion(&in.runtimeVersion);
  int count = 0;
  cudaError_t st = cudaGetDeviceCount(&count);
  if (st != cudaSuccess || count == 0)
  {
    cudaGetLastError();
    if (reason)
    {
      if (in.driverVersion == 0)
        *reason = "no CUDA driver found (libcuda not installed or not loadable)";
      else if (st == cudaErrorInsufficientDriver)
        *reason = "the CUDA driver (" + std::to_string(in.driverVersion) +
          ") is older than the runtime this was built with (" +
          std::to_string(in.runtimeVersion) + ")";
      else if (st != cudaSuccess)
        *reason = std::string("no usable CUDA device: ") + cudaGetErrorName(st) + " (" +
          cudaGetErrorString(st) + ")";
      else
        *reason = "no CUDA device present";
    }
    return false;
  }
  if (!ok(cudaGetDevice(&in.device), "cudaGetDevice", reason))
    return false;
  cudaDeviceProp prop;
  if (!ok(cudaGetDeviceProperties(&prop, in.device), "cudaGetDeviceProperties", reason))
    return false;
  in.name = prop.name;
  in.computeMajor = prop.major;
  in.computeMinor = prop.minor;
  in.multiprocessors = prop.multiProcessorCount;
  // The library carries sm_90 code and compute_90 PTX: older devices cannot run it.
  if (prop.major < 9)
  {
    if (reason)
      *reason = "CUDA device " + in.name + " has compute capability " +
        std::to_string(prop.major) + "." + std::to_string(prop.minor) +
        "; this build needs 9.0 or newer";
    return false;
  }
  // The first runtime call that needs a context creates it; a failure here (device busy
  // in exclusive mode, out of memory for the context) is reported, not fatal.
  if (!ok(cudaMemGetInfo(&in.freeBytes, &in.totalBytes), "cudaMemGetInfo", reason))
    return false;
  if (in.freeBytes < requiredBytes)
  {
    if (reason)
    {
      char buf[256];
      std::snprintf(buf, sizeof buf,
        "not enough device memory on %s: %.1f MiB needed, %.1f MiB free", in.name.c_str(),
        requiredBytes / 1048576.0, in.freeBytes / 1048576.0);
      *reason = buf;
    }
    return false;
  }
  return true;
}

std::string cudaDescribe(const CudaDeviceInfo& in)
{
  char buf[512];
  std::snprintf(buf, sizeof buf, "%s (sm_%d%d, %d SMs, %.1f of %.1f GiB free, driver %d, runtime %d)",
    in.name.c_str(), in.computeMajor, in.computeMinor, in.multiprocessors,
    in.freeBytes / 1073741824.0, in.totalBytes / 1073741824.0, in.driverVersion,
    in.runtimeVersion);
  return buf;
}

CudaOctreeBuffer::~CudaOctreeBuffer() { this->release(); }

void CudaOctreeBuffer::release()
{
  if (this->Nodes)
    cudaFree(this->Nodes);
  if (this->Terms)
    cudaFree(this->Terms);
  if (this->Tails)
    cudaFree(this->Tails);
  if (this->SkipGrid)
    cudaFree(this->SkipGrid);
  this->Nodes = nullptr;
  this->Terms = nullptr;
  this->Tails = nullptr;
  this->SkipGrid = nullptr;
  this->TermBytes = 0;
  this->TailBytes = 0;
  this->SkipGridBytes = 0;
  this->Bytes = 0;
  this->View = OctreeView{};
  this->Version = 0;
  this->Held = false;
}

bool CudaOctreeBuffer::ensure(const OctreeView& host, uint64_t version, std::string* err)
{
  if (this->Held && version == this->Version && host.nodeCount == this->View.nodeCount &&
    host.levels == this->View.levels)
  {
    // Bounds scale may change without the nodes changing (re-quantised elsewhere): cheap.
    this->View.boundLo = host.boundLo;
    this->View.boundScale = host.boundScale;
    return true;
  }
  this->release();
  const bool compactForm = host.compact != nullptr;
  if (host.nodeCount > 0 && !host.nodes &&
    !(compactForm && host.childRank && host.compactTable && host.levels <= MaxLevels))
  {
    if (err)
      *err = "CudaOctreeBuffer: null node pointer";
    return false;
  }
  // Compact: the 12-byte nodes, their child-rank index and the decode table in one
  // allocation, each part on a 256-byte boundary; no node constants (32 bytes a node).
  const std::size_t count = host.nodeCount;
  const auto align = [](std::size_t b) { return (b + 255) & ~static_cast<std::size_t>(255); };
  const std::size_t rankAt = compactForm ? align(count * sizeof(CompactNode)) : 0;
  const std::size_t tableAt =
    compactForm ? rankAt + align((count + 63) / 64 * sizeof(ChildRankBlock)) : 0;
  const std::size_t bytes = count == 0 ? 0
    : compactForm ? tableAt + sizeof(float) * compactTableSize(host.levels)
                  : count * sizeof(PackedNode);
  if (bytes > 0)
  {
    std::size_t freeB = 0, totalB = 0;
    if (!ok(cudaMemGetInfo(&freeB, &totalB), "cudaMemGetInfo", err))
      return false;
    if (bytes > freeB)
    {
      if (err)
      {
        char buf[256];
        std::snprintf(buf, sizeof buf,
          "not enough device memory for the octree: %.1f MiB needed, %.1f MiB free",
          bytes / 1048576.0, freeB / 1048576.0);
        *err = buf;
      }
      return false;
    }
    if (!ok(cudaMalloc(&this->Nodes, bytes), "cudaMalloc(octree nodes)", err))
    {
      this->Nodes = nullptr;
      return false;
    }
    char* dst = static_cast<char*>(this->Nodes);
    const bool copied = compactForm
      ? ok(cudaMemcpy(dst, host.compact, count * sizeof(CompactNode), cudaMemcpyHostToDevice),
          "cudaMemcpy(compact nodes)", err) &&
        ok(cudaMemcpy(dst + rankAt, host.childRank, (count + 63) / 64 * sizeof(ChildRankBlock),
             cudaMemcpyHostToDevice),
          "cudaMemcpy(child ranks)", err) &&
        ok(cudaMemcpy(dst + tableAt, host.compactTable,
             sizeof(float) * compactTableSize(host.levels), cudaMemcpyHostToDevice),
          "cudaMemcpy(compact table)", err)
      : ok(cudaMemcpy(dst, host.nodes, bytes, cudaMemcpyHostToDevice), "cudaMemcpy(octree nodes)",
          err);
    if (!copied)
    {
      this->release();
      return false;
    }
  }
  this->Bytes = bytes;
  this->View = host;
  char* base = static_cast<char*>(this->Nodes);
  this->View.nodes = compactForm ? nullptr : static_cast<const PackedNode*>(this->Nodes);
  this->View.compact = compactForm ? reinterpret_cast<const CompactNode*>(base) : nullptr;
  this->View.childRank =
    compactForm && base ? reinterpret_cast<const ChildRankBlock*>(base + rankAt) : nullptr;
  this->View.compactTable =
    compactForm && base ? reinterpret_cast<const float*>(base + tableAt) : nullptr;
  this->View.terms = nullptr;
  this->View.tails = nullptr;
  this->View.tailScale = 0.0f;
  this->View.skipGrid = nullptr;
  this->View.skipGridDepth = -1;
  this->View.skipGridSparse = 0;
  this->uploadTerms(host);
  this->uploadTails(host);
  this->uploadSkipGrid(host);
  this->Version = version;
  this->Held = true;
  ++this->Uploads;
  return true;
}

namespace
{
/// An optional side buffer (node terms, tail bounds): null when it does not fit beside a
/// margin for the frame buffers and other users of the card, or a CUDA call failed; it
/// only costs speed, never the frame.
void* uploadOptional(const void* src, std::size_t bytes)
{
  std::size_t freeB = 0, totalB = 0;
  if (cudaMemGetInfo(&freeB, &totalB) != cudaSuccess || bytes + (256u << 20) > freeB)
  {
    cudaGetLastError();
    return nullptr;
  }
  void* dst = nullptr;
  if (cudaMalloc(&dst, bytes) != cudaSuccess)
  {
    cudaGetLastError();
    return nullptr;
  }
  if (cudaMemcpy(dst, src, bytes, cudaMemcpyHostToDevice) != cudaSuccess)
  {
    cudaGetLastError();
    cudaFree(dst);
    return nullptr;
  }
  return dst;
}
} // namespace

void CudaOctreeBuffer::uploadTerms(const OctreeView& host)
{
  // The node constants save the ray caster recomputing them per sample (H100: the 1024^2
  // target frames 23 % / 19 % faster, Docs/CUDA.md); without room for them it recomputes.
  // Not for compact nodes: the terms would take 32 bytes a node beside their 12 (the
  // render-time memory the compact form exists to save); the kernels decode each term.
  if (host.nodeCount == 0 || host.compact)
    return;
  const std::size_t bytes = static_cast<std::size_t>(host.nodeCount) * sizeof(NodeTerm);
  std::vector<NodeTerm> terms(host.nodeCount);
  computeNodeTerms(host, terms.data());
  this->Terms = uploadOptional(terms.data(), bytes);
  if (!this->Terms)
    return;
  this->TermBytes = bytes;
  this->View.terms = static_cast<const NodeTerm*>(this->Terms);
}

void CudaOctreeBuffer::uploadTails(const OctreeView& host)
{
  // The host's tail bounds, when it has them (without: every sample is evaluated).
  if (host.nodeCount == 0 || !host.tails)
    return;
  // Compact views bound the subdivided nodes only, (n - 1) / 8 of them (strict BFS).
  const std::size_t entries = host.compact ? (host.nodeCount - 1) / 8 : host.nodeCount;
  const std::size_t bytes = entries * sizeof(uint32_t);
  if (bytes == 0)
    return;
  this->Tails = uploadOptional(host.tails, bytes);
  if (!this->Tails)
    return;
  this->TailBytes = bytes;
  this->View.tails = static_cast<const uint32_t*>(this->Tails);
  this->View.tailScale = host.tailScale;
}

void CudaOctreeBuffer::uploadSkipGrid(const OctreeView& host)
{
  // The host's skip grid, when it has one (without: node bounds only).
  if (host.nodeCount == 0 || !host.skipGrid || host.skipGridDepth < 1 ||
    host.skipGridDepth > 10)
    return;
  const std::size_t bytes =
    skipGridWords(host.skipGrid, host.skipGridDepth, host.skipGridSparse) * sizeof(uint16_t);
  this->SkipGrid = uploadOptional(host.skipGrid, bytes);
  if (!this->SkipGrid)
    return;
  this->SkipGridBytes = bytes;
  this->View.skipGrid = static_cast<const uint16_t*>(this->SkipGrid);
  this->View.skipGridDepth = host.skipGridDepth;
  this->View.skipGridSparse = host.skipGridSparse;
}

namespace
{

struct SampleFunctor
{
  OctreeView tree;
  CudaSampleGrid grid;
  float* values;
  float* gradients;

  // One launch covers the whole lattice: the launch's rows are (y, z) pairs.
  __device__ void operator()(int x, int row) const
  {
    const int y = row % grid.dims[1], slice = row / grid.dims[1];
    Vec3 u = make_vec3(grid.origin[0] + x * grid.step[0], grid.origin[1] + y * grid.step[1],
      grid.origin[2] + slice * grid.step[2]);
    const std::size_t i =
      (static_cast<std::size_t>(slice) * grid.dims[1] + y) * grid.dims[0] + x;
    if (gradients)
    {
      Vec3 g;
      values[i] = evaluate(tree, u, grid.maxLevel, grid.blend, &g);
      gradients[3 * i + 0] = g.x;
      gradients[3 * i + 1] = g.y;
      gradients[3 * i + 2] = g.z;
    }
    else
      values[i] = evaluate(tree, u, grid.maxLevel, grid.blend, nullptr);
  }
};

} // namespace

CudaKernelStats cudaSamplerStats() { return cudadetail::statsFor<SampleFunctor>(); }

bool cudaSampleGrid(const CudaOctreeBuffer& tree, const CudaSampleGrid& grid, float* values,
  float* gradients, std::string* err)
{
  if (!tree.valid())
  {
    if (err)
      *err = "cudaSampleGrid: octree not uploaded";
    return false;
  }
  if (grid.dims[0] <= 0 || grid.dims[1] <= 0 || grid.dims[2] <= 0 || !values)
  {
    if (err)
      *err = "cudaSampleGrid: empty grid or no output";
    return false;
  }
  const std::size_t n =
    static_cast<std::size_t>(grid.dims[0]) * grid.dims[1] * grid.dims[2];
  cudadetail::DeviceBuffer dv, dg;
  if (!dv.reserve(n * sizeof(float), "cudaMalloc(sample values)", err))
    return false;
  if (gradients && !dg.reserve(3 * n * sizeof(float), "cudaMalloc(sample gradients)", err))
    return false;
  SampleFunctor f;
  f.tree = tree.deviceView();
  f.grid = grid;
  f.values = static_cast<float*>(dv.ptr);
  f.gradients = gradients ? static_cast<float*>(dg.ptr) : nullptr;
  if (static_cast<long long>(grid.dims[1]) * grid.dims[2] > (1ll << 30))
  {
    if (err)
      *err = "cudaSampleGrid: lattice too large";
    return false;
  }
  if (!cudadetail::parallelFor2D(f, grid.dims[0], grid.dims[1] * grid.dims[2], 0, err))
    return false;
  if (!ok(cudaDeviceSynchronize(), "sampler kernel", err))
    return false;
  if (!ok(cudaMemcpy(values, dv.ptr, n * sizeof(float), cudaMemcpyDeviceToHost),
        "cudaMemcpy(sample values)", err))
    return false;
  if (gradients &&
    !ok(cudaMemcpy(gradients, dg.ptr, 3 * n * sizeof(float), cudaMemcpyDeviceToHost),
      "cudaMemcpy(sample gradients)", err))
    return false;
  return true;
}

} // namespace rbf
