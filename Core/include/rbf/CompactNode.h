// SPDX-License-Identifier: BSD-3-Clause
// The compact node lattice of format version 2 (Docs/FileFormat.md "Compact nodes"): which
// widths, weights and bounds a 12-byte node can hold, the exact decoders the reader uses,
// and the quantisers the fitter and rbf::quantizeOctree use to put values onto it.
//
// Every decoded value is exact in float32 and every lattice value has exactly one code, so
// decode -> encode is the identity and version-2 files are canonical.
#pragma once

#include "rbf/Octree.h"

#include <cstdint>
#include <string>
#include <vector>

namespace rbf
{
namespace compact
{

/// Bytes of one node in a version-2 file (the child bit is in each level's mask).
constexpr uint32_t NodeBytes = 12;

/// Widths: sigma = cell * 2^(code / 32 - 4), cell = 2^-depth, code 0..255: 32 steps an
/// octave (2.2 % apart, the nearest code within 1.1 %) from cell / 16 to almost 16 cells.
/// The fitter's widths lie in [cell / 8, 4 cells] (Docs/Fitting.md).
constexpr int WidthStepsPerOctave = 32;
constexpr int WidthCodeOfCell = 128; // sigma = cell
float widthValue(uint8_t code, int depth);
/// 2^(k / 32), k = 0..31, as the float32 widthValue scales (the table renderers decode with).
float widthMantissa(int k);
/// Nearest code on the log scale, clamped to 0..255.
uint8_t nearestWidthCode(double sigma, int depth);
/// True (and *code) when sigma is a lattice value of this depth.
bool widthCode(float sigma, int depth, uint8_t* code);

/// Weights: w = code * 2^e, code in [-32767, 32767], one exponent e per level and weight (w0,
/// w1), the smallest in [WeightExpMin, WeightExpMax] for which the level's largest |w| fits.
constexpr int32_t WeightCodeMax = 32767;
constexpr int WeightExpMin = -120;
constexpr int WeightExpMax = 112;
/// The level exponent for a largest magnitude; WeightExpMax + 1 when none fits (not finite
/// or beyond 32767 * 2^112).
int weightExponent(double maxAbs);
/// Exact: |code| < 2^15 and e >= -120 keep the product a normal float32.
float weightValue(int32_t code, int e);
/// Nearest code (ties away from zero); |w| <= 32767 * 2^e is the caller's to ensure.
int32_t nearestWeightCode(double w, int e);

/// Bounds: 8-bit codes; the 16-bit codes the renderers read are code8 * 257 (the same
/// [boundLo, boundHi] mapping with 255 steps).
constexpr uint16_t BoundStep = 257;
inline uint8_t lowerBoundCode(uint16_t vmin)
{
  return static_cast<uint8_t>(vmin / BoundStep);
}
inline uint8_t upperBoundCode(uint16_t vmax)
{
  return static_cast<uint8_t>((vmax + BoundStep - 1) / BoundStep);
}

/// Per-level weight exponents of an octree's nodes (levels entries each).
struct LevelExponents
{
  std::vector<int> w0, w1;
};

/// The exponents writeOctree stores: each level's smallest that holds its weights.
LevelExponents levelExponents(const Octree& tree);

/**
 * Round the weights of nodes [begin, end) (one level) onto the lattice with that level's
 * exponents. False when a weight is too large for any exponent (the nodes are unchanged).
 */
bool quantizeLevelWeights(PackedNode* nodes, size_t count);
/// The same with the level's exponents those of weight magnitudes up to maxW0 and maxW1
/// (a level of which `nodes` is a part: a piece of a distributed fit).
bool quantizeLevelWeights(PackedNode* nodes, size_t count, double maxW0, double maxW1);

/// Widen every node's bounds to the 8-bit codes (still conservative).
void coarsenBounds(Octree& tree);

/// Empty when every value of the octree lies on the compact lattice; else the first value
/// that does not, in words.
std::string latticeProblem(const Octree& tree);

} // namespace compact

/**
 * Make tree.compact, the 12-byte nodes renderers read (OctreeView::compact), from tree.nodes:
 * the nodes as in a version-2 file's level blocks, the child-rank index, the decode table
 * and, when tree.tails holds one bound per node, the subdivided nodes' tail bounds. With
 * dropNodes, tree.nodes and tree.tails are freed (view() reads only the compact form;
 * expandCompactNodes brings them back). False with *err (tree unchanged) for an empty octree,
 * one off the lattice (compact::latticeProblem) or one not in strict breadth-first order.
 */
bool compactOctreeNodes(Octree& tree, bool dropNodes, std::string* err = nullptr);

/// tree.nodes decoded from tree.compact where they were dropped (the floats readOctree gives
/// for the same version-2 bytes); the per-node tail bounds are not restored (tree.tails
/// stays empty). Nothing when tree.nodes is not empty.
void expandCompactNodes(Octree& tree);

/// Compact node `node` of a compact view, at its depth, as the file reader's PackedNode.
PackedNode compactToPacked(const OctreeView& view, uint32_t node, int depth);

/**
 * Put an octree on the compact lattice (lossy): widths to the nearest code, each level's
 * weights rounded with its exponent, then conservative bounds recomputed for the new
 * function and widened to 8-bit codes. The fit results become unknown (-1): the function
 * changed. tree.info.encoding becomes Compact. False (tree unchanged) when a weight is too
 * large for the lattice.
 */
bool quantizeOctree(Octree& tree, std::string* err = nullptr);

} // namespace rbf
