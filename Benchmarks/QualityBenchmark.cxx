// SPDX-License-Identifier: BSD-3-Clause
// Shaded image quality of the RBF octree against VTK on the raw volume (Docs/Rendering.md,
// "Shading normals"). The reference is vtkFixedPointVolumeRayCastMapper on the raw volume;
// each row gives the PSNR over RGB of
//   - "sampled grid": the same VTK mapper on the grid vtkRBFOctreeSampler makes from the
//     octree (the raw volume's dimensions and spacing: what `rbf sample` writes), and
//   - "direct": vtkRBFVolumeMapper (CPU) rendering the octree, 4- and 8-sample, with each
//     shading normal (vtkRBFVolumeMapper::SetShadingNormal), with its median frame time.
// The scene: ResetCamera on the volume's bounds, azimuth 30, elevation 20 degrees, N^2
// pixels, fixed sample distance 0.5 x the smallest spacing for every mapper, linear
// interpolation, VTK's default light (the renderer's headlight), the volume property's
// default lighting coefficients; opacity 0, 0, 0.05, 0.05, 0.6, 0.9 at 0, 0.2, 0.27, 0.4,
// 0.45, 1 of the value range, colours black, (0.9, 0.6, 0.5), (1, 0.9, 0.8), white at 0,
// 0.25, 0.45, 1. Shading on and off.
//
//   QualityBenchmark [--data DIR] [--cache DIR] [--size N] [--frames F]
//                    [--datasets unc,rm,stent,neghip] [--images DIR]
//
// unc: ct_head_unc.vti with its slices linearly interpolated to 256^3 (the paper's UNC
// head); rm: richtmyer_meshkov_256x256x240.vti; stent: stent.vti (CT); neghip: neghip.vti
// (simulation). Each is fitted once with the fitter's defaults and cached as
// DIR/<name>.rbf (the same files as RenderBenchmark's). --images writes each row's images
// as PNG (reference, sampled grid, direct). Needs a display: run under xvfb-run. Data
// missing: the row says so and is skipped.
#include "RBFExpatWorkaround.h" // VTK < 9.3 with Debian 12's expat
#include "BenchmarkVolumes.h"
#include "RBFImageInput.h"

#include "vtkRBFOctreeConverter.h"
#include "vtkRBFOctreeSampler.h"
#include "vtkRBFVolumeMapper.h"

#include "rbf/Bounds.h"
#include "rbf/FileFormat.h"
#include "rbf/Fit.h"

#include <vtkCamera.h>
#include <vtkColorTransferFunction.h>
#include <vtkDataArray.h>
#include <vtkFixedPointVolumeRayCastMapper.h>
#include <vtkHyperTreeGrid.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPNGWriter.h>
#include <vtkPiecewiseFunction.h>
#include <vtkPointData.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkTimerLog.h>
#include <vtkUnsignedCharArray.h>
#include <vtkUnsignedShortArray.h>
#include <vtkVolume.h>
#include <vtkVolumeProperty.h>
#include <vtkWindowToImageFilter.h>
#include <vtkXMLImageDataReader.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <unistd.h>
#include <vector>

namespace
{

struct Dataset
{
  std::string name, file, label;
};

/// The cached default fit of raw (DIR/<name>.rbf), made and written when missing.
bool fitOrLoad(
  const std::string& name, vtkImageData* raw, const std::string& cache, rbf::Octree& tree)
{
  const std::string path = cache + "/" + name + ".rbf";
  std::string err;
  if (access(path.c_str(), R_OK) == 0 && rbf::readOctree(path, tree, 0, &err))
  {
    rbf::computeConservativeBounds(tree); // this build's bounds for empty-space skipping
    std::printf("# %s: cached fit %s (%zu RBFs, RMS %.2f%%)\n", name.c_str(), path.c_str(),
      tree.nodes.size(), tree.info.results.rmsPercent);
    return true;
  }
  rbfvtk::ImageInput input;
  if (!input.Set(raw, nullptr, 0, &err))
  {
    std::fprintf(stderr, "%s: %s\n", name.c_str(), err.c_str());
    return false;
  }
  const double t0 = vtkTimerLog::GetUniversalTime();
  if (!rbf::fitOctree(input.Get(), rbf::FitParameters(), tree, &err))
  {
    std::fprintf(stderr, "%s: fit failed: %s\n", name.c_str(), err.c_str());
    return false;
  }
  std::printf("# %s: fitted %zu RBFs in %.1f s, RMS %.2f%% (default parameters)\n", name.c_str(),
    tree.nodes.size(), vtkTimerLog::GetUniversalTime() - t0, tree.info.results.rmsPercent);
  if (!rbf::writeOctree(tree, path, &err))
    std::fprintf(stderr, "# warning: cannot cache %s: %s\n", path.c_str(), err.c_str());
  return true;
}

/// The transfer function over [lo, hi].
void setupProperty(vtkVolumeProperty* prop, double lo, double hi, bool shade)
{
  const double r = hi - lo;
  vtkNew<vtkPiecewiseFunction> otf;
  const double ox[6] = { 0, 0.2, 0.27, 0.4, 0.45, 1.0 }, oa[6] = { 0, 0, 0.05, 0.05, 0.6, 0.9 };
  for (int i = 0; i < 6; ++i)
    otf->AddPoint(lo + ox[i] * r, oa[i]);
  vtkNew<vtkColorTransferFunction> ctf;
  ctf->AddRGBPoint(lo, 0, 0, 0);
  ctf->AddRGBPoint(lo + 0.25 * r, 0.9, 0.6, 0.5);
  ctf->AddRGBPoint(lo + 0.45 * r, 1.0, 0.9, 0.8);
  ctf->AddRGBPoint(hi, 1, 1, 1);
  prop->SetColor(ctf);
  prop->SetScalarOpacity(otf);
  prop->SetInterpolationTypeToLinear();
  prop->SetShade(shade ? 1 : 0);
}

vtkSmartPointer<vtkImageData> capture(vtkRenderWindow* win)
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

/// PSNR over the RGB channels of two images of the same size (dB; 99 when identical).
double psnr(vtkImageData* a, vtkImageData* b)
{
  auto* pa = vtkUnsignedCharArray::SafeDownCast(a->GetPointData()->GetScalars());
  auto* pb = vtkUnsignedCharArray::SafeDownCast(b->GetPointData()->GetScalars());
  if (!pa || !pb || pa->GetNumberOfTuples() != pb->GetNumberOfTuples())
    return 0.0;
  double sum = 0;
  const vtkIdType n = pa->GetNumberOfTuples();
  for (vtkIdType i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c)
    {
      const double d = (pa->GetValue(i * pa->GetNumberOfComponents() + c) -
                         pb->GetValue(i * pb->GetNumberOfComponents() + c)) /
        255.0;
      sum += d * d;
    }
  const double mse = sum / (3.0 * n);
  return mse > 0 ? 10.0 * std::log10(1.0 / mse) : 99.0;
}

void writePng(vtkImageData* img, const std::string& path)
{
  vtkNew<vtkPNGWriter> w;
  w->SetInputData(img);
  w->SetFileName(path.c_str());
  w->Write();
}

/// Renders `vol` alone in `win` with the benchmark's camera; median ms of `frames` frames
/// after one warm-up; the last frame's image.
vtkSmartPointer<vtkImageData> renderScene(
  vtkRenderWindow* win, vtkRenderer* ren, vtkVolume* vol, int frames, double* ms)
{
  ren->RemoveAllViewProps();
  ren->AddVolume(vol);
  vtkCamera* cam = ren->GetActiveCamera();
  cam->SetPosition(0, 0, 1); // VTK's initial camera: looking down -z, y up
  cam->SetFocalPoint(0, 0, 0);
  cam->SetViewUp(0, 1, 0);
  ren->ResetCamera(vol->GetBounds());
  cam->Azimuth(30);
  cam->Elevation(20);
  cam->OrthogonalizeViewUp();
  ren->ResetCameraClippingRange();
  win->Render();
  std::vector<double> t;
  for (int i = 0; i < frames; ++i)
  {
    const double t0 = vtkTimerLog::GetUniversalTime();
    win->Render();
    t.push_back(1000.0 * (vtkTimerLog::GetUniversalTime() - t0));
  }
  std::sort(t.begin(), t.end());
  if (ms)
    *ms = t.empty() ? 0.0 : t[t.size() / 2];
  return capture(win);
}

vtkSmartPointer<vtkVolume> fixedPointVolume(vtkImageData* img, vtkVolumeProperty* prop, double sd)
{
  vtkNew<vtkFixedPointVolumeRayCastMapper> m;
  m->SetInputData(img);
  m->SetAutoAdjustSampleDistances(0);
  m->SetSampleDistance(sd);
  m->SetImageSampleDistance(1.0);
  auto vol = vtkSmartPointer<vtkVolume>::New();
  vol->SetMapper(m);
  vol->SetProperty(prop);
  return vol;
}

} // namespace

int main(int argc, char* argv[])
{
  std::string data = RBF_BENCH_DATA_DIR, cache = "/tmp", which = "unc,rm,stent", images;
  int size = 512, frames = 3;
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    if (a == "--data" && i + 1 < argc)
      data = argv[++i];
    else if (a == "--cache" && i + 1 < argc)
      cache = argv[++i];
    else if (a == "--size" && i + 1 < argc)
      size = std::max(16, std::min(4096, std::atoi(argv[++i])));
    else if (a == "--frames" && i + 1 < argc)
      frames = std::max(1, std::min(100, std::atoi(argv[++i])));
    else if (a == "--datasets" && i + 1 < argc)
      which = argv[++i];
    else if (a == "--images" && i + 1 < argc)
      images = argv[++i];
    else
    {
      std::fprintf(stderr,
        "usage: %s [--data DIR] [--cache DIR] [--size N] [--frames F]\n"
        "       [--datasets unc,rm,stent,neghip] [--images DIR]\n",
        argv[0]);
      return 2;
    }
  }
  std::error_code ec;
  std::filesystem::create_directories(cache, ec);
  if (!images.empty())
    std::filesystem::create_directories(images, ec);

  const Dataset all[] = { { "unc256", "ct_head_unc.vti", "UNC head 256^3" },
    { "rm256", "richtmyer_meshkov_256x256x240.vti", "LLNL R-M 256^2x240" },
    { "stent", "stent.vti", "stent CT 128^2x256" }, { "neghip", "neghip.vti", "neghip 66^3" } };
  const char* keys[] = { "unc", "rm", "stent", "neghip" };

  std::printf("# QualityBenchmark: %dx%d, PSNR (dB, RGB) against vtkFixedPointVolumeRayCastMapper "
              "on the raw volume; RBF ms = median of %d frames (CPU backend)\n",
    size, size, frames);
  std::printf("| data | shade | sampled grid dB | blend | normal | direct dB | RBF ms |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  int ran = 0;
  for (int di = 0; di < 4; ++di)
  {
    if (which.find(keys[di]) == std::string::npos)
      continue;
    const Dataset& ds = all[di];
    vtkSmartPointer<vtkImageData> raw = rbfbench::loadVti(data + "/" + ds.file);
    if (!raw)
    {
      std::printf("| %s | skipped: %s/%s not found or unreadable | | | | | |\n", ds.label.c_str(),
        data.c_str(), ds.file.c_str());
      continue;
    }
    if (ds.name == "unc256")
      raw = rbfbench::resampleZ(raw, 256);
    rbf::Octree tree;
    if (!fitOrLoad(ds.name, raw, cache, tree))
      continue;
    std::string err;
    vtkNew<vtkHyperTreeGrid> htg;
    if (!vtkRBFOctreeConverter::ToHyperTreeGrid(tree, htg, &err))
    {
      std::fprintf(stderr, "%s: %s\n", ds.name.c_str(), err.c_str());
      continue;
    }
    vtkNew<vtkRBFOctreeSampler> sampler;
    sampler->SetInputData(htg);
    sampler->Update();
    vtkImageData* grid = sampler->GetOutput();

    double range[2];
    raw->GetPointData()->GetScalars()->GetRange(range);
    const double* sp = raw->GetSpacing();
    const double sd = 0.5 * std::min(sp[0], std::min(sp[1], sp[2]));

    vtkNew<vtkRenderWindow> win;
    vtkNew<vtkRenderer> ren;
    win->SetSize(size, size);
    win->SetMultiSamples(0);
    win->AddRenderer(ren);
    ren->SetBackground(0, 0, 0);
    for (const bool shade : { true, false })
    {
      vtkNew<vtkVolumeProperty> prop;
      setupProperty(prop, range[0], range[1], shade);
      auto ref = renderScene(win, ren, fixedPointVolume(raw, prop, sd), 0, nullptr);
      auto smp = renderScene(win, ren, fixedPointVolume(grid, prop, sd), 0, nullptr);
      const double gridDb = psnr(smp, ref);
      const std::string stem = images + "/" + ds.name + (shade ? "-shaded" : "-unshaded");
      if (!images.empty())
      {
        writePng(ref, stem + "-vtk-raw.png");
        writePng(smp, stem + "-vtk-sampled.png");
      }
      for (const int blend : { 4, 8 })
      {
        const int normals[] = { vtkRBFVolumeMapper::NORMAL_ANALYTIC,
          vtkRBFVolumeMapper::NORMAL_CENTRAL_DIFFERENCE };
        for (const int normal : normals)
        {
          if (!shade && normal != normals[0])
            continue; // the normal only changes shaded images
          vtkNew<vtkRBFVolumeMapper> m;
          m->SetInputDataObject(htg);
          m->SetBackendToCPU();
          m->SetBlend(blend);
          m->SetShadingNormal(normal);
          m->SetAutoAdjustSampleDistances(0);
          m->SetSampleDistance(sd);
          vtkNew<vtkVolume> vol;
          vol->SetMapper(m);
          vol->SetProperty(prop);
          double ms = 0;
          auto img = renderScene(win, ren, vol, frames, &ms);
          std::printf("| %s | %s | %.1f | %d | %s | %.1f | %.0f |\n", ds.label.c_str(),
            shade ? "on" : "off", gridDb, blend, shade ? m->GetShadingNormalAsString() : "-",
            psnr(img, ref), ms);
          std::fflush(stdout);
          if (!images.empty())
            writePng(img,
              stem + "-rbf" + std::to_string(blend) + "-" + m->GetShadingNormalAsString() + ".png");
          ++ran;
        }
      }
    }
  }
  return ran > 0 ? 0 : 1;
}
