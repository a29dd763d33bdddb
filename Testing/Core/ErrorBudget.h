// SPDX-License-Identifier: BSD-3-Clause
// The renderer's error budget (Docs/Rendering.md, "Error budget") as checks that any
// backend's test can run: a float64 reference of the reconstructed function and its
// gradient (Docs/Reconstruction.md), written independently of rbf::evaluate (its own
// location-code walk from the root, double arithmetic, std::exp), the value and gradient
// bounds, and the image comparison (PSNR and largest channel difference of two RGBA8
// frames). Header-only and VTK-free, so the CPU core tests, the VTK rendering tests and the
// GPU tests share one definition.
#pragma once

#include "rbf/Octree.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>

namespace rbfbudget
{

/// |f~ - f| of a fast evaluation at a sample, as a fraction of the data range.
constexpr double ValueBudget = 1e-4;
/// |grad f~ - grad f| (Euclidean, octree units), as a fraction of the data range per finest
/// cell (range x 2^log2N): the same relative budget as the value over one cell.
constexpr double GradientBudget = 1e-4;
/// Image: the fast frame against the exact frame of the same scene.
constexpr double ImageMinPsnrDb = 45.0;
constexpr int ImageMaxChannel = 8; // of 255

/// The node of depth d at cell (cx, cy, cz), by its location code from the root; -1 where a
/// node on the way is a leaf (or its children lie outside the buffer).
inline long referenceNode(const rbf::Octree& t, int d, const int c[3])
{
  if (t.nodes.empty())
    return -1;
  long n = 0;
  for (int l = 1; l <= d; ++l)
  {
    const uint32_t first = t.nodes[static_cast<size_t>(n)].firstChild;
    if (first == 0 || static_cast<size_t>(first) + 8 > t.nodes.size())
      return -1;
    const int sh = d - l;
    const int child = ((c[0] >> sh) & 1) | (((c[1] >> sh) & 1) << 1) | (((c[2] >> sh) & 1) << 2);
    n = static_cast<long>(first) + child;
  }
  return n;
}

/**
 * F(u) in float64 with 1-, 4- or 8-sample blending down to maxLevel, and its gradient
 * (octree units) when grad is non-null: the sum over depths of the blend slots' partition-of-
 * unity weights times w0 + w1 exp(-|(u - mu) / sigma|^2 / 2), u clamped to the unit cube.
 */
inline double referenceEvaluate(
  const rbf::Octree& t, const double u0[3], int maxLevel, int blend, double grad[3] = nullptr)
{
  double u[3];
  for (int a = 0; a < 3; ++a)
    u[a] = std::min(1.0, std::max(0.0, u0[a]));
  const int levels = static_cast<int>(t.info.log2N) + 1;
  const int dMax = std::min(maxLevel, levels - 1);
  double value = 0.0, g[3] = { 0.0, 0.0, 0.0 };
  for (int d = 0; d <= dMax; ++d)
  {
    const int res = 1 << d;
    int own[3], nbr[3];
    double s[3], ds[3];
    for (int a = 0; a < 3; ++a)
    {
      const double c = u[a] * res;
      own[a] = std::min(res - 1, std::max(0, static_cast<int>(std::floor(c))));
      const double dd = c - own[a] - 0.5;
      nbr[a] = dd >= 0.0 ? own[a] + 1 : own[a] - 1;
      const bool exists = blend != 1 && nbr[a] >= 0 && nbr[a] < res;
      const double tt = std::min(0.5, std::fabs(dd));
      s[a] = exists ? 2.0 * tt * tt : 0.0;
      ds[a] = exists ? (dd >= 0.0 ? 4.0 : -4.0) * tt * res : 0.0;
    }
    // Slots: bit a set = the neighbour on axis a. 4-sample: own and one neighbour at most.
    double wt[8], wg[8][3], sum = 0.0, sg[3] = { 0.0, 0.0, 0.0 };
    bool used[8];
    for (int b = 0; b < 8; ++b)
    {
      const int bits = (b & 1) + ((b >> 1) & 1) + ((b >> 2) & 1);
      used[b] = blend == 8 || b == 0 || (blend == 4 && bits == 1);
      double f[3], df[3];
      for (int a = 0; a < 3; ++a)
      {
        const bool n = (b >> a) & 1;
        f[a] = n ? s[a] : 1.0 - s[a];
        df[a] = n ? ds[a] : -ds[a];
      }
      wt[b] = f[0] * f[1] * f[2];
      wg[b][0] = df[0] * f[1] * f[2];
      wg[b][1] = f[0] * df[1] * f[2];
      wg[b][2] = f[0] * f[1] * df[2];
      if (blend == 1)
      {
        wt[b] = b == 0 ? 1.0 : 0.0;
        wg[b][0] = wg[b][1] = wg[b][2] = 0.0;
      }
      if (used[b])
      {
        sum += wt[b];
        for (int a = 0; a < 3; ++a)
          sg[a] += wg[b][a];
      }
    }
    for (int b = 0; b < 8; ++b)
    {
      if (!used[b] || wt[b] <= 0.0)
        continue;
      int cell[3];
      bool inside = true;
      for (int a = 0; a < 3; ++a)
      {
        cell[a] = ((b >> a) & 1) ? nbr[a] : own[a];
        inside = inside && cell[a] >= 0 && cell[a] < res;
      }
      if (!inside)
        continue;
      const long n = referenceNode(t, d, cell);
      if (n < 0)
        continue;
      const rbf::PackedNode& nd = t.nodes[static_cast<size_t>(n)];
      double r2 = 0.0, dq[3];
      for (int a = 0; a < 3; ++a)
      {
        const double m = (cell[a] + nd.mu[a] / 256.0) / res;
        const double q = (u[a] - m) / nd.sigma[a];
        dq[a] = q / nd.sigma[a];
        r2 += q * q;
      }
      const double e = static_cast<double>(nd.w1) * std::exp(-0.5 * r2);
      const double gv = nd.w0 + e;
      double w = wt[b], wgr[3] = { wg[b][0], wg[b][1], wg[b][2] };
      if (blend == 4)
      {
        w = wt[b] / sum;
        for (int a = 0; a < 3; ++a)
          wgr[a] = (wg[b][a] - w * sg[a]) / sum;
      }
      value += w * gv;
      for (int a = 0; a < 3; ++a)
        g[a] += w * (-e * dq[a]) + gv * wgr[a];
    }
  }
  if (grad)
    for (int a = 0; a < 3; ++a)
      grad[a] = g[a];
  return value;
}

/// Largest errors seen against the reference, as fractions of the budgets' scales.
struct ValueCheck
{
  double range = 1.0;     // data range
  double gradScale = 1.0; // range x 2^log2N
  double maxValue = 0.0, maxGradient = 0.0;
  size_t samples = 0, gradients = 0;

  explicit ValueCheck(const rbf::Octree& t)
  {
    range = t.info.valueMax - t.info.valueMin;
    if (!(range > 0.0))
      range = 1.0;
    gradScale = range * static_cast<double>(1u << t.info.log2N);
  }
  void value(double fast, double ref)
  {
    maxValue = std::max(maxValue, std::fabs(fast - ref) / range);
    ++samples;
  }
  void gradient(const float fast[3], const double ref[3])
  {
    double e2 = 0.0;
    for (int a = 0; a < 3; ++a)
      e2 += (fast[a] - ref[a]) * (fast[a] - ref[a]);
    maxGradient = std::max(maxGradient, std::sqrt(e2) / gradScale);
    ++gradients;
  }
  bool ok() const { return maxValue <= ValueBudget && maxGradient <= GradientBudget; }
};

/// Two 8-bit frames of the same scene: PSNR over all channels (infinite when equal) and the
/// largest channel difference.
struct ImageCheck
{
  double psnr = 0.0;
  int maxChannel = 0;
  bool ok() const { return psnr >= ImageMinPsnrDb && maxChannel <= ImageMaxChannel; }
};

/// `channels` values of each frame (RGBA8: 4 per pixel; a window capture: 3).
inline ImageCheck compareChannels(const uint8_t* a, const uint8_t* b, size_t channels)
{
  ImageCheck c;
  double se = 0.0;
  for (size_t i = 0; i < channels; ++i)
  {
    const int d = std::abs(static_cast<int>(a[i]) - static_cast<int>(b[i]));
    c.maxChannel = std::max(c.maxChannel, d);
    se += static_cast<double>(d) * d;
  }
  const double mse = channels ? se / static_cast<double>(channels) : 0.0;
  c.psnr = mse > 0.0 ? 10.0 * std::log10(255.0 * 255.0 / mse) : INFINITY;
  return c;
}

inline ImageCheck compareRGBA8(const uint8_t* a, const uint8_t* b, size_t pixels)
{
  return compareChannels(a, b, 4 * pixels);
}

} // namespace rbfbudget
