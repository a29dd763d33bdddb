// SPDX-License-Identifier: BSD-3-Clause
// The value budget of the renderer's fast evaluation (ErrorBudget.h, Docs/Rendering.md
// "Error budget"): along random rays through each test octree, the fast evaluation as the
// CPU ray caster runs it (RayEval with the descent cache and RayCacheFast, value alone and
// value with gradient) and evaluateBlendFast at a point against the float64 reference,
// |f~ - f| <= 1e-4 of the data range and |grad f~ - grad f| <= 1e-4 of the range per finest
// cell, at >= 1e6 samples per octree (blends 1, 4 and 8 in turn by ray). The exact
// evaluator is held to the same reference (a check of the reference itself), and the cached
// and plain fast evaluations must agree bit for bit. Octrees: two hand-built random trees,
// a fit of a synthetic volume, and a fit of Data/headsq.vti (read here: zlib-compressed
// appended raw data).
#include "Check.h"
#include "ErrorBudget.h"
#include "FitTestUtil.h"
#include "HandBuilt.h"

#include "rbf/Bounds.h"
#include "rbf/Evaluate.h"
#include "rbf/Fit.h"
#include "rbf/RayCast.h"

#ifdef RBF_TEST_HAVE_ZLIB
#include <zlib.h>
#endif

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace
{

/// Data/headsq.vti's Int16 samples (VTK XML image, one appended zlib-compressed array with
/// UInt32 headers); false when the file is missing or not in that form.
bool readHeadsq(const std::string& path, std::vector<int16_t>& v, int dims[3], double spacing[3])
{
#ifndef RBF_TEST_HAVE_ZLIB
  (void)path, (void)v, (void)dims, (void)spacing;
  return false;
#else
  std::ifstream f(path, std::ios::binary);
  if (!f)
    return false;
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string s = ss.str();
  int e[6];
  const size_t we = s.find("WholeExtent=\"");
  const size_t sp = s.find("Spacing=\"");
  const size_t app = s.find("<AppendedData encoding=\"raw\">");
  if (we == std::string::npos || sp == std::string::npos || app == std::string::npos ||
    s.find("type=\"Int16\"") == std::string::npos ||
    std::sscanf(s.c_str() + we + 13, "%d %d %d %d %d %d", &e[0], &e[1], &e[2], &e[3], &e[4],
      &e[5]) != 6 ||
    std::sscanf(s.c_str() + sp + 9, "%lf %lf %lf", &spacing[0], &spacing[1], &spacing[2]) != 3)
    return false;
  for (int a = 0; a < 3; ++a)
    dims[a] = e[2 * a + 1] - e[2 * a] + 1;
  const size_t start = s.find('_', app);
  if (start == std::string::npos)
    return false;
  const unsigned char* p = reinterpret_cast<const unsigned char*>(s.data()) + start + 1;
  const size_t avail = s.size() - start - 1;
  auto u32 = [&](size_t i) {
    uint32_t x;
    std::memcpy(&x, p + 4 * i, 4);
    return x;
  };
  if (avail < 12)
    return false;
  const uint32_t blocks = u32(0), block = u32(1), last = u32(2);
  if (avail < 4 * (3 + static_cast<size_t>(blocks)))
    return false;
  const size_t total = static_cast<size_t>(dims[0]) * dims[1] * dims[2];
  std::vector<unsigned char> raw(total * 2);
  size_t in = 4 * (3 + static_cast<size_t>(blocks)), out = 0;
  for (uint32_t b = 0; b < blocks; ++b)
  {
    const uint32_t csize = u32(3 + b);
    uLongf n = (b + 1 == blocks && last) ? last : block;
    if (in + csize > avail || out + n > raw.size() ||
      uncompress(raw.data() + out, &n, p + in, csize) != Z_OK)
      return false;
    in += csize;
    out += n;
  }
  if (out != raw.size())
    return false;
  v.resize(total);
  std::memcpy(v.data(), raw.data(), raw.size());
  return true;
#endif
}

struct Counts
{
  size_t samples = 0;
};

/// Random rays through the cube, sampled on their lattice as the ray caster samples them
/// (u = start + t dir); each sample checked in the four ways the header describes.
template <int Blend>
void checkRay(const rbf::Octree& t, std::mt19937& rng, int samplesPerRay,
  rbfbudget::ValueCheck& fast, rbfbudget::ValueCheck& exact, Counts& c)
{
  const rbf::OctreeView view = t.view();
  std::uniform_real_distribution<float> U(0.0f, 1.0f), D(-1.0f, 1.0f);
  rbf::Vec3 a = rbf::make_vec3(U(rng), U(rng), U(rng));
  rbf::Vec3 dir = rbf::make_vec3(D(rng), D(rng), D(rng));
  const float len = std::sqrt(rbf::dot(dir, dir));
  if (!(len > 1e-3f))
    return;
  dir = dir * (1.0f / len);
  // Steps of a quarter of the finest cell to half of it, as the ray caster's samples.
  const float step = (0.25f + 0.25f * U(rng)) / static_cast<float>(1u << t.info.log2N);
  const rbf::Vec3 start = a - (0.5f * samplesPerRay * step) * dir;
  const int level = view.levels; // all depths
  rbf::detail::RayEval<Blend, rbf::detail::RayCacheTerms | rbf::detail::RayCacheFast> ev, evg;
  rbf::detail::RayEval<Blend, rbf::detail::RayCacheTerms> evx;
  ev.reset();
  evg.reset();
  evx.reset();
  const float h = 1.0f / static_cast<float>(1u << t.info.log2N);
  for (int k = 0; k < samplesPerRay; ++k)
  {
    const rbf::Vec3 u = start + (static_cast<float>(k) * step) * dir;
    const double ud[3] = { u.x, u.y, u.z };
    double rg[3];
    const double ref = rbfbudget::referenceEvaluate(t, ud, level, Blend, rg);
    const float v = ev.value(view, u, level, nullptr);
    rbf::Vec3 g;
    const float vg = evg.value(view, u, level, &g);
    rbf::Vec3 gp;
    const float vp = rbf::evaluateBlendFast<Blend>(view, u, level, &gp);
    RBF_CHECK(v == vp && vg == vp && g.x == gp.x && g.y == gp.y && g.z == gp.z);
    // The six parallel rays of a central-difference normal, through their own caches: the
    // plain evaluations' bits, fast and exact; every tenth sample (a run of them shares cells).
    if (k % 10 == 0)
      for (int i = 0; i < 6; ++i)
      {
        rbf::Vec3 uo = u;
        (i / 2 == 0 ? uo.x : (i / 2 == 1 ? uo.y : uo.z)) += (i & 1) ? -h : h;
        const float of = ev.offsetValue(view, i, uo, level);
        const float ox = evx.offsetValue(view, i, uo, level);
        RBF_CHECK(of == rbf::evaluateBlendFast<Blend>(view, uo, level, nullptr));
        RBF_CHECK(ox == rbf::evaluateBlend<Blend>(view, uo, level, nullptr));
        const double uod[3] = { uo.x, uo.y, uo.z };
        fast.value(of, rbfbudget::referenceEvaluate(t, uod, level, Blend));
      }
    fast.value(v, ref);
    fast.value(vg, ref);
    const float gf[3] = { g.x, g.y, g.z };
    fast.gradient(gf, rg);
    rbf::Vec3 ge;
    const float ve = rbf::evaluateBlend<Blend>(view, u, level, &ge);
    exact.value(ve, ref);
    const float gef[3] = { ge.x, ge.y, ge.z };
    exact.gradient(gef, rg);
    ++c.samples;
  }
}

void checkTree(const char* name, const rbf::Octree& t, unsigned seed, size_t minSamples)
{
  rbfbudget::ValueCheck fast(t), exact(t);
  std::mt19937 rng(seed);
  Counts c;
  for (int r = 0; c.samples < minSamples; ++r)
  {
    switch (r % 3)
    {
      case 0:
        checkRay<1>(t, rng, 200, fast, exact, c);
        break;
      case 1:
        checkRay<4>(t, rng, 200, fast, exact, c);
        break;
      default:
        checkRay<8>(t, rng, 200, fast, exact, c);
    }
  }
  std::printf("%-28s %8zu nodes %8zu samples: fast |df| %.2e |dgrad| %.2e; exact |df| %.2e "
              "|dgrad| %.2e (of range, range per finest cell)\n",
    name, t.nodes.size(), c.samples, fast.maxValue, fast.maxGradient, exact.maxValue,
    exact.maxGradient);
  RBF_CHECK(c.samples >= minSamples);
  RBF_CHECK(fast.ok());
  RBF_CHECK(exact.ok());
}

} // namespace

int main()
{
  const size_t N = 1000000;
  {
    rbf::Octree t = rbftest::randomTree(6, 7, 0.6);
    checkTree("hand-built random, 6 levels", t, 1, N);
  }
  {
    rbf::Octree t = rbftest::randomTree(10, 11, 0.22);
    checkTree("hand-built random, 10 levels", t, 2, N);
  }
  {
    rbf::Octree t;
    std::string err;
    RBF_CHECK(rbftest::fitTwoBlobs(t, &err));
    checkTree("fitted two blobs 32^3", t, 3, N);
  }
  const char* dir = std::getenv("RBF_TEST_DATA_DIR");
  std::vector<int16_t> v;
  rbf::FitInput in;
  if (dir && readHeadsq(std::string(dir) + "/headsq.vti", v, in.dims, in.spacing))
  {
    in.data = v.data();
    in.kind = rbf::ScalarKind::Int16;
    rbf::Octree t;
    std::string err;
    RBF_CHECK(rbf::fitOctree(in, rbf::FitParameters(), t, &err));
    checkTree("fitted Data/headsq.vti", t, 4, N);
  }
  else
  {
#ifdef RBF_TEST_HAVE_ZLIB
    std::printf("Data/headsq.vti not read (RBF_TEST_DATA_DIR unset or file unreadable)\n");
    RBF_CHECK(!"headsq.vti is part of the source tree");
#else
    std::printf("Data/headsq.vti skipped: this build found no zlib to read it\n");
#endif
  }
  return rbftest::failures() ? 1 : 0;
}
