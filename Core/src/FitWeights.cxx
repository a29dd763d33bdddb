// SPDX-License-Identifier: BSD-3-Clause
// A node's weights (paper 3.3): the weighted least squares for the constant w0 and the
// Gaussian's weight w1 over the node's block, and the Gaussian's values at the block.
#include "FitInternal.h"

namespace rbf
{
namespace fit
{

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

} // namespace fit
} // namespace rbf
