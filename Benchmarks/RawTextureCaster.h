// SPDX-License-Identifier: BSD-3-Clause
// The GPU anchor of the benchmarks: a plain CUDA ray caster of the raw volume the octree was
// fitted to, read from a 3D texture with hardware trilinear filtering, optionally skipping
// 8^3-voxel min/max macro cells. It renders the frame an rbf::RenderParams describes (camera,
// sample lattice, jitter, transfer function, Phong shading, early termination; composite
// only, no LOD), so its times are what the RBF renderer's are measured against. Benchmark
// code, not part of the product; VTK-free like the core.
#pragma once

#include "rbf/RenderParams.h"

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace rbfbench
{

/// Scalar type of a raw volume file: what the texture holds (read back as float).
enum class RawKind
{
  UInt8,
  UInt16,
  Float32
};

class RawTextureCaster
{
public:
  RawTextureCaster();
  ~RawTextureCaster();
  RawTextureCaster(const RawTextureCaster&) = delete;
  RawTextureCaster& operator=(const RawTextureCaster&) = delete;

  /**
   * Upload a raw volume (x fastest, dims[0] * dims[1] * dims[2] values of `kind`) that sits
   * in an octree cube of side `side` samples (sample i at octree coordinate (i + 0.5) / side,
   * the octree's convention), and build its 8^3 macro cells. False with a reason on error.
   */
  bool upload(const void* values, RawKind kind, const int dims[3], int side, std::string* err);

  /**
   * Render frame p (composite; p.lod is ignored) `reps` times after two warm-up frames and
   * give the median kernel time. skip: jump macro cells whose [min, max] misses
   * [p.visibleLo, p.visibleHi]. image (optional): the last frame, RGBA8 premultiplied,
   * bottom row first (RenderParams' layout).
   */
  bool render(const rbf::RenderParams& p, bool skip, int reps, double* medianMs,
    std::vector<uint8_t>* image, std::string* err);

  /// Device bytes held: the texture and the macro cells.
  size_t deviceBytes() const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

} // namespace rbfbench
