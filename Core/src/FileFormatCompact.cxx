// SPDX-License-Identifier: BSD-3-Clause
// Version 2's level blocks: a child bit mask (bit i of byte i / 8, least significant first,
// set where node i of the level is subdivided), then 12 bytes a node:
//   0 int16 w0 code, 2 int16 w1 code (w = code * 2^e, e from the header per level)
//   4 uint8 mu[3]    centre codes, as version 1
//   7 uint8 sigma[3] width codes (compact::widthValue)
//  10 uint8 vmin, 11 uint8 vmax (8-bit bound codes; 16-bit code = code8 * 257)
// firstChild is not stored: under the strict breadth-first rule the j-th subdivided node's
// children start at 1 + 8 j.
#include "FileFormatInternal.h"

#include "rbf/CompactNode.h"

#include <sstream>

namespace rbf
{
namespace fileio
{

void encodeCompactLevel(
  unsigned char* p, const PackedNode* nodes, size_t n, int depth, int e0, int e1)
{
  const size_t maskBytes = (n + 7) / 8;
  std::memset(p, 0, maskBytes);
  unsigned char* q = p + maskBytes;
  for (size_t i = 0; i < n; ++i, q += FileNodeSizeCompact)
  {
    const PackedNode& node = nodes[i];
    if (node.firstChild)
      p[i >> 3] = static_cast<unsigned char>(p[i >> 3] | (1u << (i & 7)));
    put16(
      q + 0, static_cast<uint16_t>(static_cast<int16_t>(compact::nearestWeightCode(node.w0, e0))));
    put16(
      q + 2, static_cast<uint16_t>(static_cast<int16_t>(compact::nearestWeightCode(node.w1, e1))));
    for (int a = 0; a < 3; ++a)
    {
      q[4 + a] = node.mu[a];
      uint8_t c = 0;
      compact::widthCode(node.sigma[a], depth, &c); // on the lattice: checked by the writer
      q[7 + a] = c;
    }
    q[10] = compact::lowerBoundCode(node.vmin);
    q[11] = compact::upperBoundCode(node.vmax);
  }
}

bool decodeCompactLevel(const unsigned char* p, PackedNode* nodes, size_t n, int depth, int e0,
  int e1, uint64_t& childIndex, std::string* err)
{
  std::ostringstream m;
  const size_t maskBytes = (n + 7) / 8;
  if (n % 8 && (p[maskBytes - 1] >> (n % 8)))
  {
    m << "level " << depth << ": child mask bits beyond the level's last node are set";
    return fail(err, m.str());
  }
  const unsigned char* q = p + maskBytes;
  int32_t max0 = 0, max1 = 0;
  for (size_t i = 0; i < n; ++i, q += FileNodeSizeCompact)
  {
    PackedNode& node = nodes[i];
    const int32_t c0 = static_cast<int16_t>(get16(q + 0)), c1 = static_cast<int16_t>(get16(q + 2));
    if (c0 < -compact::WeightCodeMax || c1 < -compact::WeightCodeMax)
    {
      m << "level " << depth << ", node " << i << ": weight code -32768 (codes are -32767..32767)";
      return fail(err, m.str());
    }
    max0 = std::max(max0, std::abs(c0));
    max1 = std::max(max1, std::abs(c1));
    if (q[10] > q[11])
    {
      m << "level " << depth << ", node " << i << ": bound codes vmin " << int(q[10]) << " > vmax "
        << int(q[11]);
      return fail(err, m.str());
    }
    const bool sub = (p[i >> 3] >> (i & 7)) & 1;
    node.firstChild = sub ? static_cast<uint32_t>(1 + 8 * childIndex++) : 0u;
    node.w0 = compact::weightValue(c0, e0);
    node.w1 = compact::weightValue(c1, e1);
    for (int a = 0; a < 3; ++a)
    {
      node.mu[a] = q[4 + a];
      node.sigma[a] = compact::widthValue(q[7 + a], depth);
    }
    node.pad = 0;
    node.vmin = static_cast<uint16_t>(q[10] * compact::BoundStep);
    node.vmax = static_cast<uint16_t>(q[11] * compact::BoundStep);
    if (childIndex > 0x1FFFFFFEull)
      return fail(err, "more subdivided nodes than 32-bit child indices hold");
  }
  // Canonical: an exponent above the smallest must be needed by some code (otherwise a
  // smaller exponent holds the same values, and the writer would have used it).
  const int32_t half = (compact::WeightCodeMax + 1) / 2;
  if ((e0 > compact::WeightExpMin && max0 < half) || (e1 > compact::WeightExpMin && max1 < half))
  {
    m << "level " << depth << ": weight exponent larger than its codes need (not canonical)";
    return fail(err, m.str());
  }
  return true;
}

} // namespace fileio
} // namespace rbf
