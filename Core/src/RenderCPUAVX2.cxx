// SPDX-License-Identifier: BSD-3-Clause
// The CPU ray caster for CPUs with AVX2 (chosen at run time by RenderCPU.cxx). The build
// compiles this file with -mavx2 -fno-weak (Core/CMakeLists.txt): the evaluator's depth
// lanes (Evaluate.h) run 8 wide, and -fno-weak gives every template this file instantiates
// (the march, the evaluator) internal linkage, so the linker cannot hand an AVX2 copy to
// the baseline path or the other way round. No FMA target is named and contraction is off:
// the same arithmetic as the baseline copy, the same bits, only wider.
#include "RenderTiles.h"

namespace rbf
{
namespace detail
{
#ifdef RBF_BUILD_AVX2_TILES
TileFunction tileFunctionAVX2(const RenderParams& p) { return tileFunctionHere(p); }
#else
TileFunction tileFunctionAVX2(const RenderParams&) { return nullptr; }
#endif
} // namespace detail
} // namespace rbf
