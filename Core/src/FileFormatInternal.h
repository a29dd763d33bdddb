// SPDX-License-Identifier: BSD-3-Clause
// Pieces of the .rbf reader and writer shared by FileFormat.cxx (header, version 1 nodes,
// files) and FileFormatCompact.cxx (version 2's compact levels). Not installed.
#pragma once

#include "rbf/FileFormat.h"

#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

namespace rbf
{
namespace fileio
{

// Explicit little-endian encoding: the file is the same on every host.
inline void put32(unsigned char* p, uint32_t v)
{
  for (int i = 0; i < 4; ++i)
    p[i] = static_cast<unsigned char>(v >> (8 * i));
}
inline void put16(unsigned char* p, uint16_t v)
{
  p[0] = static_cast<unsigned char>(v);
  p[1] = static_cast<unsigned char>(v >> 8);
}
inline void put64(unsigned char* p, uint64_t v)
{
  for (int i = 0; i < 8; ++i)
    p[i] = static_cast<unsigned char>(v >> (8 * i));
}
inline void putF32(unsigned char* p, float f)
{
  uint32_t v;
  std::memcpy(&v, &f, 4);
  put32(p, v);
}
inline void putF64(unsigned char* p, double d)
{
  uint64_t v;
  std::memcpy(&v, &d, 8);
  put64(p, v);
}
/// One node as the version-1 file stores it (32 bytes, little endian, padding zero).
inline void encodeNode(unsigned char* p, const PackedNode& n)
{
  put32(p + 0, n.firstChild);
  put16(p + 4, n.vmax);
  put16(p + 6, n.vmin);
  putF32(p + 8, n.w0);
  putF32(p + 12, n.w1);
  p[16] = n.mu[0];
  p[17] = n.mu[1];
  p[18] = n.mu[2];
  p[19] = 0;
  putF32(p + 20, n.sigma[0]);
  putF32(p + 24, n.sigma[1]);
  putF32(p + 28, n.sigma[2]);
}
inline uint32_t get32(const unsigned char* p)
{
  return static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) |
    (static_cast<uint32_t>(p[2]) << 16) | (static_cast<uint32_t>(p[3]) << 24);
}
inline uint16_t get16(const unsigned char* p)
{
  return static_cast<uint16_t>(p[0] | (p[1] << 8));
}
inline uint64_t get64(const unsigned char* p)
{
  return static_cast<uint64_t>(get32(p)) | (static_cast<uint64_t>(get32(p + 4)) << 32);
}
inline float getF32(const unsigned char* p)
{
  uint32_t v = get32(p);
  float f;
  std::memcpy(&f, &v, 4);
  return f;
}
inline double getF64(const unsigned char* p)
{
  uint64_t v = get64(p);
  double d;
  std::memcpy(&d, &v, 8);
  return d;
}

inline bool fail(std::string* err, const std::string& msg)
{
  if (err)
    *err = msg;
  return false;
}

inline bool allZero(const unsigned char* p, size_t n)
{
  for (size_t i = 0; i < n; ++i)
    if (p[i])
      return false;
  return true;
}

/// "what 'path': strerror(errno)".
inline std::string errnoText(const char* what, const std::string& path)
{
  std::ostringstream s;
  s << what << " '" << path << "': " << std::strerror(errno);
  return s.str();
}

/// Bytes of one level of n nodes in a file of this version: version 2 puts a child bit
/// mask (one bit a node, whole bytes) before the level's compact nodes.
inline uint64_t levelBytes(uint32_t version, uint64_t n)
{
  return version == FileVersionCompact ? (n + 7) / 8 + uint64_t(FileNodeSizeCompact) * n
                                       : uint64_t(FileNodeSize) * n;
}

// FileFormatCompact.cxx
/// One level's block of a version-2 file: the child mask, then the nodes; e0/e1 are the
/// level's weight exponents (compact::levelExponents).
void encodeCompactLevel(
  unsigned char* p, const PackedNode* nodes, size_t n, int depth, int e0, int e1);
/**
 * Decode one level's block into nodes, checking every code (weights not -32768 and the
 * exponents the smallest that hold them, vmin <= vmax, mask bits past the last node zero).
 * Subdivided nodes get firstChild = 1 + 8 j, j counting subdivided nodes from the root on
 * (childIndex, updated). False with a message on a bad code.
 */
bool decodeCompactLevel(const unsigned char* p, PackedNode* nodes, size_t n, int depth, int e0,
  int e1, uint64_t& childIndex, std::string* err);

// FileFormatGrid.cxx
/**
 * The bytes after a file's last level (`total` of them, the first `have` at p): a full read
 * (full) decodes them as the skip-grid section into tree (decodeSkipGridSection), a prefix
 * read checks only that they are one section (its tag and size; have >= the fixed part) and
 * leaves the grid out: it was made for the deeper octree.
 */
bool readTrailingSection(const unsigned char* p, size_t have, uint64_t total, bool full,
  Octree& tree, std::string* err);

/// The `total` bytes after a file's last level (at offset `at` of fd): all of them for a
/// full read, the section's fixed part for a prefix read. False with errno on a read error.
bool readTrailingBytes(
  int fd, uint64_t at, uint64_t total, bool full, std::vector<unsigned char>& out);

} // namespace fileio
} // namespace rbf
