// SPDX-License-Identifier: BSD-3-Clause
// The compact node buffer the renderers read in place of PackedNode (Docs/Rendering.md
// "Render-time memory"): the 12-byte nodes of a version-2 file's level blocks, breadth
// first, a child-rank index that gives firstChild with one load and a popcount, and a small
// table of decode constants. The decoders give exactly the floats the file reader puts into
// PackedNode (the same products of exact values), so a compact render is the 32-byte render
// bit for bit on one machine.
#pragma once

#include "rbf/GaussExp.h"
#include "rbf/HostDevice.h"

#include <cstdint>

namespace rbf
{

/// One node as in a version-2 level block (Docs/FileFormat.md "Compact nodes"), little
/// endian: weight codes (w = code * 2^e of the level), centre codes, width codes (sigma =
/// cell * 2^(s / 32 - 4)), 8-bit bound codes (16-bit code = code8 * 257). Read on the GPU as
/// three aligned 32-bit words.
struct alignas(4) CompactNode
{
  int16_t w0, w1;
  uint8_t q[3];
  uint8_t s[3];
  uint8_t vmin, vmax;
};
static_assert(sizeof(CompactNode) == 12, "CompactNode must be 12 bytes");

/// The child-rank index, one block per 64 nodes: bit j of mask is set where node 64 b + j is
/// subdivided, `before` counts the subdivided nodes of blocks 0..b-1. Under the strict
/// breadth-first rule the r-th subdivided node's children start at 1 + 8 r. One 16-byte load.
struct alignas(16) ChildRankBlock
{
  uint64_t mask;
  uint32_t before;
  uint32_t pad;
};
static_assert(sizeof(ChildRankBlock) == 16, "ChildRankBlock is one 16-byte word");

/// Layout of OctreeView::compactTable: 2^(k/32) (the reader's width mantissas), their
/// float32 reciprocals, then per depth d the weight scales 2^e0[d], 2^e1[d].
constexpr int CompactTableMantissa = 0;
constexpr int CompactTableReciprocal = 32;
constexpr int CompactTableScales = 64;
constexpr int compactTableSize(int levels)
{
  return CompactTableScales + 2 * levels;
}

namespace detail
{
/// 2^k as a float for -126 <= k <= 127 (exact; what ldexp multiplies by).
RBF_HOSTDEV RBF_INLINE float pow2f(int k)
{
  return bitsAsFloat((127 + k) << 23);
}
} // namespace detail

RBF_HOSTDEV RBF_INLINE CompactNode loadCompactNode(const CompactNode* p)
{
#if defined(__CUDA_ARCH__)
  // 12-byte stride in a cudaMalloc'ed buffer: every node starts on a 4-byte boundary.
  const uint32_t* w = reinterpret_cast<const uint32_t*>(p);
  union
  {
    uint32_t v[3];
    CompactNode n;
  } u;
  u.v[0] = __ldg(w);
  u.v[1] = __ldg(w + 1);
  u.v[2] = __ldg(w + 2);
  return u.n;
#else
  return *p;
#endif
}

RBF_HOSTDEV RBF_INLINE ChildRankBlock loadRankBlock(const ChildRankBlock* p)
{
#if defined(__CUDA_ARCH__)
  const ulonglong2 v = __ldg(reinterpret_cast<const ulonglong2*>(p));
  ChildRankBlock b;
  b.mask = v.x;
  b.before = static_cast<uint32_t>(v.y);
  b.pad = 0;
  return b;
#else
  return *p;
#endif
}

RBF_HOSTDEV RBF_INLINE int popcount64(uint64_t x)
{
#if defined(__CUDA_ARCH__)
  return __popcll(x);
#else
  return __builtin_popcountll(x);
#endif
}

/// How many nodes before `node` are subdivided, and (*subdivided) whether it is.
RBF_HOSTDEV RBF_INLINE uint32_t childRank(
  const ChildRankBlock* rank, uint32_t node, bool* subdivided)
{
  const ChildRankBlock b = loadRankBlock(rank + (node >> 6));
  const uint64_t bit = 1ull << (node & 63u);
  *subdivided = (b.mask & bit) != 0;
  return b.before + static_cast<uint32_t>(popcount64(b.mask & (bit - 1ull)));
}

/// firstChild of a node from the rank index: 0 for a leaf.
RBF_HOSTDEV RBF_INLINE uint32_t compactFirstChild(const ChildRankBlock* rank, uint32_t node)
{
  bool sub;
  const uint32_t r = childRank(rank, node, &sub);
  return sub ? 1u + 8u * r : 0u;
}

RBF_HOSTDEV RBF_INLINE float tableEntry(const float* table, int i)
{
#if defined(__CUDA_ARCH__)
  return __ldg(table + i);
#else
  return table[i];
#endif
}

/// sigma of width code s at depth d: compact::widthValue's float (mantissa * 2^exponent).
RBF_HOSTDEV RBF_INLINE float compactWidth(const float* table, uint8_t s, int depth)
{
  return tableEntry(table, CompactTableMantissa + (s & 31)) * detail::pow2f((s >> 5) - 4 - depth);
}

/// 1 / sigma, bit for bit the float division 1.0f / compactWidth: the reciprocal of the
/// mantissa (correctly rounded) scaled by a power of two, exact for every code and depth
/// < MaxLevels (all values normal).
RBF_HOSTDEV RBF_INLINE float compactInverseWidth(const float* table, uint8_t s, int depth)
{
  return tableEntry(table, CompactTableReciprocal + (s & 31)) * detail::pow2f(4 + depth - (s >> 5));
}

/// w0 / w1 of a node at depth d: code * 2^e (compact::weightValue's float: exact).
RBF_HOSTDEV RBF_INLINE float compactWeight(const float* table, int16_t code, int depth, int which)
{
  return static_cast<float>(code) * tableEntry(table, CompactTableScales + 2 * depth + which);
}

} // namespace rbf
