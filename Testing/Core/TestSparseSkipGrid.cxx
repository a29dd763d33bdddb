// SPDX-License-Identifier: BSD-3-Clause
// rbf::sparsifySkipGrid (the skip grid's sparse form, SparseSkipGrid.h):
//  1. conservative against exact evaluation: on random hand-built octrees and a real fit,
//     for budgets from nothing (the index only) to all blocks, every cell of every depth,
//     read as the ray caster reads it (gridCellSkippable), holds F at its 2^3 corners (a hair
//     inside) inside it for 1-, 4- and 8-sample blending truncated at the cell's depth and in full;
//  2. against the dense grid: each cell's sparse bound contains the intersection of the
//     dense bounds of the cell and its ancestors (each of which holds, core.TestSkipGrid),
//     its hi code is that intersection's wherever its block was kept, and with room for
//     every block all finest cells keep it; the bytes stay within the budget;
//  3. the same images: composite (a ramp starting above the background, so that cells are
//     jumped), isosurface and MIP frames of the fit and a random tree are bit for bit those
//     of the dense grid and of no grid;
//  4. bookkeeping: renderMemory counts the sparse bytes, a scene record holds the bounds it
//     gives every cell, plannedRenderMemory predicts them
//     for a tree holding the dense grid, a corrupt index leaves the view without a grid,
//     a truncation drops the sparse grid, a budget above the dense bytes keeps it dense,
//     ensureRenderSkipGrid keeps a sparse grid of the depth asked for.
#include "Check.h"
#include "FitTestUtil.h"
#include "HandBuilt.h"

#include "rbf/Bounds.h"
#include "rbf/Evaluate.h"
#include "rbf/FileFormat.h"
#include "rbf/RayCast.h"
#include "rbf/Render.h"
#include "rbf/RenderMemory.h"
#include "rbf/SceneRecord.h"
#include "rbf/SparseSkipGrid.h"

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

namespace
{

struct Bound
{
  float lo, hi;
};

Bound cellBound(const rbf::OctreeView& v, int d, const int c[3])
{
  Bound b{ 0.0f, 0.0f };
  rbf::detail::gridCellSkippable(v, d, c,
    [&](float lo, float hi)
    {
      b.lo = lo;
      b.hi = hi;
      return false;
    });
  return b;
}

uint16_t denseCode(const rbf::Octree& t, int d, int x, int y, int z)
{
  const size_t r = size_t(1) << d;
  return t.skipGrid[rbf::skipGridOffset(d) + (size_t(z) * r + size_t(y)) * r + size_t(x)];
}

/// 1 and 2 for one sparse grid s of the dense grid t; returns the violations.
long checkSparse(const rbf::Octree& t, const rbf::Octree& s, bool allKept, long* checked)
{
  const rbf::OctreeView v = s.view();
  RBF_CHECK(v.skipGrid != nullptr && v.skipGridSparse == s.skipGridSparse);
  if (!v.skipGrid)
    return 1;
  long bad = 0;
  const int n = 2;
  for (int d = 1; d <= v.skipGridDepth; ++d)
  {
    const int res = 1 << d;
    for (int z = 0; z < res; ++z)
      for (int y = 0; y < res; ++y)
        for (int x = 0; x < res; ++x)
        {
          // The dense cell met with its ancestors: what any kept block holds.
          uint32_t lo = 0, hi = 255;
          for (int a = d; a >= 1; --a)
          {
            const uint16_t q = denseCode(t, a, x >> (d - a), y >> (d - a), z >> (d - a));
            lo = std::max<uint32_t>(lo, q & 0xFFu);
            hi = std::min<uint32_t>(hi, q >> 8);
          }
          const int c[3] = { x, y, z };
          int from = 0;
          const uint32_t q = rbf::skipGridCell(v, d, c, &from);
          const long was = bad;
          bad += (q & 0xFFu) > lo || (q >> 8) < hi || from < 1 || from > d;
          if (from == d && d > v.skipGridDepth - v.skipGridSparse)
            bad += (q >> 8) != hi; // a kept block: the met hi code
          if (allKept && d == v.skipGridDepth && (q >> 8) != hi)
            ++bad;
          if (bad > was && bad < 5)
            std::printf("  depth %d cell (%d %d %d): codes %u..%u from depth %d, met %u..%u%s\n", d,
              x, y, z, q & 0xFFu, q >> 8, from, lo, hi, allKept ? " (all kept)" : "");
          const Bound b = cellBound(v, d, c);
          for (int k = 0; k < n * n * n; ++k)
          {
            const int f[3] = { k % n, (k / n) % n, k / (n * n) };
            float p[3];
            for (int a = 0; a < 3; ++a)
              p[a] = (c[a] + 0.001f + 0.998f * f[a] / (n - 1)) / res;
            const rbf::Vec3 u = rbf::make_vec3(p[0], p[1], p[2]);
            for (int blend : { 1, 4, 8 })
              for (int L : { d, v.levels })
              {
                const float val = rbf::evaluate(v, u, L, blend, nullptr);
                ++*checked;
                if (!(val >= b.lo && val <= b.hi))
                {
                  if (bad < 5)
                    std::printf("  depth %d cell (%d %d %d) blend %d L %d: F %.9g outside "
                                "[%.9g, %.9g]\n",
                      d, x, y, z, blend, L, val, b.lo, b.hi);
                  ++bad;
                }
              }
          }
        }
  }
  return bad;
}

/// Budgets from the index alone to room for every block.
std::vector<size_t> budgets(const rbf::Octree& t)
{
  const size_t dense = 2 * t.skipGrid.size();
  return { 0, dense / 16, dense / 6, dense / 3, dense - 1 };
}

std::vector<uint8_t> renderImage(const rbf::Octree& t, int mode, double rampFrom)
{
  rbf::RenderParams p;
  rbf::setDefaultParams(p);
  rbf::setOctree(p, t);
  const double n = t.cubeSide(), c = (n - 1) * 0.5;
  const double eye[3] = { c + 1.3 * n, c + 0.7 * n, c + 2.1 * n }, focal[3] = { c, c, c },
               up[3] = { 0, 1, 0 };
  RBF_CHECK(rbf::setLookAtCamera(p, t, eye, focal, up, 30, false, 1.0, 1.0, 10 * n, 48, 40));
  const double lo = t.info.valueMin, hi = t.info.valueMax, from = lo + rampFrom * (hi - lo);
  rbf::fillTransferTable(p.tf, lo, hi,
    { { lo, 0, 0, 0 }, { from, 0.2, 0.4, 0.6 }, { hi, 1, 1, 1 } },
    { { lo, 0.0 }, { from, 0.0 }, { hi, 0.5 } });
  p.blendMode = static_cast<rbf::BlendMode>(mode);
  p.blend = 4;
  p.shade = 1;
  p.sampleDistance = 0.3f;
  p.isoCount = 1;
  p.isoValues[0] = static_cast<float>(from);
  std::vector<uint8_t> img(4 * size_t(p.width) * p.height, 7);
  p.rgba8Out = img.data();
  std::string err;
  const bool ok = rbf::render(p, rbf::Backend::CPU, nullptr, &err);
  if (!ok)
    std::printf("render: %s\n", err.c_str());
  RBF_CHECK(ok);
  return img;
}

} // namespace

int main()
{
  long bad = 0, checked = 0, sparseGrids = 0;
  std::vector<rbf::Octree> trees;
  for (unsigned seed = 1; seed <= 2; ++seed)
  {
    rbf::Octree t = rbftest::randomTree(5, seed, seed == 1 ? 0.3 : 0.8);
    rbf::computeConservativeBounds(t);
    trees.push_back(t);
  }
  {
    rbf::Octree fit;
    std::string err;
    RBF_CHECK(rbftest::fitTwoBlobs(fit, &err));
    trees.push_back(fit);
  }
  for (rbf::Octree& t : trees)
    for (int g = 2; g <= static_cast<int>(t.info.log2N) - 1; ++g)
    {
      RBF_CHECK(rbf::computeSkipGrid(t, g) && t.skipGridSparse == 0);
      for (size_t budget : budgets(t))
      {
        rbf::Octree s = t;
        const size_t planned = rbf::sparseSkipGridBytes(s, budget);
        RBF_CHECK(rbf::sparsifySkipGrid(s, budget));
        RBF_CHECK(s.skipGridSparse >= 1 && s.skipGridSparse <= rbf::MaxSparseGridDepths);
        RBF_CHECK(rbf::sparseSkipGridValid(s.skipGrid, g, s.skipGridSparse));
        RBF_CHECK(2 * s.skipGrid.size() == planned);
        RBF_CHECK(rbf::renderMemory(s).skipGrid == planned);
        // Within the budget, unless even the index does not fit (then the index alone).
        RBF_CHECK(planned <= budget || budget < planned / 2 + 64 || budget == 0);
        bad += checkSparse(t, s, budget == budgets(t).back() && planned + 16 <= budget, &checked);
        ++sparseGrids;
      }
      rbf::Octree d = t;
      RBF_CHECK(!rbf::sparsifySkipGrid(d, 2 * t.skipGrid.size()) && d.skipGrid == t.skipGrid);
    }
  std::printf("%ld sparse grids: %ld of %ld values outside their cell's bound or wrong codes\n",
    sparseGrids, bad, checked);
  RBF_CHECK(bad == 0 && checked > 100000 && sparseGrids >= 15);

  // 3. Images: the fit and the denser random tree, every mode the grid serves.
  {
    long frames = 0, differ = 0;
    for (size_t i : { size_t(1), size_t(2) })
    {
      rbf::Octree dense = trees[i], none = trees[i];
      RBF_CHECK(rbf::ensureSkipGrid(dense));
      none.skipGrid.clear();
      none.skipGridDepth = -1;
      for (int mode : { 0, 1, 3 })
      {
        const std::vector<uint8_t> ref = renderImage(dense, mode, 0.15);
        differ += renderImage(none, mode, 0.15) != ref;
        for (size_t budget : budgets(dense))
        {
          rbf::Octree s = dense;
          rbf::sparsifySkipGrid(s, budget);
          RBF_CHECK(s.skipGridSparse > 0);
          differ += renderImage(s, mode, 0.15) != ref;
          ++frames;
        }
      }
    }
    std::printf(
      "images: %ld of %ld sparse-grid frames differ from the dense grid's\n", differ, frames);
    RBF_CHECK(differ == 0 && frames >= 30);
  }

  // 4. Bookkeeping.
  {
    rbf::Octree t = trees[2];
    std::string err;
    RBF_CHECK(rbf::ensureSkipGrid(t));
    const size_t budget = rbf::skipGridBudgetBytes(t, 0.02);
    RBF_CHECK(budget > 0 && budget < 2 * t.skipGrid.size());
    const rbf::RenderMemory planned = rbf::plannedRenderMemory(t, t.skipGridDepth, false, 0.02);
    rbf::Octree s = t;
    RBF_CHECK(rbf::ensureRenderSkipGrid(s, t.skipGridDepth, 0.02) && s.skipGridSparse > 0);
    RBF_CHECK(planned.skipGrid == rbf::renderMemory(s).skipGrid);
    const std::vector<uint16_t> kept = s.skipGrid;
    RBF_CHECK(rbf::ensureRenderSkipGrid(s, t.skipGridDepth, 0.5) && s.skipGrid == kept);
    RBF_CHECK(!rbf::hasSkipGrid(s)); // the file's section takes the dense grid only
    // A corrupt index: no grid in the view (skipping by node bounds), never a bad read.
    rbf::Octree c = s;
    c.skipGrid[rbf::skipGridOffset(c.skipGridDepth - c.skipGridSparse + 1) + 2 * c.skipGridSparse +
      2] ^= 1;
    RBF_CHECK(c.view().skipGrid == nullptr && c.view().skipGridSparse == 0);
    c = s;
    c.skipGrid.pop_back();
    RBF_CHECK(c.view().skipGrid == nullptr);
    // A scene record holds the sparse grid as the dense pyramid of the bounds it gives.
    {
      rbf::RenderParams p;
      rbf::setDefaultParams(p);
      rbf::setOctree(p, s);
      p.width = 8;
      p.height = 8;
      const std::string path = "TestSparseSkipGrid.rbfscene";
      rbf::SceneRecord rec;
      RBF_CHECK(rbf::writeSceneRecord(path, p, &err) && rbf::readSceneRecord(path, rec, &err));
      std::remove(path.c_str());
      const rbf::OctreeView v = s.view();
      RBF_CHECK(rec.params.tree.skipGridSparse == 0 &&
        rec.params.tree.skipGridDepth == v.skipGridDepth &&
        rec.skipGrid.size() == rbf::skipGridOffset(v.skipGridDepth + 1));
      long same = 0, cells = 0;
      for (int d = 1; d <= v.skipGridDepth && !rec.skipGrid.empty(); ++d)
      {
        const int res = 1 << d;
        for (int i = 0; i < res * res * res; ++i, ++cells)
        {
          const int c[3] = { i % res, (i / res) % res, i / (res * res) };
          int from;
          same += rec.skipGrid[rbf::skipGridOffset(d) + i] == rbf::skipGridCell(v, d, c, &from);
        }
      }
      RBF_CHECK(cells > 0 && same == cells);
    }
    // Truncated to fewer levels than the grid's depth: dropped, to be made again.
    c = s;
    c.truncateLevels(2);
    RBF_CHECK(c.skipGrid.empty() && c.skipGridSparse == 0 && c.view().skipGrid == nullptr);
  }
  if (rbftest::failures())
  {
    std::printf("%d check(s) failed\n", rbftest::failures());
    return 1;
  }
  std::printf("all sparse skip grid checks passed\n");
  return 0;
}
