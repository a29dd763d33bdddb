// SPDX-License-Identifier: BSD-3-Clause
// The CPU backend's unit of work: one image tile of castRayFixed, one copy per blend and
// blend mode. Private to rbfcore: RenderCPU.cxx compiles it for the baseline x86-64 (SSE2)
// and RenderCPUAVX2.cxx, with -mavx2, for CPUs that have AVX2.
#pragma once

#include "rbf/RayCast.h"

namespace rbf
{
namespace detail
{

typedef void (*TileFunction)(const RenderParams& p, int x0, int y0, int x1, int y1);

template <int Mode, int Blend, BlendMode BM>
void castTile(const RenderParams& p, int x0, int y0, int x1, int y1)
{
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x)
      castRayFixed<Mode, Blend, BM>(p, x, y);
}

/// The tile function of a frame kind: the exact evaluator or the fast one
/// (RenderParams::exactEvaluation).
struct TileKind
{
  bool exact;
  template <int Blend, BlendMode BM>
  TileFunction run() const
  {
    return exact ? &castTile<DefaultRayCacheMode, Blend, BM>
                 : &castTile<DefaultRayCacheMode | RayCacheFast, Blend, BM>;
  }
};

/// The tile function of a frame's blend and blend mode, from the including translation unit.
inline TileFunction tileFunctionHere(const RenderParams& p)
{
  return withFrameKind(p, TileKind{ p.exactEvaluation });
}

/// The AVX2 copy (RenderCPUAVX2.cxx), or null where this build has none.
TileFunction tileFunctionAVX2(const RenderParams& p);

} // namespace detail
} // namespace rbf
