// SPDX-License-Identifier: BSD-3-Clause
#include "rbf/Crc32.h"

namespace rbf
{
namespace
{

// Slicing-by-8 tables: eight bytes per step keeps checksumming well below the cost of
// reading the file.
struct Tables
{
  uint32_t t[8][256];
  Tables()
  {
    for (uint32_t i = 0; i < 256; ++i)
    {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k)
        c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[0][i] = c;
    }
    for (uint32_t i = 0; i < 256; ++i)
      for (int s = 1; s < 8; ++s)
        t[s][i] = (t[s - 1][i] >> 8) ^ t[0][t[s - 1][i] & 0xFFu];
  }
};

const Tables& tables()
{
  static const Tables tab;
  return tab;
}

inline uint32_t load32(const unsigned char* p)
{
  return static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) |
    (static_cast<uint32_t>(p[2]) << 16) | (static_cast<uint32_t>(p[3]) << 24);
}

} // namespace

uint32_t crc32(const void* data, size_t n, uint32_t previous)
{
  const Tables& T = tables();
  const unsigned char* p = static_cast<const unsigned char*>(data);
  uint32_t c = previous ^ 0xFFFFFFFFu;
  while (n >= 8)
  {
    const uint32_t a = c ^ load32(p), b = load32(p + 4);
    c = T.t[7][a & 0xFFu] ^ T.t[6][(a >> 8) & 0xFFu] ^ T.t[5][(a >> 16) & 0xFFu] ^ T.t[4][a >> 24] ^
      T.t[3][b & 0xFFu] ^ T.t[2][(b >> 8) & 0xFFu] ^ T.t[1][(b >> 16) & 0xFFu] ^ T.t[0][b >> 24];
    p += 8;
    n -= 8;
  }
  while (n--)
    c = T.t[0][(c ^ *p++) & 0xFFu] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

} // namespace rbf
