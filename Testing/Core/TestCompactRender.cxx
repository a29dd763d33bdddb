// SPDX-License-Identifier: BSD-3-Clause
// Rendering from compact nodes (OctreeView::compact, rbf::compactOctreeNodes) against the
// 32-byte nodes of the same octree, which the file reader decodes from the same bytes:
//  1. every node's firstChild, bounds, term (computeNodeTerms) and the PackedNode decoded
//     back (expandCompactNodes) equal the 32-byte ones bit for bit;
//  2. evaluate() with gradient, 1-/4-/8-sample blending, full and truncated, and the tail
//     bounds' early out (one bound per subdivided node) against the 32-byte evaluation;
//  3. full ray-cast frames (composite, MIP, isosurface, gradient opacity; blends 1/4/8; LOD
//     on/off; skipping off, by node bounds and with the skip grid; tail bounds), by the
//     library's CPU backend and by this test's copy of the plain-descent kernel (the one
//     that reads the tail bounds), equal the 32-byte frames bit for bit;
//  4. octrees off the lattice, empty or not breadth-first are refused with a message;
//  5. rbf::renderMemory counts the compact bytes.
// Hand-built octrees put on the lattice by rbf::quantizeOctree, and a small real fit.
#include "Check.h"
#include "FitTestUtil.h"
#include "HandBuilt.h"

#include "rbf/Bounds.h"
#include "rbf/CompactNode.h"
#include "rbf/RayCast.h"
#include "rbf/Render.h"
#include "rbf/RenderMemory.h"

#include <cstdio>
#include <cstring>
#include <memory>
#include <random>
#include <string>
#include <vector>

namespace
{

bool sameBits(float a, float b)
{
  return std::memcmp(&a, &b, sizeof a) == 0;
}

/// tree (on the lattice, with tail bounds) as compact-only: nodes dropped.
rbf::Octree compactCopy(const rbf::Octree& tree)
{
  rbf::Octree c = tree;
  std::string err;
  const bool ok = rbf::compactOctreeNodes(c, true, &err);
  if (!ok)
    std::printf("  compactOctreeNodes: %s\n", err.c_str());
  RBF_CHECK(ok);
  RBF_CHECK(c.nodes.empty() && c.tails.empty());
  const rbf::OctreeView v = c.view();
  RBF_CHECK(v.compact != nullptr && v.nodes == nullptr);
  RBF_CHECK(v.nodeCount == tree.nodes.size() && v.levels == tree.levels());
  return c;
}

void checkNodes(const rbf::Octree& t, const rbf::Octree& c)
{
  const rbf::OctreeView a = t.view(), b = c.view();
  RBF_CHECK(a.compact == nullptr);
  long bad = 0;
  for (uint32_t i = 0; i < a.nodeCount; ++i)
  {
    float lo0, hi0, lo1, hi1;
    rbf::nodeBounds(a, i, &lo0, &hi0);
    rbf::nodeBounds(b, i, &lo1, &hi1);
    if (rbf::nodeFirstChild(a, i) != rbf::nodeFirstChild(b, i) || !sameBits(lo0, lo1) ||
      !sameBits(hi0, hi1))
      ++bad;
  }
  std::vector<rbf::NodeTerm> ta(a.nodeCount), tb(a.nodeCount);
  std::memset(ta.data(), 0x55, ta.size() * sizeof(rbf::NodeTerm));
  std::memset(tb.data(), 0x33, tb.size() * sizeof(rbf::NodeTerm));
  rbf::computeNodeTerms(a, ta.data());
  rbf::computeNodeTerms(b, tb.data());
  RBF_CHECK(std::memcmp(ta.data(), tb.data(), ta.size() * sizeof(rbf::NodeTerm)) == 0);
  rbf::Octree back = c;
  rbf::expandCompactNodes(back);
  RBF_CHECK(rbftest::sameNodes(back, t));
  RBF_CHECK(bad == 0);
}

long evaluationMismatches(const rbf::Octree& t, const rbf::Octree& c, unsigned seed)
{
  const rbf::OctreeView a = t.view(), b = c.view();
  RBF_CHECK(a.tails != nullptr && b.tails != nullptr);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> U(-0.05f, 1.05f);
  const float lo0 = static_cast<float>(t.info.valueMin), hi0 = static_cast<float>(t.info.valueMax);
  std::uniform_real_distribution<float> W(lo0 - 0.2f * (hi0 - lo0), hi0 + 0.2f * (hi0 - lo0));
  long bad = 0, culls = 0;
  for (int k = 0; k < 1000; ++k)
  {
    const rbf::Vec3 u = rbf::make_vec3(U(rng), U(rng), U(rng));
    for (int blend : { 1, 4, 8 })
      for (int L : { 1, 99 })
      {
        rbf::Vec3 ga, gb;
        const float va = rbf::evaluate(a, u, L, blend, &ga);
        const float vb = rbf::evaluate(b, u, L, blend, &gb);
        if (!sameBits(va, vb) || !sameBits(ga.x, gb.x) || !sameBits(ga.y, gb.y) ||
          !sameBits(ga.z, gb.z))
          ++bad;
      }
    // The early out: culled only where the value is invisible, else the same bits.
    const float x = W(rng), y = W(rng);
    rbf::TailCull w{ std::min(x, y), std::max(x, y), false };
    rbf::TailCull cb = w;
    const float full = rbf::evaluateBlend<8>(a, u, 99, nullptr);
    const float vb = rbf::evaluateBlend<8>(b, u, 99, nullptr, &cb);
    culls += cb.culled;
    if (cb.culled ? (full >= w.lo && full <= w.hi) : !sameBits(vb, full))
      ++bad;
  }
  std::printf("  evaluations: %ld mismatches, %ld of 1000 culled\n", bad, culls);
  return bad;
}

struct Frame
{
  std::unique_ptr<rbf::RenderParams> p{ new rbf::RenderParams };
  std::vector<float> rgba, depth;
};

void setup(Frame& f, const rbf::Octree& t, int blend, int lod, int mode, int skip)
{
  const int bm = mode == 4 ? 0 : mode;
  rbf::setDefaultParams(*f.p);
  rbf::setOctree(*f.p, t);
  f.p->blend = blend;
  f.p->blendMode = static_cast<rbf::BlendMode>(bm);
  f.p->shade = 1;
  f.p->sampleDistance = 0.25f;
  f.p->lod = lod;
  f.p->lodDistance = 6.0f;
  f.p->skipEmpty = skip;
  f.p->isoCount = 1;
  const double lo = t.info.valueMin, hi = t.info.valueMax, r = hi - lo;
  f.p->isoValues[0] = static_cast<float>(lo + 0.3 * r);
  if (bm == 0)
    rbf::fillTransferTable(f.p->tf, lo, hi, { { lo, 0, 0, 1 }, { hi, 1, 0, 0 } },
      { { lo, 0 }, { lo + 0.1 * r, 0 }, { lo + 0.4 * r, 0.9 }, { hi, 0.2 } });
  else
    rbf::fillTransferTable(f.p->tf, lo, hi, { { lo, 1, 1, 1 } }, { { lo, 0.6 } });
  if (mode == 4)
  {
    f.p->gradientOpacity = 1;
    f.p->gradientScale = static_cast<float>((rbf::GradientTableSize - 1) / (0.3 * r));
    for (int i = 0; i < rbf::GradientTableSize; ++i)
      f.p->gradientOpacityTable[i] = static_cast<float>(i) / (rbf::GradientTableSize - 1);
  }
  rbf::correctOpacity(f.p->tf, 0.25, 1.0);
  rbf::updateVisibleInterval(*f.p);
  const double n = t.cubeSide();
  double eye[3] = { 2.4 * n, 1.4 * n, 3.0 * n }, focal[3] = { 0.5 * n, 0.45 * n, 0.42 * n },
         up[3] = { 0, 1, 0 };
  RBF_CHECK(rbf::setLookAtCamera(*f.p, t, eye, focal, up, 35, false, 1, 1, 200 * n, 24, 20));
  f.rgba.assign(4 * size_t(f.p->width) * f.p->height, -7.0f);
  f.depth.assign(size_t(f.p->width) * f.p->height, -7.0f);
  f.p->rgbaOut = f.rgba.data();
  f.p->depthOut = f.depth.data();
}

void renderLibrary(Frame& f)
{
  std::string err;
  const bool ok = rbf::render(*f.p, rbf::Backend::CPU, nullptr, &err);
  if (!ok)
    std::printf("  render: %s\n", err.c_str());
  RBF_CHECK(ok);
}

// The plain descent at every sample (what the CUDA kernel runs), which reads the tails.
void renderPlain(Frame& f)
{
  for (int y = 0; y < f.p->height; ++y)
    for (int x = 0; x < f.p->width; ++x)
      rbf::castRay<rbf::detail::RayCacheNone | rbf::detail::RayCacheFast>(*f.p, x, y);
}

/// all: every combination; else skipping on, the library's backend only.
long frameMismatches(const rbf::Octree& t, const rbf::Octree& c, bool all)
{
  long bad = 0, frames = 0;
  for (int blend : { 1, 4, 8 })
    for (int lod = 0; lod < 2; ++lod)
      for (int mode = 0; mode < 5; ++mode)
        for (int skip = all ? 0 : 1; skip < 2; ++skip)
          for (int plain = 0; plain < (all ? 2 : 1); ++plain)
          {
            Frame a, b;
            setup(a, t, blend, lod, mode, skip);
            setup(b, c, blend, lod, mode, skip);
            RBF_CHECK(b.p->tree.compact != nullptr && a.p->tree.compact == nullptr);
            if (plain)
            {
              renderPlain(a);
              renderPlain(b);
            }
            else
            {
              renderLibrary(a);
              renderLibrary(b);
            }
            ++frames;
            if (a.rgba != b.rgba || a.depth != b.depth)
            {
              if (bad < 5)
                std::printf("  frame differs: blend %d lod %d mode %d skip %d plain %d\n", blend,
                  lod, mode, skip, plain);
              ++bad;
            }
          }
  std::printf("  frames: %ld of %ld differ\n", bad, frames);
  return bad;
}

/// Frames of the compact and 32-byte forms with the skip grid on and off, tails as given.
void checkTree(rbf::Octree t, const char* name, unsigned seed)
{
  std::printf("%s: %zu nodes, %d levels\n", name, t.nodes.size(), t.levels());
  RBF_CHECK(rbf::compact::latticeProblem(t).empty());
  rbf::computeTailBounds(t);
  RBF_CHECK(rbf::ensureSkipGrid(t) && t.view().skipGrid != nullptr);
  const rbf::Octree c = compactCopy(t);
  RBF_CHECK(c.view().skipGrid != nullptr && c.view().tails != nullptr);
  RBF_CHECK(c.compact.tails.size() == (t.nodes.size() - 1) / 8);
  checkNodes(t, c);
  RBF_CHECK(evaluationMismatches(t, c, seed) == 0);
  RBF_CHECK(frameMismatches(t, c, true) == 0);
  // Without the skip grid (node bounds only).
  rbf::Octree t2 = t, c2 = c;
  t2.skipGrid.clear();
  c2.skipGrid.clear();
  RBF_CHECK(c2.view().skipGrid == nullptr && c2.view().compact != nullptr);
  RBF_CHECK(frameMismatches(t2, c2, false) == 0);
  // Memory: 12 bytes a node, 16 per 64 nodes, the table and one tail per subdivided node.
  const rbf::RenderMemory m = rbf::renderMemory(c);
  const size_t n = t.nodes.size();
  RBF_CHECK(m.nodes ==
    12 * n + 16 * ((n + 63) / 64) +
      sizeof(float) * static_cast<size_t>(rbf::compactTableSize(t.levels())));
  RBF_CHECK(m.tails == 4 * ((n - 1) / 8));
  RBF_CHECK(m.skipGrid == rbf::renderMemory(t).skipGrid);
}

void testRefused()
{
  std::string err;
  rbf::Octree off = rbftest::randomTree(4, 5, 0.6);
  rbf::computeConservativeBounds(off);
  RBF_CHECK(!rbf::compactOctreeNodes(off, true, &err));
  std::printf("off the lattice: %s\n", err.c_str());
  RBF_CHECK(err.find("not on the compact lattice") != std::string::npos);
  RBF_CHECK(!off.nodes.empty() && off.compact.nodes.empty() && off.view().compact == nullptr);
  rbf::Octree empty;
  err.clear();
  RBF_CHECK(!rbf::compactOctreeNodes(empty, true, &err) && !err.empty());
  // On the lattice but not breadth-first: two subdivided nodes' children swapped.
  rbf::Octree t = rbftest::randomTree(4, 6, 1.0);
  RBF_CHECK(rbf::quantizeOctree(t, &err));
  RBF_CHECK(t.nodes[1].firstChild != 0 && t.nodes[2].firstChild != 0);
  std::swap(t.nodes[1].firstChild, t.nodes[2].firstChild);
  err.clear();
  RBF_CHECK(!rbf::compactOctreeNodes(t, true, &err));
  std::printf("not breadth-first: %s\n", err.c_str());
  RBF_CHECK(err.find("breadth-first") != std::string::npos && t.compact.nodes.empty());
}

} // namespace

int main()
{
  for (unsigned seed : { 12u })
  {
    rbf::Octree t = rbftest::randomTree(5, seed, 0.6);
    std::string err;
    RBF_CHECK(rbf::quantizeOctree(t, &err));
    checkTree(t, "hand-built, quantised", seed);
  }
  rbf::Octree fit;
  std::string err;
  RBF_CHECK(rbftest::fitTwoBlobs(fit, &err));
  RBF_CHECK(fit.info.encoding == rbf::NodeEncoding::Compact);
  checkTree(fit, "two-blob fit", 7);
  testRefused();
  return RBF_TEST_RESULT();
}
