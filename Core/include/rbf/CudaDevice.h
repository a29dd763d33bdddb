// SPDX-License-Identifier: BSD-3-Clause
// Host-side API of the CUDA backend (plain C++: no CUDA header is needed to include it).
// Everything returns false with a reason instead of throwing or aborting, so a caller can
// fall back to the CPU backend: no driver, no device, an unusable device, not enough device
// memory or a failed launch all end the same way. Only declared when the library was built
// with RBF_ENABLE_CUDA (RBF_HAVE_CUDA is then a public compile definition of rbfcore).
#pragma once

#include "rbf/Octree.h"

#include <cstddef>
#include <cstdint>
#include <string>

#if defined(RBF_HAVE_CUDA)

namespace rbf
{

struct CudaDeviceInfo
{
  int device = -1;
  std::string name;
  int computeMajor = 0, computeMinor = 0;
  int multiprocessors = 0;
  std::size_t freeBytes = 0, totalBytes = 0;
  int driverVersion = 0, runtimeVersion = 0;
};

/**
 * Is the current CUDA device usable, with at least requiredBytes of free memory? Safe to
 * call where no driver or GPU is installed (it then returns false and says so in *reason).
 * Cheap after the first call; does not create a context unless a device exists.
 */
bool cudaProbe(std::size_t requiredBytes, CudaDeviceInfo* info, std::string* reason);

/// One line describing a device, e.g. "NVIDIA H100 80GB HBM3 (sm_90, 132 SMs, 79.1 GiB free)".
std::string cudaDescribe(const CudaDeviceInfo& info);

/**
 * A device copy of an octree's node buffer that persists between frames: the 32-byte nodes
 * (with their node constants, termBytes), or a compact view's 12-byte nodes, child-rank
 * index and decode table in one allocation (bytes(); no node constants). ensure() uploads
 * only when the owner's data version (e.g. the input's MTime) or the node count changed,
 * and frees the previous copy first; release() (also the destructor) frees it.
 */
class CudaOctreeBuffer
{
public:
  CudaOctreeBuffer() = default;
  ~CudaOctreeBuffer();
  CudaOctreeBuffer(const CudaOctreeBuffer&) = delete;
  CudaOctreeBuffer& operator=(const CudaOctreeBuffer&) = delete;

  /// host's node buffers are host memory. Returns false (and holds nothing) when the upload
  /// failed.
  bool ensure(const OctreeView& host, uint64_t version, std::string* err);
  void release();

  bool valid() const { return this->Nodes != nullptr || (this->Held && this->View.nodeCount == 0); }
  /// The same view with nodes pointing at device memory (only usable in device code).
  const OctreeView& deviceView() const { return this->View; }
  uint64_t version() const { return this->Version; }
  std::size_t bytes() const { return this->Bytes; }
  /// How many times ensure() actually copied nodes (tests check the caching with it).
  int uploads() const { return this->Uploads; }
  /// Bytes of the precomputed NodeTerm buffer beside the nodes (deviceView().terms), 0 when
  /// there is none: always made, and left out when it does not fit (it needs as much memory
  /// again as the nodes); the function is the same either way.
  std::size_t termBytes() const { return this->TermBytes; }
  /// Bytes of the tail bounds beside the nodes (deviceView().tails; the host view's, when
  /// it has them), 0 when there are none.
  std::size_t tailBytes() const { return this->TailBytes; }
  /// Bytes of the skip grid beside the nodes (deviceView().skipGrid; the host view's, when
  /// it has one), 0 when there is none.
  std::size_t skipGridBytes() const { return this->SkipGridBytes; }

private:
  void uploadTerms(const OctreeView& host);
  void uploadTails(const OctreeView& host);
  void uploadSkipGrid(const OctreeView& host);
  void* Nodes = nullptr;
  void* Terms = nullptr;
  void* Tails = nullptr;
  void* SkipGrid = nullptr;
  std::size_t SkipGridBytes = 0;
  std::size_t TermBytes = 0;
  std::size_t TailBytes = 0;
  std::size_t Bytes = 0;
  OctreeView View{};
  uint64_t Version = 0;
  bool Held = false;
  int Uploads = 0;
};

/// A lattice in octree space: sample (i, j, k) at origin + (i, j, k) * step.
struct CudaSampleGrid
{
  int dims[3] = { 0, 0, 0 };
  float origin[3] = { 0, 0, 0 };
  float step[3] = { 0, 0, 0 };
  int maxLevel = 1 << 20; // deepest depth used (>= levels: all)
  int blend = 8;          // 1, 4 or 8
};

/**
 * rbf::evaluate at every lattice point on the GPU (the CPU sampler's function, same code).
 * values: dims[0]*dims[1]*dims[2] floats, x fastest; gradients: 3 per sample (octree
 * units) or null. tree must be uploaded (valid()).
 */
bool cudaSampleGrid(const CudaOctreeBuffer& tree, const CudaSampleGrid& grid, float* values,
  float* gradients, std::string* err);

/// Block size the occupancy calculator chose for the last launch of the sampler / ray caster
/// and the registers per thread of that kernel (for benchmark reports).
struct CudaKernelStats
{
  int blockSize = 0;
  int minGridSize = 0;
  int registers = 0;
  int localBytes = 0; // stack frame / spills per thread
  int activeBlocksPerSM = 0;
};
CudaKernelStats cudaSamplerStats();

} // namespace rbf

#endif // RBF_HAVE_CUDA
