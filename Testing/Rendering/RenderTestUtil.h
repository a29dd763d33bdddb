// SPDX-License-Identifier: BSD-3-Clause
// Shared pieces of the rendering tests: a synthetic volume generated in code (so a fresh
// clone needs no data), its fit as an RBF octree hyper tree grid, window capture and image
// metrics (RMSE, PSNR, max channel difference) on RGB in [0, 1].
#pragma once

#include "ErrorBudget.h"
#include "RBFImageInput.h"
#include "vtkRBFOctreeConverter.h"
#include "vtkRBFVolumeMapper.h"

#include "rbf/Fit.h"

#include "vtkFloatArray.h"
#include "vtkHyperTreeGrid.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkPointData.h"
#include "vtkRenderWindow.h"
#include "vtkSmartPointer.h"
#include "vtkUnsignedCharArray.h"
#include "vtkWindowToImageFilter.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace rbfrender
{

/**
 * RBF_RECORD_SCENES=<folder> makes the rendering tests record every frame of their mappers
 * (vtkRBFVolumeMapper::SetSceneRecordDirectory), for gpu.TestCudaReplay on a GPU machine
 * (Docs/SceneReplay.md). A test harness switch: the mapper itself reads no environment.
 */
inline void recordScenesIfAsked(vtkRBFVolumeMapper* mapper)
{
  const char* dir = std::getenv("RBF_RECORD_SCENES");
  if (dir && *dir)
  {
    mapper->SetSceneRecordDirectory(dir);
  }
}

/**
 * 64 x 64 x 48 samples, spacing (1, 1, 1.5): two Gaussian blobs inside a thin spherical
 * shell, values about 0..1100. Anisotropic spacing exercises the world/octree mapping.
 */
inline vtkSmartPointer<vtkImageData> syntheticVolume()
{
  auto img = vtkSmartPointer<vtkImageData>::New();
  const int nx = 64, ny = 64, nz = 48;
  img->SetDimensions(nx, ny, nz);
  img->SetSpacing(1, 1, 1.5);
  img->SetOrigin(-10, 5, 0);
  vtkNew<vtkFloatArray> a;
  a->SetName("scalars");
  a->SetNumberOfTuples(vtkIdType(nx) * ny * nz);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
      {
        double x = i, y = j, z = k * 1.5;
        double c[3] = { 32, 32, 36 };
        double r = std::sqrt((x - c[0]) * (x - c[0]) + (y - c[1]) * (y - c[1]) + (z - c[2]) * (z - c[2]));
        double b1 = (x - 24) * (x - 24) + (y - 30) * (y - 30) + (z - 30) * (z - 30);
        double b2 = (x - 42) * (x - 42) + (y - 38) * (y - 38) + (z - 42) * (z - 42);
        double v = 1000 * std::exp(-b1 / (2 * 7.0 * 7.0)) + 700 * std::exp(-b2 / (2 * 5.0 * 5.0)) +
          450 * std::exp(-(r - 24) * (r - 24) / (2 * 1.8 * 1.8));
        a->SetValue((vtkIdType(k) * ny + j) * nx + i, float(v));
      }
  img->GetPointData()->SetScalars(a);
  return img;
}

/// Fit an image (float, short or unsigned short/char scalars) and convert to the HTG.
inline vtkSmartPointer<vtkHyperTreeGrid> fitToHTG(vtkImageData* img, int blend = 8)
{
  rbfvtk::ImageInput input;
  std::string err;
  if (!input.Set(img, img->GetPointData()->GetScalars(), 0, &err))
  {
    std::fprintf(stderr, "image input: %s\n", err.c_str());
    return nullptr;
  }
  const rbf::FitInput& in = input.Get();
  rbf::FitParameters fp;
  fp.blend = static_cast<uint32_t>(blend);
  rbf::Octree tree;
  if (!rbf::fitOctree(in, fp, tree, &err))
  {
    std::fprintf(stderr, "fit failed: %s\n", err.c_str());
    return nullptr;
  }
  std::printf("fit: %zu RBFs, %d levels, RMS %.2f%%\n", tree.nodes.size(), tree.levels(),
    tree.info.results.rmsPercent);
  auto htg = vtkSmartPointer<vtkHyperTreeGrid>::New();
  if (!vtkRBFOctreeConverter::ToHyperTreeGrid(tree, htg, &err))
  {
    std::fprintf(stderr, "conversion failed: %s\n", err.c_str());
    return nullptr;
  }
  return htg;
}

inline vtkSmartPointer<vtkImageData> capture(vtkRenderWindow* win)
{
  vtkNew<vtkWindowToImageFilter> w2i;
  w2i->SetInput(win);
  w2i->SetInputBufferTypeToRGB();
  w2i->ReadFrontBufferOff();
  w2i->Update();
  auto out = vtkSmartPointer<vtkImageData>::New();
  out->DeepCopy(w2i->GetOutput());
  return out;
}

/**
 * The image budget of the fast evaluation (ErrorBudget.h): the window's frame rendered by
 * the CPU backend with the mapper's fast evaluation and again with ExactEvaluation on (the
 * same scene, the same definitions, normals included), PSNR >= 45 dB and no channel off by
 * more than 8/255. Leaves the mapper as it found it and the window with the fast frame.
 */
inline bool fastFrameWithinBudget(
  vtkRenderWindow* win, vtkRBFVolumeMapper* mapper, const char* scene)
{
  const int backend = mapper->GetBackend();
  const int exact = mapper->GetExactEvaluation();
  mapper->SetBackendToCPU();
  mapper->ExactEvaluationOn();
  win->Render();
  auto ex = capture(win);
  mapper->ExactEvaluationOff();
  win->Render();
  auto fast = capture(win);
  vtkUnsignedCharArray* a = vtkUnsignedCharArray::SafeDownCast(ex->GetPointData()->GetScalars());
  vtkUnsignedCharArray* b = vtkUnsignedCharArray::SafeDownCast(fast->GetPointData()->GetScalars());
  bool ok = a && b && a->GetNumberOfValues() == b->GetNumberOfValues() &&
    a->GetNumberOfValues() > 0;
  if (ok)
  {
    const rbfbudget::ImageCheck c = rbfbudget::compareChannels(a->GetPointer(0),
      b->GetPointer(0), static_cast<size_t>(a->GetNumberOfValues()));
    std::printf("%s: fast vs exact evaluation (CPU): PSNR %.1f dB (budget >= %.0f), max channel "
                "difference %d/255 (budget <= %d)\n",
      scene, c.psnr, rbfbudget::ImageMinPsnrDb, c.maxChannel, rbfbudget::ImageMaxChannel);
    ok = c.ok();
  }
  if (!ok)
    std::fprintf(stderr, "%s: the fast frame is outside the error budget\n", scene);
  mapper->SetBackend(backend);
  mapper->SetExactEvaluation(exact);
  win->Render();
  return ok;
}

struct ImageDiff
{
  double rmse = 0; // RGB in [0, 1]
  double maxDiff = 0;
  double psnr() const { return rmse > 0 ? 20.0 * std::log10(1.0 / rmse) : 999.0; }
};

/// Compare the first 3 components of two unsigned char images of the same size.
inline ImageDiff compare(vtkImageData* a, vtkImageData* b)
{
  ImageDiff d;
  auto* pa = vtkUnsignedCharArray::SafeDownCast(a->GetPointData()->GetScalars());
  auto* pb = vtkUnsignedCharArray::SafeDownCast(b->GetPointData()->GetScalars());
  if (!pa || !pb || pa->GetNumberOfTuples() != pb->GetNumberOfTuples())
  {
    d.rmse = d.maxDiff = 1.0;
    return d;
  }
  const int ca = pa->GetNumberOfComponents(), cb = pb->GetNumberOfComponents();
  double sum = 0;
  vtkIdType n = pa->GetNumberOfTuples();
  for (vtkIdType i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c)
    {
      double e = (pa->GetValue(i * ca + c) - pb->GetValue(i * cb + c)) / 255.0;
      sum += e * e;
      d.maxDiff = std::max(d.maxDiff, std::fabs(e));
    }
  d.rmse = std::sqrt(sum / (3.0 * double(n)));
  return d;
}

} // namespace rbfrender
