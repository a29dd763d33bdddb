// SPDX-License-Identifier: BSD-3-Clause
// The fitter skips a node's error pass when a subset of its cell's samples already proves
// that the node is subdivided (the subset's squared-error sum and max are lower bounds of
// the cell's), and adds that depth's terms together with the next depth's. That must change
// nothing: the same octree, byte for byte, and the same reported errors, in every threshold
// mode and blend, as the fit that measures every node on all its samples
// (FitControl::subsetProofs off). Run on the bundled head CT (Data/headsq.vti, 128^3 octree space,
// so subsets are tried at depths 0-4) and on a synthetic 70x64x50 field (non-cubic).
#include "Check.h"
#include "FitTestUtil.h"
#include "ExpatWorkaround.h"

#include "rbf/Fit.h"
#include "rbf/Octree.h"

#include <vtkDataArray.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkXMLImageDataReader.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <unistd.h>
#include <vector>

namespace
{

using rbftest::FitOutcome;
using rbftest::sameNodes;

FitOutcome run(const rbf::FitInput& in, const rbf::FitParameters& p, bool subset, int threads)
{
  rbf::FitControl c;
  c.threads = threads;
  return rbftest::runFit(in, p, c, subset);
}

void compare(const char* name, const rbf::FitInput& in, rbf::ThresholdMode mode, double threshold,
  int blend)
{
  rbf::FitParameters p;
  p.thresholdMode = mode;
  p.threshold = threshold;
  p.blend = blend;
  FitOutcome full = run(in, p, false, 2);
  FitOutcome fast = run(in, p, true, 2);
  FitOutcome fast1 = run(in, p, true, 1);
  RBF_CHECK(full.ok == fast.ok);
  RBF_CHECK(fast.ok == fast1.ok);
  if (!full.ok || !fast.ok)
  {
    std::printf("%s: mode %d threshold %g blend %d: not fitted (%s / %s)\n", name,
      static_cast<int>(mode), threshold, blend, full.err.c_str(), fast.err.c_str());
    return;
  }
  const bool same = sameNodes(full.tree, fast.tree);
  RBF_CHECK(same);
  RBF_CHECK(sameNodes(fast.tree, fast1.tree));
  RBF_CHECK(full.report.rmsAbsolute == fast.report.rmsAbsolute);
  RBF_CHECK(full.report.maxAbsolute == fast.report.maxAbsolute);
  RBF_CHECK(full.tree.info.results.rmsPercent == fast.tree.info.results.rmsPercent);
  RBF_CHECK(full.report.passes == fast.report.passes);
  std::printf("%s: mode %d threshold %g blend %d: %zu RBFs, RMS %.4f%%, %d fits, %s\n", name,
    static_cast<int>(mode), threshold, blend, fast.tree.nodes.size(),
    fast.tree.info.results.rmsPercent, fast.report.passes, same ? "identical" : "DIFFERENT");
}

} // namespace

int main(int, char**)
{
  // Synthetic: smooth waves, a few blobs and a hard-edged ball, float samples.
  {
    const int dims[3] = { 70, 64, 50 };
    std::vector<float> v(static_cast<size_t>(dims[0]) * dims[1] * dims[2]);
    size_t k = 0;
    for (int z = 0; z < dims[2]; ++z)
      for (int y = 0; y < dims[1]; ++y)
        for (int x = 0; x < dims[0]; ++x, ++k)
        {
          const double u = (x + 0.5) / dims[0], w = (y + 0.5) / dims[1], t = (z + 0.5) / dims[2];
          double f = 40 * std::sin(6.1 * u) * std::cos(4.3 * w) + 25 * std::sin(5.0 * t + 0.4);
          f += 60 * std::exp(-((u - 0.3) * (u - 0.3) + (w - 0.6) * (w - 0.6) + (t - 0.5) * (t - 0.5)) / 0.004);
          f -= 45 * std::exp(-((u - 0.7) * (u - 0.7) + (w - 0.2) * (w - 0.2)) / 0.01 - (t - 0.3) * (t - 0.3) / 0.05);
          if ((u - 0.6) * (u - 0.6) + (w - 0.7) * (w - 0.7) + (t - 0.6) * (t - 0.6) < 0.02)
            f += 30;
          v[k] = static_cast<float>(f);
        }
    rbf::FitInput in;
    in.data = v.data();
    in.kind = rbf::ScalarKind::Float32;
    for (int a = 0; a < 3; ++a)
      in.dims[a] = dims[a];
    for (int blend : { 1, 4, 8 })
      compare("synthetic", in, rbf::ThresholdMode::NodeRMS, 0.02, blend);
    compare("synthetic", in, rbf::ThresholdMode::GlobalRMS, 0.01, 8);
    compare("synthetic", in, rbf::ThresholdMode::MaxAbsolute, 0.2, 8);
  }

  // The head CT.
  const char* dir = std::getenv("RBF_TEST_DATA_DIR");
  const std::string path = std::string(dir ? dir : ".") + "/headsq.vti";
  if (access(path.c_str(), R_OK) != 0)
  {
    std::printf("skipped: %s not present\n", path.c_str());
    return RBF_TEST_RESULT();
  }
  vtkNew<vtkXMLImageDataReader> r;
  r->SetFileName(path.c_str());
  r->Update();
  vtkImageData* img = r->GetOutput();
  vtkDataArray* a = img->GetPointData()->GetScalars();
  if (!a && img->GetPointData()->GetNumberOfArrays() > 0)
    a = img->GetPointData()->GetArray(0);
  RBF_CHECK(a != nullptr);
  if (!a)
    return RBF_TEST_RESULT();
  std::vector<float> v(static_cast<size_t>(a->GetNumberOfTuples()));
  for (vtkIdType i = 0; i < a->GetNumberOfTuples(); ++i)
    v[static_cast<size_t>(i)] = static_cast<float>(a->GetComponent(i, 0));
  rbf::FitInput in;
  in.data = v.data();
  in.kind = rbf::ScalarKind::Float32;
  img->GetDimensions(in.dims);
  compare("headsq", in, rbf::ThresholdMode::NodeRMS, 0.02, 8);
  compare("headsq", in, rbf::ThresholdMode::NodeRMS, 0.03, 4);
  compare("headsq", in, rbf::ThresholdMode::GlobalRMS, 0.02, 8);
  compare("headsq", in, rbf::ThresholdMode::MaxAbsolute, 0.5, 8);
  return RBF_TEST_RESULT();
}
