// SPDX-License-Identifier: BSD-3-Clause
// The CUDA ray caster beyond the rbf::cudaRender hook of Render.h: a variant for owners that
// keep their own device node buffer keyed by their data version (the mapper: the input's
// MTime), timings of the last frame, and freeing the hook's own cache.
#pragma once

#include "rbf/CudaDevice.h"
#include "rbf/RayCast.h"

#include <string>

#if defined(RBF_HAVE_CUDA)

namespace rbf
{

struct CudaRenderStats
{
  bool nodesUploaded = false; // this frame copied the node buffer (first frame / new data)
  double uploadMs = 0;        // host clock: node buffer (if any), parameters, depth limit
  double kernelMs = 0;        // device events around the ray-cast launch
  double downloadMs = 0;      // host clock: outputs back to the host
  double totalMs = 0;         // host clock, the whole call
  CudaKernelStats kernel;     // the per-pixel kernel, or the wavefront's shading pass
  int wavefrontSamples = 0;   // > 0: a composite frame rendered as a wavefront of rounds of
                              // this many samples per ray (CudaWavefront.cu); 0: per pixel
};

/**
 * Render p (host pointers, as for rbf::render) on the GPU with the caller's node buffer,
 * which is (re)uploaded only when version differs from what it holds. False with *err when
 * the device is unusable or a CUDA call failed; the outputs are then untouched or partial.
 */
bool cudaRender(const RenderParams& p, CudaOctreeBuffer& nodes, uint64_t version,
  std::string* err, CudaRenderStats* stats = nullptr);

/**
 * The hook rbf::cudaRender(p, err) has no data version; it keeps one process-wide node
 * buffer keyed by the node pointer, count, levels and a checksum of a strided sample of
 * nodes. Owners that modify a node buffer in place should call this (or use the variant
 * above); it also frees the hook's image buffers.
 */
void cudaReleaseRenderCache();

/// Timings of the last rbf::cudaRender(p, err) call (hook variant).
CudaRenderStats cudaLastRenderStats();

/**
 * Why the last rbf::cudaRender(p, err) call failed ("" when it succeeded or none ran yet).
 * rbf::render(Backend::Auto) falls back to the CPU without passing the reason on; a caller
 * that warns once on the fallback (the mapper) reads it here, or cudaUnavailableReason().
 */
std::string cudaLastRenderError();

/// "" when a CUDA device is usable, else why not (no driver, no device, ...). Probed once.
std::string cudaUnavailableReason();

} // namespace rbf

#endif // RBF_HAVE_CUDA
