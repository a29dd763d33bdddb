// SPDX-License-Identifier: BSD-3-Clause
// The raw-texture anchor (RawTextureCaster.h). It walks the same sample lattice as the RBF
// composite march (rbf::detail::setupRay / nextMember / memberAfterExit), so the two differ
// only in how a sample's value and gradient are found: one trilinear texture fetch (six more
// for the central-difference gradient of a visible sample, as VTK's ray casters shade)
// against the octree's sum of Gaussians.
#include "RawTextureCaster.h"

#include "rbf/RayCast.h"

#include <cuda_runtime.h>

#include <algorithm>
#include <cstring>

namespace rbfbench
{

namespace
{

using rbf::Vec3;

bool ok(cudaError_t e, const char* what, std::string* err)
{
  if (e == cudaSuccess)
    return true;
  if (err)
    *err = std::string(what) + ": " + cudaGetErrorString(e);
  return false;
}

/// Macro cells of 8^3 voxels: the octree cells of depth log2(side) - 3.
constexpr int CellShift = 3;

struct Grid
{
  cudaTextureObject_t tex;
  float scale; // texture read (normalised for integer kinds) to data units
  float side;  // octree cube side in samples
  const float2* cells;
  int cellDims[3];
  int cellDepth;
};

__device__ __forceinline__ float fetch(const Grid& g, float x, float y, float z)
{
  return tex3D<float>(g.tex, x, y, z) * g.scale;
}

template <bool Skip>
__global__ void __launch_bounds__(256) castRawRays(const rbf::RenderParams* __restrict__ pp, Grid g)
{
  const rbf::RenderParams& p = *pp;
  const int x = blockIdx.x * blockDim.x + threadIdx.x;
  const int y = blockIdx.y * blockDim.y + threadIdx.y;
  if (x >= p.width || y >= p.height)
    return;
  const int idx = y * p.width + x;
  rbf::detail::RaySetup s;
  if (!rbf::detail::setupRay(p, x, y, &s))
  {
    rbf::detail::writePixel(p, idx, 0, 0, 0, 0, -1.0f);
    return;
  }
  const float step = p.sampleDistance;
  int k = static_cast<int>(ceilf(s.t0 / step - s.jit));
  k = rbf::detail::nextMember(p, k, s.jit, s.t0);
  rbf::detail::CompositeAccum c{ 0.0f, 0.0f, 0.0f, 0.0f, -1.0f };
  const float cellScale = g.side / static_cast<float>(1 << CellShift);
  while (true)
  {
    const float t = (static_cast<float>(k) + s.jit) * step;
    if (t > s.t1)
      break;
    const Vec3 u = s.start + t * s.dir;
    if (Skip)
    {
      int cc[3] = { static_cast<int>(u.x * cellScale), static_cast<int>(u.y * cellScale),
        static_cast<int>(u.z * cellScale) };
      for (int a = 0; a < 3; ++a)
        cc[a] = min(max(cc[a], 0), g.cellDims[a] - 1);
      const float2 mm = g.cells[(cc[2] * g.cellDims[1] + cc[1]) * g.cellDims[0] + cc[0]];
      if (mm.y < p.visibleLo || mm.x > p.visibleHi)
      {
        const float te = t + rbf::detail::cellExit(u, s.dir, cc, g.cellDepth);
        k = rbf::detail::memberAfterExit(p, te, k, s.jit, s.t0);
        continue;
      }
    }
    const float tx = u.x * g.side, ty = u.y * g.side, tz = u.z * g.side;
    const float v = fetch(g, tx, ty, tz);
    const float pos = rbf::tablePosition(p.tf, v);
    const float a = rbf::opacityAt(p.tf, pos);
    const int next = k + 1;
    if (a > 0.0f)
    {
      float r, gr, b;
      rbf::colorAt(p.tf, pos, &r, &gr, &b);
      if (p.shade)
      {
        // d value / d octree coordinate: a texel is 1 / side of the cube.
        const float h = 0.5f * g.side;
        const Vec3 grad = rbf::make_vec3((fetch(g, tx + 1, ty, tz) - fetch(g, tx - 1, ty, tz)) * h,
          (fetch(g, tx, ty + 1, tz) - fetch(g, tx, ty - 1, tz)) * h,
          (fetch(g, tx, ty, tz + 1) - fetch(g, tx, ty, tz - 1)) * h);
        rbf::detail::shadeColor(p, grad, s.viewWorld, &r, &gr, &b);
      }
      if (rbf::detail::compositeSample(p, c, r, gr, b, a, k, next, t))
        break;
    }
    k = next;
  }
  rbf::detail::writePixel(p, idx, c.r, c.g, c.b, c.a, c.depth);
}

template <typename T>
void macroCells(const T* v, const int dims[3], float scale, const int cellDims[3],
  std::vector<float2>* out)
{
  out->assign(size_t(cellDims[0]) * cellDims[1] * cellDims[2], float2{ 1e30f, -1e30f });
  const int n = 1 << CellShift;
  for (int cz = 0; cz < cellDims[2]; ++cz)
    for (int cy = 0; cy < cellDims[1]; ++cy)
      for (int cx = 0; cx < cellDims[0]; ++cx)
      {
        // Trilinear samples inside the cell read texels from one before to one after it.
        const int lo[3] = { cx * n - 1, cy * n - 1, cz * n - 1 };
        float mn = 1e30f, mx = -1e30f;
        for (int z = std::max(lo[2], 0); z <= std::min(lo[2] + n + 1, dims[2] - 1); ++z)
          for (int y = std::max(lo[1], 0); y <= std::min(lo[1] + n + 1, dims[1] - 1); ++y)
            for (int x = std::max(lo[0], 0); x <= std::min(lo[0] + n + 1, dims[0] - 1); ++x)
            {
              const float f = static_cast<float>(v[(size_t(z) * dims[1] + y) * dims[0] + x]) * scale;
              mn = std::min(mn, f);
              mx = std::max(mx, f);
            }
        (*out)[(size_t(cz) * cellDims[1] + cy) * cellDims[0] + cx] = float2{ mn, mx };
      }
}

double median(std::vector<double> v)
{
  if (v.empty())
    return -1;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

} // namespace

struct RawTextureCaster::Impl
{
  cudaArray_t array = nullptr;
  cudaTextureObject_t tex = 0;
  float2* cells = nullptr;
  size_t texBytes = 0, cellBytes = 0;
  Grid grid{};
  rbf::RenderParams* params = nullptr;
  uint8_t* image = nullptr;
  size_t imageBytes = 0;

  ~Impl()
  {
    if (tex)
      cudaDestroyTextureObject(tex);
    if (array)
      cudaFreeArray(array);
    cudaFree(cells);
    cudaFree(params);
    cudaFree(image);
  }
};

RawTextureCaster::RawTextureCaster()
  : impl_(new Impl)
{
}

RawTextureCaster::~RawTextureCaster() = default;

size_t RawTextureCaster::deviceBytes() const
{
  return impl_->texBytes + impl_->cellBytes;
}

bool RawTextureCaster::upload(const void* values, RawKind kind, const int dims[3], int side,
  std::string* err)
{
  impl_.reset(new Impl);
  Impl& m = *impl_;
  int log2Side = 0;
  while ((1 << log2Side) < side)
    ++log2Side;
  if ((1 << log2Side) != side || log2Side < CellShift || dims[0] < 1 || dims[1] < 1 ||
    dims[2] < 1 || dims[0] > side || dims[1] > side || dims[2] > side)
  {
    if (err)
      *err = "raw volume: dims must be >= 1 and fit the octree cube of side " + std::to_string(side) +
        " (a power of two >= 8)";
    return false;
  }
  cudaChannelFormatDesc desc;
  size_t elem = 1;
  float scale = 1.0f;
  switch (kind)
  {
    case RawKind::UInt8:
      desc = cudaCreateChannelDesc<uint8_t>(), elem = 1, scale = 255.0f;
      break;
    case RawKind::UInt16:
      desc = cudaCreateChannelDesc<uint16_t>(), elem = 2, scale = 65535.0f;
      break;
    default:
      desc = cudaCreateChannelDesc<float>(), elem = 4, scale = 1.0f;
      break;
  }
  const cudaExtent ext = make_cudaExtent(dims[0], dims[1], dims[2]);
  if (!ok(cudaMalloc3DArray(&m.array, &desc, ext), "cudaMalloc3DArray", err))
    return false;
  m.texBytes = elem * size_t(dims[0]) * dims[1] * dims[2];
  cudaMemcpy3DParms cp;
  std::memset(&cp, 0, sizeof cp);
  cp.srcPtr = make_cudaPitchedPtr(const_cast<void*>(values), dims[0] * elem, dims[0], dims[1]);
  cp.dstArray = m.array;
  cp.extent = ext;
  cp.kind = cudaMemcpyHostToDevice;
  if (!ok(cudaMemcpy3D(&cp), "cudaMemcpy3D", err))
    return false;
  cudaResourceDesc res;
  std::memset(&res, 0, sizeof res);
  res.resType = cudaResourceTypeArray;
  res.res.array.array = m.array;
  cudaTextureDesc td;
  std::memset(&td, 0, sizeof td);
  td.addressMode[0] = td.addressMode[1] = td.addressMode[2] = cudaAddressModeClamp;
  td.filterMode = cudaFilterModeLinear;
  td.readMode = kind == RawKind::Float32 ? cudaReadModeElementType : cudaReadModeNormalizedFloat;
  td.normalizedCoords = 0;
  if (!ok(cudaCreateTextureObject(&m.tex, &res, &td, nullptr), "cudaCreateTextureObject", err))
    return false;

  const int n = 1 << CellShift;
  int cellDims[3];
  for (int a = 0; a < 3; ++a)
    cellDims[a] = (dims[a] + n - 1) / n;
  std::vector<float2> cells;
  if (kind == RawKind::UInt8)
    macroCells(static_cast<const uint8_t*>(values), dims, 1.0f, cellDims, &cells);
  else if (kind == RawKind::UInt16)
    macroCells(static_cast<const uint16_t*>(values), dims, 1.0f, cellDims, &cells);
  else
    macroCells(static_cast<const float*>(values), dims, 1.0f, cellDims, &cells);
  m.cellBytes = cells.size() * sizeof(float2);
  if (!ok(cudaMalloc(&m.cells, m.cellBytes), "cudaMalloc", err) ||
    !ok(cudaMemcpy(m.cells, cells.data(), m.cellBytes, cudaMemcpyHostToDevice), "cudaMemcpy", err))
    return false;
  m.grid.tex = m.tex;
  m.grid.scale = scale;
  m.grid.side = static_cast<float>(side);
  m.grid.cells = m.cells;
  for (int a = 0; a < 3; ++a)
    m.grid.cellDims[a] = cellDims[a];
  m.grid.cellDepth = log2Side - CellShift;
  return ok(cudaMalloc(&m.params, sizeof(rbf::RenderParams)), "cudaMalloc", err);
}

bool RawTextureCaster::render(const rbf::RenderParams& frame, bool skip, int reps,
  double* medianMs, std::vector<uint8_t>* image, std::string* err)
{
  Impl& m = *impl_;
  if (!m.tex)
  {
    if (err)
      *err = "raw volume not uploaded";
    return false;
  }
  const size_t bytes = 4 * size_t(frame.width) * frame.height;
  if (bytes > m.imageBytes)
  {
    cudaFree(m.image);
    m.image = nullptr;
    m.imageBytes = 0;
    if (!ok(cudaMalloc(&m.image, bytes), "cudaMalloc", err))
      return false;
    m.imageBytes = bytes;
  }
  std::unique_ptr<rbf::RenderParams> p(new rbf::RenderParams(frame));
  p->rgbaOut = nullptr;
  p->depthOut = nullptr;
  p->depthLimit = nullptr;
  p->rgba8Out = m.image;
  if (!ok(cudaMemcpy(m.params, p.get(), sizeof *p, cudaMemcpyHostToDevice), "cudaMemcpy", err))
    return false;
  const dim3 block(16, 16);
  const dim3 blocks((frame.width + 15) / 16, (frame.height + 15) / 16);
  cudaEvent_t start, stop;
  if (!ok(cudaEventCreate(&start), "cudaEventCreate", err))
    return false;
  if (!ok(cudaEventCreate(&stop), "cudaEventCreate", err))
  {
    cudaEventDestroy(start);
    return false;
  }
  std::vector<double> times;
  bool good = true;
  for (int r = 0; r < reps + 2 && good; ++r)
  {
    cudaEventRecord(start);
    if (skip)
      castRawRays<true><<<blocks, block>>>(m.params, m.grid);
    else
      castRawRays<false><<<blocks, block>>>(m.params, m.grid);
    cudaEventRecord(stop);
    good = ok(cudaGetLastError(), "raw caster launch", err) &&
      ok(cudaEventSynchronize(stop), "raw caster kernel", err);
    float ms = 0;
    cudaEventElapsedTime(&ms, start, stop);
    if (r >= 2)
      times.push_back(ms);
  }
  cudaEventDestroy(start);
  cudaEventDestroy(stop);
  if (!good)
    return false;
  *medianMs = median(times);
  if (image)
  {
    image->resize(bytes);
    return ok(cudaMemcpy(image->data(), m.image, bytes, cudaMemcpyDeviceToHost), "cudaMemcpy", err);
  }
  return true;
}

} // namespace rbfbench
