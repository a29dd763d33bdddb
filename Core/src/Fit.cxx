// SPDX-License-Identifier: BSD-3-Clause
// The multiresolution fitter (paper 3.1-3.4). See Docs/Fitting.md for the design.
//
// Memory: the input is read in place through a typed reader (never copied to float); the
// pyramid levels 0..L-3 (about n/56 floats; level L-2 is made from the input where needed),
// the current level's residuals for its needed cells only and the octree; in the
// Reconstruction memory mode also the running full-resolution reconstruction (float, one
// value per input sample), which the Low mode does without (FitControl::Memory).
#include "rbf/Fit.h"

#include "rbf/Bounds.h"
#include "rbf/Evaluate.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <memory>
#include <sstream>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace rbf
{

size_t scalarKindSize(ScalarKind kind)
{
  switch (kind)
  {
    case ScalarKind::Int8:
    case ScalarKind::UInt8:
      return 1;
    case ScalarKind::Int16:
    case ScalarKind::UInt16:
      return 2;
    case ScalarKind::Int32:
    case ScalarKind::UInt32:
    case ScalarKind::Float32:
      return 4;
    default:
      return 8;
  }
}

namespace
{

template <class T>
struct Reader
{
  const T* p;
  size_t stride;
  double operator()(size_t i) const { return static_cast<double>(p[i * stride]); }
};

/// Call f(Reader<T>) for the input's sample type.
template <class F>
void withReader(const FitInput& in, F&& f)
{
  const size_t stride = static_cast<size_t>(in.components);
  const char* base = static_cast<const char*>(in.data) + scalarKindSize(in.kind) * in.component;
  switch (in.kind)
  {
    case ScalarKind::Int8:
      f(Reader<int8_t>{ reinterpret_cast<const int8_t*>(base), stride });
      break;
    case ScalarKind::UInt8:
      f(Reader<uint8_t>{ reinterpret_cast<const uint8_t*>(base), stride });
      break;
    case ScalarKind::Int16:
      f(Reader<int16_t>{ reinterpret_cast<const int16_t*>(base), stride });
      break;
    case ScalarKind::UInt16:
      f(Reader<uint16_t>{ reinterpret_cast<const uint16_t*>(base), stride });
      break;
    case ScalarKind::Int32:
      f(Reader<int32_t>{ reinterpret_cast<const int32_t*>(base), stride });
      break;
    case ScalarKind::UInt32:
      f(Reader<uint32_t>{ reinterpret_cast<const uint32_t*>(base), stride });
      break;
    case ScalarKind::Int64:
      f(Reader<int64_t>{ reinterpret_cast<const int64_t*>(base), stride });
      break;
    case ScalarKind::UInt64:
      f(Reader<uint64_t>{ reinterpret_cast<const uint64_t*>(base), stride });
      break;
    case ScalarKind::Float32:
      f(Reader<float>{ reinterpret_cast<const float*>(base), stride });
      break;
    case ScalarKind::Float64:
      f(Reader<double>{ reinterpret_cast<const double*>(base), stride });
      break;
  }
}

struct Cell
{
  uint32_t x, y, z;
};

/// Bit set over the cells of one depth that intersect the input.
struct CellBits
{
  int ext[3] = { 0, 0, 0 };
  std::vector<uint64_t> words;
  void reset(const int e[3])
  {
    for (int a = 0; a < 3; ++a)
      ext[a] = e[a];
    size_t n = static_cast<size_t>(e[0]) * e[1] * e[2];
    words.assign((n + 63) / 64, 0);
  }
  size_t index(int x, int y, int z) const
  {
    return static_cast<size_t>(x) + static_cast<size_t>(ext[0]) * (y + static_cast<size_t>(ext[1]) * z);
  }
  bool inside(int x, int y, int z) const
  {
    return x >= 0 && y >= 0 && z >= 0 && x < ext[0] && y < ext[1] && z < ext[2];
  }
  void set(size_t i) { words[i >> 6] |= 1ull << (i & 63); }
  bool test(size_t i) const { return (words[i >> 6] >> (i & 63)) & 1; }
};

/// Everything one complete fit needs that does not change between passes.
struct Setup
{
  FitInput in;
  FitParameters params;
  int threads = 1;
  // No whole-volume reconstruction: every error pass evaluates F_{0..d} from scratch and a
  // last pass the whole-volume error (FitControl::Memory::Low).
  bool lowMemory = false;
  int L = 1;      // log2N: number of possible levels
  int N = 2;      // cube side
  int dims[3];
  size_t count = 0; // input samples
  double vmin = 0, vmax = 0, mean = 0;
  // pyr[d] for d <= L-3: level d box-averaged over valid samples, extents pext[d] (level L-2
  // is made from the input where needed: finestLevelValue).
  std::vector<std::vector<float>> pyr;
  std::vector<std::array<int, 3>> pext;
  const FitControl* control = nullptr;
};

/// Full-resolution samples of a level-d sample j along an axis of n input samples.
inline double axisCount(int j, int s, int n)
{
  long lo = static_cast<long>(j) * s, hi = std::min<long>(static_cast<long>(j + 1) * s, n);
  return hi > lo ? static_cast<double>(hi - lo) : 0.0;
}

/// Progress: the fit passes end here, the bounds pass takes the rest.
constexpr double FitPassesEnd = 0.95;

bool aborted(const Setup& S)
{
  return S.control && S.control->abort && S.control->abort->load(std::memory_order_relaxed);
}

bool scanInput(Setup& S, std::string* err)
{
  const int nz = S.dims[2];
  std::vector<double> lo(nz), hi(nz), sum(nz);
  std::vector<char> bad(nz, 0);
  const size_t slice = static_cast<size_t>(S.dims[0]) * S.dims[1];
  withReader(S.in, [&](auto rd) {
#pragma omp parallel for schedule(static) num_threads(S.threads)
    for (int z = 0; z < nz; ++z)
    {
      double l = std::numeric_limits<double>::infinity(), h = -l, s = 0;
      const size_t b = slice * z;
      for (size_t i = 0; i < slice; ++i)
      {
        double v = rd(b + i);
        if (!std::isfinite(v))
        {
          bad[z] = 1;
          break;
        }
        l = std::min(l, v);
        h = std::max(h, v);
        s += v;
      }
      lo[z] = l;
      hi[z] = h;
      sum[z] = s;
    }
  });
  double l = std::numeric_limits<double>::infinity(), h = -l, s = 0;
  for (int z = 0; z < nz; ++z)
  {
    if (bad[z])
    {
      if (err)
        *err = "the input has NaN or infinite samples (slice " + std::to_string(z) + ")";
      return false;
    }
    l = std::min(l, lo[z]);
    h = std::max(h, hi[z]);
    s += sum[z];
  }
  S.vmin = l;
  S.vmax = h;
  S.mean = s / static_cast<double>(S.count);
  return true;
}

/**
 * Value of level-d pyramid sample (x, y, z): the mean of the (up to) 2^3 samples of level
 * d+1 below it, weighted by how many valid input samples each averages (axisCount), so
 * padding never biases a mean. fine(fx, fy, fz) gives a level-(d+1) value.
 */
template <class Fine>
inline float boxMean(const Setup& S, int d, int x, int y, int z, const Fine& fine)
{
  const std::array<int, 3>& f = S.pext[d + 1];
  const int sf = S.N >> (d + 2); // full-res samples per finer-level sample
  double sw = 0, sv = 0;
  for (int c = 0; c < 8; ++c)
  {
    int fx = 2 * x + (c & 1), fy = 2 * y + ((c >> 1) & 1), fz = 2 * z + (c >> 2);
    if (fx >= f[0] || fy >= f[1] || fz >= f[2])
      continue;
    double w =
      axisCount(fx, sf, S.dims[0]) * axisCount(fy, sf, S.dims[1]) * axisCount(fz, sf, S.dims[2]);
    if (w <= 0)
      continue;
    sw += w;
    sv += w * fine(fx, fy, fz);
  }
  return sw > 0 ? static_cast<float>(sv / sw) : 0.0f;
}

/// Level L-2 (the finest below full resolution) is not stored: its sample is the mean of
/// at most 8 input samples, computed where it is needed (the same value a stored one had).
template <class Rd>
inline float finestLevelValue(const Setup& S, const Rd& rd, int x, int y, int z)
{
  return boxMean(S, S.L - 2, x, y, z, [&](int fx, int fy, int fz) {
    return rd(fx + static_cast<size_t>(S.dims[0]) * (fy + static_cast<size_t>(S.dims[1]) * fz));
  });
}

void buildPyramid(Setup& S)
{
  const int L = S.L;
  S.pyr.assign(std::max(L - 1, 0), std::vector<float>());
  S.pext.assign(L, std::array<int, 3>{ { 0, 0, 0 } });
  for (int d = 0; d < L; ++d)
  {
    const int s = S.N >> (d + 1); // full-resolution samples per level sample
    for (int a = 0; a < 3; ++a)
      S.pext[d][a] = (S.dims[a] + s - 1) / s;
  }
  // Levels 0..L-3 are stored (about n/56 floats), each from the next finer one; level L-3
  // from the finest level L-2, whose values are made from the input on the fly (storing it
  // would cost n/8 floats: half the size of an 8-bit input).
  for (int d = L - 3; d >= 0; --d)
  {
    const std::array<int, 3> e = S.pext[d];
    const std::array<int, 3> f = S.pext[d + 1];
    S.pyr[d].assign(static_cast<size_t>(e[0]) * e[1] * e[2], 0.0f);
    float* out = S.pyr[d].data();
    auto reduce = [&](auto fine) {
#pragma omp parallel for schedule(dynamic, 1) num_threads(S.threads)
      for (int z = 0; z < e[2]; ++z)
        for (int y = 0; y < e[1]; ++y)
          for (int x = 0; x < e[0]; ++x)
            out[x + static_cast<size_t>(e[0]) * (y + static_cast<size_t>(e[1]) * z)] =
              boxMean(S, d, x, y, z, fine);
    };
    if (d == L - 3)
      withReader(S.in, [&](auto rd) {
        reduce([&](int x, int y, int z) {
          return static_cast<double>(finestLevelValue(S, rd, x, y, z));
        });
      });
    else
    {
      const float* fine = S.pyr[d + 1].data();
      reduce([&](int x, int y, int z) {
        return static_cast<double>(
          fine[x + static_cast<size_t>(f[0]) * (y + static_cast<size_t>(f[1]) * z)]);
      });
    }
  }
}

/// One node's 4^3 bordered block of residuals.
struct Block
{
  int n = 0;
  double r[64], w[64], x[3][64];
  double lw[64]; // least-squares weight: w times the node's blend weight at the sample
  int core[64]; // 1 when the sample is inside the node's own 2^3 block
};

struct LsqResult
{
  double w0, w1, sse;
};

/// Weighted least squares for (w0, w1) given phi; robust when phi is (nearly) constant.
LsqResult solveWeights(const Block& b, const double* phi, bool fixW0, double w0Fixed)
{
  double s0 = 0, s1 = 0, s11 = 0, sr = 0, s1r = 0, srr = 0;
  for (int i = 0; i < b.n; ++i)
  {
    const double w = b.lw[i], p = phi[i], r = b.r[i];
    s0 += w;
    s1 += w * p;
    s11 += w * p * p;
    sr += w * r;
    s1r += w * p * r;
    srr += w * r * r;
  }
  LsqResult res{ 0, 0, 0 };
  if (s0 <= 0)
    return res;
  if (fixW0)
  {
    res.w0 = w0Fixed;
    // minimise sum w (r - w0 - w1 p)^2 over w1
    double t = s1r - w0Fixed * s1;
    res.w1 = s11 > 1e-300 ? t / s11 : 0.0;
  }
  else
  {
    // Centred form: w1 = cov(p, r) / var(p); var(p) ~ 0 means phi cannot be told apart
    // from the constant, so the block is fitted by its mean alone.
    const double mp = s1 / s0, mr = sr / s0;
    const double vp = s11 / s0 - mp * mp;
    const double cpr = s1r / s0 - mp * mr;
    if (vp > 1e-12 * std::max(1e-300, s11 / s0))
    {
      res.w1 = cpr / vp;
      res.w0 = mr - res.w1 * mp;
    }
    else
    {
      res.w1 = 0;
      res.w0 = mr;
    }
  }
  // sse = sum w (r - w0 - w1 p)^2 expanded
  double sse = srr + res.w0 * res.w0 * s0 + res.w1 * res.w1 * s11 - 2 * res.w0 * sr -
    2 * res.w1 * s1r + 2 * res.w0 * res.w1 * s1;
  res.sse = std::max(0.0, sse);
  return res;
}

void gaussian(const Block& b, const double mu[3], const double sg[3], double* phi)
{
  // Separable: one exp per distinct coordinate and axis (the block is a box of <= 4^3).
  double key[3][4], val[3][4];
  int nk[3] = { 0, 0, 0 };
  for (int i = 0; i < b.n; ++i)
  {
    double p = 1.0;
    for (int a = 0; a < 3; ++a)
    {
      const double x = b.x[a][i];
      int k = 0;
      while (k < nk[a] && key[a][k] != x)
        ++k;
      if (k == nk[a])
      {
        const double dx = (x - mu[a]) / sg[a];
        key[a][k] = x;
        val[a][k] = std::exp(-0.5 * dx * dx);
        if (nk[a] < 4)
          ++nk[a];
      }
      p *= val[a][k];
    }
    phi[i] = p;
  }
}

/// Fit one node to its block; h is the level's sample spacing (octree units).
void fitNode(const Block& b, const Cell& c, int d, double h, const FitParameters& P,
  bool root, double rootConst, PackedNode& n)
{
  const double cell = 1.0 / static_cast<double>(1 << d);
  const double smin = 0.25 * h, smax = 8.0 * h;
  std::memset(&n, 0, sizeof(n));
  // Centre: largest |residual| in the node's own 2^3 block (the first one on ties).
  int best = -1;
  double bestAbs = -1;
  for (int i = 0; i < b.n; ++i)
    if (b.core[i] && b.w[i] > 0 && std::fabs(b.r[i]) > bestAbs)
    {
      bestAbs = std::fabs(b.r[i]);
      best = i;
    }
  double mu[3], sg[3] = { 2 * h, 2 * h, 2 * h };
  if (best < 0)
  {
    // Only padding: a neutral node that contributes nothing.
    for (int a = 0; a < 3; ++a)
    {
      n.mu[a] = 128;
      n.sigma[a] = static_cast<float>(2 * h);
    }
    return;
  }
  const double lo[3] = { c.x * cell, c.y * cell, c.z * cell };
  for (int a = 0; a < 3; ++a)
  {
    n.mu[a] = quantizeCentre(static_cast<float>((b.x[a][best] - lo[a]) / cell));
    mu[a] = lo[a] + dequantizeCentre(n.mu[a]) * cell;
  }
  // For the root the residual is data - initial constant: shifts what the MLE histogram sees.
  const double shift = root ? rootConst : 0.0;
  const double sign = (b.r[best] - shift) >= 0 ? 1.0 : -1.0;
  double phi[64];

  if (P.widthMethod == WidthMethod::MLE)
  {
    // Maximum likelihood with the known mean: the histogram f (residual of the centre's
    // sign, 3.3's rule, times the sample weight) is taken as draws from the Gaussian on the
    // block's own sample positions. With the normaliser over those few positions, the
    // likelihood equation per axis is "model second moment = observed second moment"
    // (eq. 4's sum f (x - mu)^2 / sum f), solved for sigma by bisection; the plain moment
    // would be biased low because the block truncates the Gaussian.
    double u0 = 0, uxx[3] = { 0, 0, 0 };
    double pos[3][4], pw[3][4];
    int np[3] = { 0, 0, 0 };
    for (int i = 0; i < b.n; ++i)
    {
      for (int a = 0; a < 3; ++a)
      {
        double dx = b.x[a][i] - mu[a];
        int k = 0;
        while (k < np[a] && pos[a][k] != dx)
          ++k;
        if (k == np[a] && np[a] < 4)
        {
          pos[a][k] = dx;
          pw[a][k] = 0;
          ++np[a];
        }
        if (k < 4)
          pw[a][k] += b.lw[i];
      }
      double f = sign * (b.r[i] - shift);
      if (f <= 0)
        continue;
      f *= b.lw[i];
      u0 += f;
      for (int a = 0; a < 3; ++a)
      {
        double dx = b.x[a][i] - mu[a];
        uxx[a] += dx * dx * f;
      }
    }
    for (int a = 0; a < 3; ++a)
    {
      if (!(u0 > 0) || np[a] < 2)
      {
        sg[a] = u0 > 0 ? smax : 2 * h; // one position: the width is not observable
        continue;
      }
      // Offsets are whole sample spacings, so with t = exp(-h^2 / (2 sigma^2)) the model
      // moment is a ratio of polynomials in t: bisect on t, no exp in the loop.
      const double m2 = uxx[a] / (u0 * h * h);
      int k2[4];
      for (int k = 0; k < np[a]; ++k)
      {
        const double o = pos[a][k] / h;
        k2[k] = static_cast<int>(std::lround(o * o));
      }
      auto model = [&](double t) {
        double num = 0, den = 0;
        for (int k = 0; k < np[a]; ++k)
        {
          double g = pw[a][k];
          for (int e = 0; e < k2[k]; ++e)
            g *= t;
          num += g * k2[k];
          den += g;
        }
        return den > 0 ? num / den : 0.0;
      };
      auto tOf = [&](double sigma) { return std::exp(-0.5 * h * h / (sigma * sigma)); };
      double tl = tOf(smin), tr = tOf(smax);
      if (m2 <= model(tl))
        sg[a] = smin;
      else if (m2 >= model(tr))
        sg[a] = smax;
      else
      {
        for (int it = 0; it < 34; ++it)
        {
          double tm = 0.5 * (tl + tr);
          if (model(tm) < m2)
            tl = tm;
          else
            tr = tm;
        }
        const double t = 0.5 * (tl + tr);
        sg[a] = std::min(smax, std::max(smin, h / std::sqrt(-2.0 * std::log(t))));
      }
    }
    gaussian(b, mu, sg, phi);
  }
  else
  {
    // Greedy growth (3.2/3.3): from 0.3 sample spacings in steps of 0.1 while the block's
    // squared error (after re-solving the weights) does not get worse.
    const bool iso = P.widthMethod == WidthMethod::Isotropic;
    for (int a = 0; a < 3; ++a)
      sg[a] = 0.3 * h;
    gaussian(b, mu, sg, phi);
    double e = solveWeights(b, phi, false, 0).sse;
    bool grow[3] = { true, !iso, !iso };
    for (int it = 0; it < 400 && (grow[0] || grow[1] || grow[2]); ++it)
      for (int a = 0; a < 3; ++a)
      {
        if (!grow[a])
          continue;
        double t[3] = { sg[0], sg[1], sg[2] };
        if (iso)
          t[0] = t[1] = t[2] = sg[0] + 0.1 * h;
        else
          t[a] += 0.1 * h;
        if (t[a] > smax)
        {
          grow[a] = false;
          continue;
        }
        double trial[64];
        gaussian(b, mu, t, trial);
        double e2 = solveWeights(b, trial, false, 0).sse;
        if (e2 > e)
          grow[a] = false;
        else
        {
          e = e2;
          std::memcpy(sg, t, sizeof(sg));
          std::memcpy(phi, trial, sizeof(double) * b.n);
        }
      }
  }
  LsqResult w = solveWeights(b, phi, false, 0);
  n.w0 = static_cast<float>(w.w0);
  n.w1 = static_cast<float>(w.w1);
  for (int a = 0; a < 3; ++a)
    n.sigma[a] = static_cast<float>(sg[a]);
}

/**
 * The error pass's inner loop over one row of full-resolution samples: adds depth d's
 * terms onto the running reconstruction with the one evaluator (rbf::evaluateBlendRange
 * through a row's SlotCache,
 * called here with its blend mode, depth range and null gradient known at compile time;
 * `flatten` inlines it into this loop so the unused gradient work is dropped. Same
 * function, same float operations in the same order: the values are bit-identical to
 * evaluate(0..d)). recon[j] holds evaluate(0..minLevel-1); minLevel < d when the cell's
 * earlier increments were postponed (see subsetRow). mask(x) says whether sample x gets any
 * term of depth d (ring cells: only octants next to an active cell); sse/maxAbs accumulate
 * when `measure` is set.
 */
template <int Blend, bool Store, class Rd, class Mask>
__attribute__((flatten)) void errorRow(const OctreeView& v, int minLevel, int d, float invN,
  float uy, float uz, int x0, int x1, size_t j, float* recon, const Rd& rd, bool measure,
  const Mask& mask, double& sse, double& maxAbs)
{
  // Consecutive samples of a row share most depths' cells: the ray casters' descent cache
  // (same function, bit for bit) skips re-descending those. Without Store (low-memory
  // mode) there is no running value: F_{0..d} from scratch (minLevel 0, start 0), the same
  // terms in the same order, so the same float.
  SlotCache<Blend, true> cache;
  cache.reset();
  for (int x = x0; x < x1; ++x, ++j)
  {
    if (!mask(x))
      continue;
    const float r = evaluateBlendRangeCached<Blend, true>(v, make_vec3((x + 0.5f) * invN, uy, uz),
      Store ? minLevel : 0, d, nullptr, cache, Store ? recon[j] : 0.0f);
    if (Store)
      recon[j] = r;
    if (measure)
    {
      const double ev = static_cast<double>(r) - rd(j);
      sse += ev * ev;
      maxAbs = std::max(maxAbs, std::fabs(ev));
    }
  }
}

/**
 * Squared-error sum and max |error| of F_{0..d} over every `step`-th sample of a row, from
 * x0 on, without storing anything: a subset of a cell's samples. The sum over a subset is
 * a lower bound of the cell's sum (and the max a lower bound of its max), so when it
 * already makes the subdivision rule true the node is subdivided exactly as the full sum
 * would decide, and the cell's own error pass at this depth can be skipped: its samples
 * get this depth's terms together with the next depth's, in one call (same terms, same
 * order, same float result; one location-code descent instead of two).
 */
template <int Blend, bool Stored, class Rd>
__attribute__((flatten)) void subsetRow(const OctreeView& v, int minLevel, int d, float invN,
  float uy, float uz, int x0, int x1, int step, size_t rowBase, const float* recon, const Rd& rd,
  double& sse, double& maxAbs)
{
  SlotCache<Blend, true> cache;
  cache.reset();
  for (int x = x0; x < x1; x += step)
  {
    const size_t j = rowBase + static_cast<size_t>(x);
    const float r = evaluateBlendRangeCached<Blend, true>(v, make_vec3((x + 0.5f) * invN, uy, uz),
      Stored ? minLevel : 0, d, nullptr, cache, Stored ? recon[j] : 0.0f);
    const double ev = static_cast<double>(r) - rd(j);
    sse += ev * ev;
    maxAbs = std::max(maxAbs, std::fabs(ev));
  }
}

/**
 * Low-memory mode's whole-volume error for one row of input samples: F over all depths
 * from scratch (through the row's descent cache, the same float as the running
 * reconstruction), its squared error added in index order onto `sse`: the same sum, in the
 * same order, as the reconstruction mode's per-slice loop over recon.
 */
template <int Blend, class Rd>
__attribute__((flatten)) void finalRow(const OctreeView& v, float invN, float uy, float uz, int nx,
  size_t rowBase, const Rd& rd, double& sse, double& maxAbs)
{
  SlotCache<Blend, true> cache;
  cache.reset();
  const int all = v.levels > 0 ? v.levels - 1 : 0;
  for (int x = 0; x < nx; ++x)
  {
    const float r = evaluateBlendRangeCached<Blend, true>(
      v, make_vec3((x + 0.5f) * invN, uy, uz), 0, all, nullptr, cache);
    const double ev = static_cast<double>(r) - rd(rowBase + static_cast<size_t>(x));
    sse += ev * ev;
    maxAbs = std::max(maxAbs, std::fabs(ev));
  }
}

/// The residual pass's evaluation at a pyramid position (the renderer's F over depths < d).
template <int Blend>
__attribute__((flatten)) float evaluateAbove(const OctreeView& v, Vec3 u, int maxLevel)
{
  return evaluateBlendRange<Blend>(v, u, 0, maxLevel, nullptr);
}

float evaluateAboveDispatch(const OctreeView& v, Vec3 u, int maxLevel, int blend)
{
  return blend == 1 ? evaluateAbove<1>(v, u, maxLevel)
                    : (blend == 4 ? evaluateAbove<4>(v, u, maxLevel) : evaluateAbove<8>(v, u, maxLevel));
}

struct NodeError
{
  double sse = 0, maxAbs = 0, count = 0;
};

inline void atomicAdd(std::atomic<double>& a, double v)
{
  double o = a.load(std::memory_order_relaxed);
  while (!a.compare_exchange_weak(o, o + v, std::memory_order_relaxed))
  {
  }
}

inline void atomicMax(std::atomic<double>& a, double v)
{
  double o = a.load(std::memory_order_relaxed);
  while (o < v && !a.compare_exchange_weak(o, v, std::memory_order_relaxed))
  {
  }
}

struct PassResult
{
  Octree tree;
  double sse = 0, maxAbs = 0;
  bool ok = false;
  bool saturated = true; // every node that could be subdivided was: more refinement is impossible
};

/**
 * One complete fit with a fixed subdivision rule: subdivide when crit(error) is true.
 * Builds the octree level by level in BFS order and keeps the full-resolution
 * reconstruction in recon. maxNodes > 0 abandons the pass once it has more nodes (a
 * bisection step that can no longer win).
 */
/// State of a pass after one level's error pass, before its subdivision: a later pass
/// whose decisions on all shallower levels are the same can resume from it.
struct Snapshot
{
  bool valid = false;
  int depth = 0;
  std::vector<PackedNode> nodes;
  std::vector<Cell> cells;
  size_t levelBegin = 0;
  std::vector<float> recon;
  std::vector<NodeError> nodeErr;
  std::vector<uint8_t> pend;      // per node of `depth`: first depth its samples lack
  std::vector<uint8_t> postponed; // per node of `depth`: its increment was postponed
};

/// unstable(e): whether the node's decision could differ for another pass that may resume
/// from `save`; snapshots are saved at the deepest level above which no decision was.
template <class Rule, class Unstable>
bool fitPass(const Setup& S, Rule rule, PassResult& out, std::vector<float>& recon,
  double progressLo, double progressHi, uint64_t maxNodes, std::string* err,
  const Snapshot* resume, Snapshot* save, Unstable unstable)
{
  const int L = S.L, N = S.N;
  const int maxDepth = (S.params.maxLevels > 0 ? std::min<int>(S.params.maxLevels, L) : L) - 1;
  const int blend = S.params.blend == 1 ? 1 : (S.params.blend == 4 ? 4 : 8);
  const float invN = 1.0f / static_cast<float>(N);
  const int nx = S.dims[0], ny = S.dims[1];
  auto fidx = [&](int x, int y, int z) {
    return static_cast<size_t>(x) + static_cast<size_t>(nx) * (y + static_cast<size_t>(ny) * z);
  };
  const double rootConst = S.params.constantMode == ConstantMode::Minimum
    ? S.vmin
    : (S.params.constantMode == ConstantMode::Mean ? S.mean : 0.0);

  Octree& tree = out.tree;
  tree.nodes.clear();
  std::vector<Cell> cells(1, Cell{ 0, 0, 0 });
  // pend[i]: the first depth whose terms the samples of node i's cell do not have yet in
  // recon (i's depth unless an ancestor's increment was postponed, see subsetRow).
  std::vector<uint8_t> pend(1, 0), postponed;
  size_t levelBegin = 0;
  int firstDepth = 0;
  if (resume && resume->valid)
  {
    tree.nodes = resume->nodes;
    cells = resume->cells;
    levelBegin = resume->levelBegin;
    if (!S.lowMemory)
      recon = resume->recon;
    firstDepth = resume->depth;
    pend = resume->pend;
    postponed = resume->postponed;
  }
  else
  {
    tree.nodes.push_back(PackedNode{});
    if (!S.lowMemory)
      std::fill(recon.begin(), recon.end(), 0.0f);
  }
  bool stable = true; // no decision so far depends on where in the bracket lambda is
  // Residuals of the current level, only for the needed cells' samples: slot
  // rank(cell) * 8 + octant, rank = the cell's position among the needed cells.
  std::vector<float> res;
  std::vector<uint32_t> neededRank; // set bits of needed.words before each word
  CellBits active, needed;
  const bool blendWeighted = blend != 1 && std::getenv("RBF_FIT_PLAIN_LSQ") == nullptr;

  static const bool timing = std::getenv("RBF_FIT_TIMING") != nullptr;
  auto now = [] { return std::chrono::steady_clock::now(); };
  auto secs = [](std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
    return std::chrono::duration<double>(b - a).count();
  };
  for (int d = firstDepth; d <= maxDepth && !cells.empty(); ++d)
  {
    auto tA = now();
    if (aborted(S))
      return false;
    if (S.control && S.control->progress)
      S.control->progress(progressLo + (progressHi - progressLo) * d / (maxDepth + 1.0), "fit");
    const size_t count = cells.size();
    std::vector<NodeError> nodeErr;
    auto tB = tA, tC = tA;
    size_t evals = 0;
    size_t neededCount = 0, ringCount = 0;
    if (resume && resume->valid && d == firstDepth)
      nodeErr = resume->nodeErr;
    else
    {
    const int cs = N >> d; // full-res samples per cell edge
    int cext[3];
    for (int a = 0; a < 3; ++a)
      cext[a] = (S.dims[a] + cs - 1) / cs;
    active.reset(cext);
    needed.reset(cext);
    for (size_t i = 0; i < count; ++i)
    {
      const Cell& c = cells[i];
      if (!active.inside(c.x, c.y, c.z))
        continue;
      active.set(active.index(c.x, c.y, c.z));
    }
    // Cells whose samples a node of this depth reads (block border) or changes (blending).
    for (size_t i = 0; i < count; ++i)
    {
      const Cell& c = cells[i];
      if (!active.inside(c.x, c.y, c.z))
        continue;
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx)
          {
            int x = c.x + dx, y = c.y + dy, z = c.z + dz;
            if (needed.inside(x, y, z))
              needed.set(needed.index(x, y, z));
          }
    }
    std::vector<Cell> neededList, ringList;
    for (size_t w = 0; w < needed.words.size(); ++w)
    {
      uint64_t bits = needed.words[w];
      while (bits)
      {
        int b = __builtin_ctzll(bits);
        bits &= bits - 1;
        size_t i = w * 64 + b;
        Cell c;
        c.x = static_cast<uint32_t>(i % cext[0]);
        c.y = static_cast<uint32_t>((i / cext[0]) % cext[1]);
        c.z = static_cast<uint32_t>(i / (static_cast<size_t>(cext[0]) * cext[1]));
        neededList.push_back(c);
        if (!active.test(i))
          ringList.push_back(c);
      }
    }

    const OctreeView view = tree.view();
    const bool fullRes = d == L - 1;
    const int R = 2 << d; // level samples per axis
    const double h = 1.0 / R;
    const std::array<int, 3> pe = S.pext[d];
    const int s = N >> (d + 1);
    auto ridx = [&](int x, int y, int z) {
      const size_t i = needed.index(x >> 1, y >> 1, z >> 1), w = i >> 6;
      const uint64_t below = needed.words[w] & ((1ull << (i & 63)) - 1);
      return 8 * (static_cast<size_t>(neededRank[w]) + static_cast<size_t>(__builtin_popcountll(below))) +
        static_cast<size_t>((x & 1) | ((y & 1) << 1) | ((z & 1) << 2));
    };

    // 1. Residuals at this level's sample positions: pyramid - F_{<d} (the one evaluator).
    //    At full resolution in low-memory mode (no running reconstruction to read), F_{<d}
    //    itself at the input samples of the needed cells: the fit reads input - F in double
    //    there, as it reads input - recon otherwise (the same float F).
    const bool fullResF = fullRes && S.lowMemory;
    if (!fullRes || fullResF)
    {
      neededRank.resize(needed.words.size());
      uint32_t rank = 0;
      for (size_t w = 0; w < needed.words.size(); ++w)
      {
        neededRank[w] = rank;
        rank += static_cast<uint32_t>(__builtin_popcountll(needed.words[w]));
      }
      res.assign(8 * neededList.size(), 0.0f);
      const bool finest = d == L - 2; // not stored: made from the input here
      const float* pyr = finest || fullRes ? nullptr : S.pyr[d].data();
      const long nn = static_cast<long>(neededList.size());
      withReader(S.in, [&](auto rd) {
#pragma omp parallel for schedule(dynamic, 64) num_threads(S.threads)
        for (long i = 0; i < nn; ++i)
        {
          const Cell c = neededList[i];
          for (int k = 0; k < 8; ++k)
          {
            int x = 2 * c.x + (k & 1), y = 2 * c.y + ((k >> 1) & 1), z = 2 * c.z + (k >> 2);
            if (x >= pe[0] || y >= pe[1] || z >= pe[2])
              continue;
            float f = 0.0f;
            if (d > 0)
              f = evaluateAboveDispatch(view,
                make_vec3((x + 0.5f) / R, (y + 0.5f) / R, (z + 0.5f) / R), d - 1, blend);
            if (fullResF)
            {
              res[8 * static_cast<size_t>(i) + k] = f;
              continue;
            }
            const float p = finest ? finestLevelValue(S, rd, x, y, z)
                                   : pyr[x + static_cast<size_t>(pe[0]) * (y + static_cast<size_t>(pe[1]) * z)];
            res[8 * static_cast<size_t>(i) + k] = p - f;
          }
        }
      });
    }

    tB = now();
    // 2. Fit every node of this depth (independent: deterministic for any thread count).
    {
      std::vector<PackedNode> fitted(count);
      const long nn = static_cast<long>(count);
      withReader(S.in, [&](auto rd) {
#pragma omp parallel for schedule(dynamic, 16) num_threads(S.threads)
        for (long i = 0; i < nn; ++i)
        {
          if (aborted(S))
            continue;
          const Cell c = cells[i];
          Block b;
          b.n = 0;
          if (active.inside(c.x, c.y, c.z))
          {
            int lo[3] = { 2 * static_cast<int>(c.x) - 1, 2 * static_cast<int>(c.y) - 1,
              2 * static_cast<int>(c.z) - 1 };
            for (int z = std::max(lo[2], 0); z <= std::min(lo[2] + 3, pe[2] - 1); ++z)
              for (int y = std::max(lo[1], 0); y <= std::min(lo[1] + 3, pe[1] - 1); ++y)
                for (int x = std::max(lo[0], 0); x <= std::min(lo[0] + 3, pe[0] - 1); ++x)
                {
                  double w = axisCount(x, s, S.dims[0]) * axisCount(y, s, S.dims[1]) *
                    axisCount(z, s, S.dims[2]);
                  if (w <= 0)
                    continue;
                  double r;
                  if (fullResF)
                    r = rd(fidx(x, y, z)) - static_cast<double>(res[ridx(x, y, z)]);
                  else if (fullRes)
                  {
                    size_t j = fidx(x, y, z);
                    r = rd(j) - static_cast<double>(recon[j]);
                  }
                  else
                    r = res[ridx(x, y, z)];
                  const int k = b.n++;
                  b.r[k] = r;
                  b.w[k] = w;
                  b.x[0][k] = (x + 0.5) * h;
                  b.x[1][k] = (y + 0.5) * h;
                  b.x[2][k] = (z + 0.5) * h;
                  const bool cx = (x >> 1) == static_cast<int>(c.x),
                             cy = (y >> 1) == static_cast<int>(c.y),
                             cz = (z >> 1) == static_cast<int>(c.z);
                  b.core[k] = cx && cy && cz;
                  // With blending the node's own weight at its block samples is 7/8 per
                  // axis inside the cell and 1/8 at the border (s(1/4) = 1/8): weigh the
                  // least squares by it, so the fit is best where the node's value is used.
                  b.lw[k] = w;
                  if (blendWeighted)
                    b.lw[k] *= (cx ? 0.875 : 0.125) * (cy ? 0.875 : 0.125) * (cz ? 0.875 : 0.125);
                }
          }
          fitNode(b, c, d, h, S.params, d == 0, rootConst, fitted[i]);
        }
      });
      if (aborted(S))
        return false;
      for (size_t i = 0; i < count; ++i)
        tree.nodes[levelBegin + i] = fitted[i];
    }

    tC = now();
    // 3. Error pass on the full-resolution samples: add this depth's increment to the
    //    running reconstruction (the renderer's evaluator, depths d..d) and measure each
    //    node's error on its cell. Big cells are split into row ranges for the threads; the
    //    partial sums are combined in a fixed order.
    nodeErr.assign(count, NodeError());
    neededCount = neededList.size();
    ringCount = ringList.size();
    {
      const OctreeView v2 = tree.view();
      struct Piece
      {
        uint32_t item; // index into cells (active) or ringList (+count)
        uint32_t row0, row1;
      };
      std::vector<Piece> pieces;
      const uint32_t rowLen = static_cast<uint32_t>(std::min(cs, S.dims[0]));
      const uint64_t target = 16384;
      auto addPieces = [&](uint32_t item, const Cell& c) {
        int ry = std::min(cs, S.dims[1] - static_cast<int>(c.y) * cs);
        int rz = std::min(cs, S.dims[2] - static_cast<int>(c.z) * cs);
        uint32_t rows = static_cast<uint32_t>(ry * rz);
        uint32_t per = static_cast<uint32_t>(std::max<uint64_t>(1, target / std::max<uint32_t>(rowLen, 1)));
        for (uint32_t r0 = 0; r0 < rows; r0 += per)
          pieces.push_back(Piece{ item, r0, std::min(rows, r0 + per) });
      };
      for (size_t i = 0; i < count; ++i)
        if (active.inside(cells[i].x, cells[i].y, cells[i].z))
          addPieces(static_cast<uint32_t>(i), cells[i]);
      const size_t activePieces = pieces.size();
      // Ring cells only keep the running reconstruction current (their samples get the
      // neighbours' terms); without one (low memory) nothing is measured there.
      if (blend != 1 && !S.lowMemory)
        for (size_t i = 0; i < ringList.size(); ++i)
          addPieces(static_cast<uint32_t>(count + i), ringList[i]);
      std::vector<NodeError> pieceErr(activePieces);
      // Samples of each active node's cell (within the input).
      std::vector<double> cellCount(count, 0.0);
      for (size_t p = 0; p < activePieces; ++p)
      {
        const Cell& c = cells[pieces[p].item];
        cellCount[pieces[p].item] += static_cast<double>(pieces[p].row1 - pieces[p].row0) *
          (std::min(static_cast<int>(c.x) * cs + cs, S.dims[0]) - static_cast<int>(c.x) * cs);
      }
      // Postpone the increment of nodes whose subdivision a subset of their samples already
      // proves (every 4th sample per axis, then every 2nd where the first subset's sum
      // promises it). Not at depth L-2 and deeper: the full-resolution fit reads recon.
      postponed.assign(count, 0);
      const bool noSubset = std::getenv("RBF_FIT_NO_SUBSET") != nullptr; // A/B, tests
      if (!noSubset && d < maxDepth && d < L - 2 && cs >= 8)
      {
        std::vector<NodeError> sub4(count), stageErr(activePieces);
        for (int step : { 4, 2 })
        {
          std::vector<char> tryNode(count, 0);
          for (size_t i = 0; i < count; ++i)
          {
            if (cellCount[i] <= 0 || postponed[i])
              continue;
            NodeError guess = sub4[i];
            guess.sse *= 4.0; // half of what every 2nd sample would give if like every 4th
            guess.count = cellCount[i];
            tryNode[i] = step == 4 || rule(guess, d);
          }
          const long na = static_cast<long>(activePieces);
          withReader(S.in, [&](auto rd) {
#pragma omp parallel for schedule(dynamic, 4) num_threads(S.threads)
            for (long p = 0; p < na; ++p)
            {
              const Piece pc = pieces[p];
              NodeError e;
              if (!tryNode[pc.item] || aborted(S))
              {
                stageErr[p] = e;
                continue;
              }
              const Cell c = cells[pc.item];
              const int x0 = c.x * cs, y0 = c.y * cs, z0 = c.z * cs;
              const int x1 = std::min(x0 + cs, S.dims[0]);
              const int ry = std::min(cs, S.dims[1] - y0);
              const int off = step / 2, ml = S.lowMemory ? 0 : pend[pc.item];
              const bool low = S.lowMemory;
              for (uint32_t row = pc.row0; row < pc.row1; ++row)
              {
                const int ly = static_cast<int>(row % ry), lz = static_cast<int>(row / ry);
                if (ly % step != off || lz % step != off)
                  continue;
                const int y = y0 + ly, z = z0 + lz;
                const float uy = (y + 0.5f) * invN, uz = (z + 0.5f) * invN;
                const size_t base = fidx(0, y, z);
                const float* rc = recon.data();
                if (low)
                {
                  if (blend == 1)
                    subsetRow<1, false>(v2, 0, d, invN, uy, uz, x0 + off, x1, step, base, rc, rd, e.sse, e.maxAbs);
                  else if (blend == 4)
                    subsetRow<4, false>(v2, 0, d, invN, uy, uz, x0 + off, x1, step, base, rc, rd, e.sse, e.maxAbs);
                  else
                    subsetRow<8, false>(v2, 0, d, invN, uy, uz, x0 + off, x1, step, base, rc, rd, e.sse, e.maxAbs);
                }
                else if (blend == 1)
                  subsetRow<1, true>(v2, ml, d, invN, uy, uz, x0 + off, x1, step, base, rc, rd, e.sse, e.maxAbs);
                else if (blend == 4)
                  subsetRow<4, true>(v2, ml, d, invN, uy, uz, x0 + off, x1, step, base, rc, rd, e.sse, e.maxAbs);
                else
                  subsetRow<8, true>(v2, ml, d, invN, uy, uz, x0 + off, x1, step, base, rc, rd, e.sse, e.maxAbs);
              }
              stageErr[p] = e;
            }
          });
          if (aborted(S))
            return false;
          std::vector<NodeError> sub(count);
          for (size_t p = 0; p < activePieces; ++p)
          {
            NodeError& ne = sub[pieces[p].item];
            ne.sse += stageErr[p].sse;
            ne.maxAbs = std::max(ne.maxAbs, stageErr[p].maxAbs);
          }
          for (size_t i = 0; i < count; ++i)
          {
            if (!tryNode[i])
              continue;
            sub[i].count = cellCount[i];
            if (step == 4)
              sub4[i] = sub[i];
            // In a bracketed global-RMS search the decision must also hold for every
            // lambda of the bracket (a later pass may resume from this level).
            if (rule(sub[i], d) && !unstable(sub[i]))
            {
              postponed[i] = 1;
              nodeErr[i] = sub[i]; // a lower bound: enough for the decision
            }
          }
        }
      }
      if (timing)
        for (const Piece& pc : pieces)
          if (pc.item >= count || !postponed[pc.item])
            evals += static_cast<size_t>(pc.row1 - pc.row0) * rowLen;
      // Low memory: nothing is stored, so a cell's pass can stop as soon as the rows it has
      // measured so far (all its pieces together) prove the subdivision, as a subset does:
      // their squared-error sum and max are lower bounds of the cell's. Which rows that took
      // depends on the threads; the decision does not (every rule is monotone in sse and
      // max, and, in a bracketed global-RMS search, the bound must lie outside the bracket,
      // as for the subsets). Cells that are not proven are measured on all their samples
      // and summed in the fixed order below, as before.
      const bool earlyStop = S.lowMemory && !noSubset && d < maxDepth && cs >= 8;
      std::unique_ptr<std::atomic<int>[]> stopCell;
      std::unique_ptr<std::atomic<double>[]> doneSse, doneMax;
      std::vector<NodeError> proof;
      if (earlyStop)
      {
        stopCell.reset(new std::atomic<int>[count]);
        doneSse.reset(new std::atomic<double>[count]);
        doneMax.reset(new std::atomic<double>[count]);
        for (size_t i = 0; i < count; ++i)
        {
          stopCell[i].store(0, std::memory_order_relaxed);
          doneSse[i].store(0.0, std::memory_order_relaxed);
          doneMax[i].store(0.0, std::memory_order_relaxed);
        }
        proof.assign(count, NodeError());
      }
      const long np = static_cast<long>(pieces.size());
      withReader(S.in, [&](auto rd) {
#pragma omp parallel for schedule(dynamic, 4) num_threads(S.threads)
        for (long p = 0; p < np; ++p)
        {
          if (aborted(S))
            continue;
          const Piece pc = pieces[p];
          const bool isActive = pc.item < count;
          if (isActive && postponed[pc.item])
            continue;
          const bool canStop = earlyStop && isActive;
          bool stopped = false;
          // Ring cells belong to leaves of earlier depths: never postponed, so current.
          const int ml = isActive ? pend[pc.item] : d;
          const Cell c = isActive ? cells[pc.item] : ringList[pc.item - count];
          const int x0 = c.x * cs, y0 = c.y * cs, z0 = c.z * cs;
          const int x1 = std::min(x0 + cs, S.dims[0]);
          const int ry = std::min(cs, S.dims[1] - y0);
          NodeError e;
          // A ring cell's sample gets this depth's terms only from the neighbours on the
          // side of its own half-cell: skip octants with no active neighbour there.
          bool octant[8] = { true, true, true, true, true, true, true, true };
          if (!isActive)
            for (int o = 0; o < 8; ++o)
            {
              const int hx = (o & 1) ? 1 : -1, hy = (o & 2) ? 1 : -1, hz = (o & 4) ? 1 : -1;
              bool any = false;
              for (int m = 1; m < 8 && !any; ++m)
              {
                int qx = c.x + ((m & 1) ? hx : 0), qy = c.y + ((m & 2) ? hy : 0),
                    qz = c.z + ((m & 4) ? hz : 0);
                any = active.inside(qx, qy, qz) && active.test(active.index(qx, qy, qz));
              }
              octant[o] = any;
            }
          const int half = cs / 2;
          for (uint32_t row = pc.row0; row < pc.row1; ++row)
          {
            if (canStop && stopCell[pc.item].load(std::memory_order_relaxed))
            {
              stopped = true; // another piece of the cell proved it
              break;
            }
            const int y = y0 + static_cast<int>(row % ry), z = z0 + static_cast<int>(row / ry);
            const float uy = (y + 0.5f) * invN, uz = (z + 0.5f) * invN;
            const int oyz = (y - y0 >= half ? 2 : 0) | (z - z0 >= half ? 4 : 0);
            if (!isActive && !octant[oyz] && !octant[oyz | 1])
              continue;
            const size_t j = fidx(x0, y, z);
            // Onto the running value: bit-identical to evaluate(0..d), what the sampler gets.
            auto all = [](int) { return true; };
            auto ring = [&](int x) { return octant[oyz | (x - x0 >= half ? 1 : 0)]; };
            float* rc = recon.data();
            if (S.lowMemory) // active cells only (no ring pieces): F_{0..d} from scratch
            {
              if (blend == 1)
                errorRow<1, false>(v2, 0, d, invN, uy, uz, x0, x1, j, rc, rd, true, all, e.sse, e.maxAbs);
              else if (blend == 4)
                errorRow<4, false>(v2, 0, d, invN, uy, uz, x0, x1, j, rc, rd, true, all, e.sse, e.maxAbs);
              else
                errorRow<8, false>(v2, 0, d, invN, uy, uz, x0, x1, j, rc, rd, true, all, e.sse, e.maxAbs);
              if (canStop)
              {
                NodeError g;
                g.sse = doneSse[pc.item].load(std::memory_order_relaxed) + e.sse;
                g.maxAbs = std::max(doneMax[pc.item].load(std::memory_order_relaxed), e.maxAbs);
                g.count = cellCount[pc.item];
                if (rule(g, d) && !unstable(g))
                {
                  if (stopCell[pc.item].exchange(1) == 0)
                    proof[pc.item] = g;
                  stopped = true;
                  break;
                }
              }
            }
            else if (isActive)
            {
              if (blend == 1)
                errorRow<1, true>(v2, ml, d, invN, uy, uz, x0, x1, j, rc, rd, true, all, e.sse, e.maxAbs);
              else if (blend == 4)
                errorRow<4, true>(v2, ml, d, invN, uy, uz, x0, x1, j, rc, rd, true, all, e.sse, e.maxAbs);
              else
                errorRow<8, true>(v2, ml, d, invN, uy, uz, x0, x1, j, rc, rd, true, all, e.sse, e.maxAbs);
            }
            else
            {
              if (blend == 4)
                errorRow<4, true>(v2, ml, d, invN, uy, uz, x0, x1, j, rc, rd, false, ring, e.sse, e.maxAbs);
              else
                errorRow<8, true>(v2, ml, d, invN, uy, uz, x0, x1, j, rc, rd, false, ring, e.sse, e.maxAbs);
            }
          }
          if (canStop && !stopped)
          {
            atomicAdd(doneSse[pc.item], e.sse);
            atomicMax(doneMax[pc.item], e.maxAbs);
          }
          if (isActive)
          {
            e.count = static_cast<double>(pc.row1 - pc.row0) * (x1 - x0);
            pieceErr[p] = e;
          }
        }
      });
      if (aborted(S))
        return false;
      if (earlyStop)
        for (size_t i = 0; i < count; ++i)
          if (stopCell[i].load(std::memory_order_relaxed))
          {
            postponed[i] = 1; // proven: subdivided, its pieces' partial sums are not used
            nodeErr[i] = proof[i];
          }
      for (size_t p = 0; p < activePieces; ++p)
      {
        if (postponed[pieces[p].item])
          continue;
        NodeError& ne = nodeErr[pieces[p].item];
        ne.sse += pieceErr[p].sse;
        ne.maxAbs = std::max(ne.maxAbs, pieceErr[p].maxAbs);
        ne.count += pieceErr[p].count;
      }
    }

    } // computed (not resumed)
    auto tD = now();
    if (timing)
      std::fprintf(stderr, "level %d: %zu nodes, %zu needed cells (%zu ring), residual %.3fs fit %.3fs error %.3fs (~%zu evaluations)\n",
        d, count, neededCount, ringCount, secs(tA, tB), secs(tB, tC), secs(tC, tD), evals);
    if (save && stable)
    {
      save->valid = true;
      save->depth = d;
      save->nodes = tree.nodes;
      save->cells = cells;
      save->levelBegin = levelBegin;
      if (!S.lowMemory)
        save->recon = recon; // (low memory: nothing to keep, the next pass recomputes)
      save->nodeErr = nodeErr;
      save->pend = pend;
      save->postponed = postponed;
    }
    for (size_t i = 0; i < count && stable; ++i)
      if (nodeErr[i].count > 0 && unstable(nodeErr[i]))
        stable = false;
    // 4. Subdivide (BFS: the children of this depth's nodes are the next depth, in order).
    std::vector<Cell> next;
    std::vector<uint8_t> nextPend;
    if (d < maxDepth)
      for (size_t i = 0; i < count; ++i)
      {
        if (nodeErr[i].count <= 0)
          continue;
        if (!rule(nodeErr[i], d))
        {
          out.saturated = false;
          continue;
        }
        tree.nodes[levelBegin + i].firstChild =
          static_cast<uint32_t>(tree.nodes.size() + next.size());
        for (int k = 0; k < 8; ++k)
          next.push_back(Cell{ 2 * cells[i].x + (k & 1), 2 * cells[i].y + ((k >> 1) & 1),
            2 * cells[i].z + (k >> 2) });
        nextPend.insert(nextPend.end(), 8,
          static_cast<uint8_t>(postponed[i] ? pend[i] : static_cast<uint8_t>(d + 1)));
      }
    levelBegin = tree.nodes.size();
    tree.nodes.resize(tree.nodes.size() + next.size(), PackedNode{});
    cells.swap(next);
    pend.swap(nextPend);
    if (maxNodes > 0 && tree.nodes.size() > maxNodes)
    {
      out.ok = false;
      return true; // abandoned, not an error
    }
    if (tree.nodes.size() >= 0xFFFFFFF0ull)
    {
      if (err)
        *err = "the octree would exceed 2^32 nodes";
      return false;
    }
  }

  // Whole-volume error (deterministic: per-slice partials summed in order).
  if (S.lowMemory)
  {
    // No reconstruction kept: F on every input sample from scratch, row by row through the
    // descent cache; each slice's squared errors are summed in index order, the slices in
    // order, exactly as the loop over recon below (the same sum, bit for bit).
    if (S.control && S.control->progress)
      S.control->progress(progressHi - 0.02 * (progressHi - progressLo), "error");
    const int nz = S.dims[2];
    std::vector<double> sse(nz), mx(nz);
    const OctreeView v = tree.view();
    auto tE = now();
    withReader(S.in, [&](auto rd) {
#pragma omp parallel for schedule(dynamic, 1) num_threads(S.threads)
      for (int z = 0; z < nz; ++z)
      {
        double a = 0, m = 0;
        if (!aborted(S))
          for (int y = 0; y < ny; ++y)
          {
            const float uy = (y + 0.5f) * invN, uz = (z + 0.5f) * invN;
            const size_t base = fidx(0, y, z);
            if (blend == 1)
              finalRow<1>(v, invN, uy, uz, nx, base, rd, a, m);
            else if (blend == 4)
              finalRow<4>(v, invN, uy, uz, nx, base, rd, a, m);
            else
              finalRow<8>(v, invN, uy, uz, nx, base, rd, a, m);
          }
        sse[z] = a;
        mx[z] = m;
      }
    });
    if (aborted(S))
      return false;
    if (timing)
      std::fprintf(stderr, "whole-volume error (low memory): %.3fs\n", secs(tE, now()));
    out.sse = 0;
    out.maxAbs = 0;
    for (int z = 0; z < nz; ++z)
    {
      out.sse += sse[z];
      out.maxAbs = std::max(out.maxAbs, mx[z]);
    }
  }
  else
  {
    const int nz = S.dims[2];
    std::vector<double> sse(nz), mx(nz);
    const size_t slice = static_cast<size_t>(S.dims[0]) * S.dims[1];
    withReader(S.in, [&](auto rd) {
#pragma omp parallel for schedule(static) num_threads(S.threads)
      for (int z = 0; z < nz; ++z)
      {
        double a = 0, m = 0;
        for (size_t i = slice * z, e = slice * (z + 1); i < e; ++i)
        {
          double ev = static_cast<double>(recon[i]) - rd(i);
          a += ev * ev;
          m = std::max(m, std::fabs(ev));
        }
        sse[z] = a;
        mx[z] = m;
      }
    });
    out.sse = 0;
    out.maxAbs = 0;
    for (int z = 0; z < nz; ++z)
    {
      out.sse += sse[z];
      out.maxAbs = std::max(out.maxAbs, mx[z]);
    }
  }
  out.ok = true;
  return true;
}

} // namespace

bool fitOctree(const FitInput& input, const FitParameters& params, Octree& out,
  std::string* err, const FitControl& control, FitReport* report)
{
  auto t0 = std::chrono::steady_clock::now();
  out = Octree();
  auto fail = [&](const std::string& m) {
    if (err)
      *err = m;
    out = Octree();
    return false;
  };
  if (!input.data)
    return fail("no input samples");
  for (int a = 0; a < 3; ++a)
    if (input.dims[a] < 1)
      return fail("the input is empty (a dimension is < 1)");
  if (input.components < 1 || input.component < 0 || input.component >= input.components)
    return fail("component index outside the tuple");
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(input.origin[a]) || !std::isfinite(input.spacing[a]) || input.spacing[a] == 0)
      return fail("origin and spacing must be finite and spacing non-zero");
  if (!(params.threshold >= 0) || !std::isfinite(params.threshold))
    return fail("the threshold must be a finite number >= 0");
  if (params.blend != 1 && params.blend != 4 && params.blend != 8)
    return fail("blend must be 1, 4 or 8");

  Setup S;
  S.in = input;
  S.params = params;
  S.control = &control;
#ifdef _OPENMP
  S.threads = control.threads > 0 ? control.threads : omp_get_max_threads();
#else
  S.threads = 1;
#endif
  for (int a = 0; a < 3; ++a)
    S.dims[a] = input.dims[a];
  S.L = static_cast<int>(cubeLog2ForDims(S.dims));
  if (S.L > MaxLevels)
    return fail("the input is too large for the octree's depth limit");
  S.N = 1 << S.L;
  S.count = static_cast<size_t>(S.dims[0]) * S.dims[1] * S.dims[2];
  // Auto: without the running reconstruction where it would be larger than the input
  // (samples of fewer than 4 bytes) and at least AutoLowSamples floats; smaller or wider
  // inputs keep the faster running reconstruction (Docs/Fitting.md "Memory").
  S.lowMemory = control.memory == FitControl::Memory::Low ||
    (control.memory == FitControl::Memory::Auto && scalarKindSize(input.kind) < 4 &&
      S.count >= FitControl::AutoLowSamples);
  if (const char* m = std::getenv("RBF_FIT_MEMORY")) // A/B in benchmarks: low | recon
    S.lowMemory = std::strcmp(m, "low") == 0 ? true : (std::strcmp(m, "recon") == 0 ? false : S.lowMemory);
  if (control.progress)
    control.progress(0.0, "scan");
  if (!scanInput(S, err))
  {
    out = Octree();
    return false;
  }
  if (aborted(S))
    return fail("aborted");
  const double range = S.vmax - S.vmin;

  OctreeInfo info;
  for (int a = 0; a < 3; ++a)
  {
    info.dims[a] = input.dims[a];
    info.origin[a] = input.origin[a];
    info.spacing[a] = input.spacing[a];
  }
  info.log2N = static_cast<uint32_t>(S.L);
  info.valueMin = S.vmin;
  info.valueMax = S.vmax;
  info.fit = params;

  FitReport rep;
  rep.valueRange = range;
  PassResult best;
  if (range == 0)
  {
    // A constant volume: one node reproduces it exactly; no fitting can improve on it.
    PackedNode n{};
    n.w0 = static_cast<float>(S.vmin);
    for (int a = 0; a < 3; ++a)
    {
      n.mu[a] = 128;
      n.sigma[a] = 0.5f;
    }
    best.tree.nodes.push_back(n);
    best.sse = 0;
    best.maxAbs = std::fabs(static_cast<double>(n.w0) - S.vmin);
    best.ok = true;
    rep.nodeThreshold = params.threshold;
  }
  else
  {
    if (control.progress)
      control.progress(0.02, "pyramid");
    buildPyramid(S);
    if (aborted(S))
      return fail("aborted");
    std::vector<float> recon(S.lowMemory ? 0 : S.count);
    const double tau = params.threshold * range;
    std::string perr;
    if (params.thresholdMode == ThresholdMode::NodeRMS)
    {
      auto rule = [tau](const NodeError& e, int) { return std::sqrt(e.sse / e.count) > tau; };
      auto never = [](const NodeError&) { return false; };
      if (!fitPass(S, rule, best, recon, 0.05, FitPassesEnd, 0, &perr, nullptr, nullptr, never))
        return fail(perr.empty() ? "aborted" : perr);
      rep.nodeThreshold = params.threshold;
    }
    else if (params.thresholdMode == ThresholdMode::MaxAbsolute)
    {
      // Blending with finer neighbours can push a finished cell's samples over the bound,
      // and full-resolution nodes cannot be refined: tighten the per-node bound and refit.
      double t = tau;
      bool met = false;
      for (int pass = 0; pass < 8 && !met; ++pass)
      {
        auto rule = [t](const NodeError& e, int) { return e.maxAbs > t; };
        PassResult pr;
        double lo = 0.05 + (FitPassesEnd - 0.05) * pass / 8.0,
               hi = 0.05 + (FitPassesEnd - 0.05) * (pass + 1) / 8.0;
        auto never = [](const NodeError&) { return false; };
        if (!fitPass(S, rule, pr, recon, lo, hi, 0, &perr, nullptr, nullptr, never))
          return fail(perr.empty() ? "aborted" : perr);
        rep.passes = pass + 1;
        rep.nodeThreshold = t / range;
        best = std::move(pr);
        met = best.maxAbs <= tau;
        if (!met)
          t *= std::max(0.3, std::min(0.8, 0.9 * tau / best.maxAbs));
      }
      if (!met)
      {
        std::ostringstream m;
        m << "the max-error bound " << 100.0 * params.threshold
          << "% of the range is not reachable: best max error " << 100.0 * best.maxAbs / range
          << "% after " << rep.passes << " fits (even full-resolution nodes miss it)";
        return fail(m.str());
      }
    }
    else
    {
      // Global RMS: subdivide when a node's squared-error sum exceeds lambda, bisecting
      // lambda (log scale) over complete fits; keep the feasible fit with the fewest nodes.
      const double target = tau * tau * static_cast<double>(S.count);
      // Leaves end with squared errors below lambda, on average a fraction of it; guess
      // about one leaf per 32 samples. The total SSE is close to a power of lambda, so the
      // next lambda comes from a secant in log-log space through the last fits (clamped to
      // the bracket), bisection where that is not available.
      double lam = std::max(target * 100.0 / static_cast<double>(S.count), 1e-300);
      double lo = std::numeric_limits<double>::quiet_NaN(); // feasible (or no better) side
      double hi = std::numeric_limits<double>::quiet_NaN(); // infeasible side
      double sseLo = -1, sseHi = -1;
      double prevLam = -1, prevSse = -1;
      uint64_t bestNodes = 0;
      PassResult fallback; // the most refined infeasible fit, if nothing meets the target
      Snapshot snap;
      bool fallbackSaturated = false;
      double fallbackLam = std::numeric_limits<double>::infinity();
      const int maxPasses = 12;
      int pass = 0;
      for (; pass < maxPasses; ++pass)
      {
        auto rule = [lam](const NodeError& e, int) { return e.sse > lam; };
        PassResult pr;
        double plo = 0.05 + (FitPassesEnd - 0.05) * pass / maxPasses,
               phi = 0.05 + (FitPassesEnd - 0.05) * (pass + 1) / maxPasses;
        // Once lambda is bracketed, every later lambda lies inside the bracket: decisions
        // of nodes whose SSE is outside it are the same in all later fits, so a fit can
        // resume from the deepest level above which no decision depended on lambda.
        const bool noResume = std::getenv("RBF_FIT_NO_RESUME") != nullptr; // for tests
        const bool bracketed = !noResume && !std::isnan(lo) && !std::isnan(hi);
        const double bl = bracketed ? lo : 0, bh = bracketed ? hi : 0;
        auto unstable = [bl, bh](const NodeError& e) { return e.sse > bl && e.sse <= bh; };
        if (!fitPass(S, rule, pr, recon, plo, phi, bestNodes, &perr,
              bracketed && snap.valid ? &snap : nullptr, bracketed ? &snap : nullptr, unstable))
          return fail(perr.empty() ? "aborted" : perr);
        double sse = pr.ok ? pr.sse : -1;
        bool closeEnough = false;
        if (!pr.ok)
        {
          lo = std::isnan(lo) ? lam : std::max(lo, lam); // more nodes than a feasible fit
          sseLo = -1;
        }
        else if (pr.sse <= target)
        {
          if (!bestNodes || pr.tree.nodes.size() <= bestNodes)
          {
            best = std::move(pr);
            bestNodes = best.tree.nodes.size();
            rep.nodeThreshold = lam / (range * range);
          }
          if (std::isnan(lo) || lam >= lo)
          {
            lo = lam;
            sseLo = sse;
          }
          closeEnough = sse >= 0.97 * target;
        }
        else
        {
          if (std::isnan(hi) || lam <= hi)
          {
            hi = lam;
            sseHi = sse;
          }
          if (lam < fallbackLam)
          {
            fallbackSaturated = pr.saturated;
            fallback = std::move(pr);
            fallbackLam = lam;
          }
        }
        if (closeEnough)
          break;
        // log-log slope of SSE against lambda from the last two fits (0.5 if unknown)
        double slope = 0.5;
        if (sse > 0 && prevSse > 0 && prevLam > 0 && prevLam != lam && prevSse != sse)
          slope = std::min(2.0, std::max(0.1, std::log(sse / prevSse) / std::log(lam / prevLam)));
        if (sse > 0)
        {
          prevLam = lam;
          prevSse = sse;
        }
        if (std::isnan(lo))
        {
          if (lam < 1e-30 * target || fallbackSaturated)
            break; // even full refinement misses the target
          double f = sse > 0 ? std::pow(0.97 * target / sse, 1.0 / slope) : 0.25;
          lam *= std::min(0.5, std::max(1.0 / 64, f));
        }
        else if (std::isnan(hi))
        {
          if (bestNodes <= 1)
            break; // the root alone meets the target
          double f = sse > 0 ? std::pow(0.97 * target / sse, 1.0 / slope) : 4.0;
          lam *= std::max(2.0, std::min(64.0, f));
        }
        else
        {
          if (hi / lo < 1.08)
            break;
          double l = std::log(lo), h = std::log(hi), m = 0.5 * (l + h);
          if (sseLo > 0 && sseHi > 0 && sseHi > sseLo)
          {
            double t = std::log(0.985 * target);
            m = l + (t - std::log(sseLo)) * (h - l) / (std::log(sseHi) - std::log(sseLo));
            m = std::min(h - 0.1 * (h - l), std::max(l + 0.1 * (h - l), m));
          }
          lam = std::exp(m);
        }
      }
      rep.passes = std::min(pass + 1, maxPasses);
      if (!bestNodes)
      {
        // Unreachable target: return the most refined fit; its RMS says by how much.
        best = std::move(fallback);
        rep.nodeThreshold = fallbackLam / (range * range);
        if (best.tree.nodes.empty())
          return fail("global RMS fit produced no tree");
      }
    }
  }

  out.nodes = std::move(best.tree.nodes);
  out.info = info;
  const double rms = std::sqrt(best.sse / static_cast<double>(S.count));
  out.info.results.rmsPercent = range > 0 ? 100.0 * rms / range : 0.0;
  out.info.results.maxPercent = range > 0 ? 100.0 * best.maxAbs / range : 0.0;
  // The bounds pass takes seconds on large fits: it reports as "bounds" and can be aborted.
  BoundsControl bounds;
  bounds.progress = [&control](double f) {
    if (control.progress)
      control.progress(FitPassesEnd + (1.0 - FitPassesEnd) * f, "bounds");
    return control.abort && control.abort->load(std::memory_order_relaxed);
  };
  if (!computeConservativeBounds(out, bounds))
    return fail("aborted");
  const std::string v = out.validate();
  if (!v.empty())
    return fail("internal error, the fitted octree is invalid: " + v);
  auto t1 = std::chrono::steady_clock::now();
  rep.seconds = std::chrono::duration<double>(t1 - t0).count();
  // results.seconds stays 0: the octree (and its file) must be identical for any thread
  // count and run; the time is in the report.
  out.info.results.seconds = 0.0;
  rep.rbfs = out.nodes.size();
  rep.levels = out.levels();
  rep.rmsAbsolute = rms;
  rep.lowMemory = S.lowMemory;
  rep.maxAbsolute = best.maxAbs;
  if (control.progress)
    control.progress(1.0, "done");
  if (report)
    *report = rep;
  return true;
}

} // namespace rbf
