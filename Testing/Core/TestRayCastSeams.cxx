// SPDX-License-Identifier: BSD-3-Clause
// Blending continuity (paper 4.3): a smooth volume is fitted and rendered with a parallel
// camera and low constant opacity (the image is a smooth average of F along each ray when F
// is smooth). Seams along octree cell faces show as spikes of the image's second difference
// across pixels. 1-sample blending must show them; 4- and 8-sample blending must not.
#include "Check.h"

#include "rbf/Fit.h"
#include "rbf/Render.h"

#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

int main()
{
  const int n = 32;
  std::vector<float> vol(size_t(n) * n * n);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
      {
        double x = i / double(n), y = j / double(n), z = k / double(n);
        vol[(size_t(k) * n + j) * n + i] = float(100 * std::exp(-((x - 0.4) * (x - 0.4) + (y - 0.55) * (y - 0.55) +
          (z - 0.5) * (z - 0.5)) / 0.05) + 30 * std::sin(6 * x + 2 * y) * std::cos(4 * z) + 20 * y);
      }
  rbf::FitInput in;
  in.data = vol.data();
  in.kind = rbf::ScalarKind::Float32;
  in.dims[0] = in.dims[1] = in.dims[2] = n;
  rbf::FitParameters fp;
  fp.threshold = 0.01;
  rbf::Octree tree;
  std::string err;
  RBF_CHECK(rbf::fitOctree(in, fp, tree, &err));
  if (tree.nodes.empty())
    return RBF_TEST_RESULT();
  std::printf("fit: %zu RBFs, %d levels\n", tree.nodes.size(), tree.levels());

  const int W = 256;
  double metric[9] = { 0 };
  for (int blend : { 1, 4, 8 })
  {
    std::unique_ptr<rbf::RenderParams> p(new rbf::RenderParams);
    rbf::setDefaultParams(*p);
    rbf::setOctree(*p, tree);
    p->blend = blend;
    p->sampleDistance = 0.25f;
    p->earlyTermination = 2.0f;
    double lo = tree.info.valueMin, hi = tree.info.valueMax;
    rbf::fillTransferTable(p->tf, lo, hi, { { lo, 0, 0, 0 }, { hi, 1, 1, 1 } }, { { lo, 0.02 }, { hi, 0.02 } });
    rbf::correctOpacity(p->tf, 0.25, 1.0);
    rbf::updateVisibleInterval(*p);
    // Looking down -z, the view covering the interior of the data (x, y in [4, 27]).
    double eye[3] = { 15.5, 15.5, 100 }, focal[3] = { 15.5, 15.5, 15.5 }, up[3] = { 0, 1, 0 };
    RBF_CHECK(rbf::setLookAtCamera(*p, tree, eye, focal, up, 30, true, 11.5, 1, 200, W, W));
    std::vector<float> rgba(4 * size_t(W) * W);
    p->rgbaOut = rgba.data();
    RBF_CHECK(rbf::render(*p, rbf::Backend::CPU, nullptr, &err));
    // Colour / alpha = the opacity-weighted mean of the normalised value along the ray.
    auto val = [&](int x, int y) {
      const float* q = &rgba[4 * (size_t(y) * W + x)];
      return q[3] > 0 ? double(q[0]) / q[3] : 0.0;
    };
    double worst = 0, typical = 0;
    int count = 0;
    for (int y = 2; y < W - 2; ++y)
      for (int x = 2; x < W - 2; ++x)
      {
        double sx = val(x + 1, y) - 2 * val(x, y) + val(x - 1, y);
        double sy = val(x, y + 1) - 2 * val(x, y) + val(x, y - 1);
        double s = std::max(std::fabs(sx), std::fabs(sy));
        worst = std::max(worst, s);
        typical += s;
        ++count;
      }
    typical /= count;
    metric[blend] = worst;
    std::printf("blend %d: max |second difference| %.2e (mean %.2e) of the normalised value\n",
      blend, worst, typical);
  }
  // Seams of 1-sample blending are jumps; C1 blending leaves only the smooth curvature.
  RBF_CHECK(metric[1] > 10 * metric[8]);
  RBF_CHECK(metric[1] > 3 * metric[4]);
  RBF_CHECK(metric[8] < 0.01); // 1 % of the value range over one pixel
  // 4-sample blending is only continuous away from cell edges (see Evaluate.h).
  RBF_CHECK(metric[4] < 0.06);
  return RBF_TEST_RESULT();
}
