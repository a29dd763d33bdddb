// SPDX-License-Identifier: BSD-3-Clause
// The CUDA ray caster beyond the rbf::cudaRender hook of Render.h: a variant for owners that
// key their device octree by their own data version (the benchmark: one version per loaded
// file), the timings of a context's last frame, and why a device is unusable.
#pragma once

#include "rbf/CudaDevice.h"
#include "rbf/RayCast.h"
#include "rbf/RenderContext.h"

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
 * Render p (host pointers, as for rbf::render) on the GPU with gpu's device octree, which is
 * (re)uploaded only when version differs from the one it holds. False with *err when the
 * device is unusable or a CUDA call failed; the outputs are then untouched or partial.
 */
bool cudaRender(const RenderParams& p, CudaRenderContext& gpu, uint64_t version,
  std::string* err, CudaRenderStats* stats = nullptr);

/// Timings of gpu's last CUDA frame (zeros before the first).
CudaRenderStats cudaLastRenderStats(const CudaRenderContext& gpu);

/**
 * f at each of count points (octree space) evaluated exactly as a ray-cast sample is: the
 * kernels' code path, built with their compiler flags (RBF_CUDA_FAST_MATH, RBF_CUDA_FAST_EXP),
 * with the analytic gradient (octree units) where gradients is not null. Host arrays; tree
 * must be uploaded. What the GPU error-budget test (gpu.TestCudaBudget) checks against a
 * float64 reference.
 */
bool cudaEvaluateLikeRenderer(const CudaOctreeBuffer& tree, const Vec3* points, std::size_t count,
  int blend, int maxLevel, float* values, Vec3* gradients, std::string* err);

/// "" when a CUDA device is usable, else why not (no driver, no device, ...). Probed once.
std::string cudaUnavailableReason();

} // namespace rbf

#endif // RBF_HAVE_CUDA
