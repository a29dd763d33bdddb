// SPDX-License-Identifier: BSD-3-Clause
// The composite ray caster of CudaRender.cu as a wavefront: the same march, the same sample
// shading and the same compositing as rbf::castRay (RayCast.h), split into passes so that the
// lanes of a warp do the same work. Private to Core/cuda.
#pragma once

#include "rbf/CudaLaunch.h"
#include "rbf/RayCast.h"

#include <string>

namespace rbf
{
namespace cudadetail
{

/// Device buffers of the wavefront, reused from frame to frame (they only grow).
struct WavefrontBuffers
{
  DeviceBuffer rays, listA, listB, flags, counts, samplesIn, samplesSteps, samplesOut, selected,
    scratch;
  std::size_t bytes() const
  {
    return rays.bytes + listA.bytes + listB.bytes + flags.bytes + counts.bytes + samplesIn.bytes +
      samplesSteps.bytes + samplesOut.bytes + selected.bytes + scratch.bytes;
  }
  void release()
  {
    rays.release();
    listA.release();
    listB.release();
    flags.release();
    counts.release();
    samplesIn.release();
    samplesSteps.release();
    samplesOut.release();
    selected.release();
    scratch.release();
  }
};

/**
 * Samples per ray and round the wavefront takes for frame p, or 0 when p goes to the per-pixel
 * kernel: other blend modes than composite, or an image so large that even 4 samples per ray
 * would need more than 2 GiB of sample buffers (the round is halved from 32, one warp shading
 * one ray's round, until its buffers fit).
 */
int wavefrontSamples(const RenderParams& p);

/**
 * Render composite frame d (device view of the parameters; dp: the same on the device) with
 * n samples per ray and round. The image is castRay's: the rays visit the same samples, shade
 * them with the same function and composite them in the same order; only the samples after
 * early termination of a round's last batch are shaded and dropped. ks: the shading pass.
 * *noMemory (if given) is set when the sample buffers could not be allocated: nothing was
 * launched, the buffers are released and the caller may use the per-pixel kernel instead.
 */
bool renderWavefront(const RenderParams& d, const RenderParams* dp, int n, WavefrontBuffers& b,
  CudaKernelStats* ks, std::string* err, bool* noMemory = nullptr);

} // namespace cudadetail
} // namespace rbf
