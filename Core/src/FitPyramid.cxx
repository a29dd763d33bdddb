// SPDX-License-Identifier: BSD-3-Clause
// The box-downsampled pyramid (paper 3.1) and the residuals at a level's sample positions.
#include "FitInternal.h"

#include <limits>

namespace rbf
{
namespace fit
{

namespace
{

/// A distributed piece's scan: range and sum over its owned box, reduced over the pieces.
bool scanPiece(Setup& S, std::string* err)
{
  double l = std::numeric_limits<double>::infinity(), h = -l, s = 0;
  bool bad = false;
  withReader(S.in, [&](auto rd) {
    for (int z = S.ownLo[2]; z < S.ownHi[2] && !bad; ++z)
      for (int y = S.ownLo[1]; y < S.ownHi[1] && !bad; ++y)
        for (int x = S.ownLo[0]; x < S.ownHi[0]; ++x)
        {
          const double v = rd(sampleIndex(S, x, y, z));
          if (!std::isfinite(v))
          {
            bad = true;
            break;
          }
          l = std::min(l, v);
          h = std::max(h, v);
          s += v;
        }
  });
  double mx[3] = { -l, h, bad ? 1.0 : 0.0 };
  const bool ok = reduce(S, mx, 3, FitControl::ReduceOp::Max) &&
    reduce(S, &s, 1, FitControl::ReduceOp::Sum);
  if (!ok || mx[2] > 0)
  {
    if (err)
      *err = !ok ? "the reduction over the pieces failed"
                 : (bad ? "the input has NaN or infinite samples"
                        : "another piece's input has NaN or infinite samples");
    return false;
  }
  S.vmin = -mx[0];
  S.vmax = mx[1];
  S.mean = s / static_cast<double>(S.count);
  return true;
}

/**
 * A distributed piece's level d = L-3 (samples of 4^3 input samples): each piece computes
 * the samples whose first input sample it owns (their 4^3 samples lie in its input), the
 * rest are -inf, and a max over the pieces gives every piece the whole level, bit for bit
 * the single fit's (the same float operations on the same samples). The coarser levels are
 * then made from it as in a single fit.
 */
bool reducedLevel(Setup& S, int d)
{
  const std::array<int, 3> e = S.pext[d];
  const int s = S.N >> (d + 1);
  const size_t n = static_cast<size_t>(e[0]) * e[1] * e[2];
  std::vector<double> v(n, -std::numeric_limits<double>::infinity());
  int lo[3], hi[3];
  for (int a = 0; a < 3; ++a)
  {
    lo[a] = (S.ownLo[a] + s - 1) / s; // first sample whose first input sample is owned
    hi[a] = std::min(e[a], (S.ownHi[a] + s - 1) / s);
  }
  withReader(S.in, [&](auto rd) {
    auto fine = [&](int x, int y, int z) {
      return static_cast<double>(finestLevelValue(S, rd, x, y, z));
    };
#pragma omp parallel for schedule(dynamic, 1) num_threads(S.threads)
    for (int z = lo[2]; z < hi[2]; ++z)
      for (int y = lo[1]; y < hi[1]; ++y)
        for (int x = lo[0]; x < hi[0]; ++x)
          v[x + static_cast<size_t>(e[0]) * (y + static_cast<size_t>(e[1]) * z)] =
            boxMean(S, d, x, y, z, fine);
  });
  if (!reduce(S, v.data(), n, FitControl::ReduceOp::Max))
    return false;
  float* out = S.pyr[d].data();
  for (size_t i = 0; i < n; ++i)
    out[i] = static_cast<float>(v[i]);
  return true;
}

} // namespace

bool scanInput(Setup& S, std::string* err)
{
  if (S.dist)
    return scanPiece(S, err);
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

bool buildPyramid(Setup& S)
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
    if (S.dist && d == L - 3)
    {
      if (!reducedLevel(S, d))
        return false;
      continue;
    }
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
  return true;
}

void markCells(const Setup& S, const std::vector<Cell>& cells, int d, LevelCells& lc)
{
  lc.d = d;
  lc.cs = S.N >> d;
  for (int a = 0; a < 3; ++a)
    lc.cext[a] = (S.dims[a] + lc.cs - 1) / lc.cs;
  const int* cext = lc.cext;
  CellBits& active = lc.active;
  CellBits& needed = lc.needed;
  active.reset(cext);
  needed.reset(cext);
  const size_t count = cells.size();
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
  lc.neededList.clear();
  lc.ringList.clear();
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
      lc.neededList.push_back(c);
      if (!active.test(i))
        lc.ringList.push_back(c);
    }
  }
}

namespace
{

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

} // namespace

void computeResiduals(const Setup& S, const Octree& tree, LevelCells& lc)
{
  const int d = lc.d;
  const int L = S.L;
  const bool fullRes = d == L - 1;
  const bool fullResF = fullRes && S.lowMemory;
  if (fullRes && !fullResF)
    return; // the full-resolution fit reads input - recon directly
  const OctreeView view = tree.view();
  const int R = 2 << d; // level samples per axis
  const std::array<int, 3> pe = S.pext[d];
  const int blend = blendOf(S);
  const CellBits& needed = lc.needed;
  std::vector<float>& res = lc.res;
  lc.neededRank.resize(needed.words.size());
  uint32_t rank = 0;
  for (size_t w = 0; w < needed.words.size(); ++w)
  {
    lc.neededRank[w] = rank;
    rank += static_cast<uint32_t>(__builtin_popcountll(needed.words[w]));
  }
  const std::vector<Cell>& neededList = lc.neededList;
  res.assign(8 * neededList.size(), 0.0f);
  const bool finest = d == L - 2; // not stored: made from the input here
  const float* pyr = finest || fullRes ? nullptr : S.pyr[d].data();
  const long nn = static_cast<long>(neededList.size());
  withReader(S.in, [&](auto rd) {
#pragma omp parallel for schedule(dynamic, 64) num_threads(S.threads)
    for (long i = 0; i < nn; ++i)
    {
      const Cell c = neededList[i];
      const int cp[3] = { static_cast<int>(c.x) * lc.cs, static_cast<int>(c.y) * lc.cs,
        static_cast<int>(c.z) * lc.cs };
      if (S.dist && d >= S.firstLocal && !boxesMeet(cp, lc.cs, S.dataLo, S.dataHi))
        continue; // beyond a piece's input: no node it fits reads it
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

} // namespace fit
} // namespace rbf
