// SPDX-License-Identifier: BSD-3-Clause
// The single-source ray-cast kernel of the paper's section 4: one function castRay() that
// the CPU backend (OpenMP loop over pixels, RenderCPU.cxx) and the CUDA backend (one thread
// per pixel) both call with the same RenderParams. VTK-free, pointer-free POD parameters
// apart from the node buffer and the per-pixel input/output arrays, which each backend points
// at its own memory (host or device).
#pragma once

#include "rbf/Evaluate.h"
#include "rbf/TransferFunction.h"

namespace rbf
{

enum class BlendMode : int32_t
{
  Composite = 0,
  MaximumIntensity = 1,
  MinimumIntensity = 2,
  Isosurface = 3
};

constexpr int MaxClipPlanes = 6;
constexpr int MaxIsoValues = 8;
/// Entries of the gradient-opacity table (RenderParams::gradientOpacityTable).
constexpr int GradientTableSize = 256;

/**
 * Everything one frame needs. Layout rule: fields are only ever appended (the CUDA
 * backend copies this struct as-is).
 *
 * Rays. For pixel (x, y) (row 0 at the bottom, VTK's convention) let p = (x + 0.5, y + 0.5):
 *   start(p) = rayOrigin + p.x * rayOriginDx + p.y * rayOriginDy       (octree space)
 *   span(p)  = rayDir    + p.x * rayDirDx    + p.y * rayDirDy          (octree space)
 * The ray runs from start (the near clipping plane) to start + span (the far plane); both are
 * affine in p for perspective and parallel projections alike, so one formula serves both.
 * Distances along the ray (t, sampleDistance, LOD distance, depth limit/output) are WORLD
 * units measured from the start: the kernel divides span by its world length, which needs
 * octreeScale (du/dworld per axis, the diagonal of the world-to-octree map).
 */
struct RenderParams
{
  OctreeView tree;
  int32_t width, height;

  Vec3 rayOrigin, rayOriginDx, rayOriginDy;
  Vec3 rayDir, rayDirDx, rayDirDy;
  Vec3 octreeScale; // du / dworld per axis (> 0)

  /// The data region in octree space: sample centres of the input, [0.5/N, (dims-0.5)/N].
  Vec3 volumeLo, volumeHi;

  float sampleDistance; // world units, > 0
  int32_t blend;        // 1, 4 or 8
  int32_t maxLevel;     // deepest depth evaluated (>= levels: all)

  BlendMode blendMode;
  int32_t isoCount; // Isosurface: number of isoValues used
  float isoValues[MaxIsoValues];

  /// Colour and opacity per sample step (composite/isosurface: opacity corrected for
  /// sampleDistance; MIP/MinIP: raw).
  TransferTable tf;

  int32_t shade;
  float ambient, diffuse, specular, specularPower;
  Vec3 lightDirection; // world, unit, pointing from the surface towards the light

  /// Composite: stop when the accumulated opacity reaches this (> 1 disables).
  float earlyTermination;

  /// Empty-space skipping by node bounds against [visibleLo, visibleHi] (composite), the
  /// running extremum (MIP/MinIP) or the iso values (isosurface). Never changes the image.
  int32_t skipEmpty;
  float visibleLo, visibleHi;

  /// View-dependent level of detail (paper 4.2): every lodDistance (world) travelled inside
  /// the volume the maximum depth drops by one level and the step doubles, at most
  /// lodMaxReduction times and never below depth lodMinLevel.
  int32_t lod;
  float lodDistance;
  int32_t lodMaxReduction;
  int32_t lodMinLevel;

  /// Jitter of the sample grid per pixel (against wood-grain), in [0, 1) steps.
  int32_t jitter;
  uint32_t jitterSeed;

  /// vtkVolumeMapper cropping: planes (xmin, xmax, ymin, ymax, zmin, zmax) in octree space
  /// and the 27-bit region mask (bit of region x + 3y + 9z, 0 = below the min plane).
  int32_t cropping;
  uint32_t croppingFlags;
  float croppingPlanes[6];

  /// Clipping planes in octree space: a point u is kept when dot(n, u) + d >= 0,
  /// clipPlanes[i] = (n.x, n.y, n.z, d).
  int32_t clipCount;
  float clipPlanes[MaxClipPlanes][4];

  /// Optional per-pixel ray end (world distance from the ray start, e.g. opaque geometry
  /// from the z-buffer); null = none.
  const float* depthLimit;

  /// Outputs (any may be null): premultiplied RGBA, 4 per pixel, row-major from the bottom
  /// row; depthOut = world distance of the first sample that contributed (composite,
  /// isosurface) or of the extremum (MIP/MinIP), -1 when nothing did.
  float* rgbaOut;
  uint8_t* rgba8Out;
  float* depthOut;

  /// Gradient opacity (vtkVolumeProperty's; composite only, as in VTK's ray casters): a
  /// sample's opacity is multiplied by gradientOpacityTable, linear between entries and
  /// clamped at its ends, at entry |grad s| * gradientScale, grad s the analytic gradient in
  /// data coordinates. The mapper sets gradientScale so that the table's abscissa is VTK's
  /// gradient magnitude (scalar units per average voxel spacing). Entries in [0, 1]; 0 = off.
  /// Last in the struct: scene records made before it load with it off.
  int32_t gradientOpacity;
  float gradientScale;
  float gradientOpacityTable[GradientTableSize];
};

namespace detail
{

RBF_HOSTDEV RBF_INLINE float hashToUnit(uint32_t x, uint32_t y, uint32_t seed)
{
  uint32_t h = x * 0x8da6b343u ^ y * 0xd8163841u ^ seed * 0xcb1ab31fu;
  h ^= h >> 16;
  h *= 0x7feb352du;
  h ^= h >> 15;
  h *= 0x846ca68bu;
  h ^= h >> 16;
  return static_cast<float>(h >> 8) * (1.0f / 16777216.0f);
}

RBF_HOSTDEV RBF_INLINE float vlength(Vec3 v) { return sqrtRn(dot(v, v)); }

/// Intersect [*t0, *t1] with the slab lo <= o + t d <= hi on every axis.
RBF_HOSTDEV RBF_INLINE void clipToBox(Vec3 o, Vec3 d, Vec3 lo, Vec3 hi, float* t0, float* t1)
{
  for (int a = 0; a < 3; ++a)
  {
    float oa = get(o, a), da = get(d, a), la = get(lo, a), ha = get(hi, a);
    if (da == 0.0f)
    {
      if (oa < la || oa > ha)
      {
        *t1 = -1.0f;
        *t0 = 0.0f;
        return;
      }
      continue;
    }
    float inv = divRn(1.0f, da);
    float ta = (la - oa) * inv, tb = (ha - oa) * inv;
    if (ta > tb)
    {
      float s = ta;
      ta = tb;
      tb = s;
    }
    if (ta > *t0)
      *t0 = ta;
    if (tb < *t1)
      *t1 = tb;
  }
}

/// Distance along the ray from u (inside the cell) to the exit of the depth-d cell c.
RBF_HOSTDEV RBF_INLINE float cellExit(Vec3 u, Vec3 d, const int c[3], int depth)
{
  float size = divRn(1.0f, static_cast<float>(1 << depth));
  float best = 3.0e38f;
  for (int a = 0; a < 3; ++a)
  {
    float da = get(d, a);
    if (da == 0.0f)
      continue;
    // mulRn: fused into the subtraction by nvcc, the face would move by an ulp on the GPU.
    float face = mulRn(da > 0.0f ? static_cast<float>(c[a] + 1) : static_cast<float>(c[a]), size);
    float ta = divRn(face - get(u, a), da);
    if (ta < best)
      best = ta;
  }
  return best < 0.0f ? 0.0f : best;
}

/// Is u inside a visible cropping region?
RBF_HOSTDEV RBF_INLINE bool cropVisible(const RenderParams& p, Vec3 u)
{
  int idx = 0, mul = 1;
  for (int a = 0; a < 3; ++a)
  {
    float v = get(u, a);
    int r = v < p.croppingPlanes[2 * a] ? 0 : (v > p.croppingPlanes[2 * a + 1] ? 2 : 1);
    idx += r * mul;
    mul *= 3;
  }
  return (p.croppingFlags >> idx) & 1u;
}

/// LOD reduction (levels dropped) at distance t.
RBF_HOSTDEV RBF_INLINE int lodReduction(const RenderParams& p, float t, float tEntry)
{
  if (!p.lod || !(p.lodDistance > 0.0f))
    return 0;
  // addRn: t is usually a product, which nvcc would fuse with the subtraction; a one-ulp
  // difference at a whole-number distance flips the reduction and the sample lattice.
  float r = divRn(addRn(t, -tEntry), p.lodDistance);
  if (!(r > 0.0f))
    return 0;
  int ri = r >= static_cast<float>(p.lodMaxReduction) ? p.lodMaxReduction : static_cast<int>(r);
  return ri < 0 ? 0 : (ri > 20 ? 20 : ri);
}

/**
 * The sample lattice with LOD: sample k (at t = (k + jitter) * step) is taken when k is a
 * multiple of 2^r(t_k). r grows with t, so this set depends only on positions: whichever
 * sample the march (or an empty-space jump) starts from, the next member is the same. Each
 * member stands for the base steps up to the next member (the paper's integer step ratio),
 * so jumps over empty space never change the image, with or without LOD.
 */
RBF_HOSTDEV RBF_INLINE int nextMember(
  const RenderParams& p, int c, float jit, float tEntry)
{
  for (int guard = 0; guard < 32; ++guard)
  {
    int r = lodReduction(p, (static_cast<float>(c) + jit) * p.sampleDistance, tEntry);
    int m = (1 << r) - 1;
    int up = (c + m) & ~m;
    if (up == c)
      return c;
    c = up;
  }
  return c;
}

/// Depth a sample at t evaluates with: the octree's (or maxLevel's) minus the LOD reduction,
/// not below lodMinLevel once reduced. Never increases along the ray.
RBF_HOSTDEV RBF_INLINE int sampleLevel(const RenderParams& p, float t, float tEntry, int depthMax)
{
  int red = lodReduction(p, t, tEntry);
  int level = depthMax - red;
  if (level < p.lodMinLevel && red > 0)
    level = p.lodMinLevel < depthMax ? p.lodMinLevel : depthMax;
  return level;
}

struct RayShade
{
  Vec3 viewWorld; // unit, towards the eye
};

/// Phong shading with two-sided lighting (VTK's default for volumes) of colour c.
RBF_HOSTDEV RBF_INLINE void shadeColor(const RenderParams& p, Vec3 gradOct, Vec3 view, float* r,
  float* g, float* b)
{
  Vec3 n = make_vec3(gradOct.x * p.octreeScale.x, gradOct.y * p.octreeScale.y,
    gradOct.z * p.octreeScale.z);
  float len = vlength(n);
  float kd = 0.0f, ks = 0.0f;
  if (len > 0.0f)
  {
    n = n * (1.0f / len);
    float nl = dot(n, p.lightDirection);
    kd = fabsf(nl);
    Vec3 h = p.lightDirection + view;
    float hl = vlength(h);
    if (hl > 0.0f && p.specular > 0.0f)
    {
      float nh = fabsf(dot(n, h)) / hl;
      ks = powf(nh, p.specularPower);
    }
  }
  float s = p.ambient + p.diffuse * kd;
  float sp = p.specular * ks;
  *r = *r * s + sp;
  *g = *g * s + sp;
  *b = *b * s + sp;
  *r = *r > 1.0f ? 1.0f : *r;
  *g = *g > 1.0f ? 1.0f : *g;
  *b = *b > 1.0f ? 1.0f : *b;
}

/// The gradient-opacity factor of a sample whose octree-space gradient is gradOct.
RBF_HOSTDEV RBF_INLINE float gradientOpacityFactor(const RenderParams& p, Vec3 gradOct)
{
  Vec3 n = make_vec3(gradOct.x * p.octreeScale.x, gradOct.y * p.octreeScale.y,
    gradOct.z * p.octreeScale.z);
  float x = vlength(n) * p.gradientScale;
  if (!(x > 0.0f)) // also catches NaN
    x = 0.0f;
  if (x > static_cast<float>(GradientTableSize - 1))
    x = static_cast<float>(GradientTableSize - 1);
  int i = static_cast<int>(x);
  if (i > GradientTableSize - 2)
    i = GradientTableSize - 2;
  const float f = x - static_cast<float>(i);
  const float* e = p.gradientOpacityTable + i;
  return e[0] + f * (e[1] - e[0]);
}

/// Shallowest node on the path to u, at most maxLevel deep, whose bounds make it skippable by
/// pred; returns its depth (and cell) or -1. Descends by location code like rbf::locate.
/// A node's bounds hold for F truncated at its own depth or deeper (rbf::nodeBounds), so
/// the caller may skip its cell only where every sample in it uses at least that depth.
template <typename Pred>
RBF_HOSTDEV RBF_INLINE int skippableCell(const OctreeView& tree, Vec3 u, int cell[3], Pred pred,
  int maxLevel, int* deepest = nullptr)
{
  float px = clamp01(u.x), py = clamp01(u.y), pz = clamp01(u.z);
  uint32_t node = 0;
  const int depthLimit = maxLevel < tree.levels - 1 ? maxLevel : tree.levels - 1;
  for (int d = 0; d <= depthLimit; ++d)
  {
    const int res = 1 << d;
    int c[3];
    c[0] = static_cast<int>(floorf(px * res));
    c[1] = static_cast<int>(floorf(py * res));
    c[2] = static_cast<int>(floorf(pz * res));
    for (int a = 0; a < 3; ++a)
      c[a] = c[a] < 0 ? 0 : (c[a] > res - 1 ? res - 1 : c[a]);
    if (d > 0)
    {
      uint32_t first = tree.nodes[node].firstChild;
      if (first == 0)
        return -1;
      node = first + static_cast<uint32_t>((c[0] & 1) | ((c[1] & 1) << 1) | ((c[2] & 1) << 2));
    }
    cell[0] = c[0];
    cell[1] = c[1];
    cell[2] = c[2];
    if (deepest)
      *deepest = d;
    float lo, hi;
    nodeBounds(tree, node, &lo, &hi);
    if (pred(lo, hi))
      return d;
  }
  return -1;
}

/// Whether cell c of the skip grid of depth d (1..tree.skipGridDepth) is skippable by pred.
template <typename Pred>
RBF_HOSTDEV RBF_INLINE bool gridCellSkippable(
  const OctreeView& tree, int d, const int c[3], Pred pred)
{
  const int res = 1 << d;
  const uint32_t q =
    tree.skipGrid[skipGridOffset(d) + (static_cast<size_t>(c[2]) * res + c[1]) * res + c[0]];
  const float lo = tree.boundLo + static_cast<float>(q & 0xFFFFu) * tree.boundScale;
  const float hi = tree.boundLo + static_cast<float>(q >> 16) * tree.boundScale;
  return pred(lo, hi);
}

/**
 * The cell at u of the skip grid of depth d (1..tree.skipGridDepth; OctreeView::skipGrid)
 * and whether its bound makes it skippable by pred. Holds for samples whose level is at
 * least d, as the node bounds do for theirs.
 */
template <typename Pred>
RBF_HOSTDEV RBF_INLINE bool gridSkippable(
  const OctreeView& tree, int d, Vec3 u, int cell[3], Pred pred)
{
  const int res = 1 << d;
  const float pu[3] = { clamp01(u.x), clamp01(u.y), clamp01(u.z) };
  for (int a = 0; a < 3; ++a)
  {
    const int c = static_cast<int>(floorf(pu[a] * static_cast<float>(res)));
    cell[a] = c < 0 ? 0 : (c > res - 1 ? res - 1 : c);
  }
  return gridCellSkippable(tree, d, cell, pred);
}

/// Distance to the exit of u's cell in the skip grid of depth d = min(the sample's level,
/// the finest grid's depth) when that grid lets the ray jump it: the exit's level reaches d
/// too (levels only fall along the ray, so every skipped sample's does) and the cell's
/// bound satisfies pred; else -1.
template <typename Pred>
RBF_HOSTDEV RBF_INLINE float gridJump(const RenderParams& p, Vec3 u, Vec3 dir, float t,
  float tEntry, int depthMax, Pred pred)
{
  if (!p.tree.skipGrid)
    return -1.0f;
  const int level = sampleLevel(p, t, tEntry, depthMax);
  const int g = level < p.tree.skipGridDepth ? level : p.tree.skipGridDepth;
  int cell[3];
  if (g < 1 || !gridSkippable(p.tree, g, u, cell, pred))
    return -1.0f;
  // Climb to the coarsest skippable cell on u's path: air inside a shallow leaf is one
  // jump, not one per finest cell (every grid holds for levels >= its depth, and a coarser
  // cell's exit is never nearer).
  int d = g;
  while (d > 1)
  {
    const int c[3] = { cell[0] >> 1, cell[1] >> 1, cell[2] >> 1 };
    if (!gridCellSkippable(p.tree, d - 1, c, pred))
      break;
    cell[0] = c[0];
    cell[1] = c[1];
    cell[2] = c[2];
    --d;
  }
  const float te = t + cellExit(u, dir, cell, d);
  return sampleLevel(p, te, tEntry, depthMax) >= d ? te : -1.0f;
}

/// Where the march resumes after jumping a cell whose exit is at te: the first lattice
/// member after k from a hair before the exit (a sample that rounds onto the face is still
/// evaluated).
RBF_HOSTDEV RBF_INLINE int memberAfterExit(const RenderParams& p, float te, int k, float jit, float tEntry)
{
  const float step = p.sampleDistance;
  int kn = static_cast<int>(floorf(divRn(te - mulRn(1e-4f, step), step) - jit)) + 1;
  kn = kn > k + 1 ? kn : k + 1;
  return nextMember(p, kn, jit, tEntry);
}

/**
 * The last lattice member before kn, walking from member k (whose successor is next); k
 * when next >= kn. The same member as stepping nextMember from next, without visiting
 * each: the reduction never falls along the ray (float arithmetic is monotone), so once
 * the member c and kn - 1 have the same reduction r, every sample between has r and the
 * members there are the multiples of 2^r. Without LOD that is the first step; a skipped
 * cell holds many samples, and stepping through them one nextMember (a division) each was
 * half of the isosurface caster's own time with LOD (R-M iso frame: about 10 %).
 */
RBF_HOSTDEV RBF_INLINE int lastMemberBefore(
  const RenderParams& p, int kn, int k, int next, float jit, float tEntry)
{
  const float step = p.sampleDistance;
  const int rEnd = lodReduction(p, (static_cast<float>(kn - 1) + jit) * step, tEntry);
  int last = k, c = next;
  while (c < kn)
  {
    const int r = lodReduction(p, (static_cast<float>(c) + jit) * step, tEntry);
    if (r == rEnd)
      return (kn - 1) & ~((1 << r) - 1);
    last = c;
    c = nextMember(p, c + 1, jit, tEntry);
  }
  return last;
}

/// Which per-ray evaluator castRay uses: the plain evaluator at every sample, or through a
/// SlotCache (node indices only, or node indices and NodeTerm constants). All three give
/// the same image bit for bit; they differ in speed and per-ray memory.
enum RayCacheMode : int
{
  RayCacheNone = 0,
  RayCacheNodes = 1,
  RayCacheTerms = 2
};

/// The evaluator of one ray: evaluateBlend and the skip test's descent, optionally sharing
/// one SlotCache (the skip test reads the own-cell path of the same descent).
template <int Blend, int Mode>
struct RayEval
{
  SlotCache<Blend, Mode == RayCacheTerms> cache;
  RBF_HOSTDEV void reset() { cache.reset(); }
  RBF_HOSTDEV float value(
    const OctreeView& tree, Vec3 u, int level, Vec3* grad, TailCull* cull = nullptr)
  {
    return evaluateBlendCached<Blend>(tree, u, level, grad, cache, cull);
  }
  /// skippableCell through the cache (same result).
  template <typename Pred>
  RBF_HOSTDEV int skippable(const OctreeView& tree, Vec3 u, int cell[3], Pred pred,
    int maxLevel, int* deepest = nullptr)
  {
    if (tree.levels > SlotCache<Blend, Mode == RayCacheTerms>::MaxDepth)
      return skippableCell(tree, u, cell, pred, maxLevel, deepest);
    const int depthLimit = maxLevel < tree.levels - 1 ? maxLevel : tree.levels - 1;
    if (depthLimit < 0) // as skippableCell: nothing descended, nothing written
      return -1;
    const int n = cache.update(tree, clamp01(u.x), clamp01(u.y), clamp01(u.z), depthLimit);
    const int L = tree.levels;
    for (int d = 0; d < n; ++d)
    {
      const uint32_t node = cache.node[d][0];
      if (node == NoNode)
        return -1;
      cell[0] = cache.key[0] >> (L - d);
      cell[1] = cache.key[1] >> (L - d);
      cell[2] = cache.key[2] >> (L - d);
      if (deepest)
        *deepest = d;
      float lo, hi;
      nodeBounds(tree, node, &lo, &hi);
      if (pred(lo, hi))
        return d;
    }
    return -1;
  }
};

template <int Blend>
struct RayEval<Blend, RayCacheNone>
{
  RBF_HOSTDEV void reset() {}
  RBF_HOSTDEV float value(
    const OctreeView& tree, Vec3 u, int level, Vec3* grad, TailCull* cull = nullptr)
  {
    return evaluateBlend<Blend>(tree, u, level, grad, cull);
  }
  template <typename Pred>
  RBF_HOSTDEV int skippable(const OctreeView& tree, Vec3 u, int cell[3], Pred pred,
    int maxLevel, int* deepest = nullptr)
  {
    return skippableCell(tree, u, cell, pred, maxLevel, deepest);
  }
};

struct CompositeSkip
{
  float lo, hi;
  RBF_HOSTDEV bool operator()(float a, float b) const { return b < lo || a > hi; }
};
struct MaxSkip
{
  float cur;
  RBF_HOSTDEV bool operator()(float, float b) const { return b <= cur; }
};
struct MinSkip
{
  float cur;
  RBF_HOSTDEV bool operator()(float a, float) const { return a >= cur; }
};
struct IsoSkip
{
  const float* iso;
  int n;
  RBF_HOSTDEV bool operator()(float a, float b) const
  {
    for (int i = 0; i < n; ++i)
      if (iso[i] >= a && iso[i] <= b)
        return false;
    return true;
  }
};

RBF_HOSTDEV RBF_INLINE void writePixel(
  const RenderParams& p, int idx, float r, float g, float b, float a, float depth)
{
  if (p.rgbaOut)
  {
    float* o = p.rgbaOut + 4 * static_cast<size_t>(idx);
    o[0] = r;
    o[1] = g;
    o[2] = b;
    o[3] = a;
  }
  if (p.rgba8Out)
  {
    uint8_t* o = p.rgba8Out + 4 * static_cast<size_t>(idx);
    float c[4] = { r, g, b, a };
    for (int i = 0; i < 4; ++i)
    {
      float v = c[i] * 255.0f + 0.5f;
      v = v < 0.0f ? 0.0f : (v > 255.0f ? 255.0f : v);
      o[i] = static_cast<uint8_t>(v);
    }
  }
  if (p.depthOut)
    p.depthOut[idx] = depth;
}

/// Where the sample lattice of one ray starts and ends.
struct RaySetup
{
  Vec3 start, dir; // octree space; dir advances one WORLD unit per unit of t
  Vec3 viewWorld;  // unit world vector towards the eye
  float t0, t1;    // world distances from start
  float jit;       // lattice offset in steps
};

RBF_HOSTDEV RBF_INLINE bool setupRay(const RenderParams& p, int x, int y, RaySetup* s)
{
  float fx = static_cast<float>(x) + 0.5f, fy = static_cast<float>(y) + 0.5f;
  Vec3 o = p.rayOrigin + fx * p.rayOriginDx + fy * p.rayOriginDy;
  Vec3 d = p.rayDir + fx * p.rayDirDx + fy * p.rayDirDy;
  Vec3 dw = make_vec3(divRn(d.x, p.octreeScale.x), divRn(d.y, p.octreeScale.y),
    divRn(d.z, p.octreeScale.z));
  float len = vlength(dw);
  if (!(len > 0.0f) || !(p.sampleDistance > 0.0f))
    return false;
  s->start = o;
  s->dir = d * divRn(1.0f, len);
  s->viewWorld = dw * divRn(-1.0f, len);
  float t0 = 0.0f, t1 = len;
  if (p.depthLimit)
  {
    float lim = p.depthLimit[static_cast<size_t>(y) * p.width + x];
    if (lim < t1)
      t1 = lim;
  }
  clipToBox(o, s->dir, p.volumeLo, p.volumeHi, &t0, &t1);
  for (int i = 0; i < p.clipCount && i < MaxClipPlanes && t0 <= t1; ++i)
  {
    Vec3 n = make_vec3(p.clipPlanes[i][0], p.clipPlanes[i][1], p.clipPlanes[i][2]);
    float dn = dot(n, s->dir);
    float f0 = dot(n, o) + p.clipPlanes[i][3]; // value at t = 0
    if (dn == 0.0f)
    {
      if (f0 < 0.0f)
        t1 = -1.0f;
      continue;
    }
    float tc = divRn(-f0, dn);
    if (dn > 0.0f)
      t0 = tc > t0 ? tc : t0;
    else
      t1 = tc < t1 ? tc : t1;
  }
  if (!(t0 <= t1))
    return false;
  s->t0 = t0;
  s->t1 = t1;
  s->jit = p.jitter ? hashToUnit(static_cast<uint32_t>(x), static_cast<uint32_t>(y), p.jitterSeed) : 0.0f;
  return true;
}

/// Where a composite march stands between two visited samples: all a ray caster that stops
/// the march and resumes it later (the CUDA wavefront, Core/cuda/CudaWavefront.cu) keeps.
struct CompositeMarch
{
  int k;             // the next lattice index the march considers
  float noSkipUntil; // the node skip test cannot succeed before this t (see the march)
  bool jumped;       // an empty-space jump since the last visited sample
};

RBF_HOSTDEV RBF_INLINE CompositeMarch compositeMarchStart(const RenderParams& p, const RaySetup& s)
{
  CompositeMarch m;
  const int k = static_cast<int>(ceilf(divRn(s.t0, p.sampleDistance) - s.jit));
  m.k = nextMember(p, k, s.jit, s.t0);
  m.noSkipUntil = -1.0f;
  m.jumped = false;
  return m;
}

/**
 * The composite march of one ray from m.k on: empty-space skipping (skip grid, node bounds)
 * and cropping decide which lattice samples are visited, and each one is handed to
 * visit(u, t, k, next, level, afterJump), which returns false to stop the march (then m.k =
 * next: a later call resumes with the following sample). k..next-1 are the base steps the
 * sample stands for (LOD's integer step ratio); afterJump: an empty-space jump came since the
 * previous visited sample. Returns true when the ray's end was reached. Which samples are
 * visited depends on positions and bounds only, never on what visit computed.
 */
template <int Blend, int Mode, typename Visit>
RBF_HOSTDEV RBF_INLINE bool marchComposite(const RenderParams& p, const RaySetup& s,
  RayEval<Blend, Mode>& ev, CompositeMarch& m, Visit&& visit)
{
  const float step = p.sampleDistance;
  const int depthMax = p.maxLevel < p.tree.levels - 1 ? p.maxLevel : p.tree.levels - 1;
  CompositeSkip skip;
  skip.lo = p.visibleLo;
  skip.hi = p.visibleHi;
  int k = m.k;
  while (true)
  {
    float t = (static_cast<float>(k) + s.jit) * step;
    if (t > s.t1)
    {
      m.k = k;
      return true;
    }
    Vec3 u = s.start + t * s.dir;
    if (p.skipEmpty)
    {
      // The skip grid first (one load): finer than the node cells where the octree stops
      // early, e.g. the air next to a surface inside a coarse leaf.
      const float tg = gridJump(p, u, s.dir, t, s.t0, depthMax, skip);
      if (tg >= 0.0f)
      {
        k = memberAfterExit(p, tg, k, s.jit, s.t0);
        m.jumped = true;
        continue;
      }
    }
    // The skip test depends only on the cells on the sample's path: after a failed test it
    // cannot succeed before the deepest of those cells is left.
    if (p.skipEmpty && t >= m.noSkipUntil)
    {
      int cell[3], deepest = 0;
      int d = ev.skippable(p.tree, u, cell, skip, sampleLevel(p, t, s.t0, depthMax), &deepest);
      if (d < 0)
        m.noSkipUntil = t + cellExit(u, s.dir, cell, deepest) - mulRn(1e-4f, step);
      else
      {
        float te = t + cellExit(u, s.dir, cell, d);
        // Levels only fall along the ray: if the exit's is still >= d, so is every skipped one.
        if (sampleLevel(p, te, s.t0, depthMax) >= d)
        {
          k = memberAfterExit(p, te, k, s.jit, s.t0);
          m.jumped = true;
          continue;
        }
      }
    }
    int next = nextMember(p, k + 1, s.jit, s.t0);
    if (!p.cropping || cropVisible(p, u))
    {
      const bool afterJump = m.jumped;
      m.jumped = false;
      if (!visit(u, t, k, next, sampleLevel(p, t, s.t0, depthMax), afterJump))
      {
        m.k = next;
        return false;
      }
    }
    k = next;
  }
}

/**
 * Opacity of the composite sample at u (0: transparent) and, where it is not 0, its colour,
 * shaded with the analytic gradient when the property shades. withGrad: evaluate value and
 * gradient in one pass (worth it where the sample likely contributes); else the value alone,
 * which may stop early on the tail bounds, and the gradient only if the sample is visible.
 * The value is the same bits either way.
 */
template <int Blend, int Mode>
RBF_HOSTDEV RBF_INLINE float shadeCompositeSample(const RenderParams& p, RayEval<Blend, Mode>& ev,
  Vec3 u, int level, Vec3 view, bool withGrad, float* r, float* g, float* b)
{
  Vec3 grad;
  const bool needGrad = p.shade || p.gradientOpacity;
  withGrad = withGrad && needGrad;
  // A value-only evaluation may stop once the sample is known to be invisible (the tail
  // bounds; with skipping only, so that skipping off evaluates everything). Gradient
  // opacity only lowers the opacity (its table is in [0, 1]): the scalar test stays exact.
  TailCull cull{ p.visibleLo, p.visibleHi, false };
  float v = ev.value(p.tree, u, level, withGrad ? &grad : nullptr,
    p.skipEmpty && !withGrad ? &cull : nullptr);
  // Opacity and colour from one table position (one division).
  const float pos = cull.culled ? 0.0f : tablePosition(p.tf, v);
  float a = cull.culled ? 0.0f : opacityAt(p.tf, pos);
  if (a > 0.0f)
  {
    if (needGrad && !withGrad)
      ev.value(p.tree, u, level, &grad);
    if (p.gradientOpacity)
    {
      a *= gradientOpacityFactor(p, grad);
      if (!(a > 0.0f))
        return 0.0f;
    }
    colorAt(p.tf, pos, r, g, b);
    if (p.shade)
      shadeColor(p, grad, view, r, g, b);
  }
  return a;
}

/// A ray's front-to-back composite so far (premultiplied colour, opacity, depth of the first
/// contributing sample or -1).
struct CompositeAccum
{
  float r, g, b, a, depth;
};

/// Composite a visible sample (opacity a > 0) at t standing for base steps k..next-1, once
/// per base step (the paper's integer step ratio); true once the ray may stop.
RBF_HOSTDEV RBF_INLINE bool compositeSample(const RenderParams& p, CompositeAccum& c, float r,
  float g, float b, float a, int k, int next, float t)
{
  if (c.depth < 0.0f)
    c.depth = t;
  for (int i = k; i < next; ++i)
  {
    float w = (1.0f - c.a) * a;
    c.r += w * r;
    c.g += w * g;
    c.b += w * b;
    c.a += w;
  }
  return c.a >= p.earlyTermination;
}

/**
 * The per-ray gradient guess of castRayComposite: the gradient only where the sample likely
 * contributes. After a transparent sample the value alone (most unskipped samples are still
 * transparent), after a contributing one value and gradient in one pass (the next one likely
 * contributes too); a jump over skipped cells starts over. `shade` returns the opacity and,
 * where asked, whether the gradient came with the value (CudaBenchmark --census counts the
 * second evaluations with it).
 */
struct CompositeGradientGuess
{
  bool lastContributed = false;
  template <typename Eval>
  RBF_HOSTDEV RBF_INLINE float shade(const RenderParams& p, Eval& ev, Vec3 u, int level,
    const Vec3& view, bool afterJump, float* r, float* g, float* b, bool* withGradient = nullptr)
  {
    if (afterJump)
      lastContributed = false;
    if (withGradient)
      *withGradient = lastContributed;
    const float a = shadeCompositeSample(p, ev, u, level, view, lastContributed, r, g, b);
    lastContributed = a > 0.0f;
    return a;
  }
};

template <int Blend, int Mode>
RBF_HOSTDEV inline void castRayComposite(const RenderParams& p, int idx, const RaySetup& s)
{
  RayEval<Blend, Mode> ev;
  ev.reset();
  CompositeMarch m = compositeMarchStart(p, s);
  CompositeAccum c{ 0.0f, 0.0f, 0.0f, 0.0f, -1.0f };
  CompositeGradientGuess guess;
  marchComposite(p, s, ev, m, [&](Vec3 u, float t, int k, int next, int level, bool afterJump) {
    float r = 0.0f, g = 0.0f, b = 0.0f;
    const float a = guess.shade(p, ev, u, level, s.viewWorld, afterJump, &r, &g, &b);
    return !(a > 0.0f && compositeSample(p, c, r, g, b, a, k, next, t));
  });
  writePixel(p, idx, c.r, c.g, c.b, c.a, c.depth);
}

template <int Blend, int Mode, bool Max>
RBF_HOSTDEV inline void castRayExtremum(const RenderParams& p, int idx, const RaySetup& s)
{
  RayEval<Blend, Mode> ev;
  ev.reset();
  const float step = p.sampleDistance;
  const int depthMax = p.maxLevel < p.tree.levels - 1 ? p.maxLevel : p.tree.levels - 1;
  float best = Max ? -3.0e38f : 3.0e38f, depth = -1.0f;
  bool any = false;
  int k = static_cast<int>(ceilf(divRn(s.t0, step) - s.jit));
  k = nextMember(p, k, s.jit, s.t0);
  while (true)
  {
    float t = (static_cast<float>(k) + s.jit) * step;
    if (t > s.t1)
      break;
    Vec3 u = s.start + t * s.dir;
    if (p.skipEmpty && any)
    {
      int cell[3], d;
      const int here = sampleLevel(p, t, s.t0, depthMax);
      if (Max)
      {
        MaxSkip m;
        m.cur = best;
        d = ev.skippable(p.tree, u, cell, m, here);
      }
      else
      {
        MinSkip m;
        m.cur = best;
        d = ev.skippable(p.tree, u, cell, m, here);
      }
      if (d >= 0 && sampleLevel(p, t + cellExit(u, s.dir, cell, d), s.t0, depthMax) < d)
        d = -1;
      float te = d >= 0 ? t + cellExit(u, s.dir, cell, d) : -1.0f;
      if (te < 0.0f)
      {
        if (Max)
        {
          MaxSkip m;
          m.cur = best;
          te = gridJump(p, u, s.dir, t, s.t0, depthMax, m);
        }
        else
        {
          MinSkip m;
          m.cur = best;
          te = gridJump(p, u, s.dir, t, s.t0, depthMax, m);
        }
      }
      if (te >= 0.0f)
      {
        k = memberAfterExit(p, te, k, s.jit, s.t0);
        continue;
      }
    }
    int next = nextMember(p, k + 1, s.jit, s.t0);
    if (!p.cropping || cropVisible(p, u))
    {
      int level = sampleLevel(p, t, s.t0, depthMax);
      // Once there is an extremum, a sample known not to beat it stops early (the tail
      // bounds; with skipping only, as for the composite).
      TailCull cull{ Max ? best : -3.0e38f, Max ? 3.0e38f : best, false };
      float v = ev.value(p.tree, u, level, nullptr, p.skipEmpty && any ? &cull : nullptr);
      if (!cull.culled && (Max ? v > best : v < best))
      {
        best = v;
        depth = t;
      }
      any = true;
    }
    k = next;
  }
  if (!any)
  {
    writePixel(p, idx, 0, 0, 0, 0, -1.0f);
    return;
  }
  // Opacity and colour from one table position (one division, the same values).
  const float pos = tablePosition(p.tf, best);
  float a = opacityAt(p.tf, pos), r, g, b;
  colorAt(p.tf, pos, &r, &g, &b);
  writePixel(p, idx, r * a, g * a, b * a, a, depth);
}

template <int Blend, int Mode>
RBF_HOSTDEV inline void castRayIso(const RenderParams& p, int idx, const RaySetup& s)
{
  RayEval<Blend, Mode> ev;
  ev.reset();
  const float step = p.sampleDistance;
  const int depthMax = p.maxLevel < p.tree.levels - 1 ? p.maxLevel : p.tree.levels - 1;
  const int nIso = p.isoCount < MaxIsoValues ? p.isoCount : MaxIsoValues;
  float cr = 0.0f, cg = 0.0f, cb = 0.0f, ca = 0.0f, depth = -1.0f;
  IsoSkip skip;
  skip.iso = p.isoValues;
  skip.n = nIso;
  bool havePrev = false;
  float vPrev = 0.0f, tPrev = 0.0f, noSkipUntil = -1.0f;
  // Once the previous sample lies below (above) every iso value, a sample known to stay below
  // (above) them all crosses none: its evaluation may stop early (the tail bounds, with
  // skipping). Such a sample's value is then unknown; should the next sample cross, it is
  // evaluated again in full (same bits), so the crossings are exactly those without it.
  float isoLo = 3.0e38f, isoHi = -3.0e38f;
  for (int i = 0; i < nIso; ++i)
  {
    isoLo = p.isoValues[i] < isoLo ? p.isoValues[i] : isoLo;
    isoHi = p.isoValues[i] > isoHi ? p.isoValues[i] : isoHi;
  }
  int prevSide = 0; // -1: below every iso value, 1: above every one, 0: neither
  bool prevKnown = true;
  Vec3 uPrev = s.start;
  int levelPrev = 0;
  int k = static_cast<int>(ceilf(divRn(s.t0, step) - s.jit));
  k = nextMember(p, k, s.jit, s.t0);
  while (nIso > 0)
  {
    float t = (static_cast<float>(k) + s.jit) * step;
    if (t > s.t1)
      break;
    Vec3 u = s.start + t * s.dir;
    int next = nextMember(p, k + 1, s.jit, s.t0);
    int level = sampleLevel(p, t, s.t0, depthMax);
    bool inCrop = !p.cropping || cropVisible(p, u);
    if (!inCrop)
    {
      havePrev = false;
      k = next;
      continue;
    }
    TailCull cull{ prevSide < 0 ? isoLo : -3.0e38f, prevSide > 0 ? isoHi : 3.0e38f, false };
    const bool mayCull = p.skipEmpty && havePrev && prevSide != 0;
    float v = ev.value(p.tree, u, level, nullptr, mayCull ? &cull : nullptr);
    if (!cull.culled && havePrev && !prevKnown)
      vPrev = ev.value(p.tree, uPrev, levelPrev, nullptr);
    if (havePrev && !cull.culled)
    {
      // Crossings inside (tPrev, t], nearest first (iso values sorted by crossing distance).
      float done = -1.0f;
      for (int pass = 0; pass < nIso; ++pass)
      {
        float bestF = 2.0f;
        int bi = -1;
        for (int i = 0; i < nIso; ++i)
        {
          float iso = p.isoValues[i];
          bool cross = (vPrev < iso && v >= iso) || (vPrev > iso && v <= iso);
          if (!cross)
            continue;
          float f = (iso - vPrev) / (v - vPrev);
          if (f > done && f < bestF)
          {
            bestF = f;
            bi = i;
          }
        }
        if (bi < 0)
          break;
        done = bestF;
        float tc = tPrev + bestF * (t - tPrev);
        Vec3 uc = s.start + tc * s.dir;
        float iso = p.isoValues[bi];
        const float pos = tablePosition(p.tf, iso);
        float a = opacityAt(p.tf, pos);
        if (a > 0.0f)
        {
          float r, g, b;
          colorAt(p.tf, pos, &r, &g, &b);
          if (p.shade)
          {
            Vec3 grad;
            ev.value(p.tree, uc, level, &grad);
            shadeColor(p, grad, s.viewWorld, &r, &g, &b);
          }
          if (depth < 0.0f)
            depth = tc;
          float w = (1.0f - ca) * a;
          cr += w * r;
          cg += w * g;
          cb += w * b;
          ca += w;
        }
      }
      if (ca >= p.earlyTermination)
        break;
    }
    havePrev = true;
    prevKnown = !cull.culled;
    if (prevKnown) // a culled sample stays on its predecessor's side
    {
      vPrev = v;
      prevSide = v < isoLo ? -1 : (v > isoHi ? 1 : 0);
    }
    tPrev = t;
    uPrev = u;
    levelPrev = level;
    if (p.skipEmpty)
    {
      int cell[3], deepest = 0;
      int d = t >= noSkipUntil ? ev.skippable(p.tree, u, cell, skip, level, &deepest) : -1;
      if (d < 0 && t >= noSkipUntil)
        noSkipUntil = t + cellExit(u, s.dir, cell, deepest) - mulRn(1e-4f, step);
      if (d >= 0 && sampleLevel(p, t + cellExit(u, s.dir, cell, d), s.t0, depthMax) < d)
        d = -1;
      float te = d >= 0 ? t + cellExit(u, s.dir, cell, d) : gridJump(p, u, s.dir, t, s.t0, depthMax, skip);
      if (te >= 0.0f)
      {
        // No crossing inside the cell: resume at the last lattice sample inside it, so the
        // crossing test at the cell exit sees the same pair of samples as without skipping.
        int kn = static_cast<int>(floorf(divRn(te - mulRn(1e-4f, step), step) - s.jit)) + 1;
        const int last = lastMemberBefore(p, kn, k, next, s.jit, s.t0);
        if (last > k)
        {
          k = last;
          continue;
        }
      }
    }
    k = next;
  }
  writePixel(p, idx, cr, cg, cb, ca, depth);
}

} // namespace detail

/// Per-ray evaluator by default: node indices and constants cached on the CPU (a few KB of
/// stack per ray, measured 2x faster); on the GPU the plain descent: there the cache lives
/// in local memory: 1.3-3.3x slower on an H100, except node indices with fast math (11 %
/// faster on the head, equal on the 16M tree; RBF_CUDA_KERNEL, Docs/CUDA.md).
#if defined(__CUDA_ARCH__)
constexpr int DefaultRayCacheMode = detail::RayCacheNone;
#else
constexpr int DefaultRayCacheMode = detail::RayCacheTerms;
#endif

/// castRay for one blend (1, 4, 8) and blend mode known at compile time (what a backend
/// that compiles one copy of the march per frame kind calls; castRay picks it at run time).
template <int Mode, int Blend, BlendMode BM>
RBF_HOSTDEV inline void castRayFixed(const RenderParams& p, int x, int y)
{
  if (x < 0 || y < 0 || x >= p.width || y >= p.height)
    return;
  const int idx = y * p.width + x;
  detail::RaySetup s;
  if (p.tree.nodeCount == 0 || !detail::setupRay(p, x, y, &s))
  {
    detail::writePixel(p, idx, 0, 0, 0, 0, -1.0f);
    return;
  }
  if constexpr (BM == BlendMode::MaximumIntensity)
    detail::castRayExtremum<Blend, Mode, true>(p, idx, s);
  else if constexpr (BM == BlendMode::MinimumIntensity)
    detail::castRayExtremum<Blend, Mode, false>(p, idx, s);
  else if constexpr (BM == BlendMode::Isosurface)
    detail::castRayIso<Blend, Mode>(p, idx, s);
  else
    detail::castRayComposite<Blend, Mode>(p, idx, s);
}

/// The blend mode a frame runs (anything unknown composites, as castRay does).
RBF_HOSTDEV inline BlendMode effectiveBlendMode(const RenderParams& p)
{
  return p.blendMode == BlendMode::MaximumIntensity || p.blendMode == BlendMode::MinimumIntensity ||
      p.blendMode == BlendMode::Isosurface
    ? p.blendMode
    : BlendMode::Composite;
}

/// The blend a frame runs: 1, 4, or 8 for anything else.
RBF_HOSTDEV inline int effectiveBlend(const RenderParams& p)
{
  return p.blend == 1 || p.blend == 4 ? p.blend : 8;
}

namespace detail
{
RBF_HOSTDEV_TEMPLATE_CALLS_ANY
template <int Blend, typename Kind>
RBF_HOSTDEV inline auto withBlendMode(const RenderParams& p, const Kind& kind)
  -> decltype(kind.template run<Blend, BlendMode::Composite>())
{
  switch (effectiveBlendMode(p))
  {
    case BlendMode::MaximumIntensity:
      return kind.template run<Blend, BlendMode::MaximumIntensity>();
    case BlendMode::MinimumIntensity:
      return kind.template run<Blend, BlendMode::MinimumIntensity>();
    case BlendMode::Isosurface:
      return kind.template run<Blend, BlendMode::Isosurface>();
    default:
      return kind.template run<Blend, BlendMode::Composite>();
  }
}

template <int Mode>
struct CastRayKind
{
  const RenderParams& p;
  int x, y;
  template <int Blend, BlendMode BM>
  RBF_HOSTDEV void run() const
  {
    castRayFixed<Mode, Blend, BM>(p, x, y);
  }
};
} // namespace detail

/**
 * The one place a frame's run-time blend and blend mode become compile-time ones: returns
 * kind.run<Blend, BM>() for effectiveBlend(p) and effectiveBlendMode(p). castRay and the CPU
 * backend's tile table (Core/src/RenderTiles.h) both go through it, so they cannot disagree
 * on which copy of the march a frame runs.
 */
RBF_HOSTDEV_TEMPLATE_CALLS_ANY
template <typename Kind>
RBF_HOSTDEV inline auto withFrameKind(const RenderParams& p, const Kind& kind)
  -> decltype(kind.template run<1, BlendMode::Composite>())
{
  const int blend = effectiveBlend(p);
  if (blend == 1)
    return detail::withBlendMode<1>(p, kind);
  if (blend == 4)
    return detail::withBlendMode<4>(p, kind);
  return detail::withBlendMode<8>(p, kind);
}

/// Trace the ray of pixel (x, y) and write its outputs. Pixels outside the image are ignored.
/// Mode (detail::RayCacheMode) changes only the speed, never the image.
template <int Mode = DefaultRayCacheMode>
RBF_HOSTDEV inline void castRay(const RenderParams& p, int x, int y)
{
  withFrameKind(p, detail::CastRayKind<Mode>{ p, x, y });
}

} // namespace rbf
