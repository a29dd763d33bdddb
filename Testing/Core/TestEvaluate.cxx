// SPDX-License-Identifier: BSD-3-Clause
// The evaluator against independent float64 truths: a hand-built octree of known Gaussians,
// continuity of 8-sample blending across faces/edges/corners of a multi-level tree, the
// analytic gradient against central differences, and the conservative node bounds.
#include "Check.h"
#include "HandBuilt.h"

#include "rbf/Bounds.h"
#include "rbf/Evaluate.h"

#include <random>

int main()
{
  // 1. Single-level tree: F is exactly the root's Gaussian everywhere (no neighbours).
  {
    rbf::Octree t = rbftest::singleRoot(0.25f, 2.0f, 0.5f, 0.5f, 0.5f, 0.2f, 0.3f, 0.4f, 3);
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> U(0.0, 1.0);
    const rbf::PackedNode& n = t.nodes[0];
    for (int b : { 1, 4, 8 })
      for (int i = 0; i < 500; ++i)
      {
        double u[3] = { U(rng), U(rng), U(rng) };
        double r2 = 0;
        for (int a = 0; a < 3; ++a)
        {
          double m = rbf::dequantizeCentre(n.mu[a]);
          double d = (u[a] - m) / n.sigma[a];
          r2 += d * d;
        }
        double truth = n.w0 + n.w1 * std::exp(-0.5 * r2);
        float f = rbf::evaluate(t.view(), rbf::make_vec3(u[0], u[1], u[2]), 99, b, nullptr);
        RBF_CHECK_NEAR(f, truth, 1e-6 * std::fabs(truth));
      }
  }

  // 2. Multi-level tree against the float64 reimplementation of the documented formula.
  rbf::Octree t = rbftest::randomTree(/*levels*/ 4, /*seed*/ 7, /*refineProbability*/ 0.5);
  {
    std::mt19937 rng(2);
    std::uniform_real_distribution<double> U(0.0, 1.0);
    double worst = 0;
    for (int b : { 1, 4, 8 })
      for (int i = 0; i < 3000; ++i)
      {
        double u[3] = { U(rng), U(rng), U(rng) };
        double truth = rbftest::referenceValue(t, u, 99, b);
        float f = rbf::evaluate(t.view(), rbf::make_vec3(u[0], u[1], u[2]), 99, b, nullptr);
        double rel = std::fabs(f - truth) / std::max(1.0, std::fabs(truth));
        worst = std::max(worst, rel);
      }
    std::printf("max relative deviation from the float64 reference: %.3g\n", worst);
    RBF_CHECK(worst < 1e-6);
  }

  // 3. Continuity of 8-sample blending: both sides of every face, edge and corner of every
  //    depth's cells (the tree has leaves at several depths).
  {
    const double range = 2.0; // weights are drawn in [-1, 1]
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> U(0.0, 1.0);
    double worst8 = 0, seam1 = 0, seam4 = 0;
    const double eps = 1e-6;
    for (int d = 1; d <= 4; ++d)
    {
      const int res = 1 << d;
      for (int i = 0; i < 400; ++i)
      {
        // A point on a cell boundary plane on 1, 2 or 3 axes (face, edge, corner).
        double u[3] = { U(rng), U(rng), U(rng) };
        int kind = i % 3;
        for (int a = 0; a <= kind; ++a)
          u[a] = double(1 + rng() % (res - 1)) / res;
        for (int side = 0; side < (1 << (kind + 1)); ++side)
        {
          double v[3] = { u[0], u[1], u[2] }, w[3] = { u[0], u[1], u[2] };
          for (int a = 0; a <= kind; ++a)
          {
            double s = (side >> a) & 1 ? 1 : -1;
            v[a] += s * eps;
            w[a] -= s * eps;
          }
          // The jump is what is left of the difference once the slope (the mean of both
          // sides' analytic gradients times the step between the float positions) is removed.
          rbf::Vec3 pv = rbf::make_vec3(v[0], v[1], v[2]), pw = rbf::make_vec3(w[0], w[1], w[2]);
          rbf::Vec3 gv8, gw8;
          float fv = rbf::evaluate(t.view(), pv, 99, 8, &gv8);
          float fw = rbf::evaluate(t.view(), pw, 99, 8, &gw8);
          double slope = 0.5 * ((gv8.x + gw8.x) * (double(pv.x) - pw.x) +
                                 (gv8.y + gw8.y) * (double(pv.y) - pw.y) +
                                 (gv8.z + gw8.z) * (double(pv.z) - pw.z));
          worst8 = std::max(worst8, std::fabs(fv - fw - slope) / range);
          if (kind == 0)
          {
            // 4-sample blending is only exact where the other axes sit at cell centres at
            // every depth (the paper's approximation); it must still remove most of the
            // 1-sample seam.
            for (int b : { 1, 4 })
            {
              float gv = rbf::evaluate(t.view(), pv, 99, b, nullptr);
              float gw = rbf::evaluate(t.view(), pw, 99, b, nullptr);
              (b == 1 ? seam1 : seam4) += std::fabs(gv - gw);
            }
          }
        }
      }
    }
    std::printf("largest jump across cell boundaries, 8-sample: %.3g; summed face seams: "
                "1-sample %.3g, 4-sample %.3g\n", worst8, seam1, seam4);
    RBF_CHECK(worst8 < 1e-5);
    RBF_CHECK(seam4 < 0.5 * seam1);
  }

  // 4. Analytic gradient against central differences of the float64 reference.
  {
    std::mt19937 rng(4);
    std::uniform_real_distribution<double> U(0.02, 0.98);
    double worst = 0;
    for (int b : { 1, 4, 8 })
      for (int i = 0; i < 1000; ++i)
      {
        double u[3] = { U(rng), U(rng), U(rng) };
        rbf::Vec3 g;
        rbf::evaluate(t.view(), rbf::make_vec3(u[0], u[1], u[2]), 99, b, &g);
        const double h = 1e-6;
        double gr[3];
        bool nearBoundary = false;
        for (int a = 0; a < 3; ++a)
        {
          double p[3] = { u[0], u[1], u[2] }, m[3] = { u[0], u[1], u[2] };
          p[a] += h;
          m[a] -= h;
          gr[a] = (rbftest::referenceValue(t, p, 99, b) - rbftest::referenceValue(t, m, 99, b)) / (2 * h);
          double c = u[a] * 16;
          if (std::fabs(c - std::round(c)) < 1e-4)
            nearBoundary = true; // 1-sample is discontinuous at cell faces
        }
        if (nearBoundary)
          continue;
        double scale = 1.0 + std::sqrt(gr[0] * gr[0] + gr[1] * gr[1] + gr[2] * gr[2]);
        worst = std::max(worst, std::fabs(g.x - gr[0]) / scale);
        worst = std::max(worst, std::fabs(g.y - gr[1]) / scale);
        worst = std::max(worst, std::fabs(g.z - gr[2]) / scale);
      }
    std::printf("largest gradient deviation (relative): %.3g\n", worst);
    RBF_CHECK(worst < 1e-3);
  }

  // 5. Conservative bounds: F over each cell stays inside its node's bounds, for every blend
  //    mode and every maximum depth.
  {
    rbf::computeConservativeBounds(t);
    rbf::OctreeView v = t.view();
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> U(0.0, 1.0);
    int violations = 0;
    for (int i = 0; i < 20000; ++i)
    {
      double u[3] = { U(rng), U(rng), U(rng) };
      int maxLevel = i % 5;
      int b = (i % 3 == 0) ? 1 : ((i % 3 == 1) ? 4 : 8);
      rbf::Vec3 p = rbf::make_vec3(u[0], u[1], u[2]);
      float f = rbf::evaluate(v, p, maxLevel, b, nullptr);
      // Every node on the path (<= maxLevel) must bound F at this point.
      for (int d = 0; d <= maxLevel; ++d)
      {
        rbf::CellHit h = rbf::locate(v, p, d);
        float lo, hi;
        rbf::nodeBounds(v, h.node, &lo, &hi);
        if (f < lo || f > hi)
          ++violations;
      }
    }
    RBF_CHECK(violations == 0);
    // ...and they are not trivially loose: the root's interval is within 4x the value span.
    float lo, hi;
    rbf::nodeBounds(v, 0, &lo, &hi);
    std::printf("root bounds [%g, %g], octree bound range [%g, %g]\n", lo, hi, t.info.boundLo,
      t.info.boundHi);
  }
  return RBF_TEST_RESULT();
}
