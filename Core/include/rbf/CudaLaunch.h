// SPDX-License-Identifier: BSD-3-Clause
// Generic launch of any RBF_HOSTDEV functor over a 2D index space (the GPUParallelFor idea
// of pbrt-v4): one __global__ template wraps the functor, and the block size comes from the
// occupancy calculator once per functor type. Only for .cu files of Core/cuda.
#pragma once

#if !defined(__CUDACC__)
#error "rbf/CudaLaunch.h is for CUDA sources only"
#endif

#include "rbf/CudaDevice.h"

#include <cuda_runtime.h>

#include <string>

namespace rbf
{
namespace cudadetail
{

/// Formats "what: cudaErrorX (message)" into *err; returns false when status is an error.
inline bool ok(cudaError_t status, const char* what, std::string* err)
{
  if (status == cudaSuccess)
    return true;
  if (err)
  {
    *err = std::string(what) + ": " + cudaGetErrorName(status) + " (" +
      cudaGetErrorString(status) + ")";
  }
  // Clear a non-sticky error so the next call starts clean; a sticky one (a faulting kernel)
  // stays and makes every later call fail, which is what the caller's fallback needs.
  cudaGetLastError();
  return false;
}

/// Threads of a block are laid out 8 wide, so one warp covers an 8x4 patch of pixels: rays
/// of a warp stay close together and walk the same octree nodes (coherent loads).
constexpr int TileWidth = 8;

template <typename F>
__global__ void forEach2D(F f, int width, int height)
{
  const int x = blockIdx.x * blockDim.x + threadIdx.x;
  const int y = blockIdx.y * blockDim.y + threadIdx.y;
  if (x < width && y < height)
    f(x, y);
}

/// The same with a register budget: at most 256 threads a block and MinBlocks resident
/// blocks per multiprocessor (65536 / (256 * MinBlocks) registers a thread).
template <typename F, int MinBlocks>
__global__ void __launch_bounds__(256, MinBlocks) forEach2DBounded(F f, int width, int height)
{
  const int x = blockIdx.x * blockDim.x + threadIdx.x;
  const int y = blockIdx.y * blockDim.y + threadIdx.y;
  if (x < width && y < height)
    f(x, y);
}

/// A functor may ask for a register budget with `static constexpr int MinBlocksPerSM = N;`.
template <typename F, typename = void>
struct MinBlocksOf
{
  static constexpr int value = 0;
};
template <typename F>
struct MinBlocksOf<F, decltype(void(F::MinBlocksPerSM))>
{
  static constexpr int value = F::MinBlocksPerSM;
};

template <typename F>
auto kernelFor()
{
  if constexpr (MinBlocksOf<F>::value > 0)
    return forEach2DBounded<F, MinBlocksOf<F>::value>;
  else
    return forEach2D<F>;
}

struct LaunchShape
{
  int blockSize = 0;
  int minGridSize = 0;
  cudaError_t status = cudaSuccess;
};

/// The occupancy calculator's block size for kernel, in whole warps (whole rows of the 8-wide
/// tile for the 2D kernels).
template <typename Kernel>
LaunchShape computeShape(Kernel kernel)
{
  LaunchShape s;
  s.status = cudaOccupancyMaxPotentialBlockSize(&s.minGridSize, &s.blockSize, kernel, 0, 0);
  if (s.status == cudaSuccess)
  {
    s.blockSize = (s.blockSize / 32) * 32;
    if (s.blockSize < 32)
      s.blockSize = 32;
  }
  return s;
}

/// Registers, stack and resident blocks of kernel launched with shape s.
template <typename Kernel>
CudaKernelStats kernelStats(Kernel kernel, const LaunchShape& s)
{
  CudaKernelStats st;
  st.blockSize = s.blockSize;
  st.minGridSize = s.minGridSize;
  cudaFuncAttributes attr;
  if (cudaFuncGetAttributes(&attr, kernel) == cudaSuccess)
  {
    st.registers = attr.numRegs;
    st.localBytes = static_cast<int>(attr.localSizeBytes);
  }
  else
    cudaGetLastError();
  int blocks = 0;
  if (s.blockSize > 0 &&
    cudaOccupancyMaxActiveBlocksPerMultiprocessor(&blocks, kernel, s.blockSize, 0) == cudaSuccess)
    st.activeBlocksPerSM = blocks;
  else
    cudaGetLastError();
  return st;
}

template <typename F>
const LaunchShape& shapeFor()
{
  // Function-local static: computed once per functor type, thread-safe initialisation.
  static const LaunchShape shape = computeShape(kernelFor<F>());
  return shape;
}

/// Calls f(x, y) for every 0 <= x < width, 0 <= y < height on the device (asynchronously,
/// on stream). Returns false with *err set when the launch itself failed.
template <typename F>
bool parallelFor2D(const F& f, int width, int height, cudaStream_t stream, std::string* err)
{
  if (width <= 0 || height <= 0)
    return true;
  const LaunchShape& s = shapeFor<F>();
  if (s.status != cudaSuccess)
    return ok(s.status, "cudaOccupancyMaxPotentialBlockSize", err);
  dim3 block(TileWidth, s.blockSize / TileWidth);
  dim3 grid((width + block.x - 1) / block.x, (height + block.y - 1) / block.y);
  if (grid.y > 65535u)
  {
    if (err)
      *err = "parallelFor2D: height too large for one launch";
    return false;
  }
  kernelFor<F>()<<<grid, block, 0, stream>>>(f, width, height);
  return ok(cudaGetLastError(), "kernel launch", err);
}

template <typename F>
CudaKernelStats statsFor()
{
  return kernelStats(kernelFor<F>(), shapeFor<F>());
}

/// The 1D counterparts (the wavefront's per-ray and per-sample passes, CudaWavefront.cu):
/// f(i) for 0 <= i < n, with the same optional register budget.
template <typename F>
__global__ void forEach1D(F f, int n)
{
  const int i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i < n)
    f(i);
}

template <typename F, int MinBlocks>
__global__ void __launch_bounds__(256, MinBlocks) forEach1DBounded(F f, int n)
{
  const int i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i < n)
    f(i);
}

template <typename F>
auto kernelFor1D()
{
  if constexpr (MinBlocksOf<F>::value > 0)
    return forEach1DBounded<F, MinBlocksOf<F>::value>;
  else
    return forEach1D<F>;
}

template <typename F>
const LaunchShape& shapeFor1D()
{
  static const LaunchShape shape = computeShape(kernelFor1D<F>());
  return shape;
}

template <typename F>
bool parallelFor1D(const F& f, int n, cudaStream_t stream, std::string* err)
{
  if (n <= 0)
    return true;
  const LaunchShape& s = shapeFor1D<F>();
  if (s.status != cudaSuccess)
    return ok(s.status, "cudaOccupancyMaxPotentialBlockSize", err);
  const unsigned blocks = static_cast<unsigned>((n + s.blockSize - 1) / s.blockSize);
  kernelFor1D<F>()<<<blocks, s.blockSize, 0, stream>>>(f, n);
  return ok(cudaGetLastError(), "kernel launch", err);
}

template <typename F>
CudaKernelStats statsFor1D()
{
  return kernelStats(kernelFor1D<F>(), shapeFor1D<F>());
}

/// A device allocation that grows on demand and is freed by its destructor.
struct DeviceBuffer
{
  void* ptr = nullptr;
  std::size_t bytes = 0;
  DeviceBuffer() = default;
  DeviceBuffer(const DeviceBuffer&) = delete;
  DeviceBuffer& operator=(const DeviceBuffer&) = delete;
  ~DeviceBuffer() { release(); }
  void release()
  {
    if (ptr)
      cudaFree(ptr);
    ptr = nullptr;
    bytes = 0;
  }
  bool reserve(std::size_t n, const char* what, std::string* err)
  {
    if (n <= bytes && ptr)
      return true;
    release();
    if (n == 0)
      return true;
    if (!ok(cudaMalloc(&ptr, n), what, err))
    {
      ptr = nullptr;
      return false;
    }
    bytes = n;
    return true;
  }
};

} // namespace cudadetail
} // namespace rbf
