// SPDX-License-Identifier: BSD-3-Clause
#include "rbf/FileFormat.h"

#include "FileFormatInternal.h"
#include "rbf/CompactNode.h"
#include "rbf/Crc32.h"

#include <algorithm>
#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <new>
#include <sstream>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace rbf
{

const unsigned char FileMagic[8] = { 0x89, 'R', 'B', 'F', '\r', '\n', 0x1a, '\n' };

using namespace fileio;

namespace
{

// Header byte offsets (Docs/FileFormat.md has the table).
enum Offset : size_t
{
  OffMagic = 0,
  OffVersion = 8,
  OffEndian = 12,
  OffHeaderSize = 16,
  OffNodeSize = 20,
  OffNodeCount = 24,
  OffLevelCount = 32,
  OffLog2N = 36,
  OffDims = 40,
  OffReserved0 = 52,
  OffOrigin = 56,
  OffSpacing = 80,
  OffValueMin = 104,
  OffValueMax = 112,
  OffBoundLo = 120,
  OffBoundHi = 128,
  OffWidthMethod = 136,
  OffThresholdMode = 140,
  OffConstantMode = 144,
  OffBlend = 148,
  OffThreshold = 152,
  OffFitMaxLevels = 160,
  OffFitRefit = 164,
  OffRmsPercent = 168,
  OffMaxPercent = 176,
  OffFitSeconds = 184,
  OffNodesPerLevel = 192, // uint64[MaxLevels]
  OffLevelCrc = 384,      // uint32[MaxLevels]
  OffReserved2 = 480,     // 28 zero bytes (version 2: 32, to 512)
  OffHeaderCrc = 508,     // version 1: CRC-32 of bytes [0, 508)
  // Version 2 only:
  OffW0Exp = 512,         // int8[MaxLevels]: weight exponents of w0 per level
  OffW1Exp = 536,         // int8[MaxLevels]: of w1
  OffReserved3 = 560,     // 12 zero bytes
  OffHeaderCrcCompact = 572, // CRC-32 of bytes [0, 572)
};
static_assert(OffNodesPerLevel + 8 * MaxLevels == OffLevelCrc, "header layout");
static_assert(OffLevelCrc + 4 * MaxLevels == OffReserved2, "header layout");
static_assert(OffHeaderCrc + 4 == FileHeaderSize, "header layout");
static_assert(OffW1Exp + MaxLevels == OffReserved3, "header layout");
static_assert(OffHeaderCrcCompact + 4 == FileHeaderSizeCompact, "header layout");

uint32_t versionOf(NodeEncoding e)
{
  return e == NodeEncoding::Compact ? FileVersionCompact : FileVersion;
}
uint32_t headerSizeOf(uint32_t version)
{
  return version == FileVersionCompact ? FileHeaderSizeCompact : FileHeaderSize;
}

void decodeNode(const unsigned char* p, PackedNode& n)
{
  n.firstChild = get32(p + 0);
  n.vmax = get16(p + 4);
  n.vmin = get16(p + 6);
  n.w0 = getF32(p + 8);
  n.w1 = getF32(p + 12);
  n.mu[0] = p[16];
  n.mu[1] = p[17];
  n.mu[2] = p[18];
  n.pad = p[19];
  n.sigma[0] = getF32(p + 20);
  n.sigma[1] = getF32(p + 24);
  n.sigma[2] = getF32(p + 28);
}

#if defined(__BYTE_ORDER__) && defined(__ORDER_LITTLE_ENDIAN__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
// PackedNode's in-memory layout is the file layout on little-endian hosts (static_asserts
// below), so nodes move with one memcpy; other hosts use the per-field coders.
constexpr bool BulkNodes = true;
#else
constexpr bool BulkNodes = false;
#endif
static_assert(offsetof(PackedNode, firstChild) == 0 && offsetof(PackedNode, vmax) == 4 &&
    offsetof(PackedNode, vmin) == 6 && offsetof(PackedNode, w0) == 8 && offsetof(PackedNode, w1) == 12 &&
    offsetof(PackedNode, mu) == 16 && offsetof(PackedNode, pad) == 19 && offsetof(PackedNode, sigma) == 20,
  "PackedNode layout must match the file's node layout");

void encodeNodes(unsigned char* body, const std::vector<PackedNode>& nodes)
{
  if (BulkNodes)
  {
    std::memcpy(body, nodes.data(), FileNodeSize * nodes.size());
    for (size_t i = 0; i < nodes.size(); ++i)
      body[FileNodeSize * i + 19] = 0; // the format's padding is zero whatever memory holds
  }
  else
    for (size_t i = 0; i < nodes.size(); ++i)
      encodeNode(body + FileNodeSize * i, nodes[i]);
}

void decodeNodes(const unsigned char* body, std::vector<PackedNode>& nodes)
{
  if (BulkNodes)
    std::memcpy(nodes.data(), body, FileNodeSize * nodes.size());
  else
    for (size_t i = 0; i < nodes.size(); ++i)
      decodeNode(body + FileNodeSize * i, nodes[i]);
}

bool readAll(int fd, unsigned char* p, size_t n)
{
  while (n > 0)
  {
    ssize_t r = ::read(fd, p, n > (size_t(1) << 30) ? (size_t(1) << 30) : n);
    if (r < 0)
    {
      if (errno == EINTR)
        continue;
      return false;
    }
    if (r == 0)
      return false;
    p += r;
    n -= static_cast<size_t>(r);
  }
  return true;
}

} // namespace

//------------------------------------------------------------------------------
uint64_t fileSizeFor(const Octree& tree)
{
  return fileSizeFor(tree, tree.info.encoding);
}

uint64_t fileSizeFor(const Octree& tree, NodeEncoding encoding)
{
  const uint32_t version = versionOf(encoding);
  uint64_t bytes = headerSizeOf(version);
  for (uint64_t n : tree.nodesPerLevel())
    bytes += levelBytes(version, n);
  return bytes;
}

namespace
{

// Everything the reader will check, checked before writing: a file this writer produces is
// always one the reader accepts.
bool checkWritable(
  const Octree& tree, NodeEncoding encoding, std::vector<uint64_t>& perLevel, std::string* err)
{
  std::string problem = tree.validate();
  if (!problem.empty())
    return fail(err, "cannot write an invalid octree: " + problem);
  perLevel = tree.nodesPerLevel();
  if (perLevel.empty() || perLevel.size() > static_cast<size_t>(MaxLevels))
    return fail(err, "cannot write an octree of more than 24 levels");
  const OctreeInfo& info = tree.info;
  std::ostringstream m;
  if (static_cast<uint32_t>(info.fit.widthMethod) > 2 || static_cast<uint32_t>(info.fit.thresholdMode) > 2 ||
    static_cast<uint32_t>(info.fit.constantMode) > 2)
    return fail(err, "cannot write: unknown width method, threshold mode or constant mode");
  if (info.fit.blend != 1 && info.fit.blend != 4 && info.fit.blend != 8)
  {
    m << "cannot write: fit blend " << info.fit.blend << " is not 1, 4 or 8";
    return fail(err, m.str());
  }
  if (info.fit.maxLevels > static_cast<uint32_t>(MaxLevels))
    return fail(err, "cannot write: fit maximum level count above 24");
  if (info.fit.refitIterations > MaxRefitIterations)
    return fail(err, "cannot write: fit refit iterations above 10000");
  if (!std::isfinite(info.fit.threshold) || !std::isfinite(info.results.rmsPercent) ||
    !std::isfinite(info.results.maxPercent) || !std::isfinite(info.results.seconds))
    return fail(err, "cannot write: fit threshold or results are not finite");
  if (static_cast<uint32_t>(encoding) > 1)
    return fail(err, "cannot write: unknown node encoding");
  if (encoding == NodeEncoding::Compact)
  {
    problem = compact::latticeProblem(tree);
    if (!problem.empty())
      return fail(err, "cannot write compact nodes: the octree is not on the compact lattice (" +
          problem + "); fit it with the compact encoding, write it with the 32-byte encoding, "
          "or convert it with rbf::quantizeOctree (lossy)");
  }
  return true;
}

/// exps: version 2's per-level weight exponents (null for version 1).
void fillHeader(unsigned char* h, const Octree& tree, const std::vector<uint64_t>& perLevel,
  const std::vector<uint32_t>& levelCrc, const compact::LevelExponents* exps)
{
  const uint32_t version = exps ? FileVersionCompact : FileVersion;
  const uint32_t headerSize = headerSizeOf(version);
  std::memset(h, 0, headerSize);
  const OctreeInfo& info = tree.info;
  std::memcpy(h + OffMagic, FileMagic, 8);
  put32(h + OffVersion, version);
  put32(h + OffEndian, FileEndianTag);
  put32(h + OffHeaderSize, headerSize);
  put32(h + OffNodeSize, exps ? FileNodeSizeCompact : FileNodeSize);
  put64(h + OffNodeCount, tree.nodes.size());
  put32(h + OffLevelCount, static_cast<uint32_t>(perLevel.size()));
  put32(h + OffLog2N, info.log2N);
  for (int a = 0; a < 3; ++a)
  {
    put32(h + OffDims + 4 * a, static_cast<uint32_t>(info.dims[a]));
    putF64(h + OffOrigin + 8 * a, info.origin[a]);
    putF64(h + OffSpacing + 8 * a, info.spacing[a]);
  }
  putF64(h + OffValueMin, info.valueMin);
  putF64(h + OffValueMax, info.valueMax);
  putF64(h + OffBoundLo, info.boundLo);
  putF64(h + OffBoundHi, info.boundHi);
  put32(h + OffWidthMethod, static_cast<uint32_t>(info.fit.widthMethod));
  put32(h + OffThresholdMode, static_cast<uint32_t>(info.fit.thresholdMode));
  put32(h + OffConstantMode, static_cast<uint32_t>(info.fit.constantMode));
  put32(h + OffBlend, info.fit.blend);
  putF64(h + OffThreshold, info.fit.threshold);
  put32(h + OffFitMaxLevels, info.fit.maxLevels);
  put32(h + OffFitRefit, info.fit.refitIterations);
  putF64(h + OffRmsPercent, info.results.rmsPercent);
  putF64(h + OffMaxPercent, info.results.maxPercent);
  putF64(h + OffFitSeconds, info.results.seconds);
  for (size_t d = 0; d < perLevel.size(); ++d)
  {
    put64(h + OffNodesPerLevel + 8 * d, perLevel[d]);
    put32(h + OffLevelCrc + 4 * d, levelCrc[d]);
    if (exps)
    {
      h[OffW0Exp + d] = static_cast<unsigned char>(static_cast<int8_t>(exps->w0[d]));
      h[OffW1Exp + d] = static_cast<unsigned char>(static_cast<int8_t>(exps->w1[d]));
    }
  }
  put32(h + headerSize - 4, crc32(h, headerSize - 4));
}

std::vector<uint32_t> levelCrcs(
  uint32_t version, const unsigned char* body, const std::vector<uint64_t>& perLevel)
{
  std::vector<uint32_t> crc(perLevel.size());
  uint64_t begin = 0;
  for (size_t d = 0; d < perLevel.size(); ++d)
  {
    const uint64_t bytes = levelBytes(version, perLevel[d]);
    crc[d] = crc32(body + begin, bytes);
    begin += bytes;
  }
  return crc;
}

} // namespace

//------------------------------------------------------------------------------
std::vector<unsigned char> serializeOctree(const Octree& tree, std::string* err)
{
  return serializeOctree(tree, tree.info.encoding, err);
}

std::vector<unsigned char> serializeOctree(
  const Octree& tree, NodeEncoding encoding, std::string* err)
{
  std::vector<unsigned char> out;
  std::vector<uint64_t> perLevel;
  if (!checkWritable(tree, encoding, perLevel, err))
    return out;
  const std::vector<unsigned char> grid = encodeSkipGridSection(tree, err);
  if (hasSkipGrid(tree) && grid.empty())
    return out;
  try
  {
    out.assign(fileSizeFor(tree, encoding) + grid.size(), 0);
  }
  catch (const std::bad_alloc&)
  {
    fail(err, "not enough memory to serialise the octree");
    return out;
  }
  const uint32_t version = versionOf(encoding);
  unsigned char* body = out.data() + headerSizeOf(version);
  if (encoding == NodeEncoding::Compact)
  {
    const compact::LevelExponents exps = compact::levelExponents(tree);
    uint64_t node = 0, offset = 0;
    for (size_t d = 0; d < perLevel.size(); ++d)
    {
      encodeCompactLevel(body + offset, tree.nodes.data() + node, static_cast<size_t>(perLevel[d]),
        static_cast<int>(d), exps.w0[d], exps.w1[d]);
      node += perLevel[d];
      offset += levelBytes(version, perLevel[d]);
    }
    fillHeader(out.data(), tree, perLevel, levelCrcs(version, body, perLevel), &exps);
  }
  else
  {
    encodeNodes(body, tree.nodes);
    fillHeader(out.data(), tree, perLevel, levelCrcs(version, body, perLevel), nullptr);
  }
  std::copy(grid.begin(), grid.end(), out.end() - grid.size());
  return out;
}

//------------------------------------------------------------------------------
bool readFileHeader(const void* data, size_t size, FileSummary& s, std::string* err)
{
  std::ostringstream m;
  const unsigned char* h = static_cast<const unsigned char*>(data);
  if (!h || size < FileHeaderSize)
  {
    m << "file is truncated: " << size << " bytes, the header alone is " << FileHeaderSize;
    return fail(err, m.str());
  }
  if (std::memcmp(h + OffMagic, FileMagic, 8) != 0)
    return fail(err, "not an .rbf octree file (bad magic number)");
  const uint32_t tag = get32(h + OffEndian);
  if (tag == 0x04030201u)
    return fail(err, "big-endian .rbf file: this reader reads the little-endian format only");
  if (tag != FileEndianTag)
    return fail(err, "bad endianness tag");
  s.version = get32(h + OffVersion);
  if (s.version != FileVersion && s.version != FileVersionCompact)
  {
    m << "unsupported .rbf version " << s.version << " (this reader reads versions " << FileVersion
      << " and " << FileVersionCompact << ")";
    return fail(err, m.str());
  }
  const bool v2 = s.version == FileVersionCompact;
  s.encoding = v2 ? NodeEncoding::Compact : NodeEncoding::Paper32;
  s.headerSize = headerSizeOf(s.version);
  s.nodeSize = v2 ? FileNodeSizeCompact : FileNodeSize;
  if (get32(h + OffHeaderSize) != s.headerSize)
  {
    m << "header size " << get32(h + OffHeaderSize) << " where version " << s.version << " has "
      << s.headerSize;
    return fail(err, m.str());
  }
  if (get32(h + OffNodeSize) != s.nodeSize)
  {
    m << "node size " << get32(h + OffNodeSize) << " where version " << s.version << " has "
      << s.nodeSize;
    return fail(err, m.str());
  }
  if (size < s.headerSize)
  {
    m << "file is truncated: " << size << " bytes, the version " << s.version
      << " header alone is " << s.headerSize;
    return fail(err, m.str());
  }
  s.headerCrc = get32(h + s.headerSize - 4);
  const uint32_t crc = crc32(h, s.headerSize - 4);
  if (crc != s.headerCrc)
  {
    m << "header checksum mismatch (stored 0x" << std::hex << s.headerCrc << ", computed 0x" << crc
      << "): the file is corrupt";
    return fail(err, m.str());
  }
  if (!allZero(h + OffReserved0, 4) ||
    !allZero(
      h + OffReserved2, (v2 ? size_t(FileHeaderSize) : size_t(OffHeaderCrc)) - OffReserved2) ||
    (v2 && !allZero(h + OffReserved3, OffHeaderCrcCompact - OffReserved3)))
    return fail(err, "reserved header bytes are not zero");

  // Counts: every check is on header values only, before anything is allocated.
  s.nodeCount = get64(h + OffNodeCount);
  const uint32_t levels = get32(h + OffLevelCount);
  OctreeInfo& info = s.info;
  info.log2N = get32(h + OffLog2N);
  if (info.log2N < 1 || info.log2N > static_cast<uint32_t>(MaxLevels))
  {
    m << "log2N " << info.log2N << " outside [1, " << MaxLevels << "]";
    return fail(err, m.str());
  }
  if (levels < 1 || levels > info.log2N)
  {
    m << "level count " << levels << " outside [1, log2N = " << info.log2N << "]";
    return fail(err, m.str());
  }
  if (s.nodeCount < 1 || s.nodeCount >= 0xFFFFFFF0ull)
  {
    m << "node count " << s.nodeCount << " outside [1, 2^32 - 16)";
    return fail(err, m.str());
  }
  s.nodesPerLevel.assign(levels, 0);
  s.levelCrc.assign(levels, 0);
  s.levelBytes.assign(levels, 0);
  s.w0Exp.assign(v2 ? levels : 0, 0);
  s.w1Exp.assign(v2 ? levels : 0, 0);
  uint64_t sum = 0;
  for (uint32_t d = 0; d < static_cast<uint32_t>(MaxLevels); ++d)
  {
    const uint64_t c = get64(h + OffNodesPerLevel + 8 * d);
    const uint32_t lc = get32(h + OffLevelCrc + 4 * d);
    const int e0 = v2 ? static_cast<int8_t>(h[OffW0Exp + d]) : 0,
              e1 = v2 ? static_cast<int8_t>(h[OffW1Exp + d]) : 0;
    if (d >= levels)
    {
      if (c != 0 || lc != 0 || e0 != 0 || e1 != 0)
        return fail(err, "per-level entries beyond the level count are not zero");
      continue;
    }
    if (v2 && (e0 < compact::WeightExpMin || e0 > compact::WeightExpMax ||
                e1 < compact::WeightExpMin || e1 > compact::WeightExpMax))
    {
      m << "level " << d << ": weight exponents " << e0 << ", " << e1 << " outside ["
        << compact::WeightExpMin << ", " << compact::WeightExpMax << "]";
      return fail(err, m.str());
    }
    if (c > s.nodeCount)
    {
      m << "level " << d << " claims " << c << " nodes, more than the node count " << s.nodeCount;
      return fail(err, m.str());
    }
    if (d == 0 && c != 1)
      return fail(err, "level 0 must hold exactly the root");
    if (d > 0 && (c == 0 || c % 8 != 0 || c > 8 * s.nodesPerLevel[d - 1]))
    {
      m << "level " << d << " claims " << c << " nodes: not a positive multiple of 8 at most 8x "
        << "the previous level's " << s.nodesPerLevel[d - 1];
      return fail(err, m.str());
    }
    s.nodesPerLevel[d] = c;
    s.levelCrc[d] = lc;
    s.levelBytes[d] = levelBytes(s.version, c);
    if (v2)
    {
      s.w0Exp[d] = e0;
      s.w1Exp[d] = e1;
    }
    sum += c;
  }
  if (sum != s.nodeCount)
  {
    m << "per-level node counts sum to " << sum << ", the header's node count is " << s.nodeCount;
    return fail(err, m.str());
  }
  s.fileBytes = s.headerSize;
  for (uint64_t b : s.levelBytes)
    s.fileBytes += b;
  info.encoding = s.encoding;

  for (int a = 0; a < 3; ++a)
  {
    info.dims[a] = static_cast<int32_t>(get32(h + OffDims + 4 * a));
    info.origin[a] = getF64(h + OffOrigin + 8 * a);
    info.spacing[a] = getF64(h + OffSpacing + 8 * a);
  }
  info.valueMin = getF64(h + OffValueMin);
  info.valueMax = getF64(h + OffValueMax);
  info.boundLo = getF64(h + OffBoundLo);
  info.boundHi = getF64(h + OffBoundHi);
  const uint32_t wm = get32(h + OffWidthMethod), tm = get32(h + OffThresholdMode),
                 cm = get32(h + OffConstantMode);
  if (wm > 2 || tm > 2 || cm > 2)
    return fail(err, "unknown width method, threshold mode or constant mode");
  info.fit.widthMethod = static_cast<WidthMethod>(wm);
  info.fit.thresholdMode = static_cast<ThresholdMode>(tm);
  info.fit.constantMode = static_cast<ConstantMode>(cm);
  info.fit.blend = get32(h + OffBlend);
  if (info.fit.blend != 1 && info.fit.blend != 4 && info.fit.blend != 8)
  {
    m << "fit blend " << info.fit.blend << " is not 1, 4 or 8";
    return fail(err, m.str());
  }
  info.fit.threshold = getF64(h + OffThreshold);
  info.fit.maxLevels = get32(h + OffFitMaxLevels);
  info.fit.encoding = s.encoding;
  if (info.fit.maxLevels > static_cast<uint32_t>(MaxLevels))
    return fail(err, "fit maximum level count above 24");
  // Offset 164 was reserved (zero) before the refit: older files read as no refit.
  info.fit.refitIterations = get32(h + OffFitRefit);
  if (info.fit.refitIterations > MaxRefitIterations)
    return fail(err, "fit refit iterations above 10000");
  info.results.rmsPercent = getF64(h + OffRmsPercent);
  info.results.maxPercent = getF64(h + OffMaxPercent);
  info.results.seconds = getF64(h + OffFitSeconds);
  if (!std::isfinite(info.fit.threshold) || !std::isfinite(info.results.rmsPercent) ||
    !std::isfinite(info.results.maxPercent) || !std::isfinite(info.results.seconds))
    return fail(err, "fit threshold or results are not finite");
  return true;
}

namespace
{

// How many levels / nodes a read keeps, and whether `available` bytes (header included) are
// enough for them: exactly the whole file for a full read, at least the kept prefix for a
// partial one, never more than the file the header describes.
bool planRead(const FileSummary& s, uint64_t available, int maxLevels, int& keep, uint64_t& kept,
  std::string* err)
{
  std::ostringstream m;
  const int levels = static_cast<int>(s.nodesPerLevel.size());
  keep = maxLevels > 0 && maxLevels < levels ? maxLevels : levels;
  kept = 0;
  uint64_t needed = s.headerSize;
  for (int d = 0; d < keep; ++d)
  {
    kept += s.nodesPerLevel[d];
    needed += s.levelBytes[d];
  }
  if (available < needed)
  {
    m << "file is truncated: " << available << " bytes, "
      << (keep == levels ? std::string("the octree needs ")
                         : "its first " + std::to_string(keep) + " levels need ")
      << needed;
    return fail(err, m.str());
  }
  // Anything after the last level is the skip-grid section (checked once read).
  if (available > s.fileBytes &&
    ((keep == levels && available - s.fileBytes < SkipGridSectionHeader + 4) ||
      available - s.fileBytes > MaxSkipGridSectionBytes))
  {
    m << (available - s.fileBytes) << " unexpected bytes after the last node";
    return fail(err, m.str());
  }
  if (keep == levels && available < s.fileBytes)
  {
    m << "file is truncated: " << available << " bytes, the octree needs " << s.fileBytes;
    return fail(err, m.str());
  }
  return true;
}

bool checkLevelCrcs(const FileSummary& s, const unsigned char* body, int keep, std::string* err)
{
  uint64_t begin = 0;
  for (int d = 0; d < keep; ++d)
  {
    const uint32_t crc = crc32(body + begin, s.levelBytes[d]);
    if (crc != s.levelCrc[d])
    {
      std::ostringstream m;
      m << "level " << d << " checksum mismatch (stored 0x" << std::hex << s.levelCrc[d]
        << ", computed 0x" << crc << "): the file is corrupt";
      return fail(err, m.str());
    }
    begin += s.levelBytes[d];
  }
  return true;
}

/// The nodes of the first `keep` levels from the file's body (after the CRCs matched).
bool decodeBody(const FileSummary& s, const unsigned char* body, int keep, Octree& out,
  std::string* err)
{
  if (s.encoding != NodeEncoding::Compact)
  {
    decodeNodes(body, out.nodes);
    return true;
  }
  uint64_t node = 0, offset = 0, childIndex = 0;
  for (int d = 0; d < keep; ++d)
  {
    if (!decodeCompactLevel(body + offset, out.nodes.data() + node,
          static_cast<size_t>(s.nodesPerLevel[d]), d, s.w0Exp[d], s.w1Exp[d], childIndex, err))
      return false;
    node += s.nodesPerLevel[d];
    offset += s.levelBytes[d];
  }
  return true;
}

// The counts are already bounded by the bytes present; the machine may still lack memory.
bool allocateNodes(Octree& out, uint64_t count, std::string* err)
{
  try
  {
    out.nodes.resize(static_cast<size_t>(count));
  }
  catch (const std::bad_alloc&)
  {
    std::ostringstream m;
    m << "not enough memory for " << count << " nodes";
    return fail(err, m.str());
  }
  return true;
}

// Checks on the decoded nodes of the first `keep` levels, then the prefix becomes a tree.
// trailing: the bytes after the last level (total of them; `have` read: all for a full read).
bool finishRead(const FileSummary& s, int keep, Octree& out, Octree& tree, std::string* err,
  const unsigned char* trailing = nullptr, size_t have = 0, uint64_t total = 0)
{
  std::ostringstream m;
  const int levels = static_cast<int>(s.nodesPerLevel.size());
  const uint64_t kept = out.nodes.size();
  for (uint64_t i = 0; i < kept; ++i)
  {
    if (out.nodes[i].pad != 0)
    {
      m << "node " << i << ": padding byte is not zero";
      return fail(err, m.str());
    }
  }
  if (keep < levels)
  {
    // The last kept level's subdivided nodes must match the first dropped level's size
    // before they become leaves; otherwise the prefix would hide a corrupt header.
    uint64_t lastBegin = kept - s.nodesPerLevel[keep - 1], internal = 0;
    for (uint64_t i = lastBegin; i < kept; ++i)
      internal += out.nodes[i].firstChild != 0;
    if (8 * internal != s.nodesPerLevel[keep])
    {
      m << "level " << keep - 1 << " has " << internal << " subdivided nodes but the header gives level "
        << keep << " " << s.nodesPerLevel[keep] << " nodes";
      return fail(err, m.str());
    }
    for (uint64_t i = lastBegin; i < kept; ++i)
      out.nodes[i].firstChild = 0;
  }
  std::string problem = out.validate();
  if (!problem.empty())
    return fail(err, "invalid octree: " + problem);
  std::vector<uint64_t> perLevel = out.nodesPerLevel();
  if (perLevel.size() != static_cast<size_t>(keep) ||
    !std::equal(perLevel.begin(), perLevel.end(), s.nodesPerLevel.begin()))
    return fail(err, "the nodes' structure does not match the header's per-level counts");
  if (total > 0 && !readTrailingSection(trailing, have, total, keep == levels, out, err))
    return false;
  tree = std::move(out);
  return true;
}

} // namespace

//------------------------------------------------------------------------------
bool readOctreeFromMemory(const void* data, size_t size, Octree& tree, int maxLevels, std::string* err)
{
  FileSummary s;
  if (!readFileHeader(data, size, s, err))
    return false;
  int keep;
  uint64_t kept;
  if (!planRead(s, size, maxLevels, keep, kept, err))
    return false;
  const unsigned char* body = static_cast<const unsigned char*>(data) + s.headerSize;
  if (!checkLevelCrcs(s, body, keep, err))
    return false;
  Octree out;
  out.info = s.info;
  if (!allocateNodes(out, kept, err))
    return false;
  if (!decodeBody(s, body, keep, out, err))
    return false;
  const uint64_t trailing = size > s.fileBytes ? size - s.fileBytes : 0;
  return finishRead(s, keep, out, tree, err,
    trailing ? static_cast<const unsigned char*>(data) + s.fileBytes : nullptr,
    static_cast<size_t>(trailing), trailing);
}

//------------------------------------------------------------------------------
bool readOctree(const std::string& path, Octree& tree, int maxLevels, std::string* err)
{
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0)
    return fail(err, errnoText("cannot open", path));
  struct Closer
  {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{ fd };
  struct stat st;
  if (::fstat(fd, &st) != 0)
    return fail(err, errnoText("cannot stat", path));
  if (!S_ISREG(st.st_mode))
    return fail(err, "'" + path + "' is not a regular file");
  const uint64_t fileSize = static_cast<uint64_t>(st.st_size);
  unsigned char header[MaxFileHeaderSize];
  const size_t headerBytes =
    fileSize < MaxFileHeaderSize ? static_cast<size_t>(fileSize) : MaxFileHeaderSize;
  if (!readAll(fd, header, headerBytes))
    return fail(err, errnoText("cannot read", path));
  FileSummary s;
  int keep;
  uint64_t kept;
  // Every size check happens on the header and the file size, before allocating.
  if (!readFileHeader(header, headerBytes, s, err) || !planRead(s, fileSize, maxLevels, keep, kept, err))
  {
    if (err)
      *err = path + ": " + *err;
    return false;
  }
  uint64_t bodyBytes = 0;
  for (int d = 0; d < keep; ++d)
    bodyBytes += s.levelBytes[d];
  if (FileNodeSize * kept > static_cast<uint64_t>(SIZE_MAX))
    return fail(err, path + ": file too large for this machine");
  Octree out;
  out.info = s.info;
  if (!allocateNodes(out, kept, err))
    return false;
  const size_t bytes = static_cast<size_t>(bodyBytes);
  // Straight into the node buffer where the file layout is the memory layout (version 1 on
  // a little-endian host): no copy. Compact levels are decoded from a staging copy.
  const bool direct = BulkNodes && s.encoding == NodeEncoding::Paper32;
  std::vector<unsigned char> staging;
  try
  {
    staging.resize(direct ? 0 : bytes);
  }
  catch (const std::bad_alloc&)
  {
    return fail(err, path + ": not enough memory to read the file");
  }
  unsigned char* raw = direct ? reinterpret_cast<unsigned char*>(out.nodes.data()) : staging.data();
  if (::lseek(fd, static_cast<off_t>(s.headerSize), SEEK_SET) < 0)
    return fail(err, errnoText("cannot seek in", path));
  errno = 0;
  if (!readAll(fd, raw, bytes))
    return fail(err, errno ? errnoText("cannot read", path)
                           : "cannot read '" + path + "': it ended early (changed while reading?)");
  if (!checkLevelCrcs(s, raw, keep, err))
  {
    if (err)
      *err = path + ": " + *err;
    return false;
  }
  if (!direct && !decodeBody(s, staging.data(), keep, out, err))
  {
    if (err)
      *err = path + ": " + *err;
    return false;
  }
  std::vector<unsigned char> trailing; // the skip-grid section, bounded by planRead
  const uint64_t trailingBytes = fileSize - std::min(fileSize, s.fileBytes);
  if (!readTrailingBytes(fd, s.fileBytes, trailingBytes,
        keep == static_cast<int>(s.nodesPerLevel.size()), trailing))
    return fail(err, errnoText("cannot read the skip grid section of", path));
  if (!finishRead(s, keep, out, tree, err, trailing.data(), trailing.size(), trailingBytes))
  {
    if (err)
      *err = path + ": " + *err;
    return false;
  }
  return true;
}

//------------------------------------------------------------------------------
bool writeOctree(const Octree& tree, const std::string& path, std::string* err)
{
  return writeOctree(tree, path, tree.info.encoding, err);
}

bool writeOctree(
  const Octree& tree, const std::string& path, NodeEncoding encoding, std::string* err)
{
  if (encoding == NodeEncoding::Compact)
  {
    const std::vector<unsigned char> bytes = serializeOctree(tree, encoding, err);
    return !bytes.empty() &&
      writeFileAtomically(path, bytes.data(), bytes.size(), nullptr, 0, err);
  }
  std::vector<uint64_t> perLevel;
  if (!checkWritable(tree, encoding, perLevel, err))
    return false;
  // Where the node memory already is the file's node bytes (little endian, zero padding),
  // write it as it is; otherwise serialise a copy.
  bool direct = BulkNodes && !hasSkipGrid(tree);
  for (size_t i = 0; direct && i < tree.nodes.size(); ++i)
    direct = tree.nodes[i].pad == 0;
  std::vector<unsigned char> bytes;
  unsigned char header[FileHeaderSize];
  const unsigned char* body = nullptr;
  if (direct)
  {
    body = reinterpret_cast<const unsigned char*>(tree.nodes.data());
    fillHeader(header, tree, perLevel, levelCrcs(FileVersion, body, perLevel), nullptr);
  }
  else
  {
    bytes = serializeOctree(tree, encoding, err);
    if (bytes.empty())
      return false;
    std::memcpy(header, bytes.data(), FileHeaderSize);
    body = bytes.data() + FileHeaderSize;
  }
  return writeFileAtomically(path, header, FileHeaderSize, body,
    direct ? FileNodeSize * tree.nodes.size() : bytes.size() - FileHeaderSize, err);
}

} // namespace rbf
