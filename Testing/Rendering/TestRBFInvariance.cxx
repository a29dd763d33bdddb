// SPDX-License-Identifier: BSD-3-Clause
// Empty-space skipping and early ray termination never change the image: the mapper's
// render-to-image output with both on equals the one with both off (max channel difference
// <= 1/255) for composite with shading, MIP, MinIP and isosurface, 4- and 8-sample blending,
// with and without LOD, on the fitted synthetic volume. Also checks that the two settings
// really were different work (skipping makes the frame faster is not tested: timing belongs
// in benchmarks; instead the images must be non-trivial). A coarser skip grid
// (SkipGridDepth 3, set after a frame at the default, so the mapper must remake it) gives
// the same bytes, and the mapper's volume memory shrinks by exactly the cells it drops.
#include "RenderTestUtil.h"

#include "vtkRBFVolumeMapper.h"

#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkContourValues.h"
#include "vtkPiecewiseFunction.h"
#include "vtkRenderer.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"

int main(int, char*[])
{
  auto raw = rbfrender::syntheticVolume();
  auto htg = rbfrender::fitToHTG(raw, 8);
  if (!htg)
    return 1;
  int status = 0;
  for (int mode : { vtkVolumeMapper::COMPOSITE_BLEND, vtkVolumeMapper::MAXIMUM_INTENSITY_BLEND,
         vtkVolumeMapper::MINIMUM_INTENSITY_BLEND, vtkVolumeMapper::ISOSURFACE_BLEND })
    for (int blend : { 4, 8 })
      for (int lod = 0; lod < 2; ++lod)
      {
        vtkNew<vtkColorTransferFunction> color;
        color->AddRGBPoint(0, 0.1, 0.1, 0.8);
        color->AddRGBPoint(500, 1.0, 0.5, 0.1);
        color->AddRGBPoint(1100, 1.0, 1.0, 0.9);
        vtkNew<vtkPiecewiseFunction> opacity;
        opacity->AddPoint(0, 0);
        opacity->AddPoint(300, 0);
        opacity->AddPoint(500, 0.6);
        opacity->AddPoint(1100, 0.9);
        if (mode == vtkVolumeMapper::MINIMUM_INTENSITY_BLEND)
        {
          // The minimum is near 0 outside the shell: make low values visible.
          opacity->RemoveAllPoints();
          opacity->AddPoint(0, 1.0);
          opacity->AddPoint(1100, 1.0);
          color->RemoveAllPoints();
          color->AddRGBPoint(0, 1, 1, 1);
          color->AddRGBPoint(5, 0.2, 0.6, 0.2);
          color->AddRGBPoint(150, 0, 0, 0);
        }
        vtkNew<vtkVolumeProperty> prop;
        prop->SetColor(color);
        prop->SetScalarOpacity(opacity);
        prop->SetShade(1);
        prop->GetIsoSurfaceValues()->SetValue(0, 400);
        prop->GetIsoSurfaceValues()->SetValue(1, 800);
        vtkNew<vtkVolume> vol;
        vol->SetProperty(prop);
        vtkNew<vtkRenderer> ren;
        // 0: no skipping, no early termination; 1: both, with the skip grid; 2: both, node
        // bounds only; 3: both, the skip grid remade at depth 3.
        vtkNew<vtkImageData> img[4];
        vtkIdType memory[2] = { 0, 0 };
        for (int fast = 0; fast < 4; ++fast)
        {
          vtkNew<vtkRBFVolumeMapper> m;
          m->SetSkipGridBudget(0.0); // the dense pyramid, whose cells the depth-3 check counts
          rbfrender::recordScenesIfAsked(m);
          m->SetInputDataObject(htg);
          m->SetBlendMode(mode);
          m->SetBlend(blend);
          m->SetLOD(lod);
          m->SetLODDistance(25);
          m->SetUseJittering(1);
          m->SetEmptySpaceSkipping(fast != 0);
          m->SetUseSkipGrid(fast != 2);
          m->SetEarlyTerminationThreshold(fast ? 0.998 : 2.0);
          vol->SetMapper(m);
          if (fast == 0)
          {
            ren->AddVolume(vol);
            ren->ResetCamera(m->GetBounds());
            ren->GetActiveCamera()->Azimuth(35);
            ren->GetActiveCamera()->Elevation(25);
            ren->GetActiveCamera()->Zoom(1.5);
            ren->ResetCameraClippingRange(m->GetBounds());
          }
          if (fast == 3)
          {
            if (!m->RenderToImage(ren, vol, 160, 120, img[fast]))
              return 1;
            memory[0] = m->GetVolumeMemorySize();
            m->SetSkipGridDepth(3);
          }
          if (!m->RenderToImage(ren, vol, 160, 120, img[fast]))
            return 1;
          if (fast == 3)
            memory[1] = m->GetVolumeMemorySize();
        }
        rbfrender::ImageDiff d = rbfrender::compare(img[0], img[1]);
        // The grid only adds jumps over samples that contribute nothing: the same bytes.
        const rbfrender::ImageDiff g = rbfrender::compare(img[1], img[2]);
        const rbfrender::ImageDiff g3 = rbfrender::compare(img[1], img[3]);
        // The synthetic volume's octree spans 64 samples (log2N 6): the default grid stops at
        // depth 5, so depth 3 drops depths 4 and 5, 8^4 + 8^5 cells of 2 bytes.
        const vtkIdType dropped = (4096 + 32768) * 2;
        rbfrender::ImageDiff content;
        {
          vtkNew<vtkImageData> black;
          black->DeepCopy(img[0]);
          auto* a = vtkUnsignedCharArray::SafeDownCast(black->GetPointData()->GetScalars());
          for (vtkIdType i = 0; i < a->GetNumberOfValues(); ++i)
            a->SetValue(i, 0);
          content = rbfrender::compare(img[0], black);
        }
        std::printf("mode %d blend %d lod %d: max channel difference %.0f/255 (image RMS %.3f), "
                    "skip grid on vs off %.0f/255, depth 3 vs default %.0f/255 (%lld bytes fewer)\n",
          mode, blend, lod, d.maxDiff * 255, content.rmse, g.maxDiff * 255, g3.maxDiff * 255,
          static_cast<long long>(memory[0] - memory[1]));
        if (!(d.maxDiff <= 1.0 / 255.0 + 1e-9) || !(content.rmse > 0.05) || !(g.maxDiff == 0.0) ||
          !(g3.maxDiff == 0.0) || memory[0] - memory[1] != dropped)
          status = 1;
      }
  return status;
}
