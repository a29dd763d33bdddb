// SPDX-License-Identifier: BSD-3-Clause
// Paper Tables 3 and 4 on the CPU: vtkRBFVolumeMapper (CPU backend, OpenMP) on the fitted
// octree against vtkFixedPointVolumeRayCastMapper on the raw volume, in the same run, same
// camera, transfer function and sample distance. Each row renders the two mappers in turn
// (one window each), --frames times after a warm-up; prints each one's median ms per frame,
// their ratio, and the memory each holds for the volume.
//
//   RenderBenchmark [--data DIR] [--cache DIR] [--size N] [--frames F] [--datasets unc,rm]
//                   [--quick] [--blends 1,4,8] [--grid-ab] [--grid-depth D] [--depth-ab D]
//                   [--exact-ab] [--anchor-out DIR] [--record DIR]
//
// --blends: the blend counts of the first style's rows (default 1,4,8).
// --exact-ab: also time each RBF row with ExactEvaluation on (the exact evaluator), the same
//      mapper right after it.
// --anchor-out DIR: write each dataset's raw volume (DIR/<name>.vti) and each row's scene
//      (camera, transfer function, shading, sample distance: DIR/scenes.txt), so that another
//      VTK (Benchmarks/CpuAnchors.py: the PyPI wheel's) can render the same frames.
//
// --grid-ab: also time each RBF row with the skip grid off (UseSkipGrid 0: empty-space
//      skipping by node bounds only), the same mapper and octree, right after it.
// --grid-depth D: the RBF mapper's SkipGridDepth (default rbf::preferredSkipGridDepth, 6).
// --record DIR: the RBF mapper records its frames into DIR (an existing folder) as
//      rbf::SceneRecord files, to replay them without VTK (Docs/SceneReplay.md).
// --depth-ab D: also time each RBF row with SkipGridDepth D, the same mapper right after
//      it (the grid is remade in the warm-up frame: not timed), and give its memory.
//
// unc: the UNC CT head (ct_head_unc.vti, 256x256x113 uint16) with its slices linearly
//      interpolated to 256^3 as in the paper; rm: the Richtmyer-Meshkov field
//      (richtmyer_meshkov_256x256x240.vti, uint8). Each is fitted once with the fitter's
//      defaults and cached as DIR/<name>.rbf. Needs a display: run under xvfb-run.
//
// Caveat (see Docs/Rendering.md): ParaView 5.11's VTK on Debian has vtkSMPTools' Sequential
// backend, so vtkFixedPointVolumeRayCastMapper runs on ONE thread here while this mapper
// uses all OpenMP threads.
#include "RBFImageInput.h"
#include "RBFExpatWorkaround.h" // VTK < 9.3 with Debian 12's expat
#include "BenchmarkVolumes.h"

#include "vtkRBFOctreeConverter.h"
#include "vtkRBFVolumeMapper.h"

#include "rbf/Bounds.h"
#include "rbf/FileFormat.h"
#include "rbf/Fit.h"
#include "rbf/TransferFunction.h"

#include <vtkCamera.h>
#include <vtkColorTransferFunction.h>
#include <vtkContourValues.h>
#include <vtkDataArray.h>
#include <vtkFixedPointVolumeRayCastMapper.h>
#include <vtkHyperTreeGrid.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPiecewiseFunction.h>
#include <vtkPointData.h>
#include <vtkRenderWindow.h>
#include <vtkSMPTools.h>
#include <vtkRenderer.h>
#include <vtkTimerLog.h>
#include <vtkUnsignedCharArray.h>
#include <vtkUnsignedShortArray.h>
#include <vtkVolume.h>
#include <vtkVolumeCollection.h>
#include <vtkVolumeProperty.h>
#include <vtkXMLImageDataReader.h>
#include <vtkXMLImageDataWriter.h>

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <unistd.h>
#include <vector>

namespace
{

struct Dataset
{
  std::string name, file, label;
  vtkSmartPointer<vtkImageData> raw;
  rbf::Octree tree;
  vtkSmartPointer<vtkHyperTreeGrid> htg;
};

bool fitOrLoad(Dataset& ds, const std::string& cache)
{
  std::string rbfPath = cache + "/" + ds.name + ".rbf";
  std::string err;
  if (access(rbfPath.c_str(), R_OK) == 0 && rbf::readOctree(rbfPath, ds.tree, 0, &err))
  {
    // Empty-space skipping reads the node bounds: recompute them with this build's code.
    rbf::computeConservativeBounds(ds.tree);
    std::printf("# %s: cached fit %s (%zu RBFs; bounds recomputed)\n", ds.name.c_str(),
      rbfPath.c_str(), ds.tree.nodes.size());
  }
  else
  {
    rbfvtk::ImageInput imageInput;
    if (!imageInput.Set(ds.raw, nullptr, 0, &err))
    {
      std::fprintf(stderr, "%s: %s\n", ds.name.c_str(), err.c_str());
      return false;
    }
    const rbf::FitInput& in = imageInput.Get();
    double t0 = vtkTimerLog::GetUniversalTime();
    std::printf("# %s: fitting (default parameters)...\n", ds.name.c_str());
    std::fflush(stdout);
    if (!rbf::fitOctree(in, rbf::FitParameters(), ds.tree, &err))
    {
      std::fprintf(stderr, "%s: fit failed: %s\n", ds.name.c_str(), err.c_str());
      return false;
    }
    std::printf("# %s: fitted %zu RBFs in %.1f s, RMS %.2f%%\n", ds.name.c_str(), ds.tree.nodes.size(),
      vtkTimerLog::GetUniversalTime() - t0, ds.tree.info.results.rmsPercent);
    if (!rbf::writeOctree(ds.tree, rbfPath, &err))
      std::fprintf(stderr, "# warning: cannot cache %s: %s\n", rbfPath.c_str(), err.c_str());
  }
  ds.htg = vtkSmartPointer<vtkHyperTreeGrid>::New();
  if (!vtkRBFOctreeConverter::ToHyperTreeGrid(ds.tree, ds.htg, &err))
  {
    std::fprintf(stderr, "%s: %s\n", ds.name.c_str(), err.c_str());
    return false;
  }
  return true;
}

void setupProperty(vtkVolumeProperty* prop, const rbf::TransferPreset& tp, double unit)
{
  vtkNew<vtkColorTransferFunction> ctf;
  vtkNew<vtkPiecewiseFunction> otf;
  for (const auto& c : tp.color)
    ctf->AddRGBPoint(c.x, c.r, c.g, c.b);
  for (const auto& o : tp.opacity)
    otf->AddPoint(o.x, o.a);
  prop->SetColor(ctf);
  prop->SetScalarOpacity(otf);
  prop->SetScalarOpacityUnitDistance(unit);
  prop->SetInterpolationTypeToLinear();
  prop->SetShade(tp.shade ? 1 : 0);
  prop->SetAmbient(0.2);
  prop->SetDiffuse(0.7);
  prop->SetSpecular(0.3);
  prop->SetSpecularPower(20);
  prop->GetIsoSurfaceValues()->SetNumberOfContours(0);
  if (tp.isosurface)
    prop->GetIsoSurfaceValues()->SetValue(0, tp.isoValue);
}

double medianFrameMs(vtkRenderWindow* win, int frames)
{
  win->Render(); // warm-up: builds tables, uploads, caches
  std::vector<double> t;
  for (int i = 0; i < frames; ++i)
  {
    double t0 = vtkTimerLog::GetUniversalTime();
    win->Render();
    t.push_back(1000.0 * (vtkTimerLog::GetUniversalTime() - t0));
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

/// Medians of `frames` frames of two windows rendered in turn (after a warm-up each): the
/// two mappers see the same machine state, so their ratio is steadier than that of
/// medians taken minutes apart on a machine whose speed drifts.
void pairedMedianMs(vtkRenderWindow* a, vtkRenderWindow* b, int frames, double* ma, double* mb)
{
  a->Render();
  b->Render();
  std::vector<double> ta, tb;
  for (int i = 0; i < frames; ++i)
  {
    double t0 = vtkTimerLog::GetUniversalTime();
    a->Render();
    double t1 = vtkTimerLog::GetUniversalTime();
    b->Render();
    double t2 = vtkTimerLog::GetUniversalTime();
    ta.push_back(1000.0 * (t1 - t0));
    tb.push_back(1000.0 * (t2 - t1));
  }
  std::sort(ta.begin(), ta.end());
  std::sort(tb.begin(), tb.end());
  *ma = ta[ta.size() / 2];
  *mb = tb[tb.size() / 2];
}

/**
 * One line per row for another VTK to render the same frame of VTK's fixed-point mapper:
 * dataset, style, blend, LOD, sample distance, unit distance, shading, camera (position,
 * focal point, view-up, view angle, clipping range), window size, then the opacity and
 * colour points ("o x a" and "c x r g b"); the iso rows carry the fixed-point mapper's step.
 */
void writeScene(FILE* f, const Dataset& ds, const char* style, int blend, bool lod, double sd,
  double unit, vtkRenderer* fren, vtkRenderWindow* fwin)
{
  vtkCamera* cam = fren->GetActiveCamera();
  double pos[3], foc[3], up[3], clip[2];
  cam->GetPosition(pos);
  cam->GetFocalPoint(foc);
  cam->GetViewUp(up);
  cam->GetClippingRange(clip);
  vtkVolume* fvol = vtkVolume::SafeDownCast(fren->GetVolumes()->GetItemAsObject(0));
  vtkVolumeProperty* prop = fvol->GetProperty();
  int* size = fwin->GetSize();
  std::fprintf(f,
    "scene %s %s %d %d %.17g %.17g shade %d %.17g %.17g %.17g %.17g camera %.17g %.17g %.17g "
    "%.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g size %d %d",
    ds.name.c_str(), style, blend, lod ? 1 : 0, sd, unit, prop->GetShade(), prop->GetAmbient(),
    prop->GetDiffuse(), prop->GetSpecular(), prop->GetSpecularPower(), pos[0], pos[1], pos[2],
    foc[0], foc[1], foc[2], up[0], up[1], up[2], cam->GetViewAngle(), clip[0], clip[1], size[0],
    size[1]);
  vtkPiecewiseFunction* o = prop->GetScalarOpacity();
  for (int i = 0; i < o->GetSize(); ++i)
  {
    double v[4];
    o->GetNodeValue(i, v);
    std::fprintf(f, " o %.17g %.17g", v[0], v[1]);
  }
  vtkColorTransferFunction* c = prop->GetRGBTransferFunction();
  for (int i = 0; i < c->GetSize(); ++i)
  {
    double v[6];
    c->GetNodeValue(i, v);
    std::fprintf(f, " c %.17g %.17g %.17g %.17g", v[0], v[1], v[2], v[3]);
  }
  std::fprintf(f, "\n");
  std::fflush(f);
}

} // namespace

int main(int argc, char* argv[])
{
  std::string data = RBF_BENCH_DATA_DIR, cache = "/tmp", which = "unc,rm", record;
  int size = 512, frames = 3;
  bool quick = false;
  bool gridAB = false, exactAB = false;
  int gridDepth = rbf::preferredSkipGridDepth, depthAB = 0;
  std::string blends = "1,4,8", anchorOut;
  for (int i = 1; i < argc; ++i)
  {
    std::string a = argv[i];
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
    else if (a == "--quick")
      quick = true;
    else if (a == "--grid-ab")
      gridAB = true;
    else if (a == "--grid-depth" && i + 1 < argc)
      gridDepth = std::max(1, std::min(8, std::atoi(argv[++i])));
    else if (a == "--record" && i + 1 < argc)
      record = argv[++i];
    else if (a == "--depth-ab" && i + 1 < argc)
      depthAB = std::max(1, std::min(8, std::atoi(argv[++i])));
    else if (a == "--blends" && i + 1 < argc)
      blends = argv[++i];
    else if (a == "--exact-ab")
      exactAB = true;
    else if (a == "--anchor-out" && i + 1 < argc)
      anchorOut = argv[++i];
    else
    {
      std::fprintf(stderr,
        "usage: %s [--data DIR] [--cache DIR] [--size N] [--frames F] [--datasets unc,rm]\n"
        "       [--quick]\n"
        "       [--blends 1,4,8] [--grid-ab] [--grid-depth D] [--depth-ab D] [--exact-ab]\n"
        "       [--anchor-out DIR] [--record DIR]\n",
        argv[0]);
      return 2;
    }
  }

  // The cache folder is made if missing (what the README's command names); a failure only
  // costs the cache (a warning when writing it).
  std::error_code ec;
  std::filesystem::create_directories(cache, ec);

  std::vector<Dataset> sets;
  if (which.find("unc") != std::string::npos)
    sets.push_back({ "unc256", "ct_head_unc.vti", "UNC Head 256^3", nullptr, {}, nullptr });
  if (which.find("rm") != std::string::npos)
    sets.push_back({ "rm256", "richtmyer_meshkov_256x256x240.vti", "LLNL R-M 256^2x240", nullptr, {}, nullptr });

  // The fixed-point mapper threads through vtkSMPTools: ParaView 5.11's VTK on Debian has the
  // Sequential backend (1 thread), Debian's plain VTK 9.1 a threaded one.
  std::printf("# RenderBenchmark: %dx%d image, medians of %d frames (VTK and RBF in turn), %d OpenMP threads for the RBF mapper;\n"
              "# vtkFixedPointVolumeRayCastMapper: vtkSMPTools backend %s, %d threads.\n",
    size, size, frames, omp_get_max_threads(), vtkSMPTools::GetBackend(),
    vtkSMPTools::GetEstimatedNumberOfThreads());
  FILE* scenes = nullptr;
  if (!anchorOut.empty())
  {
    std::filesystem::create_directories(anchorOut, ec);
    scenes = std::fopen((anchorOut + "/scenes.txt").c_str(), "w");
    if (!scenes)
    {
      std::fprintf(stderr, "cannot write %s/scenes.txt\n", anchorOut.c_str());
      return 2;
    }
  }
  std::string abHead = gridAB ? " RBF ms, no skip grid |" : "";
  if (exactAB)
    abHead += " RBF ms, exact evaluation |";
  if (depthAB)
    abHead += " RBF ms, grid depth " + std::to_string(depthAB) + " | its MB |";
  std::printf("# RBF mapper SkipGridDepth %d\n", gridDepth);
  std::printf("| data | style | blend | LOD | sample dist | RBF ms |%s VTK fixed-point ms | ratio | RBF volume MB | raw volume MB |\n",
    abHead.c_str());
  std::printf("|---|---|---|---|---|---|---|---|---|---|%s%s%s\n", gridAB ? "---|" : "",
    exactAB ? "---|" : "", depthAB ? "---|---|" : "");
  int ran = 0;
  for (auto& ds : sets)
  {
    ds.raw = rbfbench::loadVti(data + "/" + ds.file);
    if (!ds.raw)
    {
      std::printf("| %s | skipped: %s/%s not found or unreadable | | | | | | | | |\n", ds.label.c_str(),
        data.c_str(), ds.file.c_str());
      continue;
    }
    if (ds.name == "unc256")
      ds.raw = rbfbench::resampleZ(ds.raw, 256);
    if (!fitOrLoad(ds, cache))
      continue;
    if (scenes)
    {
      vtkNew<vtkXMLImageDataWriter> w;
      w->SetInputData(ds.raw);
      w->SetDataModeToAppended();
      w->EncodeAppendedDataOff();
      w->SetCompressorTypeToNone();
      w->SetFileName((anchorOut + "/" + ds.name + ".vti").c_str());
      if (!w->Write())
        std::fprintf(
          stderr, "# warning: cannot write %s/%s.vti\n", anchorOut.c_str(), ds.name.c_str());
    }
    double* sp = ds.raw->GetSpacing();
    const double minSp = std::min(sp[0], std::min(sp[1], sp[2]));
    const double sd = 0.5 * minSp;
    const double lo = ds.tree.info.valueMin, hi = ds.tree.info.valueMax;
    const double rawMB = ds.raw->GetPointData()->GetScalars()->GetActualMemorySize() / 1024.0; // KiB -> MiB

    struct Config
    {
      const char* style;
      int blend;
      bool lod;
    };
    std::vector<Config> configs;
    // Table 3: 1/4/8-sample blending (skin); LOD on at 4; Table 4: each style at 4-sample.
    const char* first = ds.name == "rm256" ? "iso" : "ct-skin";
    for (int b : { 1, 4, 8 })
      if (blends.find(std::to_string(b)) != std::string::npos)
        configs.push_back({ first, b, false });
    if (!quick)
    {
      configs.push_back({ first, 4, true });
      for (const char* st : { "ct-skin", "ct-bone", "iso" })
        if (std::strcmp(st, first))
          configs.push_back({ st, 4, false });
    }

    // One window per mapper, one camera: each row alternates VTK and RBF frames.
    vtkNew<vtkRenderWindow> win, fwin;
    vtkNew<vtkRenderer> ren, fren;
    for (vtkRenderWindow* w : { win.Get(), fwin.Get() })
    {
      w->SetSize(size, size);
      w->SetMultiSamples(0);
    }
    ren->SetBackground(0, 0, 0);
    fren->SetBackground(0, 0, 0);
    win->AddRenderer(ren);
    fwin->AddRenderer(fren);
    ren->SetActiveCamera(fren->GetActiveCamera());
    std::string lastStyle;
    double vtkMs = 0;
    for (const Config& c : configs)
    {
      rbf::TransferPreset tp;
      rbf::transferPreset(c.style, lo, hi, &tp);
      vtkNew<vtkVolumeProperty> prop;
      setupProperty(prop, tp, minSp);

      vtkNew<vtkVolume> vol;
      vol->SetProperty(prop);
      if (lastStyle != c.style)
      {
        // VTK's fixed-point mapper has no isosurface blend: it gets the same threshold as a
        // sharp composite ramp (opacity 0 -> 1 over 1 % of the range around the iso value).
        vtkNew<vtkVolumeProperty> fprop;
        setupProperty(fprop, tp, minSp);
        if (tp.isosurface)
        {
          vtkNew<vtkPiecewiseFunction> step;
          step->AddPoint(tp.isoValue - 0.005 * (hi - lo), 0.0);
          step->AddPoint(tp.isoValue + 0.005 * (hi - lo), 1.0);
          fprop->SetScalarOpacity(step);
        }
        vtkNew<vtkFixedPointVolumeRayCastMapper> fp;
        fp->SetInputData(ds.raw);
        fp->SetAutoAdjustSampleDistances(0);
        fp->SetSampleDistance(sd);
        fp->SetImageSampleDistance(1.0);
        vtkNew<vtkVolume> fvol;
        fvol->SetMapper(fp);
        fvol->SetProperty(fprop);
        fren->RemoveAllViewProps();
        fren->AddVolume(fvol);
        fren->ResetCamera();
        fren->GetActiveCamera()->Elevation(-90);
        fren->GetActiveCamera()->OrthogonalizeViewUp();
        fren->GetActiveCamera()->Azimuth(20);
        fren->ResetCameraClippingRange();
        lastStyle = c.style;
      }
      vtkNew<vtkRBFVolumeMapper> m;
      m->SetInputDataObject(ds.htg);
      m->SetBackendToCPU();
      m->SetSkipGridDepth(gridDepth);
      if (!record.empty())
        m->SetSceneRecordDirectory(record.c_str());
      m->SetBlend(c.blend);
      m->SetLOD(c.lod ? 1 : 0);
      m->SetAutoAdjustSampleDistances(0);
      m->SetSampleDistance(sd);
      if (tp.isosurface)
        m->SetBlendModeToIsoSurface();
      vol->SetMapper(m);
      ren->AddVolume(vol);
      ren->ResetCameraClippingRange();
      double ms = 0;
      pairedMedianMs(fwin, win, frames, &vtkMs, &ms);
      const double rbfMB = m->GetVolumeMemorySize() / (1024.0 * 1024.0); // this row's grid
      std::string noGrid;
      if (scenes)
        writeScene(scenes, ds, c.style, c.blend, c.lod, sd, minSp, fren, fwin);
      if (gridAB)
      {
        // The same mapper and octree, empty-space skipping by node bounds only.
        m->SetUseSkipGrid(0);
        char buf[64];
        std::snprintf(buf, sizeof buf, " %.0f |", medianFrameMs(win, frames));
        noGrid = buf;
        m->SetUseSkipGrid(1);
      }
      if (exactAB)
      {
        m->ExactEvaluationOn();
        char buf[64];
        std::snprintf(buf, sizeof buf, " %.0f |", medianFrameMs(win, frames));
        noGrid += buf;
        m->ExactEvaluationOff();
      }
      if (depthAB)
      {
        m->SetSkipGridDepth(depthAB);
        char buf[96];
        const double abMs = medianFrameMs(win, frames);
        std::snprintf(buf, sizeof buf, " %.0f | %.1f |", abMs,
          m->GetVolumeMemorySize() / (1024.0 * 1024.0));
        noGrid += buf;
      }
      ren->RemoveAllViewProps();
      std::printf("| %s | %s | %d | %s | %.2f | %.0f |%s %.0f | %.2f | %.1f | %.1f |\n", ds.label.c_str(),
        c.style, c.blend, c.lod ? "on" : "off", sd, ms, noGrid.c_str(), vtkMs, ms / vtkMs,
        rbfMB, rawMB);
      std::fflush(stdout);
      ++ran;
    }
  }
  if (scenes)
    std::fclose(scenes);
  return ran > 0 ? 0 : 1;
}
