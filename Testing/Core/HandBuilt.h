// SPDX-License-Identifier: BSD-3-Clause
// Hand-built octrees of known Gaussians and a float64 brute-force reference of the
// reconstruction documented in Docs/Reconstruction.md (it scans every node; it shares no
// code with rbf::evaluate, which descends by location codes).
#pragma once

#include "rbf/Octree.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace rbftest
{

inline rbf::PackedNode makeNode(float w0, float w1, float fx, float fy, float fz, float sx,
  float sy, float sz)
{
  rbf::PackedNode n{};
  n.w0 = w0;
  n.w1 = w1;
  n.mu[0] = rbf::quantizeCentre(fx);
  n.mu[1] = rbf::quantizeCentre(fy);
  n.mu[2] = rbf::quantizeCentre(fz);
  n.sigma[0] = sx;
  n.sigma[1] = sy;
  n.sigma[2] = sz;
  n.vmin = 0;
  n.vmax = 65535;
  return n;
}

inline void setCube(rbf::Octree& t, int log2N)
{
  t.info.log2N = static_cast<uint32_t>(log2N);
  for (int a = 0; a < 3; ++a)
  {
    t.info.dims[a] = 1 << log2N;
    t.info.origin[a] = 0.0;
    t.info.spacing[a] = 1.0;
  }
}

inline rbf::Octree singleRoot(float w0, float w1, float fx, float fy, float fz, float sx, float sy,
  float sz, int log2N)
{
  rbf::Octree t;
  setCube(t, log2N);
  t.nodes.push_back(makeNode(w0, w1, fx, fy, fz, sx, sy, sz));
  t.info.valueMin = std::min(w0, w0 + w1);
  t.info.valueMax = std::max(w0, w0 + w1);
  t.info.boundLo = t.info.valueMin - 1;
  t.info.boundHi = t.info.valueMax + 1;
  return t;
}

/// A random BFS octree: every node below the last level is subdivided with probability p
/// (the root always), weights in [-1, 1], widths 0.3..1 cell.
inline rbf::Octree randomTree(int levels, unsigned seed, double p)
{
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> W(-1.0f, 1.0f), F(0.0f, 0.999f), S(0.3f, 1.0f);
  std::uniform_real_distribution<double> P(0.0, 1.0);
  rbf::Octree t;
  setCube(t, levels);
  std::vector<int> depth;
  t.nodes.push_back(makeNode(W(rng) * 0.5f, W(rng), F(rng), F(rng), F(rng), S(rng), S(rng), S(rng)));
  depth.push_back(0);
  for (size_t i = 0; i < t.nodes.size(); ++i)
  {
    if (depth[i] + 1 >= levels || (i > 0 && P(rng) > p))
      continue;
    t.nodes[i].firstChild = static_cast<uint32_t>(t.nodes.size());
    float cell = 1.0f / float(1 << (depth[i] + 1));
    for (int c = 0; c < 8; ++c)
    {
      t.nodes.push_back(makeNode(W(rng) * 0.2f, W(rng), F(rng), F(rng), F(rng), S(rng) * cell,
        S(rng) * cell, S(rng) * cell));
      depth.push_back(depth[i] + 1);
    }
  }
  t.info.valueMin = -2;
  t.info.valueMax = 2;
  t.info.boundLo = -4;
  t.info.boundHi = 4;
  return t;
}

/// Depth and cell index of every node, from the BFS numbering.
inline void nodeCells(const rbf::Octree& t, std::vector<int>& depth, std::vector<int>& cell)
{
  depth.assign(t.nodes.size(), 0);
  cell.assign(3 * t.nodes.size(), 0);
  for (size_t i = 0; i < t.nodes.size(); ++i)
  {
    uint32_t c0 = t.nodes[i].firstChild;
    if (!c0)
      continue;
    for (int c = 0; c < 8; ++c)
    {
      depth[c0 + c] = depth[i] + 1;
      cell[3 * (c0 + c) + 0] = 2 * cell[3 * i + 0] + (c & 1);
      cell[3 * (c0 + c) + 1] = 2 * cell[3 * i + 1] + ((c >> 1) & 1);
      cell[3 * (c0 + c) + 2] = 2 * cell[3 * i + 2] + ((c >> 2) & 1);
    }
  }
}

inline double referenceValue(const rbf::Octree& t, const double u0[3], int maxLevel, int blend)
{
  std::vector<int> depth, cell;
  nodeCells(t, depth, cell);
  double u[3];
  for (int a = 0; a < 3; ++a)
    u[a] = std::min(1.0, std::max(0.0, u0[a]));
  double value = 0;
  for (size_t i = 0; i < t.nodes.size(); ++i)
  {
    int d = depth[i];
    if (d > maxLevel)
      continue;
    int res = 1 << d;
    double wAxis[3], ownW[3], nbrW[3];
    int nbrAxes = 0;
    bool in = true;
    for (int a = 0; a < 3; ++a)
    {
      double c = u[a] * res;
      int o = std::min(res - 1, std::max(0, int(std::floor(c))));
      double dd = c - o - 0.5;
      int n = dd >= 0 ? o + 1 : o - 1;
      double s = (blend != 1 && n >= 0 && n < res) ? 2 * std::min(0.5, std::fabs(dd)) * std::min(0.5, std::fabs(dd)) : 0.0;
      ownW[a] = 1 - s;
      nbrW[a] = s;
      int k = cell[3 * i + a];
      if (k == o)
        wAxis[a] = 1 - s;
      else if (blend != 1 && k == n && s > 0)
      {
        wAxis[a] = s;
        ++nbrAxes;
      }
      else
        in = false;
    }
    if (!in)
      continue;
    double w = wAxis[0] * wAxis[1] * wAxis[2];
    if (blend == 1)
      w = 1.0;
    if (blend == 4)
    {
      if (nbrAxes > 1)
        continue;
      double sum = ownW[0] * ownW[1] * ownW[2] + nbrW[0] * ownW[1] * ownW[2] +
        ownW[0] * nbrW[1] * ownW[2] + ownW[0] * ownW[1] * nbrW[2];
      w /= sum;
    }
    const rbf::PackedNode& nd = t.nodes[i];
    double r2 = 0;
    for (int a = 0; a < 3; ++a)
    {
      double m = (cell[3 * i + a] + nd.mu[a] / 256.0) / res;
      double q = (u[a] - m) / nd.sigma[a];
      r2 += q * q;
    }
    value += w * (nd.w0 + nd.w1 * std::exp(-0.5 * r2));
  }
  return value;
}

/// Uniform random points of octree space, every third moved onto a face of the finest
/// cells along faceAxis (where a sample's cells change).
inline std::vector<rbf::Vec3> samplePoints(const rbf::Octree& t, unsigned seed, int count, int faceAxis)
{
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> U(0.0f, 1.0f);
  std::vector<rbf::Vec3> pts;
  const float n = static_cast<float>(t.cubeSide());
  for (int i = 0; i < count; ++i)
  {
    rbf::Vec3 p = rbf::make_vec3(U(rng), U(rng), U(rng));
    if (i % 3 == 0)
    {
      float& c = faceAxis == 0 ? p.x : (faceAxis == 1 ? p.y : p.z);
      c = std::floor(c * n) / n;
    }
    pts.push_back(p);
  }
  return pts;
}

} // namespace rbftest
