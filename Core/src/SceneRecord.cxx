// SPDX-License-Identifier: BSD-3-Clause
#include "rbf/SceneRecord.h"

#include "rbf/SparseSkipGrid.h"

#include "rbf/CompactNode.h"

#include "rbf/Bounds.h"

#include <cstddef>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <unistd.h>
#include <vector>

namespace rbf
{
namespace
{

constexpr char Magic[8] = { 'R', 'B', 'F', 'S', 'C', 'E', 'N', 'E' };
constexpr uint32_t Version = 1;
enum Flags : uint32_t
{
  HasDepthLimit = 1,
  HasRGBA = 2,
  HasRGBA8 = 4,
  HasDepth = 8,
  HasTails = 16,    // the view's tail bounds, after the nodes
  HasSkipGrid = 32, // a 16-bit-code skip-grid pyramid (4 bytes a cell), after the tails
  HasSkipGrid8 = 64 // the view's skip-grid pyramid (8-bit codes, 2 bytes a cell), there
};

// Grids the renderers make stop at depth 8 (computeSkipGrid); OctreeView::skipGrid allows
// up to 10, whose pyramid is 1.3 G cells: a reader takes no depth beyond it.
constexpr int MaxGridDepth = 10;

uint64_t gridCells(int depth)
{
  return depth >= 1 && depth <= MaxGridDepth ? skipGridOffset(depth + 1) : 0;
}

struct Header
{
  char magic[8];
  uint32_t version;
  uint32_t paramsSize;
  uint32_t nodeCount;
  uint32_t width, height;
  uint32_t flags;
};

bool fail(std::string* err, const std::string& m)
{
  if (err)
    *err = m;
  return false;
}

} // namespace

bool writeSceneRecord(const std::string& path, const RenderParams& p, std::string* err)
{
  if (p.width <= 0 || p.height <= 0 || (p.tree.nodeCount > 0 && !p.tree.nodes && !p.tree.compact))
    return fail(err, "scene record: no image or no nodes");
  // A record holds 32-byte nodes: a compact view's are decoded (the same function), and its
  // tail bounds (one per subdivided node) are left out (the same image).
  std::vector<PackedNode> decoded;
  const PackedNode* nodes = p.tree.nodes;
  if (p.tree.compact)
  {
    decoded.resize(p.tree.nodeCount);
    uint64_t levelEnd = 1, next = 1;
    int depth = 0;
    for (uint32_t i = 0; i < p.tree.nodeCount; ++i)
    {
      if (i == levelEnd)
      {
        ++depth;
        levelEnd = next;
      }
      decoded[i] = compactToPacked(p.tree, i, depth);
      next += decoded[i].firstChild ? 8 : 0;
    }
    nodes = decoded.data();
  }
  const bool tails = p.tree.tails && p.tree.nodeCount > 0 && !p.tree.compact;
  const size_t pixels = static_cast<size_t>(p.width) * static_cast<size_t>(p.height);
  Header h;
  std::memcpy(h.magic, Magic, 8);
  h.version = Version;
  h.paramsSize = sizeof(RenderParams);
  h.nodeCount = p.tree.nodeCount;
  h.width = static_cast<uint32_t>(p.width);
  h.height = static_cast<uint32_t>(p.height);
  h.flags = (p.depthLimit ? HasDepthLimit : 0) | (p.rgbaOut ? HasRGBA : 0) |
    (p.rgba8Out ? HasRGBA8 : 0) | (p.depthOut ? HasDepth : 0) | (tails ? HasTails : 0);
  // The grid the frame skipped with, so a replay (the CUDA one above all) runs the same
  // jumps; without it the image is the same (skipping never changes it), the work is not.
  const uint64_t grid =
    p.tree.skipGrid && p.tree.nodeCount > 0 ? gridCells(p.tree.skipGridDepth) : 0;
  // A sparse grid is written as the dense pyramid of the bounds it gives each cell: the
  // replay jumps where the frame did (only the lookups differ).
  std::vector<uint16_t> expanded;
  const uint16_t* gridCodes = p.tree.skipGrid;
  if (grid && p.tree.skipGridSparse > 0)
  {
    expanded.resize(grid);
    for (int d = 1; d <= p.tree.skipGridDepth; ++d)
    {
      const int res = 1 << d;
      for (int z = 0; z < res; ++z)
        for (int y = 0; y < res; ++y)
          for (int x = 0; x < res; ++x)
          {
            const int c[3] = { x, y, z };
            int from;
            expanded[skipGridOffset(d) + (size_t(z) * res + y) * res + x] =
              static_cast<uint16_t>(skipGridCell(p.tree, d, c, &from));
          }
    }
    gridCodes = expanded.data();
  }
  if (grid)
    h.flags |= HasSkipGrid8;
  RenderParams q = p;
  q.tree.nodes = nullptr;
  q.tree.terms = nullptr; // a replay computes terms from the nodes (the same function)
  q.tree.tails = nullptr;
  q.tree.skipGrid = nullptr;
  q.tree.compact = nullptr;
  q.tree.childRank = nullptr;
  q.tree.compactTable = nullptr;
  q.tree.skipGridDepth = grid ? p.tree.skipGridDepth : -1;
  q.tree.skipGridSparse = 0;
  q.depthLimit = nullptr;
  q.rgbaOut = nullptr;
  q.rgba8Out = nullptr;
  q.depthOut = nullptr;
  const std::string tmp = path + ".tmp" + std::to_string(static_cast<long>(getpid()));
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f)
      return fail(err, "scene record: cannot write " + tmp);
    f.write(reinterpret_cast<const char*>(&h), sizeof(h));
    f.write(reinterpret_cast<const char*>(&q), sizeof(q));
    f.write(reinterpret_cast<const char*>(nodes),
      static_cast<std::streamsize>(sizeof(PackedNode) * p.tree.nodeCount));
    if (h.flags & HasTails)
      f.write(reinterpret_cast<const char*>(p.tree.tails),
        static_cast<std::streamsize>(sizeof(uint32_t) * p.tree.nodeCount));
    if (grid)
      f.write(reinterpret_cast<const char*>(gridCodes),
        static_cast<std::streamsize>(sizeof(uint16_t) * grid));
    if (p.depthLimit)
      f.write(reinterpret_cast<const char*>(p.depthLimit),
        static_cast<std::streamsize>(sizeof(float) * pixels));
    if (p.rgbaOut)
      f.write(reinterpret_cast<const char*>(p.rgbaOut),
        static_cast<std::streamsize>(sizeof(float) * 4 * pixels));
    if (p.rgba8Out)
      f.write(reinterpret_cast<const char*>(p.rgba8Out), static_cast<std::streamsize>(4 * pixels));
    if (p.depthOut)
      f.write(reinterpret_cast<const char*>(p.depthOut),
        static_cast<std::streamsize>(sizeof(float) * pixels));
    f.flush();
    if (!f)
    {
      f.close();
      std::remove(tmp.c_str());
      return fail(err, "scene record: write failed for " + tmp);
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
  {
    std::remove(tmp.c_str());
    return fail(err, "scene record: cannot rename to " + path);
  }
  return true;
}

bool readSceneRecord(const std::string& path, SceneRecord& rec, std::string* err)
{
  std::ifstream f(path, std::ios::binary | std::ios::ate);
  if (!f)
    return fail(err, "scene record: cannot open " + path);
  const uint64_t size = static_cast<uint64_t>(f.tellg());
  f.seekg(0);
  Header h;
  if (size < sizeof(h) || !f.read(reinterpret_cast<char*>(&h), sizeof(h)))
    return fail(err, path + ": too short for a scene record");
  if (std::memcmp(h.magic, Magic, 8) != 0 || h.version != Version)
    return fail(err, path + ": not a version-1 scene record");
  // Older records differ only in OctreeView's length: the view ends before its terms pointer
  // (24 bytes), before its tails (32 bytes), before its skip grid (48 bytes) or before its
  // compact-node pointers (64 bytes, which records always write null); the rest of
  // RenderParams follows unchanged.
  constexpr size_t ViewNow = offsetof(RenderParams, width);
  static_assert(offsetof(OctreeView, terms) == 24 && offsetof(OctreeView, tails) == 32 &&
      offsetof(OctreeView, skipGrid) == 48 && offsetof(OctreeView, compact) == 64 && ViewNow == 88,
    "RenderParams layout");
  // Records made before gradient opacity, piece clipping or exactEvaluation end RenderParams
  // before them: they load with gradient opacity and piece clipping off, and exact (what they
  // were rendered with).
  constexpr size_t GradientBytes = sizeof(RenderParams) - offsetof(RenderParams, gradientOpacity);
  constexpr size_t PieceBytes = sizeof(RenderParams) - offsetof(RenderParams, pieceFaces);
  constexpr size_t ExactBytes = sizeof(RenderParams) - offsetof(RenderParams, exactEvaluation);
  // Records made before the shading normal end before it (it loads as Analytic, 0).
  constexpr size_t NormalBytes = sizeof(RenderParams) - offsetof(RenderParams, normal);
  // Records made before the further lights end before them (they load with none).
  constexpr size_t LightsBytes = sizeof(RenderParams) - offsetof(RenderParams, moreLightCount);
  static_assert(LightsBytes < NormalBytes && NormalBytes < ExactBytes && ExactBytes < PieceBytes &&
      PieceBytes < GradientBytes,
    "appended in this order");
  size_t viewBytes = 0, tailBytes = 0;
  for (size_t tail : { size_t(0), LightsBytes, NormalBytes, ExactBytes, PieceBytes, GradientBytes })
    for (size_t v : { ViewNow, size_t(64), size_t(48), size_t(32), size_t(24) })
      if (h.paramsSize == sizeof(RenderParams) - (ViewNow - v) - tail)
      {
        viewBytes = v;
        tailBytes = tail;
      }
  if (viewBytes == 0)
    return fail(err, path + ": recorded with another RenderParams layout (" +
        std::to_string(h.paramsSize) + " bytes, this build has " +
        std::to_string(sizeof(RenderParams)) + ")");
  if (h.width == 0 || h.height == 0 || h.width > 65536 || h.height > 65536)
    return fail(err, path + ": bad image size");
  const uint64_t pixels = uint64_t(h.width) * h.height;
  if (size < sizeof(h) + uint64_t(h.paramsSize))
    return fail(err, path + ": too short for its parameters");
  {
    std::vector<char> raw(h.paramsSize);
    f.read(raw.data(), static_cast<std::streamsize>(raw.size()));
    char* dst = reinterpret_cast<char*>(&rec.params);
    std::memset(dst, 0, sizeof(RenderParams));
    std::memcpy(dst, raw.data(), viewBytes);
    std::memcpy(dst + ViewNow, raw.data() + viewBytes, raw.size() - viewBytes);
    if (tailBytes >= ExactBytes)
      rec.params.exactEvaluation = true;
    // Rendered before the light's colours were a parameter: with white ones.
    if (h.paramsSize - viewBytes + ViewNow <= offsetof(RenderParams, lightAmbient))
      rec.params.lightAmbient = rec.params.lightDiffuse = rec.params.lightSpecular =
        make_vec3(1.0f, 1.0f, 1.0f);
  }
  const uint32_t gridFlags = h.flags & (HasSkipGrid | HasSkipGrid8);
  if (gridFlags == (HasSkipGrid | HasSkipGrid8))
    return fail(err, path + ": two skip grids in the header");
  const uint64_t grid = gridFlags ? gridCells(rec.params.tree.skipGridDepth) : 0;
  const uint64_t cellBytes = (h.flags & HasSkipGrid) ? 4 : 2;
  if ((h.flags & HasSkipGrid8) && grid && !skipGridWindowValid(rec.params.tree.skipGridWindow))
    return fail(
      err, path + ": bad skip-grid window " + std::to_string(rec.params.tree.skipGridWindow));
  if (gridFlags && grid == 0)
    return fail(err, path + ": bad skip-grid depth " +
        std::to_string(rec.params.tree.skipGridDepth));
  const uint64_t need = sizeof(h) + h.paramsSize + uint64_t(h.nodeCount) * sizeof(PackedNode) +
    ((h.flags & HasTails) ? 4 * uint64_t(h.nodeCount) : 0) + cellBytes * grid +
    ((h.flags & HasDepthLimit) ? 4 * pixels : 0) + ((h.flags & HasRGBA) ? 16 * pixels : 0) +
    ((h.flags & HasRGBA8) ? 4 * pixels : 0) + ((h.flags & HasDepth) ? 4 * pixels : 0);
  if (need != size)
    return fail(err, path + ": size " + std::to_string(size) + " does not match its header (" +
        std::to_string(need) + ")");
  rec.params.tree.terms = nullptr;
  rec.params.tree.tails = nullptr;
  rec.params.tree.skipGrid = nullptr;
  rec.params.tree.compact = nullptr;
  rec.params.tree.childRank = nullptr;
  rec.params.tree.compactTable = nullptr;
  rec.params.tree.skipGridSparse = 0; // records hold dense grids (older ones: padding here)
  if (!grid) // recorded without (or before records kept it): a replay skips by node bounds
    rec.params.tree.skipGridDepth = -1;
  rec.nodes.resize(h.nodeCount);
  f.read(reinterpret_cast<char*>(rec.nodes.data()),
    static_cast<std::streamsize>(sizeof(PackedNode) * h.nodeCount));
  rec.tails.clear();
  if (h.flags & HasTails)
  {
    rec.tails.resize(h.nodeCount);
    f.read(reinterpret_cast<char*>(rec.tails.data()),
      static_cast<std::streamsize>(sizeof(uint32_t) * h.nodeCount));
  }
  else
    rec.params.tree.tailScale = 0.0f;
  rec.skipGrid.resize(grid);
  if (grid && cellBytes == 2)
    f.read(reinterpret_cast<char*>(rec.skipGrid.data()),
      static_cast<std::streamsize>(sizeof(uint16_t) * grid));
  else if (grid)
  {
    // Recorded with 16-bit codes: rounded outward to 8-bit ones.
    // Such records kept 0 where the window is now: the whole code range, 257 codes a step.
    std::vector<uint32_t> wide(grid);
    f.read(reinterpret_cast<char*>(wide.data()), static_cast<std::streamsize>(4 * grid));
    rec.params.tree.skipGridWindow = 257u << 16;
    for (uint64_t i = 0; i < grid; ++i)
      rec.skipGrid[i] =
        encodeSkipGridCell(rec.params.tree.skipGridWindow, wide[i] & 0xFFFFu, wide[i] >> 16);
  }
  auto load = [&](uint32_t flag, auto& v, size_t n) {
    v.clear();
    if (h.flags & flag)
    {
      v.resize(n);
      f.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(n * sizeof(v[0])));
    }
  };
  load(HasDepthLimit, rec.depthLimit, pixels);
  load(HasRGBA, rec.rgba, 4 * pixels);
  load(HasRGBA8, rec.rgba8, 4 * pixels);
  load(HasDepth, rec.depth, pixels);
  if (!f)
    return fail(err, path + ": read failed");
  RenderParams& p = rec.params;
  if (p.width != static_cast<int32_t>(h.width) || p.height != static_cast<int32_t>(h.height) ||
    p.tree.nodeCount != h.nodeCount)
    return fail(err, path + ": parameters disagree with the header");
  p.tree.nodes = rec.nodes.empty() ? nullptr : rec.nodes.data();
  p.tree.tails = rec.tails.empty() ? nullptr : rec.tails.data();
  p.tree.skipGrid = rec.skipGrid.empty() ? nullptr : rec.skipGrid.data();
  p.depthLimit = rec.depthLimit.empty() ? nullptr : rec.depthLimit.data();
  p.rgbaOut = nullptr;
  p.rgba8Out = nullptr;
  p.depthOut = nullptr;
  return true;
}

} // namespace rbf
