// SPDX-License-Identifier: BSD-3-Clause
// The 32-byte octree node of the paper's section 3.6, in a pointer-free linear buffer.
#pragma once

#include "rbf/HostDevice.h"

namespace rbf
{

/// Deepest octree a location code of 32 bits can address comfortably; also bounds
/// every per-level array in headers and kernels.
constexpr int MaxLevels = 24;

/// Sentinel for "no node" in traversal slots.
constexpr uint32_t NoNode = 0xFFFFFFFFu;

/**
 * One octree node holding one anisotropic Gaussian RBF (paper section 3.6, figure 4).
 *
 * Layout (little endian, 32 bytes, two 16-byte loads on the GPU):
 *   0  uint32 firstChild  index (not byte offset) of the first of 8 children, 0 = leaf.
 *                         Children are consecutive, in octant order x + 2y + 4z.
 *   4  uint16 vmax        conservative upper bound of the reconstructed function over the
 *   6  uint16 vmin        node's cell, and lower bound, quantised on the octree's
 *                         [boundLo, boundHi] (max rounded up, min rounded down).
 *   8  float  w0          constant term of this node
 *  12  float  w1          RBF weight
 *  16  uint8  mu[3]       RBF centre inside the node's cell: mu = cellLo + (q / 256) * cellSize,
 *                         so the two sample positions of a 2^3 block (1/4, 3/4) are exact.
 *  19  uint8  pad         zero
 *  20  float  sigma[3]    widths in octree units (the unit cube [0,1]^3)
 */
struct alignas(16) PackedNode
{
  uint32_t firstChild;
  uint16_t vmax;
  uint16_t vmin;
  float w0;
  float w1;
  uint8_t mu[3];
  uint8_t pad;
  float sigma[3];
};
static_assert(sizeof(PackedNode) == 32, "PackedNode must be 32 bytes");

/// Quantise a centre coordinate given as a fraction of the cell [0,1): exact for multiples
/// of 1/256 (the fitter's centres sit at samples, 1/4 and 3/4), error at most 1/512 of the
/// cell below 255.5/256 and under 1/256 above it (codes stop at 255/256).
RBF_HOSTDEV RBF_INLINE uint8_t quantizeCentre(float fractionOfCell)
{
  float q = fractionOfCell * 256.0f + 0.5f;
  if (!(q >= 0.0f))
    q = 0.0f;
  if (q > 255.0f)
    q = 255.0f;
  return static_cast<uint8_t>(q);
}

RBF_HOSTDEV RBF_INLINE float dequantizeCentre(uint8_t q) { return static_cast<float>(q) * (1.0f / 256.0f); }

/// Quantise a lower bound (rounded down) / upper bound (rounded up) on [lo, hi].
inline uint16_t quantizeLower(double v, double lo, double hi)
{
  if (!(hi > lo))
    return 0;
  double q = std::floor((v - lo) / (hi - lo) * 65535.0);
  if (!(q >= 0.0))
    q = 0.0;
  if (q > 65535.0)
    q = 65535.0;
  return static_cast<uint16_t>(q);
}
inline uint16_t quantizeUpper(double v, double lo, double hi)
{
  if (!(hi > lo))
    return 65535;
  double q = std::ceil((v - lo) / (hi - lo) * 65535.0);
  if (!(q <= 65535.0))
    q = 65535.0;
  if (q < 0.0)
    q = 0.0;
  return static_cast<uint16_t>(q);
}

} // namespace rbf
