// SPDX-License-Identifier: BSD-3-Clause
// The .rbf file: a little-endian header (identification, geometry, value and bound ranges,
// fit provenance, per-level node counts and CRC-32s) followed by the nodes in breadth-first
// order, level by level: version 1 the paper's 32-byte nodes, version 2 compact 12-byte nodes
// (rbf/CompactNode.h) after a child bit mask per level. Byte tables in Docs/FileFormat.md.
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

/// Version 1: the paper's 32-byte nodes (NodeEncoding::Paper32).
constexpr uint32_t FileVersion = 1;
constexpr uint32_t FileHeaderSize = 512;
constexpr uint32_t FileNodeSize = 32;
/// Version 2: compact nodes (NodeEncoding::Compact), a header with per-level weight scales.
constexpr uint32_t FileVersionCompact = 2;
constexpr uint32_t FileHeaderSizeCompact = 576;
constexpr uint32_t FileNodeSizeCompact = 12;
/// Enough bytes for the header of any version this reader reads.
constexpr uint32_t MaxFileHeaderSize = 576;
/// Written as a uint32 in little endian: the bytes 04 03 02 01.
constexpr uint32_t FileEndianTag = 0x01020304u;
/// 8 bytes: "\x89RBF\r\n\x1a\n" (PNG's idea: catches 7-bit and newline-translating copies).
extern const unsigned char FileMagic[8];

/// What the header says, after it has been checked.
struct FileSummary
{
  uint32_t version = 0;
  NodeEncoding encoding = NodeEncoding::Paper32;
  uint32_t headerSize = 0;
  uint32_t nodeSize = 0;  // bytes a node, without version 2's child bit
  uint64_t nodeCount = 0;
  std::vector<uint64_t> nodesPerLevel;
  uint32_t headerCrc = 0;
  std::vector<uint32_t> levelCrc;
  std::vector<uint64_t> levelBytes; // bytes of each level's block (mask and nodes)
  std::vector<int> w0Exp, w1Exp;    // version 2: the per-level weight exponents
  OctreeInfo info;
  uint64_t fileBytes = 0; // header + all levels (without the skip-grid section)
};

/// Bytes of the file for this octree in an encoding (default: tree.info.encoding).
uint64_t fileSizeFor(const Octree& tree);
uint64_t fileSizeFor(const Octree& tree, NodeEncoding encoding);

/**
 * The file's bytes (validates the octree first; empty vector and err on failure). Compact
 * needs an octree on the compact lattice (compact::latticeProblem; the fitter's with
 * FitParameters::encoding Compact, or rbf::quantizeOctree's): otherwise an error says so.
 * Without an encoding: tree.info.encoding.
 */
std::vector<unsigned char> serializeOctree(const Octree& tree, std::string* err = nullptr);
std::vector<unsigned char> serializeOctree(
  const Octree& tree, NodeEncoding encoding, std::string* err = nullptr);

/**
 * Write atomically: the bytes go to a temporary file in the target's folder, which is
 * fsync'ed and renamed over the target, so the target is either the old file or the whole
 * new one, never a partial file. Returns false (with err) if the octree is invalid or any
 * step fails; the temporary file is then removed.
 */
bool writeOctree(const Octree& tree, const std::string& path, std::string* err = nullptr);
bool writeOctree(const Octree& tree, const std::string& path, NodeEncoding encoding,
  std::string* err = nullptr);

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
 * message in err, before allocating anything sized by the file's counts. Either version
 * decodes to PackedNode; tree.info.encoding says which the file had.
 */
bool readOctree(const std::string& path, Octree& tree, int maxLevels = 0, std::string* err = nullptr);

/**
 * The same from memory. With maxLevels > 0 the buffer may hold only a prefix of the file
 * (the header and the kept levels): what a progressive download has received so far.
 */
bool readOctreeFromMemory(
  const void* data, size_t size, Octree& tree, int maxLevels = 0, std::string* err = nullptr);

/**
 * The optional skip-grid section after the last level (Docs/FileFormat.md, "Skip grid
 * section"): the octree's skip grid (OctreeView::skipGrid, computeSkipGrid) compressed, with
 * the depth, window, a key of the nodes it was made for and checksums, so a renderer loads
 * it instead of making it. serializeOctree / writeOctree append it when the tree has a grid
 * (hasSkipGrid), for either node encoding; a full read checks it (its CRC, sizes bounded
 * before allocating, depth and window valid for the octree, the key equal to the nodes')
 * and rejects the file with a message if any check fails. A prefix read of fewer levels
 * leaves the grid out (it bounds F of the deeper octree): the renderer makes one.
 */
constexpr uint32_t SkipGridSectionTag = 0x44495247u; // the bytes "GRID"
constexpr uint32_t SkipGridSectionHeader = 40;       // fixed part before the payload
/// Codec 1: xz (LZMA2, check none) of the grid's two 8-bit code planes, lo then hi.
constexpr uint32_t SkipGridCodecXZPlanes = 1;
/// The most bytes a section may have (a depth-8 grid, 38 MB decoded, plus xz's overhead).
constexpr uint64_t MaxSkipGridSectionBytes = 48ull << 20;

/// Whether tree has a complete skip grid (depth >= 1, skipGridOffset(depth + 1) cells).
bool hasSkipGrid(const Octree& tree);

/// CRC-32 of what a skip grid depends on (log2N, the value and bound ranges, every node's
/// 32-byte file encoding): the section records it, readers and renderers compare it with the
/// nodes they hold so that a grid made for other nodes is never used: 7 ms for the UNC
/// head's 194.6K nodes on 2 cores (Benchmarks/SkipGridFileBenchmark).
uint32_t skipGridKey(const Octree& tree);

/// tree.skipGridSection for tree's grid: kept where it already holds this grid for these
/// nodes, else compressed anew (0.24 CPU s for a depth-6 grid); cleared without a grid.
bool packSkipGrid(Octree& tree, std::string* err = nullptr);

/// The section's bytes for tree's grid (tree.skipGridSection where it matches, else a fresh
/// encoding); empty without a grid.
std::vector<unsigned char> encodeSkipGridSection(const Octree& tree, std::string* err = nullptr);

/// Check a section against tree (its nodes and info) and, on success, set tree.skipGrid,
/// skipGridDepth, skipGridWindow and skipGridSection. False with a message (tree's grid
/// untouched) for anything malformed or made for other nodes.
bool decodeSkipGridSection(const void* data, size_t size, Octree& tree, std::string* err = nullptr);

/// Check and decode the header only (its first FileHeaderSize bytes say the version, and so
/// the header's size: at most MaxFileHeaderSize).
bool readFileHeader(const void* data, size_t size, FileSummary& summary, std::string* err = nullptr);

} // namespace rbf
