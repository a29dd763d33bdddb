// SPDX-License-Identifier: BSD-3-Clause
// The independent oracle: the bundled CT (Data/headsq.vti) rendered by VTK's own
// vtkFixedPointVolumeRayCastMapper from the raw samples, and by vtkRBFVolumeMapper from its
// fit with 8-sample blending; same window, camera, transfer function and sample distance.
// The PSNR of ours against VTK's must be at least 30 dB (printed); again with a gradient
// opacity function on the property; again shaded under a vtkLightKit (five lights, as in
// ParaView's views), which VTK's mapper sums light by light.
#include "RBFExpatWorkaround.h"
#include "RenderTestUtil.h"

#include "vtkRBFVolumeMapper.h"

#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkFixedPointVolumeRayCastMapper.h"
#include "vtkLightCollection.h"
#include "vtkLightKit.h"
#include "vtkPNGWriter.h"
#include "vtkPiecewiseFunction.h"
#include "vtkRenderer.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"
#include "vtkXMLImageDataReader.h"

#include <cstring>
#include <unistd.h>

int main(int argc, char* argv[])
{
  std::string dir = argc > 1 ? argv[1] : ".";
  std::string tmp = ".";
  for (int i = 1; i + 1 < argc; ++i)
    if (!std::strcmp(argv[i], "-T"))
      tmp = argv[i + 1];
  std::string path = dir + "/headsq.vti";
  if (access(path.c_str(), R_OK) != 0)
  {
    std::printf("skipped: %s not found\n", path.c_str());
    return 125;
  }
  vtkNew<vtkXMLImageDataReader> reader;
  reader->SetFileName(path.c_str());
  reader->Update();
  vtkImageData* raw = reader->GetOutput();
  if (!raw->GetPointData()->GetScalars())
  {
    std::fprintf(stderr, "cannot read %s\n", path.c_str());
    return 1;
  }
  auto htg = rbfrender::fitToHTG(raw, 8);
  if (!htg)
    return 1;

  vtkNew<vtkColorTransferFunction> color;
  color->AddRGBPoint(0, 0, 0, 0);
  color->AddRGBPoint(600, 0.8, 0.45, 0.3);
  color->AddRGBPoint(1200, 1.0, 0.9, 0.8);
  color->AddRGBPoint(3926, 1, 1, 1);
  vtkNew<vtkPiecewiseFunction> opacity;
  opacity->AddPoint(0, 0);
  opacity->AddPoint(500, 0);
  opacity->AddPoint(900, 0.1);
  opacity->AddPoint(1300, 0.5);
  opacity->AddPoint(3926, 0.8);
  vtkNew<vtkVolumeProperty> prop;
  prop->SetColor(color);
  prop->SetScalarOpacity(opacity);
  prop->SetScalarOpacityUnitDistance(3.0);
  prop->SetInterpolationTypeToLinear();
  const double sd = 0.75; // half the smallest spacing (1.5)

  vtkNew<vtkRenderWindow> win;
  win->SetSize(300, 300);
  win->SetMultiSamples(0);
  vtkNew<vtkRenderer> ren;
  ren->SetBackground(0, 0, 0);
  win->AddRenderer(ren);

  vtkNew<vtkFixedPointVolumeRayCastMapper> fp;
  fp->SetInputData(raw);
  fp->SetAutoAdjustSampleDistances(0);
  fp->SetSampleDistance(sd);
  fp->SetFinalColorWindow(1.0);
  vtkNew<vtkVolume> ovol;
  ovol->SetMapper(fp);
  ovol->SetProperty(prop);

  vtkNew<vtkRBFVolumeMapper> mapper;
  rbfrender::recordScenesIfAsked(mapper);
  mapper->SetInputDataObject(htg);
  mapper->SetBlend(8);
  mapper->SetAutoAdjustSampleDistances(0);
  mapper->SetSampleDistance(sd);
  vtkNew<vtkVolume> vol;
  vol->SetMapper(mapper);
  vol->SetProperty(prop);

  ren->AddVolume(ovol);
  ren->ResetCamera();
  ren->GetActiveCamera()->Elevation(-70);
  ren->GetActiveCamera()->Azimuth(25);
  ren->GetActiveCamera()->OrthogonalizeViewUp();
  ren->GetActiveCamera()->Zoom(1.4);
  ren->ResetCameraClippingRange();
  ren->RemoveVolume(ovol);
  // VTK's frame and ours of the current property, each written as Oracle-{vtk,rbf}SUFFIX.png.
  auto renderBoth = [&](const std::string& suffix, vtkSmartPointer<vtkImageData>* vtkImage,
                      vtkSmartPointer<vtkImageData>* rbfImage) {
    for (vtkVolume* v : { ovol.GetPointer(), vol.GetPointer() })
    {
      ren->AddVolume(v);
      win->Render();
      auto image = rbfrender::capture(win);
      ren->RemoveVolume(v);
      vtkNew<vtkPNGWriter> png;
      png->SetInputData(image);
      const std::string name = tmp + (v == ovol ? "/Oracle-vtk" : "/Oracle-rbf") + suffix;
      png->SetFileName((name + ".png").c_str());
      png->Write();
      *(v == ovol ? vtkImage : rbfImage) = image;
    }
  };
  vtkSmartPointer<vtkImageData> ref, img;
  renderBoth("", &ref, &img);
  ren->AddVolume(vol);
  const bool budgetOk = rbfrender::fastFrameWithinBudget(win, mapper, "headsq");
  ren->RemoveVolume(vol);
  rbfrender::ImageDiff d = rbfrender::compare(img, ref);
  std::printf("headsq, 8-sample blending: PSNR %.2f dB against vtkFixedPointVolumeRayCastMapper "
              "(RMSE %.4f, max %.3f), %.1f ms\n",
    d.psnr(), d.rmse, d.maxDiff, 1000 * mapper->GetLastRenderTime());

  // Gradient opacity (VTK's convention: magnitude in scalar units per average voxel spacing;
  // the fixed-point mapper clamps it at a quarter of the range, above this ramp's end). Ours
  // must match VTK's image with it, and match it better than our image without it does.
  vtkNew<vtkPiecewiseFunction> gradOpacity;
  gradOpacity->AddPoint(0, 0);
  gradOpacity->AddPoint(60, 0.05);
  gradOpacity->AddPoint(400, 1);
  prop->SetGradientOpacity(gradOpacity);
  vtkSmartPointer<vtkImageData> refGO, imgGO;
  renderBoth("-go", &refGO, &imgGO);
  ren->AddVolume(vol);
  const bool budgetGoOk = rbfrender::fastFrameWithinBudget(win, mapper, "headsq, gradient opacity");
  ren->RemoveVolume(vol);
  rbfrender::ImageDiff dg = rbfrender::compare(imgGO, refGO);
  rbfrender::ImageDiff without = rbfrender::compare(img, refGO);
  rbfrender::ImageDiff change = rbfrender::compare(refGO, ref);
  std::printf("with gradient opacity: PSNR %.2f dB against vtkFixedPointVolumeRayCastMapper "
              "(RMSE %.4f, max %.3f); our image without it %.2f dB; VTK's images with and "
              "without it %.2f dB apart\n",
    dg.psnr(), dg.rmse, dg.maxDiff, without.psnr(), change.psnr());

  // Shaded under ParaView's lighting: a light kit's key, fill, head and two back lights, each
  // with its own intensity, instead of the default light (shading with the first light alone
  // gives about 17 dB).
  prop->SetGradientOpacity(nullptr);
  prop->ShadeOn();
  vtkNew<vtkLightKit> kit;
  ren->RemoveAllLights();
  kit->AddLightsToRenderer(ren);
  vtkSmartPointer<vtkImageData> refKit, imgKit;
  renderBoth("-lightkit", &refKit, &imgKit);
  rbfrender::ImageDiff dk = rbfrender::compare(imgKit, refKit);
  std::printf("shaded, light kit (%d lights): PSNR %.2f dB against "
              "vtkFixedPointVolumeRayCastMapper (RMSE %.4f, max %.3f)\n",
    ren->GetLights()->GetNumberOfItems(), dk.psnr(), dk.rmse, dk.maxDiff);
  const bool kitOk = dk.psnr() >= 30.0;
  if (!kitOk)
    std::fprintf(stderr, "shading under a light kit does not match VTK's\n");

  const bool plainOk = d.psnr() >= 30.0;
  const bool goOk = dg.psnr() >= 30.0 && dg.psnr() >= without.psnr() + 6.0 && change.psnr() < 25.0;
  if (!goOk)
    std::fprintf(stderr, "gradient opacity does not match VTK's\n");
  return plainOk && goOk && kitOk && budgetOk && budgetGoOk ? 0 : 1;
}
