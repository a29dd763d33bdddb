// SPDX-License-Identifier: BSD-3-Clause
// A node's centre and widths (paper 3.2): the centre at the block's largest residual, the
// widths by maximum likelihood or by greedy growth; and the fit of every node of a depth.
#include "FitInternal.h"

#include "rbf/CompactNode.h"

#include <cstring>

namespace rbf
{
namespace fit
{

namespace
{

/// Widths by maximum likelihood for the Gaussian centred at mu (WidthMethod::MLE).
void mleWidths(const Block& b, const double mu[3], double h, double sign, double shift,
  double sg[3])
{
  const double smin = 0.25 * h, smax = 8.0 * h;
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
}

/// Widths by greedy growth (WidthMethod::Iterative, Isotropic); phi gets the Gaussian.
void greedyWidths(const Block& b, const double mu[3], double h, bool iso, double sg[3],
  double* phi)
{
  const double smax = 8.0 * h;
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
        std::memcpy(sg, t, sizeof(t));
        std::memcpy(phi, trial, sizeof(double) * b.n);
      }
    }
}

} // namespace

/// Fit one node to its block; h is the level's sample spacing (octree units).
void fitNode(const Block& b, const Cell& c, int d, double h, const FitParameters& P,
  bool root, double rootConst, PackedNode& n)
{
  const double cell = 1.0 / static_cast<double>(1 << d);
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
    mleWidths(b, mu, h, sign, shift, sg);
  else
    greedyWidths(b, mu, h, P.widthMethod == WidthMethod::Isotropic, sg, phi);
  // Compact: the weights are solved for the widths the file will hold.
  if (P.encoding == NodeEncoding::Compact)
    for (int a = 0; a < 3; ++a)
      sg[a] = compact::widthValue(compact::nearestWidthCode(sg[a], d), d);
  if (P.widthMethod == WidthMethod::MLE || P.encoding == NodeEncoding::Compact)
    gaussian(b, mu, sg, phi);
  LsqResult w = solveWeights(b, phi, false, 0);
  n.w0 = static_cast<float>(w.w0);
  n.w1 = static_cast<float>(w.w1);
  for (int a = 0; a < 3; ++a)
    n.sigma[a] = static_cast<float>(sg[a]);
}

bool fitLevelNodes(const Setup& S, const PassState& ps, const LevelCells& lc,
  const std::vector<float>& recon, double rootConst, Octree& tree)
{
  const int d = lc.d;
  const std::vector<Cell>& cells = ps.cells;
  const size_t count = cells.size();
  const bool fullRes = d == S.L - 1;
  const bool fullResF = fullRes && S.lowMemory;
  const int R = 2 << d; // level samples per axis
  const double h = 1.0 / R;
  const std::array<int, 3> pe = S.pext[d];
  const int s = S.N >> (d + 1);
  const bool blendWeighted = blendOf(S) != 1;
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
      // A distributed piece fits its fine depths' nodes where its input reaches (the others
      // are the neutral node); the shallow depths' nodes all, as every piece does.
      const int cp[3] = { static_cast<int>(c.x) * lc.cs, static_cast<int>(c.y) * lc.cs,
        static_cast<int>(c.z) * lc.cs };
      const bool here = !S.dist || d < S.firstLocal || boxesMeet(cp, lc.cs, S.dataLo, S.dataHi);
      if (here && lc.active.inside(c.x, c.y, c.z))
      {
        int lo[3] = { 2 * static_cast<int>(c.x) - 1, 2 * static_cast<int>(c.y) - 1,
          2 * static_cast<int>(c.z) - 1 };
        for (int z = std::max(lo[2], 0); z <= std::min(lo[2] + 3, pe[2] - 1); ++z)
          for (int y = std::max(lo[1], 0); y <= std::min(lo[1] + 3, pe[1] - 1); ++y)
            for (int x = std::max(lo[0], 0); x <= std::min(lo[0] + 3, pe[0] - 1); ++x)
            {
              double w = axisCount(x, s, S.dims[0]) * axisCount(y, s, S.dims[1]) *
                axisCount(z, s, S.dims[2]);
              if (w <= 0 || (S.dist && fullRes && !inData(S, x, y, z)))
                continue;
              double r;
              if (fullResF)
                r = rd(sampleIndex(S, x, y, z)) - static_cast<double>(lc.res[lc.slot(x, y, z)]);
              else if (fullRes)
              {
                size_t j = sampleIndex(S, x, y, z);
                r = rd(j) - static_cast<double>(recon[j]);
              }
              else
                r = lc.res[lc.slot(x, y, z)];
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
    tree.nodes[ps.levelBegin + i] = fitted[i];
  return true;
}

} // namespace fit
} // namespace rbf
