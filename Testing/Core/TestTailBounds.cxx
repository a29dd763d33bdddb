// SPDX-License-Identifier: BSD-3-Clause
// rbf::computeTailBounds and the evaluator's early out (rbf::TailCull):
//  1. conservative: at random points, for 1-, 4- and 8-sample blending, every truncation L
//     and every depth k <= L on the point's path, the float sum of depths k..L that the
//     evaluator adds onto the sum of depths < k lies in the depth-k node's bound (random
//     hand-built octrees, sparse and dense, and a real fit);
//  2. the early out never changes a returned value: against random visible windows, a
//     culled evaluation's full value is outside the window, an unculled one is the plain
//     evaluator's bit for bit, by the plain descent and through both ray caches;
//  3. it pays: on the fit, most points whose value is invisible are decided before the
//     last depth.
#include "Check.h"
#include "FitTestUtil.h"
#include "HandBuilt.h"

#include "rbf/Bounds.h"
#include "rbf/Evaluate.h"
#include "rbf/Fit.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <vector>

namespace
{

void decodeTail(const rbf::OctreeView& v, uint32_t node, float* lo, float* hi)
{
  const uint32_t q = v.tails[node];
  *lo = static_cast<float>(static_cast<int>(q & 0xFFFFu) - 32768) * v.tailScale;
  *hi = static_cast<float>(static_cast<int>(q >> 16) - 32768) * v.tailScale;
}

/// Part 1: violations of the tails at the points.
long tailViolations(const rbf::Octree& t, const std::vector<rbf::Vec3>& pts, long* checked)
{
  const rbf::OctreeView v = t.view();
  RBF_CHECK(v.tails != nullptr);
  long bad = 0, n = 0;
  for (const rbf::Vec3& u : pts)
    for (int b : { 1, 4, 8 })
      for (int L = 0; L <= v.levels; ++L)
      {
        const float full = rbf::evaluate(v, u, L, b, nullptr);
        for (int k = 0; k <= L && k < v.levels; ++k)
        {
          const rbf::CellHit h = rbf::locate(v, u, k);
          if (h.depth != k)
            break; // below a leaf: the leaf's tail already covered these depths
          const float partial = k == 0 ? 0.0f : rbf::evaluateRange(v, u, 0, k - 1, b, nullptr);
          float lo, hi;
          decodeTail(v, h.node, &lo, &hi);
          ++n;
          if (!(partial + lo <= full && partial + hi >= full))
          {
            if (bad < 5)
              std::printf("  node %u depth %d blend %d L %d: F %.9g - partial %.9g = %.3g outside "
                          "tail [%.3g, %.3g]\n",
                h.node, k, b, L, full, partial, full - partial, lo, hi);
            ++bad;
          }
        }
      }
  *checked += n;
  return bad;
}

bool sameBits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

/// Part 2: the early out against random windows, all three evaluation paths.
template <int Blend>
long cullMismatches(const rbf::Octree& t, const std::vector<rbf::Vec3>& pts, unsigned seed,
  long* culls, long* checked)
{
  const rbf::OctreeView v = t.view();
  std::mt19937 rng(seed);
  const float lo0 = static_cast<float>(t.info.valueMin), hi0 = static_cast<float>(t.info.valueMax);
  std::uniform_real_distribution<float> W(lo0 - 0.2f * (hi0 - lo0), hi0 + 0.2f * (hi0 - lo0));
  long bad = 0;
  rbf::SlotCache<Blend, false> nodesCache;
  rbf::SlotCache<Blend, true> termsCache;
  nodesCache.reset();
  termsCache.reset();
  for (const rbf::Vec3& u : pts)
    for (int L : { 2, 99 })
    {
      float a = W(rng), b = W(rng);
      rbf::TailCull window{ std::min(a, b), std::max(a, b), false };
      if (rng() % 4 == 0)
        window.lo = -3.0e38f; // a transfer function visible from the lowest value
      const float full = rbf::evaluateBlend<Blend>(v, u, L, nullptr);
      const bool visible = full >= window.lo && full <= window.hi;
      rbf::TailCull c0 = window, c1 = window, c2 = window;
      const float v0 = rbf::evaluateBlend<Blend>(v, u, L, nullptr, &c0);
      const float v1 = rbf::evaluateBlendCached<Blend>(v, u, L, nullptr, nodesCache, &c1);
      const float v2 = rbf::evaluateBlendCached<Blend>(v, u, L, nullptr, termsCache, &c2);
      const rbf::TailCull* cs[3] = { &c0, &c1, &c2 };
      const float vs[3] = { v0, v1, v2 };
      for (int i = 0; i < 3; ++i)
      {
        ++*checked;
        if (cs[i]->culled)
          ++*culls;
        const bool ok = cs[i]->culled ? !visible : sameBits(vs[i], full);
        if (!ok)
        {
          if (bad < 5)
            std::printf("  blend %d path %d L %d: F %.9g window [%.9g, %.9g] culled %d value %.9g\n",
              Blend, i, L, full, window.lo, window.hi, int(cs[i]->culled), vs[i]);
          ++bad;
        }
      }
      // Blend 1's cached pass evaluates the depths side by side: it never culls.
      if (Blend != 1 && c1.culled != c0.culled)
        ++bad;
    }
  return bad;
}

long allCullMismatches(const rbf::Octree& t, const std::vector<rbf::Vec3>& pts, long* culls,
  long* checked)
{
  return cullMismatches<1>(t, pts, 1, culls, checked) + cullMismatches<4>(t, pts, 2, culls, checked) +
    cullMismatches<8>(t, pts, 3, culls, checked);
}

} // namespace

int main()
{
  // 1 + 2 on random octrees: sparse subdivision leaks deeper nodes into leaves.
  {
    long bad = 0, checked = 0, mism = 0, culls = 0, tried = 0;
    for (unsigned seed = 1; seed <= 3; ++seed)
      for (double p : { 0.3, 0.8 })
      {
        rbf::Octree t = rbftest::randomTree(5, seed, p);
        rbf::computeConservativeBounds(t);
        RBF_CHECK(t.tails.empty()); // a renderer's structure: not made with the node bounds
        rbf::ensureTailBounds(t);
        RBF_CHECK(t.tails.size() == t.nodes.size());
        const std::vector<rbf::Vec3> pts = rbftest::samplePoints(t, seed, 400, 0);
        bad += tailViolations(t, pts, &checked);
        mism += allCullMismatches(t, pts, &culls, &tried);
      }
    std::printf("random trees: %ld of %ld partial sums outside their tails; early out: %ld culls "
                "of %ld evaluations, %ld wrong\n",
      bad, checked, culls, tried, mism);
    RBF_CHECK(bad == 0);
    RBF_CHECK(mism == 0);
    RBF_CHECK(culls > 0);
  }

  // A real fit: two Gaussian blobs on an empty 32^3 background.
  rbf::Octree t;
  std::string err;
  RBF_CHECK(rbftest::fitTwoBlobs(t, &err));
  rbf::ensureTailBounds(t);
  RBF_CHECK(t.tails.size() == t.nodes.size());
  const std::vector<rbf::Vec3> pts = rbftest::samplePoints(t, 11, 3000, 0);
  {
    long checked = 0, culls = 0, tried = 0;
    const long bad = tailViolations(t, pts, &checked);
    const long mism = allCullMismatches(t, pts, &culls, &tried);
    std::printf("fit (%zu nodes, %d levels): %ld of %ld partial sums outside their tails; early "
                "out: %ld culls of %ld evaluations, %ld wrong\n",
      t.nodes.size(), t.view().levels, bad, checked, culls, tried, mism);
    RBF_CHECK(bad == 0);
    RBF_CHECK(mism == 0);
  }

  // 3. Visible from 5 % of the range: of the points below that whose leaf is at depth 2 or
  //    deeper, how many does the early out decide before spending their leaf's depth?
  {
    const rbf::OctreeView v = t.view();
    const float visLo = static_cast<float>(t.info.valueMin + 0.05 * (t.info.valueMax - t.info.valueMin));
    long invisible = 0, early = 0;
    for (const rbf::Vec3& u : pts)
    {
      const rbf::CellHit h = rbf::locate(v, u, 99);
      if (h.depth < 2 || rbf::evaluate(v, u, 99, 4, nullptr) >= visLo)
        continue;
      ++invisible;
      for (int k = 1; k <= h.depth; ++k)
      {
        const rbf::CellHit at = rbf::locate(v, u, k);
        float lo, hi;
        decodeTail(v, at.node, &lo, &hi);
        if (rbf::evaluateRange(v, u, 0, k - 1, 4, nullptr) + hi < visLo)
        {
          ++early;
          break;
        }
      }
    }
    std::printf("fit: %ld of %ld invisible points (leaf depth >= 2) decided before their leaf's depth\n",
      early, invisible);
    RBF_CHECK(invisible > 100);
    RBF_CHECK(early > invisible / 2);
  }

  // 4. Progress and abort of both bounds passes: fractions rise from 0 to 1 on the calling
  //    thread; a pass told to stop returns false and leaves the octree as it was.
  {
    // The fit widened its bounds to the compact encoding's 8-bit codes; the passes below
    // compute the full 16-bit ones, so compare with those.
    RBF_CHECK(rbf::computeConservativeBounds(t) && rbf::computeTailBounds(t));
    const std::vector<uint32_t> tails = t.tails;
    const std::vector<rbf::PackedNode> nodes = t.nodes;
    for (int pass = 0; pass < 2; ++pass)
    {
      std::vector<double> seen;
      rbf::BoundsControl c;
      c.progress = [&](double f) {
        seen.push_back(f);
        return false;
      };
      const bool ok = pass == 0 ? rbf::computeConservativeBounds(t, c) : rbf::computeTailBounds(t, c);
      RBF_CHECK(ok);
      RBF_CHECK(seen.size() >= 3 && seen.front() == 0.0 && seen.back() == 1.0);
      RBF_CHECK(std::is_sorted(seen.begin(), seen.end()));
      std::printf("pass %d: %zu progress calls\n", pass, seen.size());
    }
    // The same bounds as without a control (one computation, any thread count).
    RBF_CHECK(t.tails == tails);
    RBF_CHECK(std::memcmp(t.nodes.data(), nodes.data(), nodes.size() * sizeof(rbf::PackedNode)) == 0);

    // Stop at the first call (before any work) and at the first one after some work (how
    // many calls the subtrees make depends on the schedule; one always follows them).
    for (int when = 0; when < 2; ++when)
    {
      rbf::Octree a = t;
      for (rbf::PackedNode& n : a.nodes)
        n.vmin = n.vmax = 7; // marks: an aborted pass writes none of them
      rbf::BoundsControl c;
      c.progress = [when](double f) { return when == 0 ? true : f > 0.0; };
      RBF_CHECK(!rbf::computeConservativeBounds(a, c));
      bool untouched = true;
      for (const rbf::PackedNode& n : a.nodes)
        untouched = untouched && n.vmin == 7 && n.vmax == 7;
      RBF_CHECK(untouched);
      RBF_CHECK(a.tails == t.tails);
      RBF_CHECK(!rbf::computeTailBounds(a, c));
      RBF_CHECK(a.tails.empty() && a.tailScale == 0.0f);
      RBF_CHECK(!rbf::ensureTailBounds(a, c));
      rbf::BoundsControl none;
      RBF_CHECK(rbf::ensureTailBounds(a, none) && a.tails.size() == a.nodes.size());
    }
  }
  return RBF_TEST_RESULT();
}
