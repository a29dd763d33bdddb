// SPDX-License-Identifier: BSD-3-Clause
// Little-endian field access and re-sealing of .rbf files as bytes, for the tests that build
// corrupt files by editing valid ones (format tests, fuzz corpus and harness): decoded here
// from Docs/FileFormat.md's layout, not by the reader under test.
#pragma once

#include "rbf/Crc32.h"

#include <cstdint>
#include <vector>

namespace rbftest
{

using Bytes = std::vector<unsigned char>;

inline uint32_t le32(const unsigned char* p)
{
  return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
}
inline uint64_t le64(const unsigned char* p)
{
  return le32(p) | uint64_t(le32(p + 4)) << 32;
}
inline void set32(unsigned char* p, uint32_t v)
{
  for (int i = 0; i < 4; ++i)
    p[i] = static_cast<unsigned char>(v >> (8 * i));
}
inline uint32_t le32(const Bytes& b, size_t o)
{
  return le32(b.data() + o);
}
inline uint64_t le64(const Bytes& b, size_t o)
{
  return le64(b.data() + o);
}
inline void set32(Bytes& b, size_t o, uint32_t v)
{
  set32(b.data() + o, v);
}
inline void set64(Bytes& b, size_t o, uint64_t v)
{
  set32(b, o, static_cast<uint32_t>(v));
  set32(b, o + 4, static_cast<uint32_t>(v >> 32));
}

/// Recompute level and header CRCs in place where the header's counts fit the buffer:
/// version 1 (512-byte header, 32 bytes a node) or 2 (576-byte header, levels of a child
/// mask and 12 bytes a node; the header CRC in its last 4 bytes). A test edit then reaches
/// the structural check it targets instead of tripping a checksum.
inline void reseal(Bytes& b)
{
  if (b.size() < 512)
    return;
  const bool v2 = le32(b, 8) == 2;
  const uint64_t header = v2 ? 576 : 512;
  if (b.size() < header)
    return;
  const uint32_t levels = le32(b, 32);
  uint64_t begin = header;
  for (uint32_t d = 0; d < levels && d < 24; ++d)
  {
    const uint64_t n = le64(b, 192 + 8 * d);
    if (n > b.size())
      break;
    const uint64_t bytes = v2 ? (n + 7) / 8 + 12 * n : 32 * n;
    if (begin + bytes > b.size())
      break;
    set32(b, 384 + 4 * d, rbf::crc32(b.data() + begin, bytes));
    begin += bytes;
  }
  set32(b, header - 4, rbf::crc32(b.data(), header - 4));
}

} // namespace rbftest
