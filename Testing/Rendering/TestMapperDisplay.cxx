// SPDX-License-Identifier: BSD-3-Clause
// vtkRBFVolumeMapper::Render shows every ray unresampled: over a black background the
// window's pixels equal RenderToImage's premultiplied colours of the same size (within
// 1/255), in a window of odd size and in a renderer that fills only part of its window.
// (vtkRayCastImageDisplayHelper, which maps texel centres onto the viewport's corners,
// blends most pixels with a neighbour's ray, fails this by 29/255 and 33/255.)
#include "Check.h"
#include "RenderTestUtil.h"

#include "vtkRBFVolumeMapper.h"

#include "vtkColorTransferFunction.h"
#include "vtkHyperTreeGrid.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPointData.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkUnsignedCharArray.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>

namespace
{
// The largest channel difference between the window's pixels under the renderer and the
// renderer's RenderToImage frame.
int displayError(vtkRenderWindow* win, vtkRenderer* ren, vtkVolume* vol)
{
  win->Render();
  vtkSmartPointer<vtkImageData> shot = rbfrender::capture(win);
  int w, h, x0, y0;
  ren->GetTiledSizeAndOrigin(&w, &h, &x0, &y0);
  vtkNew<vtkImageData> rays;
  auto* mapper = vtkRBFVolumeMapper::SafeDownCast(vol->GetMapper());
  if (!mapper->RenderToImage(ren, vol, w, h, rays))
  {
    return 256;
  }
  const int sw = shot->GetDimensions()[0];
  auto* s = vtkUnsignedCharArray::SafeDownCast(shot->GetPointData()->GetScalars());
  auto* r = vtkUnsignedCharArray::SafeDownCast(rays->GetPointData()->GetScalars());
  int worst = 0, lit = 0;
  for (int y = 0; y < h; ++y)
  {
    for (int x = 0; x < w; ++x)
    {
      const unsigned char* a = r->GetPointer(4 * (static_cast<vtkIdType>(y) * w + x));
      const unsigned char* b = s->GetPointer(3 * (static_cast<vtkIdType>(y + y0) * sw + x + x0));
      lit += a[3] > 0 ? 1 : 0;
      for (int c = 0; c < 3; ++c)
      {
        worst = std::max(worst, std::abs(static_cast<int>(a[c]) - static_cast<int>(b[c])));
      }
    }
  }
  std::printf("viewport %dx%d at (%d, %d): %d pixels see the volume, max channel difference "
              "%d/255\n",
    w, h, x0, y0, lit, worst);
  return lit > w * h / 10 ? worst : 257;
}
}

int main()
{
  vtkSmartPointer<vtkHyperTreeGrid> htg = rbfrender::fitToHTG(rbfrender::syntheticVolume());
  RBF_CHECK(htg != nullptr);
  if (!htg)
  {
    return 1;
  }
  vtkNew<vtkPiecewiseFunction> opacity;
  opacity->AddPoint(0, 0);
  opacity->AddPoint(1100, 0.8);
  vtkNew<vtkColorTransferFunction> color;
  color->AddRGBPoint(0, 0.1, 0.2, 1);
  color->AddRGBPoint(1100, 1, 0.8, 0.2);
  vtkNew<vtkVolumeProperty> prop;
  prop->SetScalarOpacity(opacity);
  prop->SetColor(color);
  vtkNew<vtkRBFVolumeMapper> mapper;
  mapper->SetInputDataObject(htg);
  mapper->SetBackendToCPU();
  vtkNew<vtkVolume> vol;
  vol->SetMapper(mapper);
  vol->SetProperty(prop);

  vtkNew<vtkRenderer> ren;
  ren->SetBackground(0, 0, 0);
  ren->AddVolume(vol);
  vtkNew<vtkRenderWindow> win;
  win->SetMultiSamples(0);
  win->SetSize(101, 77);
  win->AddRenderer(ren);
  ren->ResetCamera();
  RBF_CHECK(displayError(win, ren, vol) <= 1);

  // A renderer over the right part of the window: the image lands on its viewport.
  ren->SetViewport(0.3, 0.1, 1.0, 0.9);
  ren->ResetCamera();
  RBF_CHECK(displayError(win, ren, vol) <= 1);
  if (rbftest::failures())
  {
    std::fprintf(stderr, "%d failures\n", rbftest::failures());
    return 1;
  }
  return 0;
}
