// SPDX-License-Identifier: BSD-3-Clause
// rbf::writeSceneRecord / rbf::readSceneRecord (what the mapper writes under
// vtkRBFVolumeMapper::SetSceneRecordDirectory and gpu.TestCudaReplay replays on a GPU machine):
//  1. a frame rendered with the skip grid comes back with that grid (same depth, same cells)
//     and with its nodes, tail bounds and outputs, and replays to the same image bit for bit;
//  2. the truth the replay must meet does not depend on the record: the same frame without
//     the grid (skipping only by node bounds) and without any skipping gives the same image;
//  3. a tree without a grid is recorded without one;
//  4. damaged records (truncated, a grid depth out of range or not matching the file's size,
//     a missing file) are refused with a message, and a failed write leaves no file.
#include "Check.h"
#include "HandBuilt.h"

#include "rbf/Bounds.h"
#include "rbf/Render.h"
#include "rbf/SceneRecord.h"

#include <cstddef>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <memory>
#include <string>
#include <unistd.h>
#include <vector>

namespace
{

struct Frame
{
  std::unique_ptr<rbf::RenderParams> p{ new rbf::RenderParams };
  std::vector<uint8_t> rgba8;
  std::vector<float> depth;
};

void setUp(Frame& f, const rbf::Octree& t, int blend)
{
  rbf::setDefaultParams(*f.p);
  rbf::setOctree(*f.p, t);
  f.p->blend = blend;
  f.p->shade = 1;
  f.p->sampleDistance = 0.25f;
  // Opacity only over [0.05, 0.6]: much of a random tree is skippable.
  rbf::fillTransferTable(f.p->tf, -2, 2, { { -2, 0, 0, 1 }, { 0, 0, 1, 0 }, { 2, 1, 0, 0 } },
    { { -2, 0 }, { 0.05, 0 }, { 0.3, 0.9 }, { 0.6, 0 }, { 2, 0 } });
  rbf::correctOpacity(f.p->tf, 0.25, 1.0);
  rbf::updateVisibleInterval(*f.p);
  double eye[3] = { 40, 22, 50 }, focal[3] = { 16, 15, 14 }, up[3] = { 0, 1, 0 };
  RBF_CHECK(rbf::setLookAtCamera(*f.p, t, eye, focal, up, 35, false, 1, 1, 200, 40, 32));
}

void renderFrame(Frame& f)
{
  const size_t px = static_cast<size_t>(f.p->width) * f.p->height;
  f.rgba8.assign(4 * px, 7);
  f.depth.assign(px, -7.0f);
  f.p->rgba8Out = f.rgba8.data();
  f.p->depthOut = f.depth.data();
  std::string err;
  const bool ok = rbf::render(*f.p, rbf::Backend::CPU, nullptr, &err);
  if (!ok)
    std::fprintf(stderr, "render: %s\n", err.c_str());
  RBF_CHECK(ok);
}

std::vector<char> readAll(const std::string& path)
{
  std::ifstream f(path, std::ios::binary);
  return std::vector<char>(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

void writeAll(const std::string& path, const std::vector<char>& bytes)
{
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

bool refused(const std::string& path, const char* what)
{
  rbf::SceneRecord rec;
  std::string err;
  const bool ok = rbf::readSceneRecord(path, rec, &err);
  std::printf("%s: %s\n", what, ok ? "read (should not)" : err.c_str());
  return !ok && !err.empty();
}

void testRoundTrip(const std::string& dir)
{
  for (int blend : { 1, 4, 8 })
  {
    rbf::Octree t = rbftest::randomTree(5, 20 + blend, 0.6);
    rbf::computeConservativeBounds(t);
    rbf::computeTailBounds(t);
    rbf::Octree gridded = t;
    RBF_CHECK(rbf::ensureSkipGrid(gridded) && gridded.view().skipGrid != nullptr);

    Frame g, plain, none;
    setUp(g, gridded, blend);
    setUp(plain, t, blend);
    setUp(none, t, blend);
    none.p->skipEmpty = 0;
    renderFrame(g);
    renderFrame(plain);
    renderFrame(none);
    // The independent truth: skipping never changes the image.
    RBF_CHECK(g.rgba8 == plain.rgba8 && g.depth == plain.depth);
    RBF_CHECK(g.rgba8 == none.rgba8 && g.depth == none.depth);

    const std::string path = dir + "/frame" + std::to_string(blend) + ".rbfscene";
    std::string err;
    RBF_CHECK(rbf::writeSceneRecord(path, *g.p, &err));
    rbf::SceneRecord rec;
    RBF_CHECK(rbf::readSceneRecord(path, rec, &err));
    RBF_CHECK(rec.params.tree.skipGrid != nullptr &&
      rec.params.tree.skipGridDepth == gridded.skipGridDepth);
    RBF_CHECK(rec.skipGrid == gridded.skipGrid);
    RBF_CHECK(rec.nodes.size() == gridded.nodes.size() && rec.tails == gridded.tails);
    RBF_CHECK(rec.rgba8 == g.rgba8 && rec.depth == g.depth && rec.depthLimit.empty());
    Frame replay;
    *replay.p = rec.params;
    renderFrame(replay);
    RBF_CHECK(replay.rgba8 == g.rgba8 && replay.depth == g.depth);
    std::printf("blend %d: grid depth %d, %zu cells recorded, replay identical: %s\n", blend,
      rec.params.tree.skipGridDepth, rec.skipGrid.size(),
      replay.rgba8 == g.rgba8 && replay.depth == g.depth ? "yes" : "no");

    // Without a grid: none recorded, none read back.
    const std::string bare = dir + "/bare" + std::to_string(blend) + ".rbfscene";
    RBF_CHECK(rbf::writeSceneRecord(bare, *plain.p, &err));
    rbf::SceneRecord rb;
    RBF_CHECK(rbf::readSceneRecord(bare, rb, &err));
    RBF_CHECK(rb.skipGrid.empty() && rb.params.tree.skipGrid == nullptr &&
      rb.params.tree.skipGridDepth == -1);
    RBF_CHECK(readAll(path).size() == readAll(bare).size() + 2 * gridded.skipGrid.size());

    if (blend != 4)
      continue;
    // Damage: one byte short; the grid depth out of range; a depth that is valid but does
    // not match the cells in the file.
    const std::vector<char> bytes = readAll(path);
    const std::string bad = dir + "/bad.rbfscene";
    writeAll(bad, std::vector<char>(bytes.begin(), bytes.end() - 1));
    RBF_CHECK(refused(bad, "truncated"));
    writeAll(bad, std::vector<char>(bytes.begin(), bytes.begin() + 40));
    RBF_CHECK(refused(bad, "header only"));
    const size_t headerSize = 32; // magic, version, params size, nodes, width, height, flags
    const size_t at = headerSize + offsetof(rbf::RenderParams, tree) +
      offsetof(rbf::OctreeView, skipGridDepth);
    for (int32_t depth : { 0, 11, -1, 1 << 30, gridded.skipGridDepth - 1 })
    {
      std::vector<char> b = bytes;
      std::memcpy(&b[at], &depth, sizeof depth);
      writeAll(bad, b);
      RBF_CHECK(refused(bad, ("grid depth " + std::to_string(depth)).c_str()));
    }
    // Records made before gradient opacity or before the shading normal (RenderParams ends
    // before either): read with what they were rendered with (gradient opacity off, the
    // analytic normal, white light colours), everything else as written; the replay is the
    // frame rendered with those settings.
    Frame ga;
    *ga.p = *g.p;
    ga.p->normal = rbf::NormalMode::Analytic;
    ga.p->lightAmbient = ga.p->lightDiffuse = ga.p->lightSpecular = rbf::make_vec3(1, 1, 1);
    renderFrame(ga);
    for (const size_t end :
      { offsetof(rbf::RenderParams, gradientOpacity), offsetof(rbf::RenderParams, normal) })
    {
      const size_t cut = headerSize + end;
      const uint32_t oldSize = static_cast<uint32_t>(end);
      std::vector<char> b(bytes.begin(), bytes.begin() + cut);
      b.insert(b.end(), bytes.begin() + headerSize + sizeof(rbf::RenderParams), bytes.end());
      std::memcpy(&b[12], &oldSize, sizeof oldSize);
      const std::string old = dir + "/old.rbfscene";
      writeAll(old, b);
      rbf::SceneRecord ro;
      RBF_CHECK(rbf::readSceneRecord(old, ro, &err));
      RBF_CHECK(ro.params.gradientOpacity == 0 && ro.params.blend == g.p->blend &&
        ro.params.normal == rbf::NormalMode::Analytic && ro.params.lightAmbient.x == 1.0f &&
        ro.skipGrid == gridded.skipGrid && ro.rgba8 == g.rgba8);
      Frame ra;
      *ra.p = ro.params;
      renderFrame(ra);
      RBF_CHECK(ra.rgba8 == ga.rgba8 && ra.depth == ga.depth);
      std::printf("a record of %u-byte parameters replays: %s\n", oldSize,
        ra.rgba8 == ga.rgba8 && ra.depth == ga.depth ? "identical" : "DIFFERENT");
      std::remove(old.c_str());
    }
    // A record of a 16-bit-code grid (flag 32, 4 bytes a cell, no window): read as 8-bit codes
    // rounded outward in the window of 257 codes a step. Cells lo * 257 | hi * 257 << 16 come
    // back as those codes; one code off a multiple of 257 widens its bound by one step.
    // Both grid flags at once, or an 8-bit grid with a bad window, are refused.
    {
      uint32_t flags;
      std::memcpy(&flags, &bytes[28], sizeof flags);
      const size_t gridAt = headerSize + sizeof(rbf::RenderParams) +
        sizeof(rbf::PackedNode) * gridded.nodes.size() +
        ((flags & 16) ? 4 * gridded.nodes.size() : 0);
      std::vector<char> b(bytes.begin(), bytes.begin() + static_cast<long>(gridAt));
      std::vector<uint32_t> wide(gridded.skipGrid.size());
      std::vector<uint16_t> expect(wide.size());
      for (size_t i = 0; i < wide.size(); ++i)
      {
        uint32_t lo, hi;
        rbf::skipGridCodes(gridded.skipGridWindow, gridded.skipGrid[i], &lo, &hi);
        wide[i] = lo | (hi << 16);
      }
      wide[0] = (wide[0] & 0xFFFFu) == 0 ? wide[0] : wide[0] - 1; // lo one code lower
      for (size_t i = 0; i < wide.size(); ++i)
        expect[i] =
          static_cast<uint16_t>((wide[i] & 0xFFFFu) / 257 | (((wide[i] >> 16) + 256) / 257) << 8);
      const char* w = reinterpret_cast<const char*>(wide.data());
      b.insert(b.end(), w, w + 4 * wide.size());
      b.insert(b.end(), bytes.begin() + static_cast<long>(gridAt + 2 * wide.size()), bytes.end());
      const uint32_t oldFlags = (flags & ~64u) | 32u;
      std::memcpy(&b[28], &oldFlags, sizeof oldFlags);
      const size_t windowAt =
        headerSize + offsetof(rbf::RenderParams, tree) + offsetof(rbf::OctreeView, skipGridWindow);
      const uint32_t none = 0;
      std::memcpy(&b[windowAt], &none, sizeof none);
      const std::string old = dir + "/old16.rbfscene";
      writeAll(old, b);
      rbf::SceneRecord ro;
      RBF_CHECK((flags & 64u) && rbf::readSceneRecord(old, ro, &err));
      RBF_CHECK(ro.skipGrid == expect && ro.rgba8 == g.rgba8 &&
        ro.params.tree.skipGridWindow == 257u << 16);
      const uint32_t both = flags | 32u;
      std::memcpy(&b[28], &both, sizeof both);
      writeAll(old, b);
      RBF_CHECK(refused(old, "two grid flags"));
      std::vector<char> bw = bytes;
      const uint32_t badWindow = 0xFFFFu | (1u << 16); // base + 255 steps beyond 65535
      std::memcpy(&bw[windowAt], &badWindow, sizeof badWindow);
      writeAll(old, bw);
      RBF_CHECK(refused(old, "bad window"));
      std::remove(old.c_str());
    }
    RBF_CHECK(refused(dir + "/missing.rbfscene", "missing"));
    RBF_CHECK(!rbf::writeSceneRecord(dir + "/no/such/dir.rbfscene", *g.p, &err) && !err.empty());
  }
}

} // namespace

int main()
{
  char tmpl[] = "/tmp/rbfTestSceneRecordXXXXXX";
  const char* dir = mkdtemp(tmpl);
  RBF_CHECK(dir != nullptr);
  if (!dir)
    return 1;
  testRoundTrip(dir);
  // Remove what the test wrote (best effort: the names are the test's own).
  for (const char* n : { "frame1", "frame4", "frame8", "bare1", "bare4", "bare8", "bad" })
    std::remove((std::string(dir) + "/" + n + ".rbfscene").c_str());
  rmdir(dir);
  return RBF_TEST_RESULT();
}
