// SPDX-License-Identifier: BSD-3-Clause
// The .rbf file's optional skip-grid section (Docs/FileFormat.md, "Skip grid section"): the
// renderers' empty-space grid, made by the fitter, stored after the last level so that a
// renderer does not spend seconds making it again at load. The grid's two 8-bit code planes
// are compressed apart (each plane is smooth on its own; interleaved they are not) with xz.
#include "rbf/FileFormat.h"

#include "FileFormatInternal.h"
#include "rbf/Bounds.h"
#include "rbf/Crc32.h"

#include <lzma.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <new>
#include <sstream>

namespace rbf
{

using namespace fileio;

namespace
{

enum GridOffset : size_t
{
  GTag = 0,
  GBytes = 4,
  GCodec = 8,
  GDepth = 12,
  GWindow = 16,
  GKey = 20,
  GDecoded = 24,
  GGridCrc = 32,
  GReserved = 36,
};
static_assert(GReserved + 4 == SkipGridSectionHeader, "section layout");

/// The grid as two planes: every cell's lo code, then every cell's hi code.
std::vector<unsigned char> planesOf(const std::vector<uint16_t>& grid)
{
  std::vector<unsigned char> planes(2 * grid.size());
  for (size_t i = 0; i < grid.size(); ++i)
  {
    planes[i] = static_cast<unsigned char>(grid[i] & 0xFFu);
    planes[grid.size() + i] = static_cast<unsigned char>(grid[i] >> 8);
  }
  return planes;
}

/// The dictionary a grid of `bytes` is coded with (and so what decoding it needs): the whole
/// grid, rounded up to a power of two.
uint32_t dictionaryFor(uint64_t bytes)
{
  uint32_t d = LZMA_DICT_SIZE_MIN;
  while (d < bytes && d < (64u << 20))
    d <<= 1;
  return d;
}

/// Whether a stored section holds exactly this grid for this key.
bool sectionMatches(
  const std::vector<unsigned char>& s, const Octree& tree, uint32_t key, uint32_t gridCrc)
{
  return s.size() >= SkipGridSectionHeader + 4 && get32(s.data() + GTag) == SkipGridSectionTag &&
    get32(s.data() + GDepth) == static_cast<uint32_t>(tree.skipGridDepth) &&
    get32(s.data() + GWindow) == tree.skipGridWindow && get32(s.data() + GKey) == key &&
    get32(s.data() + GGridCrc) == gridCrc &&
    get64(s.data() + GDecoded) == 2 * static_cast<uint64_t>(tree.skipGrid.size());
}

} // namespace

//------------------------------------------------------------------------------
bool hasSkipGrid(const Octree& tree)
{
  return tree.skipGridDepth >= 1 && tree.skipGridDepth <= 8 &&
    tree.skipGrid.size() == skipGridOffset(tree.skipGridDepth + 1);
}

//------------------------------------------------------------------------------
uint32_t skipGridKey(const Octree& tree)
{
  unsigned char head[36];
  put32(head, tree.info.log2N);
  putF64(head + 4, tree.info.valueMin);
  putF64(head + 12, tree.info.valueMax);
  putF64(head + 20, tree.info.boundLo);
  putF64(head + 28, tree.info.boundHi);
  uint32_t crc = crc32(head, sizeof(head));
  // The nodes as the version-1 file has them (whatever the host's layout), in blocks.
  constexpr size_t Block = 2048;
  unsigned char buf[32 * Block];
  for (size_t begin = 0; begin < tree.nodes.size(); begin += Block)
  {
    const size_t n = std::min(Block, tree.nodes.size() - begin);
    for (size_t i = 0; i < n; ++i)
      encodeNode(buf + 32 * i, tree.nodes[begin + i]);
    crc = crc32(buf, 32 * n, crc);
  }
  return crc;
}

//------------------------------------------------------------------------------
std::vector<unsigned char> encodeSkipGridSection(const Octree& tree, std::string* err)
{
  std::vector<unsigned char> out;
  if (!hasSkipGrid(tree))
    return out;
  const std::vector<unsigned char> planes = planesOf(tree.skipGrid);
  const uint32_t key = skipGridKey(tree), gridCrc = crc32(planes.data(), planes.size());
  if (sectionMatches(tree.skipGridSection, tree, key, gridCrc))
    return tree.skipGridSection;
  lzma_options_lzma opt;
  if (lzma_lzma_preset(&opt, 9 | LZMA_PRESET_EXTREME))
  {
    fail(err, "xz: no preset 9e");
    return out;
  }
  opt.dict_size = dictionaryFor(planes.size());
  lzma_filter filters[2] = { { LZMA_FILTER_LZMA2, &opt }, { LZMA_VLI_UNKNOWN, nullptr } };
  try
  {
    out.assign(SkipGridSectionHeader + lzma_stream_buffer_bound(planes.size()) + 4, 0);
  }
  catch (const std::bad_alloc&)
  {
    fail(err, "not enough memory to compress the skip grid");
    return out;
  }
  size_t pos = SkipGridSectionHeader;
  const lzma_ret r = lzma_stream_buffer_encode(filters, LZMA_CHECK_NONE, nullptr, planes.data(),
    planes.size(), out.data(), &pos, out.size() - 4);
  if (r != LZMA_OK)
  {
    std::ostringstream m;
    m << "xz could not compress the skip grid (lzma_ret " << static_cast<int>(r) << ")";
    fail(err, m.str());
    out.clear();
    return out;
  }
  out.resize(pos + 4);
  unsigned char* h = out.data();
  put32(h + GTag, SkipGridSectionTag);
  put32(h + GBytes, static_cast<uint32_t>(out.size()));
  put32(h + GCodec, SkipGridCodecXZPlanes);
  put32(h + GDepth, static_cast<uint32_t>(tree.skipGridDepth));
  put32(h + GWindow, tree.skipGridWindow);
  put32(h + GKey, key);
  put64(h + GDecoded, planes.size());
  put32(h + GGridCrc, gridCrc);
  put32(h + GReserved, 0);
  put32(h + pos, crc32(h, pos));
  return out;
}

//------------------------------------------------------------------------------
bool packSkipGrid(Octree& tree, std::string* err)
{
  if (!hasSkipGrid(tree))
  {
    tree.skipGridSection.clear();
    return true;
  }
  std::vector<unsigned char> s = encodeSkipGridSection(tree, err);
  if (s.empty())
    return false;
  tree.skipGridSection.swap(s);
  return true;
}

//------------------------------------------------------------------------------
bool decodeSkipGridSection(const void* data, size_t size, Octree& tree, std::string* err)
{
  std::ostringstream m;
  m << "skip grid section: ";
  const unsigned char* h = static_cast<const unsigned char*>(data);
  if (!h || size < SkipGridSectionHeader + 4)
  {
    m << size << " bytes, fewer than its fixed " << SkipGridSectionHeader + 4;
    return fail(err, m.str());
  }
  if (get32(h + GTag) != SkipGridSectionTag)
    return fail(err, m.str() + "bad tag (not a skip grid, or bytes after the last node)");
  if (get32(h + GBytes) != size)
  {
    m << "its size field says " << get32(h + GBytes) << " bytes, the file has " << size
      << " after the last node";
    return fail(err, m.str());
  }
  if (size > MaxSkipGridSectionBytes)
  {
    m << size << " bytes, more than any grid needs (" << MaxSkipGridSectionBytes << ")";
    return fail(err, m.str());
  }
  const uint32_t crc = crc32(h, size - 4);
  if (crc != get32(h + size - 4))
  {
    m << "checksum mismatch (stored 0x" << std::hex << get32(h + size - 4) << ", computed 0x" << crc
      << "): the file is corrupt";
    return fail(err, m.str());
  }
  if (get32(h + GCodec) != SkipGridCodecXZPlanes)
  {
    m << "unknown codec " << get32(h + GCodec);
    return fail(err, m.str());
  }
  if (get32(h + GReserved) != 0)
    return fail(err, m.str() + "reserved bytes are not zero");
  const uint32_t depth = get32(h + GDepth);
  const int most = std::min(8, static_cast<int>(tree.info.log2N) - 1);
  if (depth < 1 || static_cast<int>(depth) > most)
  {
    m << "depth " << depth << " outside [1, " << most << "] for this octree (log2N "
      << tree.info.log2N << ")";
    return fail(err, m.str());
  }
  const uint32_t window = get32(h + GWindow);
  if (!skipGridWindowValid(window) || window != skipGridWindowFor(tree))
  {
    m << "code window 0x" << std::hex << window << " is not this octree's (0x"
      << skipGridWindowFor(tree) << ")";
    return fail(err, m.str());
  }
  const uint64_t cells = skipGridOffset(static_cast<int>(depth) + 1);
  if (get64(h + GDecoded) != 2 * cells)
  {
    m << "decoded size " << get64(h + GDecoded) << " where a grid of depth " << depth << " has "
      << 2 * cells << " bytes";
    return fail(err, m.str());
  }
  const uint32_t key = skipGridKey(tree);
  if (get32(h + GKey) != key)
  {
    m << "made for other nodes (key 0x" << std::hex << get32(h + GKey) << ", these nodes' 0x" << key
      << ")";
    return fail(err, m.str());
  }
  // Sizes are bounded by the depth (at most 38 MB at depth 8) before anything is allocated;
  // the decoder's memory by the dictionary such a grid is coded with.
  std::vector<unsigned char> planes;
  std::vector<uint16_t> grid;
  try
  {
    planes.resize(2 * cells);
    grid.resize(cells);
  }
  catch (const std::bad_alloc&)
  {
    return fail(err, m.str() + "not enough memory for the grid");
  }
  uint64_t memlimit = 2 * uint64_t(dictionaryFor(2 * cells)) + (1u << 20);
  size_t inPos = SkipGridSectionHeader, outPos = 0;
  const lzma_ret r = lzma_stream_buffer_decode(
    &memlimit, 0, nullptr, h, &inPos, size - 4, planes.data(), &outPos, planes.size());
  if (r != LZMA_OK || inPos != size - 4 || outPos != planes.size())
  {
    m << "the compressed grid does not decode to " << planes.size() << " bytes (lzma_ret "
      << static_cast<int>(r) << ", " << outPos << " bytes out)";
    return fail(err, m.str());
  }
  const uint32_t gridCrc = crc32(planes.data(), planes.size());
  if (gridCrc != get32(h + GGridCrc))
    return fail(err, m.str() + "the decoded grid's checksum does not match");
  for (size_t i = 0; i < cells; ++i)
    grid[i] = static_cast<uint16_t>(planes[i] | (planes[cells + i] << 8));
  tree.skipGrid.swap(grid);
  tree.skipGridDepth = static_cast<int32_t>(depth);
  tree.skipGridWindow = window;
  tree.skipGridSparse = 0;
  tree.skipGridSection.assign(h, h + size);
  return true;
}

//------------------------------------------------------------------------------
namespace fileio
{
bool readTrailingSection(
  const unsigned char* p, size_t have, uint64_t total, bool full, Octree& tree, std::string* err)
{
  if (full)
    return decodeSkipGridSection(p, have, tree, err);
  // A progressive download may hold only the start of the section.
  std::ostringstream m;
  if ((have >= 4 && get32(p + GTag) != SkipGridSectionTag) ||
    (have >= 8 && get32(p + GBytes) < total))
  {
    m << total << " bytes after the last node are not a skip grid section";
    return fail(err, m.str());
  }
  return true;
}

bool readTrailingBytes(
  int fd, uint64_t at, uint64_t total, bool full, std::vector<unsigned char>& out)
{
  out.resize(static_cast<size_t>(full ? total : std::min<uint64_t>(total, SkipGridSectionHeader)));
  size_t done = 0;
  while (done < out.size())
  {
    const ssize_t r =
      ::pread(fd, out.data() + done, out.size() - done, static_cast<off_t>(at + done));
    if (r < 0 && errno == EINTR)
      continue;
    if (r <= 0)
    {
      if (r == 0)
        errno = EIO; // the file shrank while being read
      return false;
    }
    done += static_cast<size_t>(r);
  }
  return true;
}
} // namespace fileio

} // namespace rbf
