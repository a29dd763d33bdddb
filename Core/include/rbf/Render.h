// SPDX-License-Identifier: BSD-3-Clause
// The one dispatch point of the renderer: rbf::render() runs castRay (RayCast.h) for every
// pixel on the chosen backend. Host-side, VTK-free.
#pragma once

#include "rbf/RayCast.h"
#include "rbf/RenderContext.h"

#include <string>

namespace rbf
{

class Octree;

enum class Backend : int32_t
{
  Auto = 0, // CUDA when built with it and a device is usable, else CPU
  CPU = 1,  // OpenMP over image tiles
  CUDA = 2
};

const char* backendName(Backend b);

/// Defaults: blend 4, all levels, composite, no shading, early termination at 0.998
/// (what is left can change a channel by at most half a unit of 8 bits), empty-space
/// skipping on, LOD off (distance 0, max reduction 3), no jitter, cropping and clipping off.
/// Rays, tree, table and outputs must be set by the caller.
void setDefaultParams(RenderParams& p);

/// Fill tree, volumeLo/Hi and octreeScale from an octree.
void setOctree(RenderParams& p, const Octree& tree);

/**
 * Rays of a look-at camera in world coordinates (perspective when parallel is false:
 * viewAngle = vertical full angle in degrees; parallel: parallelScale = half the view
 * height), clipped to [nearDist, farDist] from the eye along the view direction. Needs
 * setOctree() first (it maps the rays into octree space). Returns false on a degenerate camera.
 */
bool setLookAtCamera(RenderParams& p, const Octree& tree, const double eye[3],
  const double focal[3], const double up[3], double viewAngle, bool parallel,
  double parallelScale, double nearDist, double farDist, int width, int height);

/**
 * Rays from the four corners of the near and far clipping planes in world coordinates
 * (what the VTK mapper has after unprojecting the view): nearLL/LR/UL are the lower-left,
 * lower-right and upper-left corners of the image on the near plane, farLL/LR/UL on the far
 * plane. Works for perspective and parallel projections.
 */
void setFrustumCorners(RenderParams& p, const Octree& tree, const double nearLL[3],
  const double nearLR[3], const double nearUL[3], const double farLL[3], const double farLR[3],
  const double farUL[3], int width, int height);

/// Set the composite skipping interval from p.tf (call after filling and correcting it).
void updateVisibleInterval(RenderParams& p);

/// Optional progress/abort hook of the CPU path: called between tile rows with the fraction
/// done; return true to abort (the image is then incomplete, render() returns false).
typedef bool (*RenderProgress)(double fraction, void* user);

/**
 * Render one frame. Checks the parameters (sizes, pointers, blend) and returns false with a
 * message on bad input. *used (optional) receives the backend that ran. gpu: the caller's
 * device resources, kept between its frames (the octree is uploaded once per data change);
 * nullptr: a CUDA frame uploads into a context of its own, freed when the call returns.
 */
bool render(const RenderParams& p, Backend backend, Backend* used = nullptr,
  std::string* err = nullptr, RenderProgress progress = nullptr, void* user = nullptr,
  CudaRenderContext* gpu = nullptr);

/// Check a parameter set without rendering ("" when fine).
std::string validateParams(const RenderParams& p);

/// Whether the CUDA backend is compiled in and a device is usable now.
bool cudaAvailable();

#ifdef RBF_HAVE_CUDA
/**
 * The CUDA backend (Core/cuda/CudaRender.cu): castRay over all pixels with the same
 * RenderParams, whose tree.nodes / depthLimit / outputs are HOST pointers here. The octree
 * goes up into gpu when it does not hold it yet (keyed by a fingerprint of the node buffer),
 * the outputs come back. False with *err when no device is usable or a CUDA call fails (Auto
 * then falls back to the CPU).
 */
bool cudaRender(const RenderParams& p, CudaRenderContext& gpu, std::string* err);
/// True when a CUDA device can be used (probed once per process).
bool cudaDeviceUsable();
#endif

} // namespace rbf
