// SPDX-License-Identifier: BSD-3-Clause
// The number of samples blended across neighbouring cells per octree depth (paper section
// 4.3): the one typed setting shared by the fitter, the sampler, the renderer and the tools.
#pragma once

#include <cstdint>

namespace rbf
{

/**
 * Samples blended per depth of the octree. One evaluates the cell the point lies in (the
 * fastest; seams at cell faces); Four and Eight blend the neighbouring cells' sums with
 * bilinear / trilinear weights (C1-continuous across faces). The fitter measures its error
 * with the reconstruction the renderer should use, so fit and render with the same value.
 */
enum class Blend : uint32_t
{
  One = 1,
  Four = 4,
  Eight = 8
};

/// The default everywhere (fitter, sampler, mapper, ParaView properties, `rbf` commands).
constexpr Blend kDefaultBlend = Blend::Eight;

/// The blend for 1, 4 or 8 (true); false and *out unchanged for any other value.
inline bool blendFromInt(int n, Blend* out)
{
  if (n != 1 && n != 4 && n != 8)
  {
    return false;
  }
  if (out)
  {
    *out = static_cast<Blend>(n);
  }
  return true;
}

/// The sample count of a blend (1, 4 or 8).
constexpr int blendToInt(Blend b)
{
  return static_cast<int>(b);
}

} // namespace rbf
