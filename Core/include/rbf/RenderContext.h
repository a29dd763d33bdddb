// SPDX-License-Identifier: BSD-3-Clause
// The GPU resources of one renderer: the device copy of an octree (nodes, node constants,
// tail bounds, skip grid) and the frame buffers of the CUDA backend. Each owner (a mapper, a
// benchmark, a test) holds its own, so that releasing one leaves the others' device data in
// place. Declared in every build; without CUDA it holds nothing and every call is a no-op.
#pragma once

#include <cstddef>
#include <memory>
#include <string>

namespace rbf
{

class CudaRenderContext
{
public:
  CudaRenderContext();
  ~CudaRenderContext();
  CudaRenderContext(const CudaRenderContext&) = delete;
  CudaRenderContext& operator=(const CudaRenderContext&) = delete;

  /// Free the device memory now (the destructor does too); the next CUDA frame uploads again.
  void release();

  /// Whether a device copy of an octree is held (false after release() and without CUDA).
  bool holdsDeviceData() const;

  /// Node-buffer uploads since construction (a frame whose octree is held uploads nothing).
  int uploads() const;

  /**
   * Device bytes held now: the octree's copy (octreeDeviceBytes)
   * and the frame buffers kept from frame to frame (parameters, image, depth, wavefront
   * queues), as allocated. 0 after release() and without CUDA.
   */
  std::size_t deviceBytes() const;
  /// The octree's share of deviceBytes(): nodes (32-byte, or compact with their child-rank
  /// index and decode table), node constants (32-byte nodes only), tail bounds, skip grid.
  std::size_t octreeDeviceBytes() const;

  /**
   * Why the last CUDA frame through this context failed ("" when it succeeded or none ran).
   * rbf::render(Backend::Auto) falls back to the CPU without passing the reason on; a caller
   * that reports the fallback once reads it here.
   */
  std::string lastError() const;

  /**
   * Composite frames go through the wavefront (CudaWavefront.cu) when true (the default);
   * false sends them to the per-pixel kernel, which otherwise serves only the composite frames
   * whose wavefront buffers do not fit in device memory. The GPU tests compare the two.
   */
  void setCompositeWavefront(bool on);
  bool compositeWavefront() const;

  struct Impl;
  /// The backend's state (Core/cuda); nullptr in a build without CUDA.
  Impl* impl() const { return this->State.get(); }

private:
  std::unique_ptr<Impl> State;
};

} // namespace rbf
