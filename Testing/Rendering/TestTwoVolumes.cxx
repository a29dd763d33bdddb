// SPDX-License-Identifier: BSD-3-Clause
// Two RBF volumes in one renderer, each with its own vtkRBFVolumeMapper (and so its own
// rbf::CudaRenderContext where the build has CUDA). Removing one in the middle, releasing
// its graphics resources and deleting it must leave the other untouched: its next frame
// equals the frame of the same volume rendered alone in a fresh window, and it is drawn by
// the same backend as before. Backend Auto: CUDA where a device is usable, else the CPU
// (gpu.TestCudaContexts checks the device side on a GPU machine without VTK).
#include "Check.h"
#include "RenderTestUtil.h"

#include "vtkRBFVolumeMapper.h"

#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkNew.h"
#include "vtkPiecewiseFunction.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"

#include <cmath>
#include <cstdio>

namespace
{
/// A second, different volume: one off-centre blob, values 0..800.
vtkSmartPointer<vtkImageData> blobVolume()
{
  auto img = vtkSmartPointer<vtkImageData>::New();
  const int n = 40;
  img->SetDimensions(n, n, n);
  img->SetSpacing(1.2, 1.2, 1.2);
  img->SetOrigin(60, 5, 10);
  vtkNew<vtkFloatArray> a;
  a->SetName("blob");
  a->SetNumberOfTuples(vtkIdType(n) * n * n);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i)
      {
        const double d2 = (i - 16.0) * (i - 16.0) + (j - 22.0) * (j - 22.0) + (k - 20.0) * (k - 20.0);
        a->SetValue((vtkIdType(k) * n + j) * n + i, float(800.0 * std::exp(-d2 / (2 * 6.0 * 6.0))));
      }
  img->GetPointData()->SetScalars(a);
  return img;
}

vtkSmartPointer<vtkVolume> makeVolume(vtkHyperTreeGrid* htg, vtkVolumeProperty* prop)
{
  vtkNew<vtkRBFVolumeMapper> mapper;
  mapper->SetInputDataObject(htg);
  rbfrender::recordScenesIfAsked(mapper);
  auto vol = vtkSmartPointer<vtkVolume>::New();
  vol->SetMapper(mapper);
  vol->SetProperty(prop);
  return vol;
}

void placeCamera(vtkRenderer* ren)
{
  vtkCamera* cam = ren->GetActiveCamera();
  cam->SetFocalPoint(45, 40, 36);
  cam->SetPosition(45, -120, 90);
  cam->SetViewUp(0, 0, 1);
  cam->SetViewAngle(30);
  ren->ResetCameraClippingRange(-20, 120, -20, 120, -20, 120);
}

vtkSmartPointer<vtkRenderWindow> makeWindow(vtkRenderer* ren)
{
  auto win = vtkSmartPointer<vtkRenderWindow>::New();
  win->SetSize(240, 180);
  win->SetMultiSamples(0);
  win->AddRenderer(ren);
  ren->SetBackground(0, 0, 0);
  placeCamera(ren);
  return win;
}

double litFraction(vtkImageData* img)
{
  auto* px = vtkUnsignedCharArray::SafeDownCast(img->GetPointData()->GetScalars());
  vtkIdType lit = 0;
  for (vtkIdType i = 0; i < px->GetNumberOfTuples(); ++i)
    lit += (px->GetValue(3 * i) + px->GetValue(3 * i + 1) + px->GetValue(3 * i + 2)) > 6 ? 1 : 0;
  return static_cast<double>(lit) / px->GetNumberOfTuples();
}
}

int main()
{
  vtkSmartPointer<vtkHyperTreeGrid> htgA = rbfrender::fitToHTG(rbfrender::syntheticVolume());
  vtkSmartPointer<vtkHyperTreeGrid> htgB = rbfrender::fitToHTG(blobVolume());
  RBF_CHECK(htgA && htgB);
  if (!htgA || !htgB)
    return 1;

  vtkNew<vtkPiecewiseFunction> opacity;
  opacity->AddPoint(0, 0);
  opacity->AddPoint(150, 0);
  opacity->AddPoint(1100, 0.6);
  vtkNew<vtkColorTransferFunction> color;
  color->AddRGBPoint(0, 0, 0, 0);
  color->AddRGBPoint(400, 0.9, 0.5, 0.2);
  color->AddRGBPoint(1100, 1, 1, 0.9);
  vtkNew<vtkVolumeProperty> prop;
  prop->SetScalarOpacity(opacity);
  prop->SetColor(color);
  prop->SetInterpolationTypeToLinear();

  // Both volumes in one renderer, then A removed, released and deleted.
  vtkNew<vtkRenderer> ren;
  vtkSmartPointer<vtkRenderWindow> win = makeWindow(ren);
  vtkSmartPointer<vtkVolume> volA = makeVolume(htgA, prop);
  vtkSmartPointer<vtkVolume> volB = makeVolume(htgB, prop);
  auto* mapperB = vtkRBFVolumeMapper::SafeDownCast(volB->GetMapper());
  ren->AddVolume(volA);
  ren->AddVolume(volB);
  win->Render();
  vtkSmartPointer<vtkImageData> both = rbfrender::capture(win);
  const int backendBefore = mapperB->GetLastUsedBackend();
  RBF_CHECK(backendBefore == vtkRBFVolumeMapper::BACKEND_CPU ||
    backendBefore == vtkRBFVolumeMapper::BACKEND_CUDA);

  ren->RemoveVolume(volA);
  volA->GetMapper()->ReleaseGraphicsResources(win);
  volA = nullptr;
  win->Render();
  vtkSmartPointer<vtkImageData> afterRemoval = rbfrender::capture(win);
  RBF_CHECK(mapperB->GetLastUsedBackend() == backendBefore);

  // B alone in a fresh window: the reference.
  vtkNew<vtkRenderer> refRen;
  vtkSmartPointer<vtkRenderWindow> refWin = makeWindow(refRen);
  vtkSmartPointer<vtkVolume> refB = makeVolume(htgB, prop);
  refRen->AddVolume(refB);
  refWin->Render();
  vtkSmartPointer<vtkImageData> alone = rbfrender::capture(refWin);

  const rbfrender::ImageDiff kept = rbfrender::compare(afterRemoval, alone);
  const rbfrender::ImageDiff changed = rbfrender::compare(both, alone);
  std::printf("backend %s; B after A's removal vs B alone: RMSE %.3g, max %.3g; both vs B "
              "alone: RMSE %.3g; lit: both %.3f, B %.3f\n",
    backendBefore == vtkRBFVolumeMapper::BACKEND_CUDA ? "CUDA" : "CPU", kept.rmse, kept.maxDiff,
    changed.rmse, litFraction(both), litFraction(alone));
  // B is the same frame whether or not A was there and went away.
  RBF_CHECK(kept.maxDiff <= 2.0 / 255.0);
  RBF_CHECK(kept.rmse <= 0.5 / 255.0);
  // The scene with A differs: A was drawn, so the check above compares two real frames.
  RBF_CHECK(changed.rmse > 2.0 / 255.0);
  RBF_CHECK(litFraction(alone) > 0.02 && litFraction(both) > litFraction(alone) + 0.02);
  return rbftest::failures() == 0 ? 0 : 1;
}
