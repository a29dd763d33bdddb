// SPDX-License-Identifier: BSD-3-Clause
// One rendering scene per feature of vtkRBFVolumeMapper (argv[1] names it), each checked two
// ways: numerically against VTK's own ray caster rendering the raw volume with the same
// camera, transfer function and sample distance (vtkFixedPointVolumeRayCastMapper; the
// isosurface scene uses vtkGPUVolumeRayCastMapper, the only VTK mapper with iso blending),
// RMSE printed and bounded; and by image regression against the baseline (-V).
#include "RenderTestUtil.h"

#include "vtkRBFOctreeConverter.h"
#include "vtkRBFVolumeMapper.h"

#include "vtkActor.h"
#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkContourValues.h"
#include "vtkFixedPointVolumeRayCastMapper.h"
#include "vtkGPUVolumeRayCastMapper.h"
#include "vtkPNGWriter.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPlane.h"
#include "vtkPlaneCollection.h"
#include "vtkPolyDataMapper.h"
#include "vtkProperty.h"
#include "vtkRegressionTestImage.h"
#include "vtkRenderer.h"
#include "vtkSphereSource.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"

#include "rbf/Bounds.h"
#include "rbf/Render.h"
#include "rbf/RenderMemory.h"

#include <cstring>
#include <map>

namespace
{

struct Scene
{
  int blendMode = vtkVolumeMapper::COMPOSITE_BLEND;
  bool shade = false;
  int blend = 8;
  bool lod = false;
  bool cropping = false;
  bool clipping = false;
  bool geometry = false;
  bool parallel = false;
  double rmseMax = 0.03; // against VTK's ray caster on the raw data, RGB in [0, 1]
};

std::map<std::string, Scene> scenes()
{
  std::map<std::string, Scene> s;
  Scene c;
  s["Composite"] = c;
  Scene sh = c;
  sh.shade = true;
  sh.rmseMax = 0.05; // finite-difference vs analytic normals
  s["CompositeShade"] = sh;
  Scene mip = c;
  mip.blendMode = vtkVolumeMapper::MAXIMUM_INTENSITY_BLEND;
  s["MIP"] = mip;
  Scene minip = c;
  minip.blendMode = vtkVolumeMapper::MINIMUM_INTENSITY_BLEND;
  s["MinIP"] = minip;
  Scene iso = c;
  iso.blendMode = vtkVolumeMapper::ISOSURFACE_BLEND;
  iso.shade = true;
  iso.rmseMax = 0.06;
  s["Isosurface"] = iso;
  for (int b : { 1, 4, 8 })
  {
    Scene x = c;
    x.blend = b;
    x.rmseMax = b == 1 ? 0.04 : 0.03; // 1-sample: seams at cell faces
    s["Blend" + std::to_string(b)] = x;
  }
  Scene lodOn = c;
  lodOn.lod = true;
  lodOn.rmseMax = 0.08; // coarser levels and steps far from the eye, by design
  s["LODOn"] = lodOn;
  s["LODOff"] = c;
  Scene crop = c;
  crop.cropping = true;
  s["Cropping"] = crop;
  Scene clip = c;
  clip.clipping = true;
  s["Clipping"] = clip;
  Scene geo = c;
  geo.geometry = true;
  s["Geometry"] = geo;
  Scene persp = sh;
  s["Perspective"] = persp;
  Scene par = sh;
  par.parallel = true;
  s["Parallel"] = par;
  return s;
}

void setupProperty(vtkVolumeProperty* p, const Scene& s)
{
  vtkNew<vtkColorTransferFunction> color;
  vtkNew<vtkPiecewiseFunction> opacity;
  if (s.blendMode == vtkVolumeMapper::COMPOSITE_BLEND)
  {
    color->AddRGBPoint(0, 0.0, 0.0, 0.0);
    color->AddRGBPoint(300, 0.9, 0.3, 0.1);
    color->AddRGBPoint(600, 1.0, 0.9, 0.3);
    color->AddRGBPoint(1100, 0.3, 0.6, 1.0);
    opacity->AddPoint(0, 0.0);
    if (s.shade)
    {
      // Shaded scenes show the blobs' smooth surfaces (well above the thin shell's peak of 450 and the fit's overshoot there):
      // where the gradient is well defined both normal estimates agree.
      opacity->AddPoint(560, 0.0);
      opacity->AddPoint(650, 0.3);
      opacity->AddPoint(1100, 0.6);
    }
    else
    {
      opacity->AddPoint(150, 0.0);
      opacity->AddPoint(350, 0.08);
      opacity->AddPoint(700, 0.25);
      opacity->AddPoint(1100, 0.5);
    }
  }
  else if (s.blendMode == vtkVolumeMapper::ISOSURFACE_BLEND)
  {
    color->AddRGBPoint(0, 0.2, 0.4, 1.0);
    color->AddRGBPoint(1100, 1.0, 0.8, 0.6);
    opacity->AddPoint(0, 1.0);
    opacity->AddPoint(1100, 1.0);
    p->GetIsoSurfaceValues()->SetValue(0, 620.0); // the blobs (smooth), not the thin shell
  }
  else
  {
    // MIP/MinIP: a gray ramp, fully opaque inside the data.
    color->AddRGBPoint(0, 0.0, 0.0, 0.0);
    color->AddRGBPoint(1100, 1.0, 1.0, 1.0);
    opacity->AddPoint(0, 1.0);
    opacity->AddPoint(1100, 1.0);
    if (s.blendMode == vtkVolumeMapper::MINIMUM_INTENSITY_BLEND)
    {
      color->RemoveAllPoints();
      color->AddRGBPoint(0, 0.0, 0.0, 0.0);
      color->AddRGBPoint(200, 1.0, 1.0, 1.0);
    }
  }
  p->SetColor(color);
  p->SetScalarOpacity(opacity);
  p->SetScalarOpacityUnitDistance(2.0);
  p->SetInterpolationTypeToLinear();
  p->SetShade(s.shade ? 1 : 0);
  p->SetAmbient(0.2);
  p->SetDiffuse(0.7);
  p->SetSpecular(0.2);
  p->SetSpecularPower(10.0);
}

void setupMapper(vtkVolumeMapper* m, const Scene& s, vtkImageData* raw)
{
  m->SetBlendMode(s.blendMode);
  double b[6];
  raw->GetBounds(b);
  if (s.cropping)
  {
    m->CroppingOn();
    m->SetCroppingRegionPlanes(b[0] + 0.4 * (b[1] - b[0]), b[0] + 0.7 * (b[1] - b[0]),
      b[2] + 0.3 * (b[3] - b[2]), b[2] + 0.6 * (b[3] - b[2]), b[4] + 0.5 * (b[5] - b[4]), b[5]);
    m->SetCroppingRegionFlagsToInvertedCross();
  }
  if (s.clipping)
  {
    vtkNew<vtkPlane> plane;
    plane->SetOrigin(0.5 * (b[0] + b[1]), 0.5 * (b[2] + b[3]), 0.5 * (b[4] + b[5]));
    plane->SetNormal(0.6, -0.3, 0.74);
    vtkNew<vtkPlaneCollection> planes;
    planes->AddItem(plane);
    m->SetClippingPlanes(planes);
  }
}

} // namespace

int main(int argc, char* argv[])
{
  if (argc < 2)
  {
    std::fprintf(stderr, "usage: %s SCENE [-V baseline.png -T dir]\n", argv[0]);
    return 1;
  }
  auto all = scenes();
  auto it = all.find(argv[1]);
  if (it == all.end())
  {
    std::fprintf(stderr, "unknown scene %s\n", argv[1]);
    return 1;
  }
  const Scene& s = it->second;
  auto raw = rbfrender::syntheticVolume();
  // Fitted for the reconstruction it is rendered with (as the paper fits and renders).
  auto htg = rbfrender::fitToHTG(raw, s.blend);
  if (!htg)
    return 1;

  vtkNew<vtkRenderWindow> win;
  win->SetSize(256, 224); // not square, not a power of two
  win->SetMultiSamples(0);
  vtkNew<vtkRenderer> ren;
  ren->SetBackground(0.1, 0.1, 0.15);
  win->AddRenderer(ren);

  vtkNew<vtkActor> sphere;
  if (s.geometry)
  {
    vtkNew<vtkSphereSource> src;
    double b[6];
    raw->GetBounds(b);
    src->SetCenter(0.5 * (b[0] + b[1]) + 4, 0.5 * (b[2] + b[3]) - 6, 0.5 * (b[4] + b[5]) + 6);
    src->SetRadius(14);
    src->SetThetaResolution(48);
    src->SetPhiResolution(48);
    vtkNew<vtkPolyDataMapper> pm;
    pm->SetInputConnection(src->GetOutputPort());
    sphere->SetMapper(pm);
    sphere->GetProperty()->SetColor(0.2, 0.9, 0.3);
    ren->AddActor(sphere);
  }

  vtkNew<vtkVolumeProperty> prop;
  setupProperty(prop, s);
  const double sampleDistance = 0.5;

  // The oracle: VTK's ray caster on the raw samples.
  vtkSmartPointer<vtkVolumeMapper> oracle;
  if (s.blendMode == vtkVolumeMapper::ISOSURFACE_BLEND)
  {
    auto g = vtkSmartPointer<vtkGPUVolumeRayCastMapper>::New();
    g->SetAutoAdjustSampleDistances(0);
    g->SetSampleDistance(sampleDistance);
    oracle = g;
  }
  else
  {
    auto fp = vtkSmartPointer<vtkFixedPointVolumeRayCastMapper>::New();
    fp->SetAutoAdjustSampleDistances(0);
    fp->SetSampleDistance(sampleDistance);
    fp->SetImageSampleDistance(1.0);
    fp->SetFinalColorWindow(1.0);
    oracle = fp;
  }
  oracle->SetInputData(raw);
  setupMapper(oracle, s, raw);
  vtkNew<vtkVolume> ovol;
  ovol->SetMapper(oracle);
  ovol->SetProperty(prop);

  vtkNew<vtkRBFVolumeMapper> mapper;
  rbfrender::recordScenesIfAsked(mapper);
  mapper->SetInputDataObject(htg);
  mapper->SetBlend(s.blend);
  mapper->SetSampleDistance(sampleDistance);
  mapper->SetAutoAdjustSampleDistances(0);
  if (s.lod)
  {
    mapper->LODOn();
    mapper->SetLODDistance(20.0);
    mapper->SetLODMaximumReduction(3);
  }
  setupMapper(mapper, s, raw);
  vtkNew<vtkVolume> vol;
  vol->SetMapper(mapper);
  vol->SetProperty(prop);

  ren->AddVolume(ovol);
  ren->ResetCamera();
  ren->GetActiveCamera()->Azimuth(30);
  ren->GetActiveCamera()->Elevation(20);
  ren->GetActiveCamera()->Zoom(1.8);
  ren->GetActiveCamera()->SetParallelProjection(s.parallel ? 1 : 0);
  ren->ResetCameraClippingRange();

  // Background only (what a blank image would score), then the oracle, then ours.
  ovol->VisibilityOff();
  win->Render();
  auto bg = rbfrender::capture(win);
  ovol->VisibilityOn();
  win->Render();
  auto ref = rbfrender::capture(win);
  ren->RemoveVolume(ovol);
  ren->AddVolume(vol);
  win->Render();
  auto img = rbfrender::capture(win);

  // Both images go to the -T folder for inspection.
  for (int i = 1; i + 1 < argc; ++i)
    if (!std::strcmp(argv[i], "-T"))
      for (int w = 0; w < 2; ++w)
      {
        vtkNew<vtkPNGWriter> png;
        png->SetInputData(w == 0 ? img : ref);
        png->SetFileName((std::string(argv[i + 1]) + "/Mapper" + argv[1] + (w == 0 ? "-rbf.png" : "-vtk.png")).c_str());
        png->Write();
      }
  rbfrender::ImageDiff d = rbfrender::compare(img, ref);
  rbfrender::ImageDiff blank = rbfrender::compare(bg, ref);
  std::printf("scene %s: RMSE vs VTK %.4f (limit %.4f, PSNR %.1f dB), blank image scores %.4f, "
              "backend %d, %.1f ms\n",
    argv[1], d.rmse, s.rmseMax, d.psnr(), blank.rmse, mapper->GetLastUsedBackend(),
    1000 * mapper->GetLastRenderTime());
  int status = 0;
  if (!(d.rmse <= s.rmseMax))
  {
    std::fprintf(stderr, "RMSE against VTK's ray caster too large\n");
    status = 1;
  }
  // The scene must have content the comparison can see.
  if (!(d.rmse < 0.7 * blank.rmse))
  {
    std::fprintf(stderr, "scene too empty for a meaningful comparison\n");
    status = 1;
  }
  // What the mapper keeps for the volume: the nodes (the fit lies on the compact lattice, so
  // its 12-byte compact nodes with 16 bytes of child ranks per 64 nodes and the decode
  // table) and the skip grid (sparse within SkipGridBudget), and the tail bounds (one per subdivided node) only where a
  // frame may use them (the CUDA backend; the CPU's cached evaluation never stops early, and
  // this octree is shallower than its descent cache).
  {
    rbf::Octree t;
    std::string e;
    if (!vtkRBFOctreeConverter::FromHyperTreeGrid(htg, t, &e) ||
      !rbf::ensureRenderSkipGrid(
        t, mapper->GetSkipGridDepth(), mapper->GetSkipGridBudget()))
    {
      std::fprintf(stderr, "cannot rebuild the octree: %s\n", e.c_str());
      status = 1;
    }
    const long long nodes = static_cast<long long>(t.nodes.size());
    if (!rbf::renderNodesCompact(t))
    {
      std::fprintf(stderr, "the fit is not on the compact lattice\n");
      status = 1;
    }
    // (With a usable device and CompactDeviceNodes off the mapper keeps the 32-byte nodes,
    // which the CUDA frames upload, and a tail bound per node.)
    const bool packed = rbf::cudaAvailable() && !mapper->GetCompactDeviceNodes();
    const long long expected =
      (packed ? 32 * nodes + 4 * nodes
              : 12 * nodes + 16 * ((nodes + 63) / 64) + 4 * (64 + 2 * t.levels()) +
            (rbf::cudaAvailable() ? 4 * ((nodes - 1) / 8) : 0)) +
      2 * static_cast<long long>(t.skipGrid.size());
    const long long got = static_cast<long long>(mapper->GetVolumeMemorySize());
    std::printf("volume memory %lld bytes (%lld nodes, %zu grid cells; expected %lld)\n", got,
      nodes, t.skipGrid.size(), expected);
    if (got != expected)
    {
      std::fprintf(stderr, "GetVolumeMemorySize %lld, expected %lld\n", got, expected);
      status = 1;
    }
    // Render-time memory: on the host the octree's share plus the frame's RGBA8 image (one
    // ray per pixel of the 256x224 window) and at most two viewport-sized float depth
    // buffers (the z-buffer and the depth limit, for scenes with geometry); on the device
    // what the CUDA frame left there (nodes, grid, tails, node constants and frame buffers)
    // or nothing.
    const long long pixels = 256 * 224;
    const long long host = static_cast<long long>(mapper->GetHostMemoryBytes());
    const long long device = static_cast<long long>(mapper->GetDeviceMemoryBytes());
    const bool cuda = mapper->GetLastUsedBackend() == vtkRBFVolumeMapper::BACKEND_CUDA;
    std::printf("host memory %lld bytes (octree %lld + frame %lld), device %lld bytes\n", host,
      expected, host - expected, device);
    if (host < expected + 4 * pixels || host > expected + 12 * pixels)
    {
      std::fprintf(stderr, "GetHostMemoryBytes %lld, expected %lld + 4..12 bytes a pixel\n",
        host, expected);
      status = 1;
    }
    if (cuda ? device < expected + 4 * pixels : device != 0)
    {
      std::fprintf(
        stderr, "GetDeviceMemoryBytes %lld after a %s frame\n", device, cuda ? "CUDA" : "CPU");
      status = 1;
    }
  }
  if (s.lod)
  {
    // LOD must change the image (fewer levels, longer steps) but stay close to full quality.
    mapper->LODOff();
    win->Render();
    auto full = rbfrender::capture(win);
    rbfrender::ImageDiff l = rbfrender::compare(img, full);
    std::printf("LOD on vs off: RMSE %.4f\n", l.rmse);
    if (!(l.rmse > 1e-4))
    {
      std::fprintf(stderr, "LOD had no effect\n");
      status = 1;
    }
    mapper->LODOn();
    win->Render();
  }
  if (!rbfrender::fastFrameWithinBudget(win, mapper, argv[1]))
    status = 1;
  int rv = vtkRegressionTestImageThreshold(win, 0.15);
  if (rv == vtkRegressionTester::FAILED)
    status = 1;
  return status;
}
