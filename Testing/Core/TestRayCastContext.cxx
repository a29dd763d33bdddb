// SPDX-License-Identifier: BSD-3-Clause
// rbf::CudaRenderContext where no CUDA device renders (a build without CUDA, or a machine
// without a device): the context holds no device data, releasing it (any number of times,
// before or after frames) is harmless, CPU frames through it are the frames without one,
// Auto falls back to the CPU and CUDA is refused with a message. gpu.TestCudaContexts checks
// the contexts on a GPU.
#include "Check.h"
#include "HandBuilt.h"

#include "rbf/Bounds.h"
#include "rbf/Render.h"

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

int main()
{
  rbf::Octree t = rbftest::randomTree(4, 7, 0.5);
  rbf::computeConservativeBounds(t);
  std::unique_ptr<rbf::RenderParams> p(new rbf::RenderParams);
  rbf::setDefaultParams(*p);
  rbf::setOctree(*p, t);
  p->sampleDistance = 0.25f;
  rbf::fillTransferTable(p->tf, -2, 2, { { -2, 0, 0, 1 }, { 2, 1, 0, 0 } },
    { { -2, 0 }, { 0.2, 0.5 }, { 2, 0 } });
  rbf::updateVisibleInterval(*p);
  const double c = 0.5 * (t.cubeSide() - 1);
  double eye[3] = { 3 * c, 2 * c, 4 * c }, focal[3] = { c, c, c }, up[3] = { 0, 1, 0 };
  RBF_CHECK(rbf::setLookAtCamera(*p, t, eye, focal, up, 35, false, 1, 1, 40 * c, 24, 20));
  const size_t n = size_t(p->width) * p->height;
  std::vector<float> plain(4 * n, -1.0f), withContext(4 * n, -2.0f);

  rbf::CudaRenderContext gpu;
  RBF_CHECK(!gpu.holdsDeviceData());
  RBF_CHECK(gpu.uploads() == 0);
  RBF_CHECK(gpu.lastError().empty());
  RBF_CHECK(gpu.compositeWavefront());
  gpu.setCompositeWavefront(false);
  RBF_CHECK(!gpu.compositeWavefront());
  gpu.setCompositeWavefront(true);
  gpu.release(); // before any frame

  std::string err;
  p->rgbaOut = plain.data();
  RBF_CHECK(rbf::render(*p, rbf::Backend::CPU, nullptr, &err));
  p->rgbaOut = withContext.data();
  rbf::Backend used = rbf::Backend::Auto;
  RBF_CHECK(rbf::render(*p, rbf::Backend::CPU, &used, &err, nullptr, nullptr, &gpu));
  RBF_CHECK(used == rbf::Backend::CPU);
  RBF_CHECK(plain == withContext);

  if (!rbf::cudaAvailable())
  {
    std::vector<float> fallback(4 * n, -3.0f);
    p->rgbaOut = fallback.data();
    used = rbf::Backend::CUDA;
    RBF_CHECK(rbf::render(*p, rbf::Backend::Auto, &used, &err, nullptr, nullptr, &gpu));
    RBF_CHECK(used == rbf::Backend::CPU);
    RBF_CHECK(fallback == plain);
    err.clear();
    RBF_CHECK(!rbf::render(*p, rbf::Backend::CUDA, nullptr, &err, nullptr, nullptr, &gpu));
    RBF_CHECK(!err.empty());
    RBF_CHECK(!gpu.holdsDeviceData());
    RBF_CHECK(gpu.uploads() == 0);
    std::printf("no CUDA device renders here: CUDA refused with \"%s\"\n", err.c_str());
  }
  gpu.release();
  gpu.release();
  RBF_CHECK(!gpu.holdsDeviceData());

  // Two contexts are independent objects; destroying one leaves the other usable.
  std::unique_ptr<rbf::CudaRenderContext> other(new rbf::CudaRenderContext);
  other->setCompositeWavefront(false);
  other.reset();
  RBF_CHECK(gpu.compositeWavefront());
  p->rgbaOut = withContext.data();
  RBF_CHECK(rbf::render(*p, rbf::Backend::CPU, nullptr, &err, nullptr, nullptr, &gpu));
  RBF_CHECK(plain == withContext);
  return RBF_TEST_RESULT();
}
