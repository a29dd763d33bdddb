// SPDX-License-Identifier: BSD-3-Clause
// rbf::computeSkipGrid (OctreeView::skipGrid, the ray casters' fine empty-space bounds):
//  1. conservative: at random points (a third on cell faces), for every grid depth d of the
//     pyramid, 1-, 4- and 8-sample blending and every truncation at d or deeper, F evaluated
//     by the shared evaluator lies in the bound of the point's cell of grid d, dequantised
//     as the ray caster does (random hand-built octrees, sparse and dense, every finest
//     depth, and a real fit);
//  2. finer than the node bounds: on the fit, cells inside shallow leaves get bounds
//     strictly inside their leaf's, and more cells miss a visible range than leaves do;
//  3. bookkeeping: new node bounds drop the grids, a truncation the finer ones, bad
//     depths give none, ensureSkipGrid is idempotent, a stopped pass leaves no grid;
//  4. composed bottom-up: on the fit, a cell of a coarser grid inside a shallower leaf lies
//     within the hull of its eight halves (the finest boxes are what is bounded);
//  5. rbf::renderMemory / plannedRenderMemory count the bytes the vectors hold;
//  6. the 8-bit codes, densely: on the fit, every cell of every grid depth holds F at a
//     4^3 lattice inside it (faces included) for 1-, 4- and 8-sample blending truncated at
//     the cell's depth and in full, exact evaluator; each cell's codes are ordered and decode
//     as the node codes code * 257 do.
#include "Check.h"
#include "FitTestUtil.h"
#include "HandBuilt.h"

#include "rbf/Bounds.h"
#include "rbf/CompactNode.h"
#include "rbf/Evaluate.h"
#include "rbf/RayCast.h"
#include "rbf/RenderMemory.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

namespace
{

/// The cell bound the ray caster reads at u: what gridSkippable hands its predicate.
void gridBound(const rbf::OctreeView& v, int d, rbf::Vec3 u, float* lo, float* hi, int cell[3])
{
  RBF_CHECK(rbf::detail::gridSkippable(v, d, u, cell, [&](float a, float b) {
    *lo = a;
    *hi = b;
    return true;
  }));
}

long violations(const rbf::Octree& t, const std::vector<rbf::Vec3>& pts, long* checked)
{
  const rbf::OctreeView v = t.view();
  RBF_CHECK(v.skipGrid != nullptr);
  if (!v.skipGrid)
    return 1;
  long bad = 0;
  for (const rbf::Vec3& u : pts)
    for (int d = 1; d <= v.skipGridDepth; ++d)
    {
    float lo, hi;
    int cell[3];
    gridBound(v, d, u, &lo, &hi, cell);
    for (int b : { 1, 4, 8 })
      for (int L = d; L <= v.levels; ++L)
      {
        const float f = rbf::evaluate(v, u, L, b, nullptr);
        ++*checked;
        if (!(f >= lo && f <= hi))
        {
          if (bad < 5)
            std::printf("  u (%.6f %.6f %.6f) grid %d cell (%d %d %d) blend %d L %d: F %.9g "
                        "outside [%.9g, %.9g]\n",
              u.x, u.y, u.z, d, cell[0], cell[1], cell[2], b, L, f, lo, hi);
          ++bad;
        }
      }
    }
  return bad;
}

/// Every cell of every depth of t's grid against F at n^3 points inside it (the lattice's
/// outer points a hair inside the faces), blend 1/4/8, truncated at d and in full; also
/// that each cell's 8-bit codes are ordered and decode to the node codes times 257.
long denseViolations(const rbf::Octree& t, int n, long* checked)
{
  const rbf::OctreeView v = t.view();
  long bad = 0;
  for (int d = 1; d <= v.skipGridDepth; ++d)
  {
    const int res = 1 << d;
    for (int z = 0; z < res; ++z)
      for (int y = 0; y < res; ++y)
        for (int x = 0; x < res; ++x)
        {
          const uint16_t q = v.skipGrid[rbf::skipGridOffset(d) + (size_t(z) * res + y) * res + x];
          // The window's decoding, written out: lo 0 and hi 255 are the code range's ends.
          const uint32_t base = v.skipGridWindow & 0xFFFF, step = v.skipGridWindow >> 16;
          const uint32_t cl = (q & 0xFF) == 0 ? 0 : base + (q & 0xFF) * step;
          const uint32_t ch = (q >> 8) == 255 ? 65535 : base + (q >> 8) * step;
          const float qlo = v.boundLo + static_cast<float>(cl) * v.boundScale;
          const float qhi = v.boundLo + static_cast<float>(ch) * v.boundScale;
          bad += (q & 0xFF) > (q >> 8) || ch > 65535;
          for (int k = 0; k < n * n * n; ++k)
          {
            const int f[3] = { k % n, (k / n) % n, k / (n * n) };
            float p[3];
            const int c[3] = { x, y, z };
            for (int a = 0; a < 3; ++a)
              p[a] = (c[a] + 0.001f + 0.998f * f[a] / (n - 1)) / res;
            const rbf::Vec3 u = rbf::make_vec3(p[0], p[1], p[2]);
            float lo, hi;
            int cell[3];
            gridBound(v, d, u, &lo, &hi, cell);
            if (cell[0] != x || cell[1] != y || cell[2] != z || lo != qlo || hi != qhi)
            {
              ++bad; // the caster must read this cell, decoded as a node's codes
              continue;
            }
            for (int b : { 1, 4, 8 })
              for (int L : { d, v.levels })
              {
                const float val = rbf::evaluate(v, u, L, b, nullptr);
                ++*checked;
                if (!(val >= lo && val <= hi))
                {
                  if (bad < 5)
                    std::printf("  dense: grid %d cell (%d %d %d) u (%.6f %.6f %.6f) blend %d L "
                                "%d: F %.9g outside [%.9g, %.9g]\n",
                      d, x, y, z, u.x, u.y, u.z, b, L, val, lo, hi);
                  ++bad;
                }
              }
          }
        }
  }
  return bad;
}

} // namespace

int main()
{
  // 1 on random octrees, every grid depth the cube allows.
  {
    long bad = 0, checked = 0;
    for (unsigned seed = 1; seed <= 3; ++seed)
      for (double p : { 0.3, 0.8 })
      {
        rbf::Octree t = rbftest::randomTree(5, seed, p);
        rbf::computeConservativeBounds(t);
        RBF_CHECK(t.skipGrid.empty()); // a renderer's structure: not made with the node bounds
        for (int g = 1; g <= static_cast<int>(t.info.log2N) - 1; ++g)
        {
          RBF_CHECK(rbf::computeSkipGrid(t, g));
          RBF_CHECK(t.skipGridDepth == g && t.skipGrid.size() == rbf::skipGridOffset(g + 1));
          bad += violations(t, rbftest::samplePoints(t, seed * 7 + g, 300, 1), &checked);
        }
      }
    std::printf("random trees: %ld of %ld values outside their grid cell's bound\n", bad, checked);
    RBF_CHECK(bad == 0);
    RBF_CHECK(checked > 10000);
  }

  // 1 + 2 on a real fit: two Gaussian blobs on an empty 32^3 background.
  rbf::Octree t;
  std::string err;
  RBF_CHECK(rbftest::fitTwoBlobs(t, &err));
  RBF_CHECK(rbf::ensureSkipGrid(t));
  const int g = t.skipGridDepth;
  RBF_CHECK(g == rbf::defaultSkipGridDepth(t) && g >= 2);
  {
    long checked = 0;
    const long bad = violations(t, rbftest::samplePoints(t, 5, 4000, 1), &checked);
    std::printf("fit (%zu nodes, %d levels, grid depth %d): %ld of %ld values outside their "
                "grid cell's bound\n",
      t.nodes.size(), t.view().levels, g, bad, checked);
    RBF_CHECK(bad == 0);
  }
  {
    long checked = 0;
    const long bad = denseViolations(t, 4, &checked);
    std::printf("fit, dense: %ld of %ld values (4^3 a cell, every depth 1..%d) outside their "
                "cell's bound or badly coded\n",
      bad, checked, g);
    RBF_CHECK(bad == 0 && checked > 100000);
  }
  {
    // Per grid cell: its bound against the bound of the node holding it (the deepest node on
    // the cell centre's path down to the grid's depth), and who misses a visible range
    // starting at 5 % of the data range.
    const rbf::OctreeView v = t.view();
    const float visLo =
      static_cast<float>(t.info.valueMin + 0.05 * (t.info.valueMax - t.info.valueMin));
    const int res = 1 << g;
    long inLeaves = 0, tighter = 0, gridMisses = 0, nodeMisses = 0, wider = 0;
    for (int z = 0; z < res; ++z)
      for (int y = 0; y < res; ++y)
        for (int x = 0; x < res; ++x)
        {
          const rbf::Vec3 c = rbf::make_vec3((x + 0.5f) / res, (y + 0.5f) / res, (z + 0.5f) / res);
          float lo, hi, nlo, nhi;
          int cell[3];
          gridBound(v, g, c, &lo, &hi, cell);
          RBF_CHECK(cell[0] == x && cell[1] == y && cell[2] == z);
          const rbf::CellHit h = rbf::locate(v, c, g);
          rbf::nodeBounds(v, h.node, &nlo, &nhi);
          // The node's codes rounded outward to the grid's 8-bit ones: the widest it may be.
          const rbf::PackedNode& n = t.nodes[h.node];
          uint32_t wl, wh;
          rbf::skipGridCodes(
            v.skipGridWindow, rbf::encodeSkipGridCell(v.skipGridWindow, n.vmin, n.vmax), &wl, &wh);
          RBF_CHECK(wl <= n.vmin && wh >= n.vmax);
          const float wlo = v.boundLo + static_cast<float>(wl) * v.boundScale;
          const float whi = v.boundLo + static_cast<float>(wh) * v.boundScale;
          wider += lo < wlo || hi > whi;
          gridMisses += hi < visLo;
          nodeMisses += nhi < visLo;
          if (h.depth < g)
          {
            ++inLeaves;
            tighter += lo > nlo || hi < nhi;
          }
        }
    std::printf("fit grid: %ld cells inside shallower leaves, %ld of them tighter than the leaf; "
                "invisible below 5 %%: %ld cells by the grid, %ld by node bounds; %ld wider\n",
      inLeaves, tighter, gridMisses, nodeMisses, wider);
    RBF_CHECK(wider == 0); // intersected with the node's bound, then rounded outward
    RBF_CHECK(inLeaves > 0 && tighter > 0);
    RBF_CHECK(gridMisses > nodeMisses);
  }

  // 4. Coarser cells inside shallower leaves: within the hull of their halves.
  {
    const rbf::OctreeView v = t.view();
    long composed = 0, outside = 0;
    for (int d = 1; d < g; ++d)
    {
      const int res = 1 << d;
      auto code = [&](int depth, int x, int y, int z) {
        const size_t r = size_t(1) << depth;
        return v.skipGrid[rbf::skipGridOffset(depth) + (size_t(z) * r + size_t(y)) * r +
          size_t(x)];
      };
      for (int z = 0; z < res; ++z)
        for (int y = 0; y < res; ++y)
          for (int x = 0; x < res; ++x)
          {
            const rbf::Vec3 c =
              rbf::make_vec3((x + 0.5f) / res, (y + 0.5f) / res, (z + 0.5f) / res);
            if (rbf::locate(v, c, d).depth >= d)
              continue; // under a node of this depth: the node's codes
            int lo = 255, hi = 0;
            for (int k = 0; k < 8; ++k)
            {
              const uint16_t q =
                code(d + 1, 2 * x + (k & 1), 2 * y + ((k >> 1) & 1), 2 * z + (k >> 2));
              lo = std::min(lo, q & 0xFF);
              hi = std::max(hi, q >> 8);
            }
            const uint16_t q = code(d, x, y, z);
            ++composed;
            outside += (q & 0xFF) < lo || (q >> 8) > hi;
          }
    }
    std::printf("fit grid: %ld coarser cells inside shallower leaves, %ld outside their halves' "
                "hull\n",
      composed, outside);
    RBF_CHECK(composed > 0 && outside == 0);
  }

  // 3. Bookkeeping.
  {
    rbf::Octree a = t;
    const std::vector<uint16_t> grid = a.skipGrid;
    RBF_CHECK(rbf::ensureSkipGrid(a) && a.skipGrid == grid); // already there: kept
    RBF_CHECK(a.view().skipGrid == a.skipGrid.data() && a.view().skipGridDepth == g);
    a.truncateLevels(g + 1); // keeps depth g: the grids bound that truncation too
    RBF_CHECK(a.skipGridDepth == g && a.view().skipGrid != nullptr);
    a.truncateLevels(g); // depth g gone: the grids of depths < g stay
    RBF_CHECK(a.skipGridDepth == g - 1 && a.skipGrid.size() == rbf::skipGridOffset(g));
    RBF_CHECK(std::equal(a.skipGrid.begin(), a.skipGrid.end(), grid.begin()));
    a.truncateLevels(1); // root only: no grid
    RBF_CHECK(a.skipGrid.empty() && a.view().skipGrid == nullptr && a.view().skipGridDepth == -1);

    rbf::Octree b = t;
    rbf::computeConservativeBounds(b); // new quantisation: the grid is stale
    RBF_CHECK(b.skipGrid.empty() && b.view().skipGrid == nullptr);
    RBF_CHECK(rbf::computeSkipGrid(b, 0) && b.skipGrid.empty());
    RBF_CHECK(rbf::computeSkipGrid(b, static_cast<int>(b.info.log2N)) && b.skipGrid.empty());
    RBF_CHECK(rbf::computeSkipGrid(b, -3) && b.skipGrid.empty());
    // The window spans the value range in 254 steps (finer than 257 codes a step wherever
    // the bound range is wider than the values); an invalid one makes no grid.
    {
      const uint32_t w = rbf::skipGridWindowFor(t);
      const uint32_t base = w & 0xFFFF, step = w >> 16;
      RBF_CHECK(rbf::skipGridWindowValid(w) && step >= 1 && step <= 257 &&
        base <= rbf::quantizeLower(t.info.valueMin, t.info.boundLo, t.info.boundHi) &&
        base + 254 * step >= rbf::quantizeUpper(t.info.valueMax, t.info.boundLo, t.info.boundHi));
      RBF_CHECK(t.skipGridWindow == w);
      // Every pair of node codes comes back no narrower; inside the window at most one step
      // wider a side (outside it, at the sentinels or the window's ends).
      long loose = 0;
      for (uint32_t lo = 0; lo < 65536; lo += 97)
        for (uint32_t hi = lo; hi < 65536; hi += 1013)
        {
          uint32_t a, b;
          rbf::skipGridCodes(w, rbf::encodeSkipGridCell(w, lo, hi), &a, &b);
          const bool loIn = lo >= base + step && lo < base + 255 * step;
          const bool hiIn = hi > base && hi <= base + 254 * step;
          loose += a > lo || b < hi || (loIn && lo - a >= step) || (hiIn && b - hi >= step);
        }
      RBF_CHECK(loose == 0);
      rbf::Octree bad = t;
      bad.skipGridWindow = 0;
      RBF_CHECK(bad.view().skipGrid == nullptr);
      bad.skipGridWindow = 0xFFFFu | (1u << 16);
      RBF_CHECK(bad.view().skipGrid == nullptr);
    }
    // A wrongly sized grid is not used.
    b.skipGrid.assign(7, 0u);
    b.skipGridDepth = 2;
    RBF_CHECK(b.view().skipGrid == nullptr);

    rbf::Octree c = t;
    c.skipGrid.clear();
    c.skipGridDepth = -1;
    rbf::BoundsControl stop;
    int calls = 0;
    double last = -1;
    bool monotone = true;
    stop.progress = [&](double f) {
      monotone = monotone && f >= last;
      last = f;
      ++calls;
      return true;
    };
    RBF_CHECK(!rbf::computeSkipGrid(c, g, stop));
    RBF_CHECK(calls == 1 && c.skipGrid.empty() && c.skipGridDepth == -1);
    calls = 0;
    last = -1;
    stop.progress = [&](double f) {
      monotone = monotone && f >= last;
      last = f;
      ++calls;
      return false;
    };
    RBF_CHECK(rbf::computeSkipGrid(c, g, stop) && c.skipGrid == t.skipGrid);
    RBF_CHECK(monotone && calls >= 2 && last == 1.0);
  }

  // 5. Render memory: what the tree holds, and what a renderer will hold before the
  // structures are made, against byte counts of the vectors and the pyramid's cell count.
  {
    rbf::Octree m = t;
    m.skipGrid.clear();
    m.skipGridDepth = -1;
    const rbf::RenderMemory bare = rbf::renderMemory(m);
    RBF_CHECK(bare.nodes == 32 * m.nodes.size() && bare.tails == 0 && bare.skipGrid == 0 &&
      bare.frame == 0 && bare.total() == bare.nodes);
    // The fit lies on the compact lattice: renderers hold its compact nodes (12 bytes a
    // node, 16 per 64 of child ranks, the decode table) and a tail per subdivided node.
    const size_t n = m.nodes.size();
    RBF_CHECK(rbf::renderNodesCompact(m));
    const size_t compactBytes =
      12 * n + 16 * ((n + 63) / 64) + sizeof(float) * (64 + 2 * size_t(m.levels()));
    const rbf::RenderMemory planned = rbf::plannedRenderMemory(m, g, true, 0.0); // dense
    size_t cells = 0;
    for (int d = 1; d <= g; ++d)
      cells += size_t(1) << (3 * d);
    RBF_CHECK(planned.skipGrid == 2 * cells && planned.tails == 4 * ((n - 1) / 8));
    RBF_CHECK(planned.nodes == compactBytes);
    RBF_CHECK(rbf::ensureSkipGrid(m, g) && rbf::ensureTailBounds(m));
    RBF_CHECK(rbf::compactOctreeNodes(m, true));
    const rbf::RenderMemory made = rbf::renderMemory(m);
    std::printf("render memory: %zu bytes planned, %zu held (nodes %zu, tails %zu, grid %zu)\n",
      planned.octree(), made.octree(), made.nodes, made.tails, made.skipGrid);
    RBF_CHECK(made.octree() == planned.octree() && made.skipGrid == 2 * m.skipGrid.size());
    RBF_CHECK(rbf::plannedRenderMemory(m, 0, false).octree() == compactBytes);
    // Off the lattice (a weight moved off it): the 32-byte nodes.
    rbf::Octree off = t;
    off.nodes[0].w0 = std::nextafter(off.nodes[0].w0, 1e30f);
    RBF_CHECK(!rbf::renderNodesCompact(off));
    RBF_CHECK(rbf::plannedRenderMemory(off, 0, false).octree() == bare.nodes);
    RBF_CHECK(!rbf::tailBoundsWanted(false, 12) && rbf::tailBoundsWanted(false, 13) &&
      rbf::tailBoundsWanted(true, 1));
  }

  if (rbftest::failures())
  {
    std::fprintf(stderr, "%d check(s) failed\n", rbftest::failures());
    return 1;
  }
  std::printf("all skip grid checks passed\n");
  return 0;
}
