// SPDX-License-Identifier: BSD-3-Clause
// CUDA ray caster benchmark (paper Tables 3/4 scenes): the UNC head 256^3 (a fitted .rbf, or
// fitted here from a raw volume) and a synthesised ~16M-RBF 1024^3-class octree, at 512^2 and
// 1024^2, 1/4/8-sample blending, LOD off/on; the CPU backend (OpenMP, all cores) on the same
// frames for the CUDA/CPU ratio; lattice samples per second; kernel registers/occupancy.
//
//   CudaBenchmark [--head FILE.rbf | --fit-raw FILE nx ny nz uint16|uint8|float32 sx sy sz
//                 [--save FILE.rbf]] [--synth-nodes 16000000] [--no-synth] [--sizes 512,1024]
//                 [--blends 1,4,8] [--lods 0,1] [--reps 10] [--cpu all|512|targets|none]
//                 [--images DIR] [--csv FILE] [--synth-cache FILE.rbf] [--no-cuda]
//                 [--no-tails] [--no-grid] [--grid-depth D] [--grid-budget F] [--mip] [--census]
//                 [--anchor-raw FILE nx ny nz uint16|uint8|float32] [--normals central|analytic]
//                 [--nodes both|compact|paper32]
//
// --grid-budget: the sparse skip grid within F of the node bytes each scene renders from
// (rbf::sparsifySkipGrid, the mapper's SkipGridBudget; default 0, the dense grid); each scene
// prints its grid bytes.
//
// --nodes: which node form each scene renders from (default both, one after the other in
// the same run): compact, the 12-byte nodes renderers read for octrees on the compact
// lattice (OctreeView::compact; an octree off it, the synthetic one, is put on it first with
// rbf::quantizeOctree, so its function differs slightly), or paper32, the 32-byte nodes
// with the CUDA backend's per-node constants. Each scene prints the device bytes of its
// octree (nodes, node constants, tail bounds, skip grid; frame buffers apart).
//
// --normals: the shading normal (RenderParams::normal; default central differences, the
// mapper's default).
//
// --anchor-raw: the raw volume the head octree stands for (or --fit-raw's). Every head frame
// size is then also rendered by the raw-texture CUDA ray caster (RawTextureCaster.h: same
// camera, lattice, transfer function, shading and termination; hardware trilinear), without
// and with 8^3 min/max macro-cell skipping, and a second table gives each RBF frame's time
// as a multiple of the anchor's, measured in this run on this card.
//
// --census: for each 4-sample frame, what the composite march does (counted on the CPU with
// castRay's march): samples visited, visible, evaluated twice, and their spread over the rays.
//
// The synthesised octree is NOT a fit: it is a full tree to depth 7 refined twice more in a
// band around a wrinkled interface (a Richtmyer-Meshkov-like mixing layer), each node's
// Gaussian set to the residual of the coarser levels at its cell centre. Its node count,
// depth profile, value bounds and empty space are what matter for the timing.
#include "rbf/Bounds.h"
#include "rbf/CompactNode.h"
#include "rbf/CudaRender.h"
#include "rbf/Render.h"

#if __has_include("rbf/FileFormat.h")
#include "rbf/FileFormat.h"
#define RBF_BENCH_HAVE_FILEFORMAT 1
#endif
#if __has_include("rbf/Fit.h")
#include "rbf/Fit.h"
#define RBF_BENCH_HAVE_FIT 1
#endif

#if RBF_BENCH_HAVE_ANCHOR
#include "RawTextureCaster.h"
#endif

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace
{

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0)
{
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

std::vector<int> parseList(const char* s)
{
  std::vector<int> v;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    v.push_back(std::atoi(item.c_str()));
  return v;
}

double median(std::vector<double> v)
{
  if (v.empty())
    return 0;
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

// ---- the synthesised 1024^3-class octree ----

double interfaceZ(double x, double y)
{
  const double tau = 6.283185307179586;
  return 0.5 + 0.06 * std::sin(tau * 3 * x) * std::sin(tau * 2 * y) +
    0.03 * std::sin(tau * 7 * x + 1.0) * std::sin(tau * 5 * y + 2.0) +
    0.015 * std::sin(tau * 13 * x + 0.3) * std::sin(tau * 11 * y + 1.7);
}

double field(double x, double y, double z)
{
  return 0.5 + 0.5 * std::tanh((z - interfaceZ(x, y)) / 0.03);
}

/// Children of node (depth d, cell c) are made when the interface passes within band(d)
/// of the cell (plus its half diagonal).
bool refine(int d, const int c[3], double band7, double band8)
{
  if (d < 7)
    return true;
  if (d > 8)
    return false;
  const double h = 1.0 / (1 << d);
  double cx = (c[0] + 0.5) * h, cy = (c[1] + 0.5) * h, cz = (c[2] + 0.5) * h;
  double dist = std::fabs(cz - interfaceZ(cx, cy));
  return dist < (d == 7 ? band7 : band8) + 0.87 * h;
}

rbf::Octree synthesise(uint64_t targetNodes)
{
  // Band widths scaled to reach the target node count (counted before building).
  auto count = [](double s) {
    uint64_t total = 0;
    const int res7 = 128;
    std::vector<uint64_t> perRow(res7 * res7, 0);
#pragma omp parallel for schedule(dynamic, 16)
    for (int r = 0; r < res7 * res7; ++r)
    {
      uint64_t n = 0;
      for (int k = 0; k < res7; ++k)
      {
        int c[3] = { r % res7, r / res7, k };
        if (!refine(7, c, 0.12 * s, 0.02 * s))
          continue;
        n += 8;
        for (int o = 0; o < 8; ++o)
        {
          int cc[3] = { 2 * c[0] + (o & 1), 2 * c[1] + ((o >> 1) & 1), 2 * c[2] + ((o >> 2) & 1) };
          if (refine(8, cc, 0.12 * s, 0.02 * s))
            n += 8;
        }
      }
      perRow[r] = n;
    }
    for (uint64_t n : perRow)
      total += n;
    uint64_t full = 0;
    for (int d = 0; d <= 7; ++d)
      full += uint64_t(1) << (3 * d);
    return total + full;
  };
  double lo = 0.0, hi = 4.0;
  for (int it = 0; it < 20; ++it)
  {
    double mid = 0.5 * (lo + hi);
    if (count(mid) < targetNodes)
      lo = mid;
    else
      hi = mid;
  }
  const double s = 0.5 * (lo + hi);
  const double band7 = 0.12 * s, band8 = 0.02 * s;

  rbf::Octree t;
  t.info.log2N = 10;
  for (int a = 0; a < 3; ++a)
  {
    t.info.dims[a] = 1024;
    t.info.origin[a] = 0;
    t.info.spacing[a] = 1;
  }
  t.info.valueMin = 0;
  t.info.valueMax = 1;
  t.nodes.reserve(count(s));
  std::vector<int32_t> cells; // 3 per node, this level
  t.nodes.push_back(rbf::PackedNode{});
  cells = { 0, 0, 0 };
  size_t levelBegin = 0;
  for (int d = 0; d < 10; ++d)
  {
    const size_t levelEnd = t.nodes.size();
    // Gaussians of this level: the residual of the coarser levels at the cell centre.
    rbf::OctreeView coarse;
    coarse.nodes = t.nodes.data();
    coarse.nodeCount = static_cast<uint32_t>(t.nodes.size());
    coarse.levels = d;
    coarse.boundLo = 0;
    coarse.boundScale = 1;
    coarse.terms = nullptr;
    const double h = 1.0 / (1 << d);
#pragma omp parallel for schedule(static)
    for (long long i = static_cast<long long>(levelBegin); i < static_cast<long long>(levelEnd); ++i)
    {
      const int32_t* c = &cells[3 * (i - levelBegin)];
      float ux = float((c[0] + 0.5) * h), uy = float((c[1] + 0.5) * h), uz = float((c[2] + 0.5) * h);
      double f = field(ux, uy, uz);
      double prev = d == 0 ? 0.0 : rbf::evaluate(coarse, rbf::make_vec3(ux, uy, uz), d - 1, 1, nullptr);
      rbf::PackedNode& n = t.nodes[i];
      n.firstChild = 0;
      n.w0 = d == 0 ? float(f) : 0.0f;
      n.w1 = d == 0 ? 0.0f : float(f - prev);
      n.mu[0] = n.mu[1] = n.mu[2] = 128;
      n.pad = 0;
      for (int a = 0; a < 3; ++a)
        n.sigma[a] = float(0.6 * h);
      n.vmin = 0;
      n.vmax = 65535;
    }
    if (d == 9)
      break;
    std::vector<int32_t> next;
    for (size_t i = levelBegin; i < levelEnd; ++i)
    {
      const int32_t* c = &cells[3 * (i - levelBegin)];
      int ci[3] = { c[0], c[1], c[2] };
      if (!refine(d, ci, band7, band8))
        continue;
      t.nodes[i].firstChild = static_cast<uint32_t>(t.nodes.size());
      for (int o = 0; o < 8; ++o)
      {
        t.nodes.push_back(rbf::PackedNode{});
        next.push_back(2 * c[0] + (o & 1));
        next.push_back(2 * c[1] + ((o >> 1) & 1));
        next.push_back(2 * c[2] + ((o >> 2) & 1));
      }
    }
    if (next.empty())
      break;
    levelBegin = levelEnd;
    cells.swap(next);
  }
  t.info.boundLo = -0.5;
  t.info.boundHi = 1.5;
  rbf::computeConservativeBounds(t);
  return t;
}

// ---- scenes ----

struct Scene
{
  std::string name;
  rbf::Octree tree;
  bool head = false;
  bool compact = false; // rendered from compact nodes (--nodes)
};

rbf::NormalMode gNormal = rbf::NormalMode::CentralDifference; // --normals

void setupFrame(rbf::RenderParams& p, const Scene& s, int size, int blend, int lod, bool mip)
{
  rbf::setDefaultParams(p);
  rbf::setOctree(p, s.tree);
  p.normal = gNormal;
  const rbf::OctreeInfo& in = s.tree.info;
  double lo[3], hi[3], c[3], ext = 0;
  for (int a = 0; a < 3; ++a)
  {
    lo[a] = in.origin[a];
    hi[a] = in.origin[a] + (in.dims[a] - 1) * in.spacing[a];
    c[a] = 0.5 * (lo[a] + hi[a]);
    ext = std::max(ext, hi[a] - lo[a]);
  }
  const double minSpacing = std::min({ in.spacing[0], in.spacing[1], in.spacing[2] });
  // The paper's step: 1.5 samples per voxel (1/384 of the unit cube at 256^3, 1/1536 at 1024^3).
  const double step = minSpacing / 1.5;
  p.sampleDistance = float(step);
  p.blend = blend;
  p.shade = 1;
  p.ambient = 0.25f;
  p.diffuse = 0.7f;
  p.specular = 0.2f;
  p.specularPower = 20;
  p.lod = lod;
  p.lodDistance = float(ext / 4);
  p.lodMaxReduction = 3;
  p.lodMinLevel = 2;
  double dir[3];
  double up[3];
  if (s.head)
  {
    // "Skin/Bones": faint skin, opaque bone (values 0..3272, 12 bits).
    rbf::fillTransferTable(p.tf, 0, 3272,
      { { 0, 0, 0, 0 }, { 600, 0.9, 0.6, 0.45 }, { 1100, 0.9, 0.65, 0.5 }, { 1500, 1, 1, 0.95 }, { 3272, 1, 1, 1 } },
      { { 0, 0 }, { 550, 0 }, { 700, 0.04 }, { 1050, 0.04 }, { 1200, 0 }, { 1300, 0 }, { 1500, 0.5 }, { 3272, 0.8 } });
    dir[0] = 0.3;
    dir[1] = -1.0;
    dir[2] = 0.25;
    up[0] = 0;
    up[1] = 0;
    up[2] = 1;
  }
  else
  {
    // An iso-like shell of the mixing layer (the paper's R-M "Isosurface" transfer function).
    rbf::fillTransferTable(p.tf, 0, 1,
      { { 0, 0.2, 0.4, 1.0 }, { 0.5, 1.0, 0.85, 0.6 }, { 1, 1.0, 0.3, 0.1 } },
      { { 0, 0 }, { 0.4, 0 }, { 0.5, 0.9 }, { 0.6, 0 }, { 1, 0 } });
    dir[0] = 0.7;
    dir[1] = -0.9;
    dir[2] = 0.8;
    up[0] = 0;
    up[1] = 0;
    up[2] = 1;
  }
  rbf::correctOpacity(p.tf, step, minSpacing);
  if (mip)
    p.blendMode = rbf::BlendMode::MaximumIntensity; // the colour table's grey at the maximum
  rbf::updateVisibleInterval(p);
  double dl = std::sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
  // Far enough that the bounding sphere fills about 80% of the 30 degree view.
  double radius = 0.5 * std::sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
    (hi[2] - lo[2]) * (hi[2] - lo[2]));
  double dist = radius / std::sin(0.8 * 15.0 * M_PI / 180.0) * 0.6;
  double eye[3] = { c[0] + dir[0] / dl * dist, c[1] + dir[1] / dl * dist, c[2] + dir[2] / dl * dist };
  if (!rbf::setLookAtCamera(p, s.tree, eye, c, up, 30, false, 1, 1, dist + 2 * radius, size, size))
    std::fprintf(stderr, "camera setup failed\n");
}

/// Lattice samples of all rays inside [t0, t1] (what a caster without empty-space skipping
/// and early termination would evaluate), counted with the kernel's own lattice rule.
uint64_t latticeSamples(const rbf::RenderParams& p)
{
  uint64_t total = 0;
#pragma omp parallel for schedule(dynamic, 4) reduction(+ : total)
  for (int y = 0; y < p.height; ++y)
    for (int x = 0; x < p.width; ++x)
    {
      rbf::detail::RaySetup s;
      if (!rbf::detail::setupRay(p, x, y, &s))
        continue;
      int k = static_cast<int>(std::ceil(s.t0 / p.sampleDistance - s.jit));
      k = rbf::detail::nextMember(p, k, s.jit, s.t0);
      while ((static_cast<float>(k) + s.jit) * p.sampleDistance <= s.t1)
      {
        ++total;
        k = rbf::detail::nextMember(p, k + 1, s.jit, s.t0);
      }
    }
  return total;
}

/// What the composite march of a frame does, counted on the CPU with castRay's own march and
/// sample shading (--census): samples visited (neither skipped nor cropped), visible ones,
/// visible ones right after a transparent one (their gradient is a second evaluation), and
/// how the visited samples spread over the rays (what a wavefront round of n samples sees).
void census(const rbf::RenderParams& p, const char* name)
{
  uint64_t rays = 0, visited = 0, visible = 0, second = 0, terminated = 0;
  std::vector<uint64_t> perRay;
  perRay.reserve(size_t(p.width) * p.height);
  for (int y = 0; y < p.height; ++y)
    for (int x = 0; x < p.width; ++x)
    {
      rbf::detail::RaySetup s;
      if (p.tree.nodeCount == 0 || !rbf::detail::setupRay(p, x, y, &s))
        continue;
      ++rays;
      rbf::detail::RayEval<4, rbf::detail::RayCacheTerms> ev;
      ev.reset();
      rbf::detail::CompositeMarch m = rbf::detail::compositeMarchStart(p, s);
      rbf::detail::CompositeAccum c{ 0, 0, 0, 0, -1 };
      rbf::detail::CompositeGradientGuess guess;
      uint64_t n = 0;
      const bool ended = rbf::detail::marchComposite(
        p, s, ev, m, [&](rbf::Vec3 u, float t, int k, int next, int level, bool jump) {
          ++n;
          float r = 0, g = 0, b = 0;
          bool withGradient = false;
          const float a =
            guess.shade(p, ev, u, level, s.viewWorld, jump, &r, &g, &b, &withGradient);
          second += a > 0 && !withGradient && p.shade;
          visible += a > 0;
          return !(a > 0 && rbf::detail::compositeSample(p, c, r, g, b, a, k, next, t));
        });
      terminated += !ended;
      visited += n;
      perRay.push_back(n);
    }
  std::sort(perRay.begin(), perRay.end());
  auto q = [&](double f) { return perRay.empty() ? 0 : perRay[size_t(f * (perRay.size() - 1))]; };
  std::printf("  census %s %dx%d blend %d LOD %d: %llu rays in the box, %llu visited samples "
              "(%.1f a ray; median %llu, 90%% %llu, max %llu), %llu visible, %llu of them after a "
              "transparent one, %llu rays stopped early\n",
    name, p.width, p.height, p.blend, p.lod, (unsigned long long)rays, (unsigned long long)visited,
    rays ? double(visited) / rays : 0.0, (unsigned long long)q(0.5), (unsigned long long)q(0.9),
    (unsigned long long)q(1.0), (unsigned long long)visible, (unsigned long long)second,
    (unsigned long long)terminated);
}

bool writePPM(const std::string& path, const std::vector<uint8_t>& rgba, int w, int h)
{
  std::ofstream f(path, std::ios::binary);
  if (!f)
    return false;
  f << "P6\n" << w << " " << h << "\n255\n";
  for (int y = h - 1; y >= 0; --y)
    for (int x = 0; x < w; ++x)
    {
      const uint8_t* px = &rgba[4 * (size_t(y) * w + x)];
      // Over black: the image is premultiplied.
      f.put(char(px[0])).put(char(px[1])).put(char(px[2]));
    }
  return bool(f);
}

struct Row
{
  std::string scene;
  int size, blend, lod;
  double cudaKernel, cudaFrame, cpu;
  uint64_t samples;
  rbf::CudaKernelStats ks;
  double maxDiff, rmse8, over2; // CUDA vs CPU 8-bit image: max, RMSE, % of values off by > 2
  double anchorMs[2];           // raw-texture anchor without / with macro cells (-1: none)
  double psnrRaw;               // PSNR of the CUDA image against the anchor's (dB)
};

/// PSNR (dB) of two RGBA8 images over their RGB channels.
double psnrRGB(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b)
{
  double s2 = 0;
  size_t n = 0;
  for (size_t i = 0; i < a.size() && i < b.size(); ++i)
    if (i % 4 != 3)
    {
      const double d = double(a[i]) - b[i];
      s2 += d * d;
      ++n;
    }
  return s2 > 0 ? 10 * std::log10(255.0 * 255.0 / (s2 / n)) : 99;
}

/// The anchor's frames at one size: times without and with skipping, and its image.
struct AnchorFrame
{
  double ms[2] = { -1, -1 };
  std::vector<uint8_t> image;
};

#if RBF_BENCH_HAVE_ANCHOR
bool loadAnchor(rbfbench::RawTextureCaster& caster, const std::string& path, const int dims[3],
  const std::string& kind, const rbf::Octree& tree)
{
  const size_t n = size_t(dims[0]) * dims[1] * dims[2];
  const rbfbench::RawKind k = kind == "uint16" ? rbfbench::RawKind::UInt16
    : kind == "uint8"                          ? rbfbench::RawKind::UInt8
                                               : rbfbench::RawKind::Float32;
  const size_t bytes = n * (kind == "uint16" ? 2 : kind == "uint8" ? 1 : 4);
  std::vector<char> data(bytes);
  std::ifstream f(path, std::ios::binary);
  if (!f || !f.read(data.data(), data.size()))
  {
    std::fprintf(stderr, "%s: cannot read %zu bytes\n", path.c_str(), bytes);
    return false;
  }
  for (int a = 0; a < 3; ++a)
    if (dims[a] != tree.info.dims[a])
    {
      std::fprintf(stderr, "--anchor-raw: dims differ from the head octree's\n");
      return false;
    }
  std::string err;
  if (!caster.upload(data.data(), k, dims, 1 << tree.info.log2N, &err))
  {
    std::fprintf(stderr, "anchor: %s\n", err.c_str());
    return false;
  }
  std::printf("raw-texture anchor: %s, %.1f MiB on the device (texture + 8^3 cells)\n",
    path.c_str(), caster.deviceBytes() / 1048576.0);
  return true;
}

bool renderAnchor(rbfbench::RawTextureCaster& caster, const rbf::RenderParams& p, int reps,
  AnchorFrame* out)
{
  std::string err;
  for (int skip = 0; skip < 2; ++skip)
    if (!caster.render(p, skip != 0, reps, &out->ms[skip], skip ? nullptr : &out->image, &err))
    {
      std::fprintf(stderr, "anchor: %s\n", err.c_str());
      return false;
    }
  std::printf("  raw-texture anchor %d^2: %.3f ms, with 8^3 macro cells %.3f ms\n", p.width,
    out->ms[0], out->ms[1]);
  return true;
}
#endif

void printAnchorTable(const std::vector<Row>& rows)
{
  bool any = false;
  for (const Row& r : rows)
    any = any || r.anchorMs[0] > 0;
  if (!any)
    return;
  std::printf("\n| scene | image | blend | LOD | RBF kernel ms | raw-texture ms (no skip / 8^3 cells) "
              "| RBF / raw (no skip) | RBF / raw (8^3 cells) | PSNR vs raw dB |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
  for (const Row& r : rows)
    if (r.anchorMs[0] > 0)
      std::printf("| %s | %d^2 | %d | %s | %.3f | %.3f / %.3f | %.2fx | %.2fx | %.1f |\n",
        r.scene.c_str(), r.size, r.blend, r.lod ? "on" : "off", r.cudaKernel, r.anchorMs[0],
        r.anchorMs[1], r.cudaKernel / r.anchorMs[0], r.cudaKernel / r.anchorMs[1], r.psnrRaw);
}

} // namespace

int main(int argc, char** argv)
{
  std::string headPath, savePath, imageDir, csvPath, cpuMode = "all";
  bool doCensus = false;
  std::string rawPath, rawKind, synthCache, anchorPath, anchorKind;
  int anchorDims[3] = { 0, 0, 0 };
  int rawDims[3] = { 0, 0, 0 };
  double rawSpacing[3] = { 1, 1, 1 };
  uint64_t synthNodes = 16000000;
  bool synth = true;
  std::vector<int> sizes = { 512, 1024 }, blends = { 1, 4, 8 }, lods = { 0, 1 };
  int reps = 10;
  bool useCuda = true;
  bool useTails = true;
  bool useGrid = true;
  int gridDepth = -1; // -1: rbf::defaultSkipGridDepth
  double gridBudget = 0.0; // --grid-budget
  bool mip = false;
  std::string nodeForms = "both";
  for (int i = 1; i < argc; ++i)
  {
    std::string a = argv[i];
    auto need = [&](int n) {
      if (i + n >= argc)
      {
        std::fprintf(stderr, "%s needs %d argument(s)\n", a.c_str(), n);
        std::exit(2);
      }
    };
    if (a == "--head")
      need(1), headPath = argv[++i];
    else if (a == "--fit-raw")
    {
      need(8);
      rawPath = argv[++i];
      for (int k = 0; k < 3; ++k)
        rawDims[k] = std::atoi(argv[++i]);
      rawKind = argv[++i];
      for (int k = 0; k < 3; ++k)
        rawSpacing[k] = std::atof(argv[++i]);
    }
    else if (a == "--anchor-raw")
    {
      need(5);
      anchorPath = argv[++i];
      for (int k = 0; k < 3; ++k)
        anchorDims[k] = std::atoi(argv[++i]);
      anchorKind = argv[++i];
    }
    else if (a == "--normals")
    {
      need(1);
      const std::string n = argv[++i];
      if (n != "central" && n != "analytic")
      {
        std::fprintf(stderr, "--normals: central or analytic\n");
        return 2;
      }
      gNormal = n == "central" ? rbf::NormalMode::CentralDifference : rbf::NormalMode::Analytic;
    }
    else if (a == "--save")
      need(1), savePath = argv[++i];
    else if (a == "--synth-nodes")
      need(1), synthNodes = std::strtoull(argv[++i], nullptr, 10);
    else if (a == "--no-tails")
      useTails = false; // every sample evaluated in full (the tail bounds' early out off)
    else if (a == "--no-grid")
      useGrid = false; // empty-space skipping by node bounds only (no rbf::computeSkipGrid)
    else if (a == "--grid-budget" && i + 1 < argc)
      gridBudget = std::atof(argv[++i]);
    else if (a == "--grid-depth" && i + 1 < argc)
      gridDepth = std::atoi(argv[++i]); // the finest skip grid's depth (1..8)
    else if (a == "--mip")
      mip = true; // maximum intensity projection instead of the shaded composite
    else if (a == "--no-cuda")
      useCuda = false; // a dry run of the scenes and the CPU backend (machines without a GPU)
    else if (a == "--synth-cache")
      need(1), synthCache = argv[++i]; // read the synthetic octree from here, or write it
    else if (a == "--no-synth")
      synth = false;
    else if (a == "--sizes")
      need(1), sizes = parseList(argv[++i]);
    else if (a == "--blends")
      need(1), blends = parseList(argv[++i]);
    else if (a == "--lods")
      need(1), lods = parseList(argv[++i]);
    else if (a == "--reps")
      need(1), reps = std::max(1, std::atoi(argv[++i]));
    else if (a == "--cpu")
      need(1), cpuMode = argv[++i];
    else if (a == "--images")
      need(1), imageDir = argv[++i];
    else if (a == "--csv")
      need(1), csvPath = argv[++i];
    else if (a == "--census")
      doCensus = true;
    else if (a == "--nodes")
    {
      need(1), nodeForms = argv[++i];
      if (nodeForms != "both" && nodeForms != "compact" && nodeForms != "paper32")
      {
        std::fprintf(stderr, "--nodes: both, compact or paper32\n");
        return 2;
      }
    }
    else
    {
      std::fprintf(stderr, "unknown argument %s (see the comment at the top of CudaBenchmark.cxx)\n", a.c_str());
      return 2;
    }
  }

  if (anchorPath.empty() && !rawPath.empty())
  {
    anchorPath = rawPath;
    anchorKind = rawKind;
    std::copy(rawDims, rawDims + 3, anchorDims);
  }
#if !RBF_BENCH_HAVE_ANCHOR
  if (!anchorPath.empty())
    std::printf("raw-texture anchor: not in this build (no CUDA)\n");
  anchorPath.clear();
#endif
  rbf::CudaDeviceInfo dev;
  std::string why;
  if (useCuda && !rbf::cudaProbe(0, &dev, &why))
  {
    std::printf("SKIP: no usable CUDA device: %s\n", why.c_str());
    return 77;
  }
  std::printf("device: %s\nCPU backend: %d OpenMP threads\n", useCuda ? rbf::cudaDescribe(dev).c_str() : "none (--no-cuda)",
    omp_get_max_threads());

  std::vector<std::unique_ptr<Scene>> scenes;
  if (!headPath.empty())
  {
#ifdef RBF_BENCH_HAVE_FILEFORMAT
    std::unique_ptr<Scene> s(new Scene);
    s->name = "UNC head 256^3";
    s->head = true;
    std::string err;
    if (!rbf::readOctree(headPath, s->tree, 0, &err))
    {
      std::fprintf(stderr, "%s: %s\n", headPath.c_str(), err.c_str());
      return 1;
    }
    // Empty-space skipping reads the node bounds: use this build's rbfcore's, not the
    // ones the file was written with.
    rbf::computeConservativeBounds(s->tree);
    scenes.push_back(std::move(s));
#else
    std::fprintf(stderr, "--head needs rbf/FileFormat.h, not in this build\n");
    return 1;
#endif
  }
  else if (!rawPath.empty())
  {
#ifdef RBF_BENCH_HAVE_FIT
    std::ifstream f(rawPath, std::ios::binary);
    size_t n = size_t(rawDims[0]) * rawDims[1] * rawDims[2];
    rbf::FitInput in;
    size_t bytes = rawKind == "uint16" ? 2 : (rawKind == "uint8" ? 1 : 4);
    in.kind = rawKind == "uint16" ? rbf::ScalarKind::UInt16
                                  : (rawKind == "uint8" ? rbf::ScalarKind::UInt8 : rbf::ScalarKind::Float32);
    std::vector<char> data(n * bytes);
    if (!f || !f.read(data.data(), data.size()))
    {
      std::fprintf(stderr, "%s: cannot read %zu bytes\n", rawPath.c_str(), data.size());
      return 1;
    }
    in.data = data.data();
    for (int a = 0; a < 3; ++a)
    {
      in.dims[a] = rawDims[a];
      in.spacing[a] = rawSpacing[a];
    }
    rbf::FitParameters fp;
    fp.blend = 4;
    std::unique_ptr<Scene> s(new Scene);
    s->name = "UNC head 256^3";
    s->head = true;
    std::string err;
    rbf::FitReport rep;
    Clock::time_point t0 = Clock::now();
    if (!rbf::fitOctree(in, fp, s->tree, &err, rbf::FitControl(), &rep))
    {
      std::fprintf(stderr, "fit: %s\n", err.c_str());
      return 1;
    }
    std::printf("fitted %s: %llu RBFs, %d levels, RMS %.2f%%, max %.2f%% in %.1f s\n", rawPath.c_str(),
      (unsigned long long)rep.rbfs, rep.levels, s->tree.info.results.rmsPercent,
      s->tree.info.results.maxPercent, msSince(t0) / 1000);
#ifdef RBF_BENCH_HAVE_FILEFORMAT
    if (!savePath.empty() && !rbf::writeOctree(s->tree, savePath, &err))
      std::fprintf(stderr, "%s: %s\n", savePath.c_str(), err.c_str());
#endif
    scenes.push_back(std::move(s));
#else
    std::fprintf(stderr, "--fit-raw needs rbf/Fit.h, not in this build\n");
    return 1;
#endif
  }
  if (synth)
  {
    Clock::time_point t0 = Clock::now();
    std::unique_ptr<Scene> s(new Scene);
    bool loaded = false;
#ifdef RBF_BENCH_HAVE_FILEFORMAT
    std::string err;
    if (!synthCache.empty())
    {
      std::ifstream probe(synthCache, std::ios::binary);
      loaded = probe && rbf::readOctree(synthCache, s->tree, 0, &err);
      if (loaded) // the bounds of this build's rbfcore, not the ones stored with the cache
        rbf::computeConservativeBounds(s->tree);
    }
#endif
    if (!loaded)
    {
      s->tree = synthesise(synthNodes);
#ifdef RBF_BENCH_HAVE_FILEFORMAT
      if (!synthCache.empty() && !rbf::writeOctree(s->tree, synthCache, &err))
        std::fprintf(stderr, "%s: %s\n", synthCache.c_str(), err.c_str());
#endif
    }
    char name[64];
    std::snprintf(name, sizeof name, "synthetic %.1fM 1024^3", s->tree.nodes.size() / 1e6);
    s->name = name;
    std::printf("%s %zu nodes, %d levels in %.1f s\n", loaded ? "read" : "synthesised",
      s->tree.nodes.size(), s->tree.levels(), msSince(t0) / 1000);
    scenes.push_back(std::move(s));
  }
  {
    // The node forms asked for: a compact copy beside (both) or in place of (compact) each
    // scene, put on the lattice where it is not.
    std::vector<std::unique_ptr<Scene>> forms;
    for (auto& s : scenes)
    {
      std::unique_ptr<Scene> c;
      if (nodeForms != "paper32")
      {
        c.reset(new Scene(*s));
        const bool onLattice = rbf::compact::latticeProblem(c->tree).empty();
        std::string err;
        if (!onLattice && !rbf::quantizeOctree(c->tree, &err))
        {
          std::fprintf(stderr, "%s: %s\n", s->name.c_str(), err.c_str());
          return 1;
        }
        c->name += onLattice ? " compact" : " compact (quantised)";
        c->compact = true;
      }
      if (nodeForms != "compact")
      {
        s->name += " 32-byte";
        forms.push_back(std::move(s));
      }
      if (c)
        forms.push_back(std::move(c));
    }
    scenes.swap(forms);
  }
  for (auto& s : scenes)
  {
    Clock::time_point tt = Clock::now();
    if (useTails)
      rbf::ensureTailBounds(s->tree);
    else
      s->tree.tails.clear();
    std::printf("%s: tail bounds %s (%.0f ms)\n", s->name.c_str(), useTails ? "on" : "off", msSince(tt));
    tt = Clock::now();
    // ensureSkipGrid clamps a requested depth to what the tree supports (skipGridDepthFor),
    // as the mapper's SkipGridDepth does, so an out-of-range --grid-depth gives a grid.
    if (useGrid && gridDepth > 0)
      rbf::ensureSkipGrid(s->tree, gridDepth);
    else if (useGrid)
      rbf::ensureSkipGrid(s->tree);
    else
    {
      s->tree.skipGrid.clear();
      s->tree.skipGridDepth = -1;
    }
    std::printf("%s: skip grid %s, depth %d (%.0f ms)\n", s->name.c_str(), useGrid ? "on" : "off",
      s->tree.skipGridDepth, msSince(tt));
    std::vector<uint64_t> per = s->tree.nodesPerLevel();
    std::printf("%s: %zu nodes (%.0f MiB), per level:", s->name.c_str(), s->tree.nodes.size(),
      s->tree.nodes.size() * 32.0 / 1048576);
    if (s->compact)
    {
      std::string err;
      if (!rbf::compactOctreeNodes(s->tree, true, &err))
      {
        std::fprintf(stderr, "%s: %s\n", s->name.c_str(), err.c_str());
        return 1;
      }
    }
    for (uint64_t n : per)
      std::printf(" %llu", (unsigned long long)n);
    std::printf("\n");
    // After the node form: the budget is a share of the bytes of the form rendered.
    if (useGrid && gridBudget > 0.0)
      rbf::sparsifySkipGrid(s->tree, rbf::skipGridBudgetBytes(s->tree, gridBudget));
    if (useGrid)
      std::printf("%s: skip grid %.1f KiB (%d sparse depths)\n", s->name.c_str(),
        rbf::skipGridWords(s->tree.skipGrid.data(), s->tree.skipGridDepth,
          s->tree.skipGridSparse) * 2.0 / 1024, s->tree.skipGridSparse);
  }

  std::vector<Row> rows;
  for (size_t si = 0; si < scenes.size(); ++si)
  {
    const Scene& s = *scenes[si];
    rbf::CudaRenderContext gpu; // one per scene: each octree goes up once
    const uint64_t version = si + 1;
#if RBF_BENCH_HAVE_ANCHOR
    rbfbench::RawTextureCaster caster;
    const bool anchor = useCuda && s.head && !anchorPath.empty() &&
      loadAnchor(caster, anchorPath, anchorDims, anchorKind, s.tree);
#endif
    for (int size : sizes)
    {
      AnchorFrame af;
#if RBF_BENCH_HAVE_ANCHOR
      if (anchor)
      {
        std::unique_ptr<rbf::RenderParams> ap(new rbf::RenderParams);
        setupFrame(*ap, s, size, 4, 0, mip);
        if (mip || !renderAnchor(caster, *ap, reps, &af))
          af = AnchorFrame();
      }
#endif
      for (int lod : lods)
      {
        uint64_t samples = 0;
        for (int blend : blends)
        {
          std::unique_ptr<rbf::RenderParams> p(new rbf::RenderParams);
          setupFrame(*p, s, size, blend, lod, mip);
          if (!samples)
            samples = latticeSamples(*p);
          if (doCensus && blend == 4)
            census(*p, s.name.c_str());
          std::vector<uint8_t> img(4 * size_t(size) * size), cpuImg(img.size());
          std::vector<float> depth(size_t(size) * size);
          p->rgba8Out = img.data();
          p->depthOut = depth.data();
          std::string err;
          rbf::CudaRenderStats st;
          std::vector<double> kernel, frame;
          bool ok = true;
          for (int r = 0; r < reps + 2 && ok && useCuda; ++r)
          {
            ok = rbf::cudaRender(*p, gpu, version, &err, &st);
            if (r >= 2)
            {
              kernel.push_back(st.kernelMs);
              frame.push_back(st.totalMs);
            }
          }
          if (!ok)
          {
            std::fprintf(stderr, "CUDA render failed: %s\n", err.c_str());
            return 1;
          }
          Row row{ s.name, size, blend, lod, median(kernel), median(frame), -1, samples, st.kernel, -1,
            -1, -1, { af.ms[0], af.ms[1] }, af.image.empty() ? -1 : psnrRGB(img, af.image) };
          // "targets": every 512^2 frame and the two 1024^2 target frames (4-sample, no LOD).
          bool cpu = cpuMode == "all" || (cpuMode == "512" && size <= 512) ||
            (cpuMode == "targets" && (size <= 512 || (blend == 4 && lod == 0)));
          if (cpu)
          {
            p->rgba8Out = cpuImg.data();
            Clock::time_point t0 = Clock::now();
            if (!rbf::render(*p, rbf::Backend::CPU, nullptr, &err))
            {
              std::fprintf(stderr, "CPU render failed: %s\n", err.c_str());
              return 1;
            }
            row.cpu = msSince(t0);
            double m = 0, s2 = 0, over = 0;
            if (!useCuda)
              img = cpuImg; // --no-cuda: nothing to compare
            for (size_t i = 0; i < img.size(); ++i)
            {
              double d = std::fabs(double(img[i]) - cpuImg[i]);
              m = std::max(m, d);
              s2 += d * d;
              over += d > 2;
            }
            row.maxDiff = m;
            row.rmse8 = std::sqrt(s2 / img.size());
            row.over2 = 100.0 * over / img.size();
          }
          if (!imageDir.empty() && blend == 4 && lod == 0 && size == sizes.front())
          {
            std::string path = imageDir + "/" + (s.head ? "head" : "synth") + "-" + std::to_string(size) + ".ppm";
            writePPM(path, useCuda ? img : cpuImg, size, size);
          }
          // FNV-1a of the CUDA image and depth: two runs (e.g. two builds) that print the
          // same hash made the same bytes.
          uint64_t hash = 1469598103934665603ull;
          auto mix = [&hash](const void* data, size_t n) {
            const unsigned char* c = static_cast<const unsigned char*>(data);
            for (size_t i = 0; i < n; ++i)
              hash = (hash ^ c[i]) * 1099511628211ull;
          };
          mix(img.data(), img.size());
          mix(depth.data(), depth.size() * sizeof(float));
          std::printf("  %s %d^2 blend %d LOD %d: CUDA %.3f ms (frame %.3f ms)%s, %s, image %016llx\n",
            s.name.c_str(), size, blend, lod, row.cudaKernel, row.cudaFrame,
            row.cpu >= 0 ? (", CPU " + std::to_string(row.cpu) + " ms").c_str() : "",
            st.wavefrontSamples > 0 ? ("wavefront " + std::to_string(st.wavefrontSamples)).c_str()
                                    : "per pixel",
            static_cast<unsigned long long>(hash));
          std::fflush(stdout);
          rows.push_back(row);
        }
      }
    }
    if (useCuda)
      std::printf("%s: device bytes of the octree %.1f MiB (%zu bytes; frame buffers apart: "
                  "%.1f MiB)\n",
        s.name.c_str(), gpu.octreeDeviceBytes() / 1048576.0, gpu.octreeDeviceBytes(),
        (gpu.deviceBytes() - gpu.octreeDeviceBytes()) / 1048576.0);
  }

  std::printf("\n| scene | image | blend | LOD | CUDA kernel ms | CUDA frame ms | CPU ms (%d thr) | CPU/CUDA | "
              "lattice Msamples | Gsamples/s (kernel) | regs | block | occupancy | vs CPU: 8-bit max / RMSE / %% > 2 |\n",
    omp_get_max_threads());
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  std::FILE* csv = csvPath.empty() ? nullptr : std::fopen(csvPath.c_str(), "w");
  if (csv)
    std::fprintf(csv, "scene,image,blend,lod,cuda_kernel_ms,cuda_frame_ms,cpu_ms,lattice_samples,regs,block,blocks_per_sm\n");
  for (const Row& r : rows)
  {
    double occ = r.ks.blockSize > 0 ? 100.0 * r.ks.activeBlocksPerSM * r.ks.blockSize / 2048.0 : 0;
    char cpu[32] = "-", ratio[32] = "-", diff[64] = "-";
    if (r.cpu >= 0)
    {
      std::snprintf(cpu, sizeof cpu, "%.1f", r.cpu);
      if (useCuda)
      {
        std::snprintf(ratio, sizeof ratio, "%.0fx", r.cpu / r.cudaKernel);
        std::snprintf(diff, sizeof diff, "%.0f / %.3f / %.3f%%", r.maxDiff, r.rmse8, r.over2);
      }
    }
    std::printf("| %s | %d^2 | %d | %s | %.3f | %.3f | %s | %s | %.1f | %.1f | %d | %d | %.0f%% | %s |\n",
      r.scene.c_str(), r.size, r.blend, r.lod ? "on" : "off", r.cudaKernel, r.cudaFrame, cpu, ratio,
      r.samples / 1e6, r.samples / (r.cudaKernel * 1e-3) / 1e9, r.ks.registers, r.ks.blockSize, occ, diff);
    if (csv)
      std::fprintf(csv, "%s,%d,%d,%d,%.4f,%.4f,%.2f,%llu,%d,%d,%d\n", r.scene.c_str(), r.size, r.blend, r.lod,
        r.cudaKernel, r.cudaFrame, r.cpu, (unsigned long long)r.samples, r.ks.registers, r.ks.blockSize,
        r.ks.activeBlocksPerSM);
  }
  if (csv)
    std::fclose(csv);
  printAnchorTable(rows);
  return 0;
}
