// SPDX-License-Identifier: BSD-3-Clause
#include "rbf/CompactNode.h"

#include <cmath>
#include <cstring>
#include <sstream>

namespace rbf
{
namespace compact
{

namespace
{

// 2^(j / 32) rounded to float32, j = 0..31: a fixed table (rather than exp2 at run time) so
// that every machine decodes a width code to the same float.
const float WidthMantissa[32] = { 0x1.000000p+0f, 0x1.059b0ep+0f, 0x1.0b5586p+0f, 0x1.11301ep+0f,
  0x1.172b84p+0f, 0x1.1d4874p+0f, 0x1.2387a6p+0f, 0x1.29e9e0p+0f, 0x1.306fe0p+0f, 0x1.371a74p+0f,
  0x1.3dea64p+0f, 0x1.44e086p+0f, 0x1.4bfdaep+0f, 0x1.5342b6p+0f, 0x1.5ab07ep+0f, 0x1.6247ecp+0f,
  0x1.6a09e6p+0f, 0x1.71f75ep+0f, 0x1.7a1148p+0f, 0x1.82589ap+0f, 0x1.8ace54p+0f, 0x1.93737cp+0f,
  0x1.9c4918p+0f, 0x1.a5503cp+0f, 0x1.ae89fap+0f, 0x1.b7f770p+0f, 0x1.c199bep+0f, 0x1.cb720ep+0f,
  0x1.d5818ep+0f, 0x1.dfc974p+0f, 0x1.ea4afap+0f, 0x1.f50766p+0f };

void levelRanges(const Octree& tree, std::vector<size_t>& begin)
{
  const std::vector<uint64_t> perLevel = tree.nodesPerLevel();
  begin.assign(perLevel.size() + 1, 0);
  for (size_t d = 0; d < perLevel.size(); ++d)
    begin[d + 1] = begin[d] + static_cast<size_t>(perLevel[d]);
}

void maxWeights(const PackedNode* nodes, size_t count, double& m0, double& m1)
{
  m0 = 0;
  m1 = 0;
  for (size_t i = 0; i < count; ++i)
  {
    m0 = std::max(m0, std::fabs(static_cast<double>(nodes[i].w0)));
    m1 = std::max(m1, std::fabs(static_cast<double>(nodes[i].w1)));
  }
}

// Bitwise, so that -0 (which would read back as +0) is off the lattice.
bool onWeightLattice(float w, int e)
{
  const float q = weightValue(nearestWeightCode(w, e), e);
  return std::memcmp(&q, &w, sizeof(float)) == 0;
}

} // namespace

float widthMantissa(int k)
{
  return WidthMantissa[k & 31];
}

float widthValue(uint8_t code, int depth)
{
  return std::ldexp(WidthMantissa[code & 31], (code >> 5) - 4 - depth);
}

uint8_t nearestWidthCode(double sigma, int depth)
{
  if (!(sigma > 0))
    return 0;
  const double c =
    std::nearbyint(WidthStepsPerOctave * (std::log2(sigma) + depth) + WidthCodeOfCell);
  return static_cast<uint8_t>(std::min(255.0, std::max(0.0, c)));
}

bool widthCode(float sigma, int depth, uint8_t* code)
{
  const int c = nearestWidthCode(sigma, depth);
  for (int k = std::max(0, c - 1); k <= std::min(255, c + 1); ++k)
    if (widthValue(static_cast<uint8_t>(k), depth) == sigma)
    {
      *code = static_cast<uint8_t>(k);
      return true;
    }
  return false;
}

int weightExponent(double maxAbs)
{
  if (!std::isfinite(maxAbs))
    return WeightExpMax + 1;
  for (int e = WeightExpMin; e <= WeightExpMax; ++e)
    if (maxAbs <= std::ldexp(static_cast<double>(WeightCodeMax), e))
      return e;
  return WeightExpMax + 1;
}

float weightValue(int32_t code, int e)
{
  return std::ldexp(static_cast<float>(code), e);
}

int32_t nearestWeightCode(double w, int e)
{
  const double q = std::round(std::ldexp(w, -e));
  return static_cast<int32_t>(std::min<double>(WeightCodeMax, std::max<double>(-WeightCodeMax, q)));
}

LevelExponents levelExponents(const Octree& tree)
{
  std::vector<size_t> begin;
  levelRanges(tree, begin);
  LevelExponents x;
  for (size_t d = 0; d + 1 < begin.size(); ++d)
  {
    double m0, m1;
    maxWeights(tree.nodes.data() + begin[d], begin[d + 1] - begin[d], m0, m1);
    x.w0.push_back(weightExponent(m0));
    x.w1.push_back(weightExponent(m1));
  }
  return x;
}

bool quantizeLevelWeights(PackedNode* nodes, size_t count)
{
  double m0, m1;
  maxWeights(nodes, count, m0, m1);
  return quantizeLevelWeights(nodes, count, m0, m1);
}

bool quantizeLevelWeights(PackedNode* nodes, size_t count, double m0, double m1)
{
  const int e0 = weightExponent(m0), e1 = weightExponent(m1);
  if (e0 > WeightExpMax || e1 > WeightExpMax)
    return false;
  for (size_t i = 0; i < count; ++i)
  {
    nodes[i].w0 = weightValue(nearestWeightCode(nodes[i].w0, e0), e0);
    nodes[i].w1 = weightValue(nearestWeightCode(nodes[i].w1, e1), e1);
  }
  return true;
}

void coarsenBounds(Octree& tree)
{
  for (PackedNode& n : tree.nodes)
  {
    n.vmin = static_cast<uint16_t>(lowerBoundCode(n.vmin) * BoundStep);
    n.vmax = static_cast<uint16_t>(upperBoundCode(n.vmax) * BoundStep);
  }
}

std::string latticeProblem(const Octree& tree)
{
  std::vector<size_t> begin;
  levelRanges(tree, begin);
  const LevelExponents x = levelExponents(tree);
  std::ostringstream m;
  for (size_t d = 0; d + 1 < begin.size(); ++d)
  {
    if (x.w0[d] > WeightExpMax || x.w1[d] > WeightExpMax)
    {
      m << "level " << d << " has weights beyond 32767 * 2^" << WeightExpMax;
      return m.str();
    }
    for (size_t i = begin[d]; i < begin[d + 1]; ++i)
    {
      const PackedNode& n = tree.nodes[i];
      uint8_t code;
      const char* what = nullptr;
      if (!onWeightLattice(n.w0, x.w0[d]) || !onWeightLattice(n.w1, x.w1[d]))
        what = "a weight is not a 16-bit integer times its level's power of two";
      else if (!widthCode(n.sigma[0], static_cast<int>(d), &code) ||
        !widthCode(n.sigma[1], static_cast<int>(d), &code) ||
        !widthCode(n.sigma[2], static_cast<int>(d), &code))
        what = "a width is not on the log lattice of its cell";
      else if (n.vmin % BoundStep || n.vmax % BoundStep)
        what = "a bound code is not an 8-bit code (a multiple of 257)";
      if (what)
      {
        m << "node " << i << " (level " << d << "): " << what;
        return m.str();
      }
    }
  }
  return std::string();
}

} // namespace compact
} // namespace rbf
