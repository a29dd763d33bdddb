// SPDX-License-Identifier: BSD-3-Clause
// The ray-cast kernel against analytic truths: MIP of one Gaussian (closed-form maximum along
// each ray), composite of a constant field (Beer-Lambert opacity of the chord length),
// isosurface depth of a Gaussian ball (closed-form radius), gradient opacity of a Gaussian
// (float64 compositing of its analytic gradient), clipping/cropping geometry, and
// the promises that empty-space skipping and early termination never change the image
// (random octrees with conservative bounds, with and without LOD).
#include "Check.h"
#include "HandBuilt.h"

#include "rbf/Bounds.h"
#include "rbf/RayCast.h"
#include "rbf/Render.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

namespace
{

struct Frame
{
  std::unique_ptr<rbf::RenderParams> p{ new rbf::RenderParams };
  std::vector<float> rgba, depth;
};

// Greyscale identity ramp over [lo, hi] with constant opacity a (opacity per unit world distance).
void grayRamp(rbf::RenderParams& p, double lo, double hi, double a)
{
  rbf::fillTransferTable(p.tf, lo, hi, { { lo, 0, 0, 0 }, { hi, 1, 1, 1 } }, { { lo, a }, { hi, a } });
}

// Camera looking down -z (from +z) at the cube centre, parallel, covering [0, N]^2 exactly.
void topParallel(rbf::RenderParams& p, const rbf::Octree& t, int w, int h)
{
  double n = t.cubeSide(), c = (n - 1) * 0.5;
  double eye[3] = { c, c, c + 4 * n }, focal[3] = { c, c, c }, up[3] = { 0, 1, 0 };
  RBF_CHECK(rbf::setLookAtCamera(p, t, eye, focal, up, 30, true, (n - 1) * 0.5, 1.0, 10 * n, w, h));
}

void renderFrame(Frame& f, rbf::Backend b = rbf::Backend::CPU)
{
  f.rgba.assign(4 * size_t(f.p->width) * f.p->height, -7.0f);
  f.depth.assign(size_t(f.p->width) * f.p->height, -7.0f);
  f.p->rgbaOut = f.rgba.data();
  f.p->depthOut = f.depth.data();
  std::string err;
  bool ok = rbf::render(*f.p, b, nullptr, &err);
  if (!ok)
    std::fprintf(stderr, "render: %s\n", err.c_str());
  RBF_CHECK(ok);
}

// The frame traced here, by this test's own copy of the kernel (compiled for the baseline
// x86-64, with the per-ray evaluator Mode, fast or exact as the frame's exactEvaluation
// says), not by the library's render(): what the library's AVX2 copy of the ray caster must
// reproduce bit for bit.
template <int Mode>
void traceHere(Frame& f)
{
  f.rgba.assign(4 * size_t(f.p->width) * f.p->height, -7.0f);
  f.depth.assign(size_t(f.p->width) * f.p->height, -7.0f);
  f.p->rgbaOut = f.rgba.data();
  f.p->depthOut = f.depth.data();
  for (int y = 0; y < f.p->height; ++y)
    for (int x = 0; x < f.p->width; ++x)
      if (f.p->exactEvaluation)
        rbf::castRay<Mode>(*f.p, x, y);
      else
        rbf::castRay<Mode | rbf::detail::RayCacheFast>(*f.p, x, y);
}

// A composite frame as the CUDA wavefront renders it (Core/cuda/CudaWavefront.cu), here on
// one thread: every ray's march stops after n visited samples and resumes in the next round,
// the samples are shaded on their own (value first, gradient where visible: no hint from the
// previous sample) and composited afterwards in order. Must be castRay's frame bit for bit.
template <int Blend, int Mode>
void traceInRoundsMode(Frame& f, int n)
{
  const rbf::RenderParams& p = *f.p;
  f.rgba.assign(4 * size_t(p.width) * p.height, -7.0f);
  f.depth.assign(size_t(p.width) * p.height, -7.0f);
  f.p->rgbaOut = f.rgba.data();
  f.p->depthOut = f.depth.data();
  struct Sample
  {
    rbf::Vec3 u;
    int level, k, next;
    float r, g, b, a;
  };
  std::vector<Sample> batch;
  for (int y = 0; y < p.height; ++y)
    for (int x = 0; x < p.width; ++x)
    {
      const int idx = y * p.width + x;
      rbf::detail::RaySetup s;
      if (p.tree.nodeCount == 0 || !rbf::detail::setupRay(p, x, y, &s))
      {
        rbf::detail::writePixel(p, idx, 0, 0, 0, 0, -1.0f);
        continue;
      }
      rbf::detail::CompositeMarch m = rbf::detail::compositeMarchStart(p, s);
      rbf::detail::CompositeAccum c{ 0, 0, 0, 0, -1 };
      bool done = false;
      while (!done)
      {
        batch.clear();
        rbf::detail::RayEval<Blend, Mode> ev;
        const bool ended = rbf::detail::marchComposite(
          p, s, ev, m, [&](rbf::Vec3 u, float, int k, int next, int level, bool) {
            batch.push_back(Sample{ u, level, k, next, 0, 0, 0, 0 });
            return static_cast<int>(batch.size()) < n;
          });
        for (Sample& q : batch)
          q.a = rbf::detail::shadeCompositeSample(p, ev, q.u, q.level, s.viewWorld, false, &q.r,
            &q.g, &q.b);
        for (const Sample& q : batch)
          if (q.a > 0.0f &&
            rbf::detail::compositeSample(p, c, q.r, q.g, q.b, q.a, q.k, q.next,
              (static_cast<float>(q.k) + s.jit) * p.sampleDistance))
          {
            done = true;
            break;
          }
        done = done || ended;
      }
      rbf::detail::writePixel(p, idx, c.r, c.g, c.b, c.a, c.depth);
    }
}

/// traceInRoundsMode with the plain descent, fast or exact as the frame says.
template <int Blend>
void traceInRounds(Frame& f, int n)
{
  if (f.p->exactEvaluation)
    traceInRoundsMode<Blend, rbf::detail::RayCacheNone>(f, n);
  else
    traceInRoundsMode<Blend, rbf::detail::RayCacheNone | rbf::detail::RayCacheFast>(f, n);
}

double maxDiff(const std::vector<float>& a, const std::vector<float>& b)
{
  double m = 0;
  for (size_t i = 0; i < a.size(); ++i)
    m = std::max(m, double(std::fabs(a[i] - b[i])));
  return m;
}

void testMIPGaussian()
{
  // Root-only tree: F = w0 + w1 exp(-r^2/2) (blending does not change a single root).
  const float w0 = 0.1f, w1 = 0.8f, sx = 0.15f, sy = 0.2f, sz = 0.1f;
  rbf::Octree t = rbftest::singleRoot(w0, w1, 0.5f, 0.5f, 0.5f, sx, sy, sz, 5);
  rbf::computeConservativeBounds(t);
  for (int skip = 0; skip < 2; ++skip)
  {
    Frame f;
    rbf::setDefaultParams(*f.p);
    rbf::setOctree(*f.p, t);
    f.p->blendMode = rbf::BlendMode::MaximumIntensity;
    f.p->sampleDistance = 0.05f;
    f.p->skipEmpty = skip;
    grayRamp(*f.p, 0.0, 1.0, 1.0);
    topParallel(*f.p, t, 31, 31);
    renderFrame(f);
    double worst = 0;
    const double n = t.cubeSide();
    for (int y = 0; y < 31; ++y)
      for (int x = 0; x < 31; ++x)
      {
        // Pixel centre in world: the view spans [0, n-1] over 31 pixels.
        double wx = (x + 0.5) / 31.0 * (n - 1), wy = (y + 0.5) / 31.0 * (n - 1);
        double ux = (wx + 0.5) / n - 0.5, uy = (wy + 0.5) / n - 0.5;
        double truth = w0 + w1 * std::exp(-0.5 * (ux * ux / (sx * sx) + uy * uy / (sy * sy)));
        const float* px = &f.rgba[4 * (y * 31 + x)];
        // Colour = value (identity ramp) times opacity 1.
        worst = std::max(worst, std::fabs(px[0] - truth));
        RBF_CHECK_NEAR(px[3], 1.0, 1e-6);
      }
    std::printf("MIP of a Gaussian (skip %d): max |value - analytic| = %.2e\n", skip, worst);
    // Samples every 0.05 world units: the maximum is missed by at most w1 * (0.025/(n sz))^2/2.
    RBF_CHECK(worst < 2e-3);
  }
}

void testCompositeConstant()
{
  // Constant field F = 0.5: opacity a per unit distance over a chord of length L gives
  // 1 - (1 - a)^(L) up to one step. Perspective camera so chords vary per pixel.
  rbf::Octree t = rbftest::singleRoot(0.5f, 0.0f, 0.5f, 0.5f, 0.5f, 1, 1, 1, 4);
  rbf::computeConservativeBounds(t);
  Frame f;
  rbf::setDefaultParams(*f.p);
  rbf::setOctree(*f.p, t);
  const double a = 0.05, step = 0.01;
  f.p->sampleDistance = float(step);
  f.p->earlyTermination = 2.0f;
  grayRamp(*f.p, 0.0, 1.0, a);
  rbf::correctOpacity(f.p->tf, step, 1.0);
  rbf::updateVisibleInterval(*f.p);
  double eye[3] = { 7.5, 7.5, 40 }, focal[3] = { 7.5, 7.5, 7.5 }, up[3] = { 0, 1, 0 };
  const int W = 41;
  RBF_CHECK(rbf::setLookAtCamera(*f.p, t, eye, focal, up, 40, false, 1, 0.5, 100, W, W));
  renderFrame(f);
  // Reference chord length through the data box [0, 15]^3 (sample centres) in float64.
  double worst = 0;
  int hit = 0;
  const double th = std::tan(20.0 * M_PI / 180.0);
  for (int y = 0; y < W; ++y)
    for (int x = 0; x < W; ++x)
    {
      double nx = 2 * (x + 0.5) / W - 1, ny = 2 * (y + 0.5) / W - 1;
      double d[3] = { nx * th, ny * th, -1 };
      double dl = std::sqrt(d[0] * d[0] + d[1] * d[1] + 1);
      double t0 = 0, t1 = 1e30;
      for (int ax = 0; ax < 3; ++ax)
      {
        double dd = d[ax] / dl, o = eye[ax];
        if (std::fabs(dd) < 1e-15)
        {
          if (o < 0 || o > 15)
            t1 = -1;
          continue;
        }
        double ta = (0 - o) / dd, tb = (15 - o) / dd;
        t0 = std::max(t0, std::min(ta, tb));
        t1 = std::min(t1, std::max(ta, tb));
      }
      double L = std::max(0.0, t1 - t0);
      double truth = 1 - std::pow(1 - a, L);
      double got = f.rgba[4 * (y * W + x) + 3];
      // One step of slack at each end of the chord.
      double slack = (1 - std::pow(1 - a, L + 2 * step)) - (1 - std::pow(1 - a, std::max(0.0, L - 2 * step)));
      if (std::fabs(got - truth) > slack + 1e-4)
      {
        if (worst == 0)
          std::fprintf(stderr, "pixel %d,%d: alpha %.5f vs %.5f (L %.3f)\n", x, y, got, truth, L);
        worst = std::max(worst, std::fabs(got - truth));
      }
      // Colour is premultiplied: 0.5 * alpha.
      RBF_CHECK_NEAR(f.rgba[4 * (y * W + x)], 0.5 * got, 1e-4);
      if (L > 0)
        ++hit;
    }
  std::printf("composite of a constant field: %d rays hit, worst excess error %.2e\n", hit, worst);
  RBF_CHECK(worst == 0);
  RBF_CHECK(hit > 100);
}

void setGradientRamp(rbf::RenderParams& p, double gmax)
{
  // Opacity factor min(1, |grad| / gmax) (|grad| in data units: spacing 1 here).
  p.gradientOpacity = 1;
  p.gradientScale = static_cast<float>((rbf::GradientTableSize - 1) / gmax);
  for (int i = 0; i < rbf::GradientTableSize; ++i)
    p.gradientOpacityTable[i] = static_cast<float>(i) / (rbf::GradientTableSize - 1);
}

void testGradientOpacity()
{
  // F = w1 exp(-rho^2 / (2 s^2)) (octree units, centred), |grad F| = F rho / s^2 / n per data
  // unit; opacity a per unit of every value times min(1, |grad F| / gmax): each pixel's
  // alpha and (grey identity ramp) premultiplied colour composited in float64 along the ray.
  const float w1 = 1.0f, s = 0.12f;
  const double a = 0.08, step = 0.05, gmax = 0.1;
  rbf::Octree t = rbftest::singleRoot(0.0f, w1, 0.5f, 0.5f, 0.5f, s, s, s, 5);
  rbf::computeConservativeBounds(t);
  const double n = t.cubeSide();
  const int W = 31;
  Frame f, plain, one, zero;
  for (Frame* g : { &f, &plain, &one, &zero })
  {
    rbf::setDefaultParams(*g->p);
    rbf::setOctree(*g->p, t);
    g->p->sampleDistance = float(step);
    g->p->earlyTermination = 2.0f;
    grayRamp(*g->p, 0.0, 1.0, a);
    rbf::correctOpacity(g->p->tf, step, 1.0);
    rbf::updateVisibleInterval(*g->p);
    topParallel(*g->p, t, W, W);
  }
  // The truth below is the analytic gradient's.
  for (Frame* g : { &f, &plain, &one, &zero })
    g->p->normal = rbf::NormalMode::Analytic;
  setGradientRamp(*f.p, gmax);
  // A table of ones is the image without gradient opacity; a table of zeros is empty.
  setGradientRamp(*one.p, gmax);
  setGradientRamp(*zero.p, gmax);
  for (int i = 0; i < rbf::GradientTableSize; ++i)
  {
    one.p->gradientOpacityTable[i] = 1.0f;
    zero.p->gradientOpacityTable[i] = 0.0f;
  }
  renderFrame(f);
  renderFrame(plain);
  renderFrame(one);
  renderFrame(zero);
  RBF_CHECK(one.rgba == plain.rgba && one.depth == plain.depth);
  double zeroMax = 0;
  for (float v : zero.rgba)
    zeroMax = std::max(zeroMax, double(std::fabs(v)));
  RBF_CHECK(zeroMax == 0.0);

  const double as = 1 - std::pow(1 - a, step);
  double worstA = 0, worstC = 0, maxAlpha = 0, plainDiff = 0;
  for (int y = 0; y < W; ++y)
    for (int x = 0; x < W; ++x)
    {
      double wx = (x + 0.5) / W * (n - 1), wy = (y + 0.5) / W * (n - 1);
      double ux = (wx + 0.5) / n - 0.5, uy = (wy + 0.5) / n - 0.5;
      double T = 1, C = 0;
      for (double z = 0.5 * step; z < n - 1; z += step)
      {
        double uz = (z + 0.5) / n - 0.5, rho2 = ux * ux + uy * uy + uz * uz;
        double v = w1 * std::exp(-0.5 * rho2 / (double(s) * s));
        double grad = v * std::sqrt(rho2) / (double(s) * s) / n;
        double al = as * std::min(1.0, grad / gmax);
        C += T * al * v;
        T *= 1 - al;
      }
      const float* px = &f.rgba[4 * (y * W + x)];
      worstA = std::max(worstA, std::fabs(px[3] - (1 - T)));
      worstC = std::max(worstC, std::fabs(px[0] - C));
      maxAlpha = std::max(maxAlpha, 1 - T);
      plainDiff = std::max(plainDiff, double(std::fabs(plain.rgba[4 * (y * W + x) + 3] - px[3])));
    }
  std::printf("gradient opacity of a Gaussian: max |alpha - float64| %.2e, |colour - float64| "
              "%.2e (alpha up to %.3f; %.3f below the image without it)\n",
    worstA, worstC, maxAlpha, plainDiff);
  RBF_CHECK(worstA < 1e-4 && worstC < 1e-4);
  RBF_CHECK(maxAlpha > 0.3 && plainDiff > 0.1);
}

void testIsoDepth()
{
  // F = w1 exp(-r^2 / (2 s^2)), isotropic, centred: the iso value c is crossed at radius
  // r = s sqrt(2 ln(w1 / c)) (octree units); world radius = r * n.
  const float w1 = 1.0f, s = 0.2f, iso = 0.5f;
  rbf::Octree t = rbftest::singleRoot(0.0f, w1, 0.5f, 0.5f, 0.5f, s, s, s, 5);
  rbf::computeConservativeBounds(t);
  const double n = t.cubeSide();
  const double rWorld = s * std::sqrt(2 * std::log(w1 / iso)) * n;
  for (int skip = 0; skip < 2; ++skip)
  {
    Frame f;
    rbf::setDefaultParams(*f.p);
    rbf::setOctree(*f.p, t);
    f.p->blendMode = rbf::BlendMode::Isosurface;
    f.p->isoCount = 1;
    f.p->isoValues[0] = iso;
    f.p->shade = 1;
    f.p->skipEmpty = skip;
    f.p->sampleDistance = 0.25f;
    grayRamp(*f.p, 0.0, 1.0, 1.0);
    topParallel(*f.p, t, 33, 33);
    renderFrame(f);
    // The centre pixel's ray goes through the centre (world (n/2 - 0.5) in x, y).
    double c = (n - 1) * 0.5;
    double worst = 0;
    int hits = 0, misses = 0;
    for (int y = 0; y < 33; ++y)
      for (int x = 0; x < 33; ++x)
      {
        double wx = (x + 0.5) / 33.0 * (n - 1), wy = (y + 0.5) / 33.0 * (n - 1);
        // The sphere centre is at u = 0.5, world 0.5 * n - 0.5 = c.
        double r2 = (wx - c) * (wx - c) + (wy - c) * (wy - c);
        float dpt = f.depth[y * 33 + x];
        if (r2 < rWorld * rWorld * 0.95)
        {
          // Near plane at 1 from the eye at z = c + 4n; the surface at z = c + sqrt(R^2 - r^2).
          double truth = (4 * n - 1) - std::sqrt(rWorld * rWorld - r2);
          worst = std::max(worst, std::fabs(dpt - truth));
          ++hits;
        }
        else if (r2 > rWorld * rWorld * 1.05)
        {
          if (dpt >= 0)
            ++misses;
        }
      }
    std::printf("isosurface of a Gaussian ball (skip %d): %d hits, depth error %.3f world, %d false hits\n",
      skip, hits, worst, misses);
    RBF_CHECK(hits > 50);
    RBF_CHECK(misses == 0);
    RBF_CHECK(worst < 0.1); // linear interpolation between samples 0.25 apart
  }
}

void testSkipAndTerminationInvariance()
{
  // Both evaluations: skipping and early termination change no bit of either.
  for (int exact = 0; exact < 2; ++exact)
  for (int blend : { 1, 4, 8 })
    for (int lod = 0; lod < 2; ++lod)
      for (int mode = 0; mode < 5; ++mode)
      {
        // mode 4: composite with gradient opacity
        const int bm = mode == 4 ? 0 : mode;
        rbf::Octree t = rbftest::randomTree(5, 12, 0.6);
        rbf::computeConservativeBounds(t);
        rbf::Octree untailed = t;
        rbf::computeTailBounds(t);
        rbf::Octree gridded = t;
        RBF_CHECK(rbf::ensureSkipGrid(gridded) && gridded.view().skipGrid != nullptr);
        Frame ref, fast, bare, grid;
        for (Frame* f : { &ref, &fast, &bare, &grid })
        {
          rbf::setDefaultParams(*f->p);
          f->p->exactEvaluation = exact != 0;
          rbf::setOctree(*f->p, f == &bare ? untailed : (f == &grid ? gridded : t));
          f->p->blend = blend;
          f->p->blendMode = static_cast<rbf::BlendMode>(bm);
          if (mode == 4)
            setGradientRamp(*f->p, 0.3);
          f->p->shade = 1;
          f->p->sampleDistance = 0.2f;
          f->p->lod = lod;
          f->p->lodDistance = 6.0f;
          f->p->jitter = 1;
          f->p->jitterSeed = 3;
          f->p->isoCount = 2;
          f->p->isoValues[0] = 0.3f;
          f->p->isoValues[1] = -0.4f;
          // Opacity only over [0.05, 0.6]: much of a random tree is skippable.
          rbf::fillTransferTable(f->p->tf, -2, 2,
            { { -2, 0, 0, 1 }, { 0, 0, 1, 0 }, { 2, 1, 0, 0 } },
            { { -2, 0 }, { 0.05, 0 }, { 0.3, 0.9 }, { 0.6, 0 }, { 2, 0 } });
          if (bm != 0)
            rbf::fillTransferTable(f->p->tf, -2, 2, { { -2, 1, 1, 1 } }, { { -2, 0.6 } });
          rbf::correctOpacity(f->p->tf, 0.2, 1.0);
          rbf::updateVisibleInterval(*f->p);
          double eye[3] = { 40, 22, 50 }, focal[3] = { 16, 15, 14 }, up[3] = { 0, 1, 0 };
          RBF_CHECK(rbf::setLookAtCamera(*f->p, t, eye, focal, up, 35, false, 1, 1, 200, 48, 40));
        }
        ref.p->skipEmpty = 0;
        ref.p->earlyTermination = 2.0f; // off
        fast.p->skipEmpty = 1;
        bare.p->skipEmpty = 1; // skipping without the tail bounds' early out
        grid.p->skipEmpty = 1; // and with the skip grid too
        renderFrame(ref);
        renderFrame(fast);
        renderFrame(bare);
        renderFrame(grid);
        // The early out and the grid only drop samples of zero opacity (composite), that
        // cannot beat the extremum (MIP/MinIP) or that lie between two samples with no
        // crossing (isosurface): the same image, bit for bit.
        RBF_CHECK(fast.rgba == bare.rgba && fast.depth == bare.depth);
        RBF_CHECK(grid.rgba == fast.rgba && grid.depth == fast.depth);
        // The library's CPU backend (its AVX2 copy where the CPU has AVX2) against this
        // test's baseline copy of the kernel, with the node-constant cache (the depth-lane
        // evaluator) and with the plain descent: the same bits.
        Frame here, plain;
        here.p.reset(new rbf::RenderParams(*grid.p));
        plain.p.reset(new rbf::RenderParams(*grid.p));
        traceHere<rbf::detail::RayCacheTerms>(here);
        traceHere<rbf::detail::RayCacheNone>(plain);
        RBF_CHECK(here.rgba == grid.rgba && here.depth == grid.depth);
        RBF_CHECK(plain.rgba == grid.rgba && plain.depth == grid.depth);
        if (bm == 0)
          for (int n : { 1, 3, 32 })
          {
            Frame rounds;
            rounds.p.reset(new rbf::RenderParams(*grid.p));
            if (blend == 1)
              traceInRounds<1>(rounds, n);
            else if (blend == 4)
              traceInRounds<4>(rounds, n);
            else
              traceInRounds<8>(rounds, n);
            RBF_CHECK(rounds.rgba == grid.rgba && rounds.depth == grid.depth);
          }
        double d = maxDiff(ref.rgba, fast.rgba);
        double covered = 0;
        for (size_t i = 3; i < ref.rgba.size(); i += 4)
          covered += ref.rgba[i] > 0.01f;
        std::printf("blend %d lod %d mode %d: skip+ET vs none max diff %.2e (%.0f covered px)\n",
          blend, lod, mode, d, covered);
        RBF_CHECK(d <= 1.0 / 255.0);
        RBF_CHECK(covered > 50);
      }
}

// lastMemberBefore (the isosurface caster's resume point after a skipped cell) against its
// definition: step through the LOD lattice member by member with nextMember.
void testLastMemberBefore()
{
  std::unique_ptr<rbf::RenderParams> p(new rbf::RenderParams);
  rbf::setDefaultParams(*p);
  uint32_t seed = 7;
  auto rnd = [&seed]() {
    seed = seed * 1664525u + 1013904223u;
    return static_cast<float>(seed >> 8) / 16777216.0f;
  };
  int checked = 0, bad = 0;
  for (int trial = 0; trial < 400; ++trial)
  {
    p->lod = trial % 5 != 0;
    p->lodDistance = 0.5f + 20.0f * rnd();
    p->lodMaxReduction = trial % 6;
    p->sampleDistance = 0.05f + 0.5f * rnd();
    const float jit = rnd(), tEntry = 30.0f * rnd();
    int k = rbf::detail::nextMember(*p, static_cast<int>(tEntry / p->sampleDistance), jit, tEntry);
    for (int jump = 0; jump < 20; ++jump)
    {
      const int next = rbf::detail::nextMember(*p, k + 1, jit, tEntry);
      const int kn = k + static_cast<int>(400.0f * rnd() * rnd());
      int last = k;
      for (int c = next; c < kn; c = rbf::detail::nextMember(*p, c + 1, jit, tEntry))
        last = c;
      bad += rbf::detail::lastMemberBefore(*p, kn, k, next, jit, tEntry) != last;
      ++checked;
      k = next;
    }
  }
  std::printf("lastMemberBefore: %d of %d resume points differ from the member walk\n", bad, checked);
  RBF_CHECK(bad == 0);
}

void testClipAndCrop()
{
  rbf::Octree t = rbftest::singleRoot(0.5f, 0.0f, 0.5f, 0.5f, 0.5f, 1, 1, 1, 4);
  rbf::computeConservativeBounds(t);
  for (int which = 0; which < 2; ++which)
  {
    Frame f;
    rbf::setDefaultParams(*f.p);
    rbf::setOctree(*f.p, t);
    f.p->sampleDistance = 0.1f;
    grayRamp(*f.p, 0, 1, 0.5);
    topParallel(*f.p, t, 30, 30);
    const double n = t.cubeSide();
    if (which == 0)
    {
      // Keep world x >= 7.5, i.e. u.x >= (7.5 + 0.5) / n.
      f.p->clipCount = 1;
      f.p->clipPlanes[0][0] = 1;
      f.p->clipPlanes[0][1] = 0;
      f.p->clipPlanes[0][2] = 0;
      f.p->clipPlanes[0][3] = -float(8.0 / n);
    }
    else
    {
      // Cropping: keep only the region with x below the min plane (world x < 7.5).
      f.p->cropping = 1;
      float c = float(8.0 / n);
      float pl[6] = { c, c + 0.1f, 0, 1, 0, 1 };
      for (int i = 0; i < 6; ++i)
        f.p->croppingPlanes[i] = pl[i];
      uint32_t flags = 0;
      for (int y = 0; y < 3; ++y)
        for (int z = 0; z < 3; ++z)
          flags |= 1u << (0 + 3 * y + 9 * z);
      f.p->croppingFlags = flags;
    }
    renderFrame(f);
    int bad = 0;
    for (int y = 0; y < 30; ++y)
      for (int x = 0; x < 30; ++x)
      {
        double wx = (x + 0.5) / 30.0 * (n - 1);
        float a = f.rgba[4 * (y * 30 + x) + 3];
        bool keep = which == 0 ? wx > 7.6 : wx < 7.4;
        bool drop = which == 0 ? wx < 7.4 : wx > 7.6;
        if ((keep && !(a > 0.9f)) || (drop && a != 0.0f))
          ++bad;
      }
    std::printf("%s: %d wrong pixels\n", which == 0 ? "clipping plane" : "cropping", bad);
    RBF_CHECK(bad == 0);
  }
}

void testBadInput()
{
  rbf::Octree t = rbftest::singleRoot(0.5f, 0.0f, 0.5f, 0.5f, 0.5f, 1, 1, 1, 4);
  Frame f;
  rbf::setDefaultParams(*f.p);
  rbf::setOctree(*f.p, t);
  topParallel(*f.p, t, 8, 8);
  std::vector<float> out(4 * 64);
  f.p->rgbaOut = out.data();
  std::string err;
  f.p->blend = 3;
  RBF_CHECK(!rbf::render(*f.p, rbf::Backend::CPU, nullptr, &err) && !err.empty());
  f.p->blend = 4;
  f.p->sampleDistance = 0;
  RBF_CHECK(!rbf::render(*f.p, rbf::Backend::CPU, nullptr, &err) && !err.empty());
  f.p->sampleDistance = 1e-12f;
  RBF_CHECK(!rbf::render(*f.p, rbf::Backend::CPU, nullptr, &err) && !err.empty());
  f.p->sampleDistance = 1;
  f.p->width = 0;
  RBF_CHECK(!rbf::render(*f.p, rbf::Backend::CPU, nullptr, &err) && !err.empty());
#ifndef RBF_HAVE_CUDA
  f.p->width = 8;
  RBF_CHECK(!rbf::render(*f.p, rbf::Backend::CUDA, nullptr, &err) && !err.empty());
  rbf::Backend used = rbf::Backend::CUDA;
  RBF_CHECK(rbf::render(*f.p, rbf::Backend::Auto, &used, &err) && used == rbf::Backend::CPU);
#endif
}

} // namespace

void testShadingNormal()
{
  // F = w1 exp(-|u - c|^2 / (2 s^2)) (one root RBF, 32 voxels a side): the central-difference
  // normal against the same differences of F in float64, and bit for bit the same through
  // the ray's caches as through the plain evaluator; the analytic normal against grad F.
  const float w1 = 1.0f, s = 0.12f;
  rbf::Octree t = rbftest::singleRoot(0.0f, w1, 0.5f, 0.5f, 0.5f, s, s, s, 5);
  std::unique_ptr<rbf::RenderParams> p(new rbf::RenderParams);
  rbf::setDefaultParams(*p);
  rbf::setOctree(*p, t);
  RBF_CHECK(p->normal == rbf::NormalMode::CentralDifference);
  RBF_CHECK(
    p->normalStep.x == 1.0f / 32 && p->normalStep.y == 1.0f / 32 && p->normalStep.z == 1.0f / 32);
  rbf::detail::RayEval<8, rbf::detail::RayCacheTerms> cached;
  rbf::detail::RayEval<8, rbf::detail::RayCacheNone> plain;
  cached.reset();
  const double h = 1.0 / 32, ss = double(s) * s;
  const auto F = [&](double x, double y, double z) {
    const double r2 = (x - 0.5) * (x - 0.5) + (y - 0.5) * (y - 0.5) + (z - 0.5) * (z - 0.5);
    return w1 * std::exp(-0.5 * r2 / ss);
  };
  double worstCD = 0, worstAnalytic = 0;
  int same = 0;
  const int N = 2000;
  for (int i = 0; i < N; ++i)
  {
    // One ray's samples, so the caches are exercised as the ray caster uses them.
    const float x = 0.2f + 0.6f * i / N, y = 0.43f + 0.1f * i / N, z = 0.61f - 0.2f * i / N;
    const rbf::Vec3 u = rbf::make_vec3(x, y, z);
    p->normal = rbf::NormalMode::CentralDifference;
    const rbf::Vec3 gc = rbf::detail::shadingGradient(*p, cached, u, rbf::MaxLevels);
    const rbf::Vec3 gp = rbf::detail::shadingGradient(*p, plain, u, rbf::MaxLevels);
    same += gc.x == gp.x && gc.y == gp.y && gc.z == gp.z ? 1 : 0;
    const double tx = (F(x + h, y, z) - F(x - h, y, z)) / (2 * h);
    const double ty = (F(x, y + h, z) - F(x, y - h, z)) / (2 * h);
    const double tz = (F(x, y, z + h) - F(x, y, z - h)) / (2 * h);
    worstCD =
      std::max({ worstCD, std::fabs(gc.x - tx), std::fabs(gc.y - ty), std::fabs(gc.z - tz) });
    p->normal = rbf::NormalMode::Analytic;
    const rbf::Vec3 ga = rbf::detail::shadingGradient(*p, plain, u, rbf::MaxLevels);
    const double f = F(x, y, z);
    worstAnalytic = std::max({ worstAnalytic, std::fabs(ga.x + f * (x - 0.5) / ss),
      std::fabs(ga.y + f * (y - 0.5) / ss), std::fabs(ga.z + f * (z - 0.5) / ss) });
  }
  std::printf("shading normal of a Gaussian: central differences within %.2e of float64 (%d of "
              "%d bit-identical cached vs plain), analytic gradient within %.2e\n",
    worstCD, same, N, worstAnalytic);
  // |grad F| <= 5 here; float evaluation errors of ~1e-7 divided by 2h = 1/16.
  RBF_CHECK(worstCD < 2e-5);
  RBF_CHECK(same == N);
  RBF_CHECK(worstAnalytic < 2e-5);
}

int main()
{
  testMIPGaussian();
  testCompositeConstant();
  testGradientOpacity();
  testShadingNormal();
  testIsoDepth();
  testSkipAndTerminationInvariance();
  testLastMemberBefore();
  testClipAndCrop();
  testBadInput();
  return RBF_TEST_RESULT();
}
