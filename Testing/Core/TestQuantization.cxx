// SPDX-License-Identifier: BSD-3-Clause
// Quantisation of the node's centre (8 bits per axis of the cell) and of its bounds (16-bit
// codes on [boundLo, boundHi], minimum rounded down, maximum rounded up), against the bounds
// Node.h states, and the stored bounds against the function itself sampled densely over
// every node's cell (they must be conservative for every blend mode and level of detail).
#include "Check.h"
#include "HandBuilt.h"

#include "rbf/Bounds.h"
#include "rbf/Evaluate.h"

#include <random>

int main()
{
  std::mt19937 rng(17);

  // 1. Centre codes: exact at multiples of 1/256 (so the 2^3 block's sample positions 1/4 and
  //    3/4 are exact), within 1/512 of the cell up to 255.5/256. Above that the nearest code
  //    is 255 (the code cannot reach the cell's far face), so the error is f - 255/256 < 1/256.
  {
    for (int q = 0; q < 256; ++q)
    {
      float f = q / 256.0f;
      RBF_CHECK(rbf::quantizeCentre(f) == q);
      RBF_CHECK(rbf::dequantizeCentre(rbf::quantizeCentre(f)) == f);
    }
    RBF_CHECK(rbf::dequantizeCentre(rbf::quantizeCentre(0.25f)) == 0.25f);
    RBF_CHECK(rbf::dequantizeCentre(rbf::quantizeCentre(0.75f)) == 0.75f);
    std::uniform_real_distribution<double> F(0.0, 1.0);
    double worstInside = 0, worstTop = 0;
    for (int i = 0; i < 200000; ++i)
    {
      double f = F(rng);
      float ff = static_cast<float>(f);
      double e = std::fabs(rbf::dequantizeCentre(rbf::quantizeCentre(ff)) - double(ff));
      if (ff <= 255.5f / 256.0f)
        worstInside = std::max(worstInside, e);
      else
        worstTop = std::max(worstTop, e);
    }
    std::printf("centre: worst error %.6g cells in [0, 255.5/256], %.6g above (1/512 = %.6g)\n",
      worstInside, worstTop, 1.0 / 512);
    RBF_CHECK(worstInside <= 1.0 / 512 + 1e-9);
    RBF_CHECK(worstTop < 1.0 / 256);
    // Out-of-cell and non-finite fractions clamp instead of wrapping.
    RBF_CHECK(rbf::quantizeCentre(-0.3f) == 0);
    RBF_CHECK(rbf::quantizeCentre(1.7f) == 255);
    RBF_CHECK(rbf::quantizeCentre(std::nanf("")) == 0);
  }

  // 2. Bound codes: lower <= v <= lower + step and upper - step <= v <= upper, in double.
  {
    const double lo = -3.7, hi = 12.25, step = (hi - lo) / 65535.0;
    std::uniform_real_distribution<double> V(lo, hi);
    double worstL = 0, worstU = 0;
    int violations = 0;
    for (int i = 0; i < 200000; ++i)
    {
      double v = V(rng);
      double l = lo + rbf::quantizeLower(v, lo, hi) * step;
      double u = lo + rbf::quantizeUpper(v, lo, hi) * step;
      violations += !(l <= v + 1e-12 * (hi - lo)) || !(u >= v - 1e-12 * (hi - lo));
      worstL = std::max(worstL, v - l);
      worstU = std::max(worstU, u - v);
    }
    std::printf("bounds: worst slack lower %.3g, upper %.3g steps\n", worstL / step, worstU / step);
    RBF_CHECK(violations == 0);
    RBF_CHECK(worstL <= step * (1 + 1e-9));
    RBF_CHECK(worstU <= step * (1 + 1e-9));
    RBF_CHECK(rbf::quantizeLower(lo - 1, lo, hi) == 0 && rbf::quantizeUpper(hi + 1, lo, hi) == 65535);
    RBF_CHECK(rbf::quantizeLower(lo, lo, hi) == 0 && rbf::quantizeUpper(hi, lo, hi) == 65535);
    // A degenerate range gives the widest codes rather than dividing by zero.
    RBF_CHECK(rbf::quantizeLower(1.0, 1.0, 1.0) == 0 && rbf::quantizeUpper(1.0, 1.0, 1.0) == 65535);
  }

  // 3. The stored (float-dequantised) node bounds contain F over the node's cell, sampled on
  //    a grid that includes the cell's faces, for all blend modes and levels of detail.
  {
    rbf::Octree t = rbftest::randomTree(/*levels*/ 4, /*seed*/ 23, /*p*/ 0.6);
    rbf::computeConservativeBounds(t);
    const rbf::OctreeView view = t.view();
    std::vector<int> depth, cell;
    rbftest::nodeCells(t, depth, cell);
    int outside = 0;
    long samples = 0;
    double tightest = 1e300;
    for (size_t i = 0; i < t.nodes.size(); ++i)
    {
      float lo, hi;
      rbf::nodeBounds(view, static_cast<uint32_t>(i), &lo, &hi);
      const double size = 1.0 / (1 << depth[i]);
      const int g = 6;
      for (int b : { 1, 4, 8 })
        for (int ml = depth[i]; ml < t.levels(); ++ml)
          for (int z = 0; z <= g; ++z)
            for (int y = 0; y <= g; ++y)
              for (int x = 0; x <= g; ++x)
              {
                double u[3] = { (cell[3 * i] + x / double(g)) * size, (cell[3 * i + 1] + y / double(g)) * size,
                  (cell[3 * i + 2] + z / double(g)) * size };
                // Stay inside the cell (its far faces belong to the neighbour).
                for (int a = 0; a < 3; ++a)
                  u[a] = std::min(u[a], (cell[3 * i + a] + 1) * size - 1e-7);
                float f = rbf::evaluate(view, rbf::make_vec3(u[0], u[1], u[2]), ml, b, nullptr);
                ++samples;
                if (f < lo || f > hi)
                  ++outside;
                tightest = std::min(tightest, double(std::min(f - lo, hi - f)));
              }
    }
    std::printf("node bounds: %ld samples, %d outside, tightest margin %.3g\n", samples, outside, tightest);
    RBF_CHECK(outside == 0);
  }
  return RBF_TEST_RESULT();
}
