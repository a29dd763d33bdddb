// SPDX-License-Identifier: BSD-3-Clause
// The ray casters' per-ray descent cache (rbf::SlotCache, evaluateBlendCached, the cached
// skip-test descent) against the plain evaluator: value and gradient must be the same bits
// at every sample of random rays (steps far below a cell, jumps, changing maximum depth as
// with LOD, points outside the unit cube, on cell faces, NaN), and the cached skip test must
// find the same cell as skippableCell. The plain evaluator itself is checked against the
// float64 reference in TestEvaluate. Also the evaluator reading precomputed NodeTerms
// (computeNodeTerms, the CUDA backend's OctreeView::terms): the same bits again.
#include "Check.h"
#include "HandBuilt.h"

#include "rbf/Bounds.h"
#include "rbf/RayCast.h"

#include <cstring>
#include <limits>
#include <random>
#include <vector>

namespace
{

bool sameBits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

struct Counts
{
  long samples = 0, mismatches = 0, skipMismatches = 0;
};

/// Is the cell at depth d above this value threshold? (an arbitrary bounds predicate)
struct Above
{
  float level;
  bool operator()(float lo, float) const { return lo > level; }
};

/// terms (optional): precomputed NodeTerms (computeNodeTerms), given to the cached evaluator
/// and to a second plain evaluation; the reference is always the plain one without them.
template <int Blend, int Mode>
void checkRays(const rbf::Octree& t, unsigned seed, int rays, Counts& c,
  const rbf::NodeTerm* terms = nullptr)
{
  const rbf::OctreeView v = t.view();
  rbf::OctreeView vt = v;
  vt.terms = terms;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> U(-0.1f, 1.1f), step(1e-5f, 0.02f);
  const int levels = v.levels;
  for (int r = 0; r < rays; ++r)
  {
    rbf::detail::RayEval<Blend, Mode> ev;
    ev.reset();
    rbf::Vec3 o = rbf::make_vec3(U(rng), U(rng), U(rng));
    rbf::Vec3 dir = rbf::make_vec3(U(rng) - 0.5f, U(rng) - 0.5f, U(rng) - 0.5f);
    // Some rays run along a face plane (one coordinate exactly on a cell boundary).
    if (r % 7 == 0)
      o.y = static_cast<float>(rng() % 17) / 16.0f, dir.y = 0.0f;
    float t0 = 0.0f;
    for (int k = 0; k < 200; ++k)
    {
      t0 += (k % 50 == 49) ? 0.3f : step(rng); // mostly small steps, sometimes a jump
      rbf::Vec3 u = o + t0 * dir;
      if (k == 100)
        u.x = std::numeric_limits<float>::quiet_NaN();
      const int level = (k / 20) % 3 == 0 ? 99 : levels - 1 - (k / 20) % levels;
      // As in the ray caster: the skip test first (its descent fills the cache), then value,
      // then value with gradient at the same point.
      if (k % 3 == 0)
      {
        int cell0[3] = { -1, -1, -1 }, cell1[3] = { -1, -1, -1 }, deep0 = -7, deep1 = -7;
        Above pred{ static_cast<float>(k % 5) * 0.4f - 1.0f };
        int d0 = rbf::detail::skippableCell(v, u, cell0, pred, level, &deep0);
        int d1 = ev.skippable(vt, u, cell1, pred, level, &deep1);
        if (d0 != d1 || deep0 != deep1 || cell0[0] != cell1[0] || cell0[1] != cell1[1] ||
          cell0[2] != cell1[2])
          ++c.skipMismatches;
      }
      float f0 = rbf::evaluateBlend<Blend>(v, u, level, nullptr);
      float f1 = ev.value(vt, u, level, nullptr);
      rbf::Vec3 g0, g1, g2;
      float h0 = rbf::evaluateBlend<Blend>(v, u, level, &g0);
      float h1 = ev.value(vt, u, level, &g1);
      float h2 = rbf::evaluateBlend<Blend>(vt, u, level, &g2);
      ++c.samples;
      if (!sameBits(f0, f1) || !sameBits(h0, h1) || !sameBits(g0.x, g1.x) ||
        !sameBits(g0.y, g1.y) || !sameBits(g0.z, g1.z) || !sameBits(h0, h2) ||
        !sameBits(g0.x, g2.x) || !sameBits(g0.y, g2.y) || !sameBits(g0.z, g2.z))
      {
        if (c.mismatches < 5)
          std::fprintf(stderr, "blend %d mode %d ray %d sample %d: %.9g vs %.9g\n", Blend, Mode,
            r, k, f0, f1);
        ++c.mismatches;
      }
    }
  }
}

template <int Mode>
void checkAllBlends(const rbf::Octree& t, unsigned seed, int rays, Counts& c)
{
  checkRays<1, Mode>(t, seed, rays, c);
  checkRays<4, Mode>(t, seed + 1, rays, c);
  checkRays<8, Mode>(t, seed + 2, rays, c);
  // The same through precomputed terms (what the CUDA backend evaluates with).
  std::vector<rbf::NodeTerm> terms(t.nodes.size());
  rbf::computeNodeTerms(t.view(), terms.data());
  checkRays<1, Mode>(t, seed + 3, rays, c, terms.data());
  checkRays<4, Mode>(t, seed + 4, rays, c, terms.data());
  checkRays<8, Mode>(t, seed + 5, rays, c, terms.data());
  checkRays<4, rbf::detail::RayCacheNone>(t, seed + 6, rays, c, terms.data());
}

/// A tree of `levels` depths that refines one cell per depth (deeper than the cache holds
/// when levels > SlotCache::MaxDepth).
rbf::Octree pathTree(int levels)
{
  rbf::Octree t;
  rbftest::setCube(t, levels);
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> W(-1.0f, 1.0f), F(0.0f, 0.999f), S(0.3f, 1.0f);
  t.nodes.push_back(rbftest::makeNode(0.1f, W(rng), F(rng), F(rng), F(rng), 0.5f, 0.5f, 0.5f));
  uint32_t parent = 0;
  for (int d = 1; d < levels; ++d)
  {
    t.nodes[parent].firstChild = static_cast<uint32_t>(t.nodes.size());
    float cell = 1.0f / float(1 << d);
    for (int c = 0; c < 8; ++c)
      t.nodes.push_back(rbftest::makeNode(W(rng) * 0.1f, W(rng), F(rng), F(rng), F(rng),
        S(rng) * cell, S(rng) * cell, S(rng) * cell));
    parent = t.nodes[parent].firstChild + 7; // the (1,1,1) octant: towards the far corner
  }
  t.info.valueMin = -2;
  t.info.valueMax = 2;
  t.info.boundLo = -4;
  t.info.boundHi = 4;
  return t;
}

} // namespace

int main()
{
  Counts c;
  for (unsigned seed : { 7u, 8u })
  {
    // Dense and sparse random trees (leaves at several depths, missing neighbours).
    rbf::Octree t = rbftest::randomTree(seed == 7 ? 5 : 7, seed, seed == 7 ? 0.6 : 0.25);
    rbf::computeConservativeBounds(t);
    checkAllBlends<rbf::detail::RayCacheTerms>(t, seed * 10 + 5, 300, c);
  }
  {
    rbf::Octree t = rbftest::singleRoot(0.25f, 2.0f, 0.5f, 0.5f, 0.5f, 0.2f, 0.3f, 0.4f, 3);
    rbf::computeConservativeBounds(t);
    checkAllBlends<rbf::detail::RayCacheTerms>(t, 3, 50, c);
  }
  for (int levels : { 12, 14 }) // the deepest the cache holds, and one that falls back
  {
    rbf::Octree t = pathTree(levels);
    RBF_CHECK(t.validate().empty());
    rbf::computeConservativeBounds(t);
    checkAllBlends<rbf::detail::RayCacheTerms>(t, 200 + levels, 100, c);
  }
  std::printf("%ld samples: %ld differ from the plain evaluator, %ld skip-test mismatches\n",
    c.samples, c.mismatches, c.skipMismatches);
  RBF_CHECK(c.samples > 10000);
  RBF_CHECK(c.mismatches == 0);
  RBF_CHECK(c.skipMismatches == 0);
  return RBF_TEST_RESULT();
}
