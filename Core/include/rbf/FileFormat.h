// SPDX-License-Identifier: BSD-3-Clause
// The .rbf file: a 512-byte little-endian header (identification, geometry, value and bound
// ranges, fit provenance, per-level node counts and CRC-32s) followed by the 32-byte nodes
// in breadth-first order. Byte table in Docs/FileFormat.md.
//
// BFS order makes every prefix of levels a coarser octree, and each level has its own
// checksum, so a reader can fetch, verify and use only the first levels (progressive
// transmission) without touching the rest of the file.
#pragma once

#include "rbf/Octree.h"

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace rbf
{

constexpr uint32_t FileVersion = 1;
constexpr uint32_t FileHeaderSize = 512;
constexpr uint32_t FileNodeSize = 32;
/// Written as a uint32 in little endian: the bytes 04 03 02 01.
constexpr uint32_t FileEndianTag = 0x01020304u;
/// 8 bytes: "\x89RBF\r\n\x1a\n" (PNG's idea: catches 7-bit and newline-translating copies).
extern const unsigned char FileMagic[8];

/// What the header says, after it has been checked.
struct FileSummary
{
  uint32_t version = 0;
  uint64_t nodeCount = 0;
  std::vector<uint64_t> nodesPerLevel;
  uint32_t headerCrc = 0;
  std::vector<uint32_t> levelCrc;
  OctreeInfo info;
  uint64_t fileBytes = 0; // header + all nodes
};

/// Bytes of the file for this octree (header + 32 bytes per node).
uint64_t fileSizeFor(const Octree& tree);

/// The file's bytes (validates the octree first; empty vector and err on failure).
std::vector<unsigned char> serializeOctree(const Octree& tree, std::string* err = nullptr);

/**
 * Write atomically: the bytes go to a temporary file in the target's folder, which is
 * fsync'ed and renamed over the target, so the target is either the old file or the whole
 * new one, never a partial file. Returns false (with err) if the octree is invalid or any
 * step fails; the temporary file is then removed.
 */
bool writeOctree(const Octree& tree, const std::string& path, std::string* err = nullptr);

/**
 * The atomic write behind writeOctree, for any bytes (header then body; either may be
 * empty): temporary file in the target's folder, fsync, rename, so readers see the old
 * file or the whole new one. The parallel octree index uses it too.
 */
bool writeFileAtomically(const std::string& path, const void* header, size_t headerBytes,
  const void* body, size_t bodyBytes, std::string* err = nullptr);

/**
 * Read and verify a file. maxLevels > 0 reads only the bytes of the first maxLevels levels
 * (their CRCs are checked, deeper levels are neither read nor checked) and makes the last
 * kept level's nodes leaves: the result equals Octree::truncateLevels(maxLevels) of the
 * full octree. maxLevels <= 0 reads everything. Every malformed input is rejected with a
 * message in err, before allocating anything sized by the file's counts.
 */
bool readOctree(const std::string& path, Octree& tree, int maxLevels = 0, std::string* err = nullptr);

/**
 * The same from memory. With maxLevels > 0 the buffer may hold only a prefix of the file
 * (the header and the kept levels): what a progressive download has received so far.
 */
bool readOctreeFromMemory(
  const void* data, size_t size, Octree& tree, int maxLevels = 0, std::string* err = nullptr);

/// Check and decode the header only (first FileHeaderSize bytes).
bool readFileHeader(const void* data, size_t size, FileSummary& summary, std::string* err = nullptr);

} // namespace rbf
