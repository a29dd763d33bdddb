// SPDX-License-Identifier: BSD-3-Clause
// The joint refit of the weights (Docs/Fitting.md "Joint refit"): once a fit's structure,
// centres and widths are fixed, F is linear in the weights (w0, w1) of every node, and they
// are solved together by least squares over the input's samples instead of level by level.
//
// F = A x: column (n, w0) of A is B_n, column (n, w1) is B_n phi_n. With 1- and 8-sample
// blending both are separable (B_n is a product of per-axis blend weights that do not
// depend on which neighbours exist, phi_n a product of per-axis Gaussians), so A p is a sum
// of outer products over each node's support box and A^T r a sum of separable dot products:
// no descent, no exp in the loops. Conjugate gradients on the normal equations, 2x2 block
// Jacobi preconditioned, each iteration one forward pass (A p onto a slab of samples) and one
// adjoint pass (A^T of the slab onto the nodes), all sums in float64, in a fixed order.
#include "FitInternal.h"

#include "rbf/Bounds.h"
#include "rbf/CompactNode.h"

#include <cmath>
#include <limits>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace rbf
{
namespace fit
{

namespace
{

/// Slab of float64 samples the passes work on (bounds the refit's per-sample memory).
constexpr size_t SlabSamples = size_t(1) << 23; // 64 MiB

/// Tikhonov weight towards the level-by-level weights, relative to each weight's own
/// diagonal: keeps weights that the samples barely determine (a wide Gaussian on a small
/// support is almost its own constant term) from drifting to large opposite values.
constexpr double Ridge = 1e-6;

/// Per-node separable factors of the columns: per axis the support's first sample, its
/// length and the offset of its tables (b, then b * g, len values each) in `tab`.
struct Columns
{
  std::vector<int32_t> lo, len; // 3 per node
  std::vector<size_t> off;      // 3 per node
  std::vector<double> tab;
  std::vector<size_t> planeStart; // CSR: nodes whose support meets plane z
  std::vector<uint32_t> planeNodes;
  std::vector<size_t> slabStart; // CSR: nodes whose support meets slab s
  std::vector<uint32_t> slabNodes;
  int slabZ = 1, slabs = 0;
  int dims[3] = { 0, 0, 0 };
};

/// The blend weight of a depth-d node of cell k at sample i along an axis of N samples
/// (Docs/Reconstruction.md, "Blending"), in float64.
double axisBlend(int i, int k, int res, int N, int blend)
{
  const double c = (i + 0.5) / N * res;
  const int o = std::min(res - 1, std::max(0, static_cast<int>(std::floor(c))));
  const double dd = c - o - 0.5;
  const int n = dd >= 0 ? o + 1 : o - 1;
  const double t = std::min(0.5, std::fabs(dd));
  const double s = (blend != 1 && n >= 0 && n < res) ? 2 * t * t : 0.0;
  if (k == o)
    return 1 - s;
  return (blend != 1 && k == n) ? s : 0.0;
}

/// Depth and cell of every node from the BFS numbering.
void nodeCells(
  const std::vector<PackedNode>& nodes, std::vector<uint8_t>& depth, std::vector<Cell>& cell)
{
  depth.assign(nodes.size(), 0);
  cell.assign(nodes.size(), Cell{ 0, 0, 0 });
  for (size_t i = 0; i < nodes.size(); ++i)
  {
    const uint32_t c0 = nodes[i].firstChild;
    if (!c0)
      continue;
    for (uint32_t c = 0; c < 8 && c0 + c < nodes.size(); ++c)
    {
      depth[c0 + c] = static_cast<uint8_t>(depth[i] + 1);
      cell[c0 + c] =
        Cell{ 2 * cell[i].x + (c & 1), 2 * cell[i].y + ((c >> 1) & 1), 2 * cell[i].z + (c >> 2) };
    }
  }
}

void buildColumns(const std::vector<PackedNode>& nodes, const int dims[3], int log2N, int blend,
  Columns& C, int threads)
{
  const size_t n = nodes.size();
  const int N = 1 << log2N;
  std::vector<uint8_t> depth;
  std::vector<Cell> cell;
  nodeCells(nodes, depth, cell);
  for (int a = 0; a < 3; ++a)
    C.dims[a] = dims[a];
  C.lo.assign(3 * n, 0);
  C.len.assign(3 * n, 0);
  C.off.assign(3 * n, 0);
  size_t total = 0;
  for (size_t i = 0; i < n; ++i)
  {
    const int cs = N >> depth[i];
    const uint32_t k[3] = { cell[i].x, cell[i].y, cell[i].z };
    for (int a = 0; a < 3; ++a)
    {
      const int grow = blend == 1 ? 0 : cs / 2;
      const int lo = std::max(0, static_cast<int>(k[a]) * cs - grow);
      const int hi = std::min(dims[a], (static_cast<int>(k[a]) + 1) * cs + grow);
      C.lo[3 * i + a] = lo;
      C.len[3 * i + a] = std::max(0, hi - lo);
      C.off[3 * i + a] = total;
      total += 2 * static_cast<size_t>(C.len[3 * i + a]);
    }
  }
  C.tab.assign(total, 0.0);
#pragma omp parallel for schedule(dynamic, 256) num_threads(threads)
  for (long long ii = 0; ii < static_cast<long long>(n); ++ii)
  {
    const size_t i = static_cast<size_t>(ii);
    const PackedNode& nd = nodes[i];
    const int res = 1 << depth[i];
    const uint32_t k[3] = { cell[i].x, cell[i].y, cell[i].z };
    for (int a = 0; a < 3; ++a)
    {
      const double mu = (k[a] + nd.mu[a] / 256.0) / res, sg = nd.sigma[a];
      double* b = C.tab.data() + C.off[3 * i + a];
      const int len = C.len[3 * i + a];
      for (int t = 0; t < len; ++t)
      {
        const int s = C.lo[3 * i + a] + t;
        const double q = ((s + 0.5) / N - mu) / sg;
        b[t] = axisBlend(s, static_cast<int>(k[a]), res, N, blend);
        b[len + t] = b[t] * std::exp(-0.5 * q * q);
      }
    }
  }
  // Nodes per plane and per slab (counting sort: node order within each list).
  const int nz = dims[2];
  const size_t plane = static_cast<size_t>(dims[0]) * dims[1];
  C.slabZ = static_cast<int>(std::max<size_t>(1, std::min<size_t>(nz, SlabSamples / plane)));
  C.slabs = (nz + C.slabZ - 1) / C.slabZ;
  C.planeStart.assign(static_cast<size_t>(nz) + 1, 0);
  C.slabStart.assign(static_cast<size_t>(C.slabs) + 1, 0);
  auto live = [&](size_t i)
  { return C.len[3 * i] > 0 && C.len[3 * i + 1] > 0 && C.len[3 * i + 2] > 0; };
  for (size_t i = 0; i < n; ++i)
    if (live(i))
    {
      const int z0 = C.lo[3 * i + 2], z1 = z0 + C.len[3 * i + 2];
      for (int z = z0; z < z1; ++z)
        ++C.planeStart[z + 1];
      for (int s = z0 / C.slabZ; s <= (z1 - 1) / C.slabZ; ++s)
        ++C.slabStart[s + 1];
    }
  for (int z = 0; z < nz; ++z)
    C.planeStart[z + 1] += C.planeStart[z];
  for (int s = 0; s < C.slabs; ++s)
    C.slabStart[s + 1] += C.slabStart[s];
  C.planeNodes.resize(C.planeStart[nz]);
  C.slabNodes.resize(C.slabStart[C.slabs]);
  std::vector<size_t> pf(C.planeStart.begin(), C.planeStart.end() - 1),
    sf(C.slabStart.begin(), C.slabStart.end() - 1);
  for (size_t i = 0; i < n; ++i)
    if (live(i))
    {
      const int z0 = C.lo[3 * i + 2], z1 = z0 + C.len[3 * i + 2];
      for (int z = z0; z < z1; ++z)
        C.planeNodes[pf[z]++] = static_cast<uint32_t>(i);
      for (int s = z0 / C.slabZ; s <= (z1 - 1) / C.slabZ; ++s)
        C.slabNodes[sf[s]++] = static_cast<uint32_t>(i);
    }
}

/// q[plane z - z0] = (A p) on the planes [z0, z1) (x fastest).
void forwardSlab(const Columns& C, const std::vector<double>& p, int z0, int z1,
  std::vector<double>& q, int threads)
{
  const int nx = C.dims[0];
  const size_t plane = static_cast<size_t>(nx) * C.dims[1];
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (int z = z0; z < z1; ++z)
  {
    double* qz = q.data() + static_cast<size_t>(z - z0) * plane;
    std::fill(qz, qz + plane, 0.0);
    for (size_t e = C.planeStart[z]; e < C.planeStart[z + 1]; ++e)
    {
      const uint32_t i = C.planeNodes[e];
      const double p0 = p[2 * i], p1 = p[2 * i + 1];
      if (p0 == 0 && p1 == 0)
        continue;
      const int lx = C.len[3 * i], ly = C.len[3 * i + 1], lz = C.len[3 * i + 2];
      const double* bx = C.tab.data() + C.off[3 * i];
      const double* by = C.tab.data() + C.off[3 * i + 1];
      const double* bz = C.tab.data() + C.off[3 * i + 2];
      const int tz = z - C.lo[3 * i + 2];
      const double cz0 = bz[tz] * p0, cz1 = bz[lz + tz] * p1;
      for (int ty = 0; ty < ly; ++ty)
      {
        const double a0 = cz0 * by[ty], a1 = cz1 * by[ly + ty];
        double* row = qz + static_cast<size_t>(C.lo[3 * i + 1] + ty) * nx + C.lo[3 * i];
        for (int tx = 0; tx < lx; ++tx)
          row[tx] += a0 * bx[tx] + a1 * bx[lx + tx];
      }
    }
  }
}

/// out += A^T r over the planes [z0, z1) of slab s (r: those planes, x fastest).
void adjointSlab(
  const Columns& C, const double* r, int s, int z0, int z1, std::vector<double>& out, int threads)
{
  const int nx = C.dims[0];
  const size_t plane = static_cast<size_t>(nx) * C.dims[1];
  const long long b = static_cast<long long>(C.slabStart[s]),
                  e = static_cast<long long>(C.slabStart[s + 1]);
#pragma omp parallel for schedule(dynamic, 16) num_threads(threads)
  for (long long k = b; k < e; ++k)
  {
    const uint32_t i = C.slabNodes[static_cast<size_t>(k)];
    const int lx = C.len[3 * i], ly = C.len[3 * i + 1], lz = C.len[3 * i + 2];
    const double* bx = C.tab.data() + C.off[3 * i];
    const double* by = C.tab.data() + C.off[3 * i + 1];
    const double* bz = C.tab.data() + C.off[3 * i + 2];
    const int zs = std::max(C.lo[3 * i + 2], z0), ze = std::min(C.lo[3 * i + 2] + lz, z1);
    double acc0 = 0, acc1 = 0;
    for (int z = zs; z < ze; ++z)
    {
      const int tz = z - C.lo[3 * i + 2];
      double u0 = 0, u1 = 0;
      for (int ty = 0; ty < ly; ++ty)
      {
        const double* row = r + static_cast<size_t>(z - z0) * plane +
          static_cast<size_t>(C.lo[3 * i + 1] + ty) * nx + C.lo[3 * i];
        // Four partial sums a dot product: independent chains (and SIMD) for long rows.
        double a0[4] = { 0, 0, 0, 0 }, a1[4] = { 0, 0, 0, 0 };
        int tx = 0;
        for (; tx + 4 <= lx; tx += 4)
          for (int l = 0; l < 4; ++l)
          {
            a0[l] += bx[tx + l] * row[tx + l];
            a1[l] += bx[lx + tx + l] * row[tx + l];
          }
        for (; tx < lx; ++tx)
        {
          a0[0] += bx[tx] * row[tx];
          a1[0] += bx[lx + tx] * row[tx];
        }
        const double t0 = (a0[0] + a0[1]) + (a0[2] + a0[3]), t1 = (a1[0] + a1[1]) + (a1[2] + a1[3]);
        u0 += by[ty] * t0;
        u1 += by[ly + ty] * t1;
      }
      acc0 += bz[tz] * u0;
      acc1 += bz[lz + tz] * u1;
    }
    out[2 * i] += acc0;
    out[2 * i + 1] += acc1;
  }
}

bool stop(const FitControl* control)
{
  return control && control->abort && control->abort->load(std::memory_order_relaxed);
}

/// M p = A^T A p + ridge; false when aborted.
bool normalProduct(const Columns& C, const std::vector<double>& p, const std::vector<double>& ridge,
  std::vector<double>& slab, std::vector<double>& out, int threads, const FitControl* control)
{
  std::fill(out.begin(), out.end(), 0.0);
  for (int s = 0; s < C.slabs; ++s)
  {
    const int z0 = s * C.slabZ, z1 = std::min(C.dims[2], z0 + C.slabZ);
    forwardSlab(C, p, z0, z1, slab, threads);
    if (stop(control))
      return false;
    adjointSlab(C, slab.data(), s, z0, z1, out, threads);
    if (stop(control))
      return false;
  }
  for (size_t k = 0; k < out.size(); ++k)
    out[k] += ridge[k] * p[k];
  return true;
}

double dot(const std::vector<double>& a, const std::vector<double>& b)
{
  double s = 0;
  for (size_t k = 0; k < a.size(); ++k)
    s += a[k] * b[k];
  return s;
}

/// Each node's 2x2 diagonal block of A^T A (separable: products of per-axis sums), the
/// ridge on the diagonal and whether any sample sees the node.
void diagonalBlocks(const Columns& C, size_t n, std::vector<double>& d00, std::vector<double>& d01,
  std::vector<double>& d11, std::vector<double>& ridge, std::vector<uint8_t>& live)
{
  d00.assign(n, 0.0);
  d01.assign(n, 0.0);
  d11.assign(n, 0.0);
  ridge.assign(2 * n, 0.0);
  live.assign(n, 0);
  for (size_t i = 0; i < n; ++i)
  {
    double a = 1, b = 1, g = 1;
    for (int ax = 0; ax < 3; ++ax)
    {
      const int len = C.len[3 * i + ax];
      const double* t = C.tab.data() + C.off[3 * i + ax];
      double sa = 0, sb = 0, sg = 0;
      for (int k = 0; k < len; ++k)
      {
        sa += t[k] * t[k];
        sb += t[k] * t[len + k];
        sg += t[len + k] * t[len + k];
      }
      a *= sa;
      b *= sb;
      g *= sg;
    }
    live[i] = a > 0 && g > 0;
    d00[i] = a;
    d01[i] = b;
    d11[i] = g;
    ridge[2 * i] = Ridge * a;
    ridge[2 * i + 1] = Ridge * g;
  }
}

/// Squared-error sum and max |error| of A x against the input's samples (float64).
template <class Rd>
bool errorOf(const Columns& C, const Rd& rd, const std::vector<double>& x,
  std::vector<double>& slab, int threads, const FitControl* control, double& sse, double& mx)
{
  const size_t plane = static_cast<size_t>(C.dims[0]) * C.dims[1];
  std::vector<double> ps(static_cast<size_t>(C.dims[2])), pm(static_cast<size_t>(C.dims[2]));
  for (int s = 0; s < C.slabs; ++s)
  {
    const int z0 = s * C.slabZ, z1 = std::min(C.dims[2], z0 + C.slabZ);
    forwardSlab(C, x, z0, z1, slab, threads);
    if (stop(control))
      return false;
#pragma omp parallel for schedule(static) num_threads(threads)
    for (int z = z0; z < z1; ++z)
    {
      const double* q = slab.data() + static_cast<size_t>(z - z0) * plane;
      const size_t base = static_cast<size_t>(z) * plane;
      double a = 0, m = 0;
      for (size_t k = 0; k < plane; ++k)
      {
        const double e = q[k] - rd(base + k);
        a += e * e;
        m = std::max(m, std::fabs(e));
      }
      ps[static_cast<size_t>(z)] = a;
      pm[static_cast<size_t>(z)] = m;
    }
  }
  sse = 0;
  mx = 0;
  for (int z = 0; z < C.dims[2]; ++z)
  {
    sse += ps[static_cast<size_t>(z)];
    mx = std::max(mx, pm[static_cast<size_t>(z)]);
  }
  return true;
}

} // namespace

bool refitWeights(const FitInput& in, const int dims[3], int log2N, int blend, int iterations,
  bool compact, int threads, const FitControl* control, std::vector<PackedNode>& nodes,
  RefitStats* stats, double progressLo, double progressHi)
{
  RefitStats st;
  const size_t n = nodes.size();
  Columns C;
  buildColumns(nodes, dims, log2N, blend, C, threads);
  const size_t plane = static_cast<size_t>(dims[0]) * dims[1];
  std::vector<double> slab(plane * static_cast<size_t>(C.slabZ));
  st.bytes = C.tab.size() * sizeof(double) + slab.size() * sizeof(double) +
    (C.planeNodes.size() + C.slabNodes.size()) * sizeof(uint32_t) +
    n * (3 * (2 * sizeof(int32_t) + sizeof(size_t)) + 9 * 2 * sizeof(double));
  if (stop(control))
    return false;

  // Right-hand side c = A^T v (the input's samples, slab by slab) and the diagonal blocks.
  std::vector<double> c(2 * n, 0.0);
  withReader(in,
    [&](auto rd)
    {
      for (int s = 0; s < C.slabs; ++s)
      {
        const int z0 = s * C.slabZ, z1 = std::min(dims[2], z0 + C.slabZ);
        const long long m = static_cast<long long>(plane) * (z1 - z0);
        const size_t base = static_cast<size_t>(z0) * plane;
#pragma omp parallel for schedule(static) num_threads(threads)
        for (long long k = 0; k < m; ++k)
          slab[static_cast<size_t>(k)] = rd(base + static_cast<size_t>(k));
        adjointSlab(C, slab.data(), s, z0, z1, c, threads);
      }
    });
  if (stop(control))
    return false;
  std::vector<double> d00, d01, d11, ridge;
  std::vector<uint8_t> live;
  diagonalBlocks(C, n, d00, d01, d11, ridge, live);
  // Preconditioner: the inverse of each node's 2x2 diagonal block (ridge included; positive
  // definite: d01^2 <= d00 d11 by Cauchy-Schwarz). Nodes without samples stay as they are.
  auto precondition = [&](const std::vector<double>& r, std::vector<double>& z)
  {
    for (size_t i = 0; i < n; ++i)
    {
      if (!live[i])
      {
        z[2 * i] = z[2 * i + 1] = 0;
        continue;
      }
      const double a = d00[i] + ridge[2 * i], b = d01[i], g = d11[i] + ridge[2 * i + 1];
      const double det = a * g - b * b;
      z[2 * i] = (g * r[2 * i] - b * r[2 * i + 1]) / det;
      z[2 * i + 1] = (a * r[2 * i + 1] - b * r[2 * i]) / det;
    }
  };
  std::vector<double> x(2 * n), x0(2 * n);
  for (size_t i = 0; i < n; ++i)
  {
    x[2 * i] = nodes[i].w0;
    x[2 * i + 1] = nodes[i].w1;
  }
  x0 = x;
  // Solve (A^T A + R) x = A^T v + R x0 from x = x0: r = A^T v - A^T A x0.
  std::vector<double> r(2 * n), z(2 * n), p(2 * n), mp(2 * n);
  if (!normalProduct(C, x, ridge, slab, mp, threads, control))
    return false;
  for (size_t k = 0; k < 2 * n; ++k)
    r[k] = live[k / 2] ? c[k] + ridge[k] * x0[k] - mp[k] : 0.0;
  precondition(r, z);
  p = z;
  double rz = dot(r, z);
  st.residual0 = std::sqrt(std::max(rz, 0.0));
  st.residual = st.residual0;
  for (int it = 0; it < iterations && rz > 0; ++it)
  {
    if (control && control->progress)
      control->progress(progressLo + (progressHi - progressLo) * it / iterations, "refit");
    if (!normalProduct(C, p, ridge, slab, mp, threads, control))
      return false;
    for (size_t k = 0; k < 2 * n; ++k)
      if (!live[k / 2])
        mp[k] = 0;
    const double pmp = dot(p, mp);
    if (!(pmp > 0))
      break;
    const double alpha = rz / pmp;
    for (size_t k = 0; k < 2 * n; ++k)
    {
      x[k] += alpha * p[k];
      r[k] -= alpha * mp[k];
    }
    precondition(r, z);
    const double rz1 = dot(r, z);
    st.iterations = it + 1;
    st.residual = std::sqrt(std::max(rz1, 0.0));
    // Converged to float64 precision: further steps only add rounding.
    if (rz1 <= 1e-28 * st.residual0 * st.residual0)
      break;
    const double beta = rz1 / rz;
    rz = rz1;
    for (size_t k = 0; k < 2 * n; ++k)
      p[k] = z[k] + beta * p[k];
  }
  for (size_t i = 0; i < n; ++i)
  {
    const float w0 = static_cast<float>(x[2 * i]), w1 = static_cast<float>(x[2 * i + 1]);
    if (!std::isfinite(w0) || !std::isfinite(w1))
      return false; // (cannot happen with a positive definite system; keep what was fitted)
  }
  std::vector<PackedNode> refit = nodes;
  for (size_t i = 0; i < n; ++i)
  {
    refit[i].w0 = static_cast<float>(x[2 * i]);
    refit[i].w1 = static_cast<float>(x[2 * i + 1]);
  }
  if (compact && !quantizeAllLevels(refit))
    return false;
  // The errors of the weights as stored (float32 or the lattice), before and after.
  bool ok = true;
  withReader(in,
    [&](auto rd)
    {
      ok = errorOf(C, rd, x0, slab, threads, control, st.sseBefore, st.maxBefore);
      for (size_t i = 0; i < n && ok; ++i)
      {
        x[2 * i] = refit[i].w0;
        x[2 * i + 1] = refit[i].w1;
      }
      ok = ok && errorOf(C, rd, x, slab, threads, control, st.sseAfter, st.maxAfter);
    });
  if (!ok)
    return false;
  nodes.swap(refit);
  if (stats)
    *stats = st;
  return true;
}

bool quantizeAllLevels(std::vector<PackedNode>& nodes)
{
  size_t begin = 0, end = nodes.empty() ? 0 : 1;
  while (begin < end)
  {
    size_t children = 0;
    for (size_t i = begin; i < end; ++i)
      children += nodes[i].firstChild ? 8 : 0;
    if (!compact::quantizeLevelWeights(nodes.data() + begin, end - begin))
      return false;
    begin = end;
    end = std::min(nodes.size(), end + children);
  }
  return true;
}

bool refitPassResult(const Setup& S, double progressLo, double progressHi, PassResult& out)
{
  std::vector<PackedNode> nodes = out.tree.nodes;
  RefitStats st;
  const bool ok = refitWeights(S.in, S.dims, S.L, blendOf(S),
    static_cast<int>(S.params.refitIterations), S.params.encoding == NodeEncoding::Compact,
    S.threads, S.control, nodes, &st, progressLo, progressHi);
  if (aborted(S))
    return false;
  out.refit = st;
  out.refitKept = ok && st.sseAfter < st.sseBefore;
  if (ok)
  {
    // Least squares cannot raise the squared error in float64; rounding the weights to
    // float32 or the lattice can, in principle: keep the better.
    if (out.refitKept)
      out.tree.nodes.swap(nodes);
    out.sse = out.refitKept ? st.sseAfter : st.sseBefore;
    out.maxAbs = out.refitKept ? st.maxAfter : st.maxBefore;
  }
  return ok || exactError(S, out);
}

bool exactError(const Setup& S, PassResult& out)
{
  // From scratch: the running reconstruction, if any, holds the level-by-level weights.
  Setup fresh = S;
  fresh.lowMemory = true;
  std::vector<float> none;
  const double p = S.control && S.control->progress ? FitPassesEnd : 0;
  return wholeVolumeError(fresh, none, p, p, out);
}

} // namespace fit

bool refitOctree(const FitInput& input, Octree& tree, int iterations, std::string* err,
  const FitControl& control, RefitStats* stats)
{
  auto fail = [&](const char* m)
  {
    if (err)
      *err = m;
    return false;
  };
  if (input.wholeDims[0] != 0)
    return fail("the joint refit needs the whole volume (not a piece of a distributed fit)");
  if (!input.data || input.components < 1 || input.component < 0 ||
    input.component >= input.components)
    return fail("no input samples");
  for (int a = 0; a < 3; ++a)
    if (input.dims[a] != tree.info.dims[a])
      return fail("the input's dimensions differ from the octree's");
  if (tree.nodes.empty() || !tree.validate().empty())
    return fail("the octree is empty or invalid");
  const int blend = static_cast<int>(tree.info.fit.blend);
  if (blend != 1 && blend != 8)
    return fail("the joint refit needs 1- or 8-sample blending (4-sample weights are "
                "renormalised per sample, not separable)");
  if (iterations < 1)
    return fail("the refit needs at least one iteration");
#ifdef _OPENMP
  const int threads = control.threads > 0 ? control.threads : omp_get_max_threads();
#else
  const int threads = 1;
#endif
  std::vector<PackedNode> nodes = tree.nodes;
  if (!fit::refitWeights(input, tree.info.dims, static_cast<int>(tree.info.log2N), blend,
        iterations, tree.info.encoding == NodeEncoding::Compact, threads, &control, nodes, stats,
        0.0, 0.9))
    return fail(fit::stop(&control)
        ? "aborted"
        : "the refitted weights are not finite or beyond the compact encoding's range");
  Octree out = tree;
  out.nodes = std::move(nodes);
  out.tails.clear();
  out.skipGrid.clear();
  out.skipGridDepth = -1;
  out.skipGridSparse = 0;
  out.info.results.rmsPercent = -1;
  out.info.results.maxPercent = -1;
  BoundsControl bounds;
  bounds.progress = [&control](double f)
  {
    if (control.progress)
      control.progress(0.9 + 0.1 * f, "bounds");
    return fit::stop(&control);
  };
  if (!computeConservativeBounds(out, bounds))
    return fail("aborted");
  if (out.info.encoding == NodeEncoding::Compact)
    compact::coarsenBounds(out);
  tree = std::move(out);
  return true;
}

} // namespace rbf
