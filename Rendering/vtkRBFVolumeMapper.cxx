// SPDX-License-Identifier: BSD-3-Clause
#include "vtkRBFVolumeMapper.h"

#include "vtkRBFOctreeConverter.h"
#include "vtkRBFOctreeFitter.h"

#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkContourValues.h"
#include "vtkDataArray.h"
#include "vtkFloatArray.h"
#include "vtkHyperTreeGrid.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkLight.h"
#include "vtkLightCollection.h"
#include "vtkMath.h"
#include "vtkMatrix4x4.h"
#include "vtkNew.h"
#include "vtkObjectFactory.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPlane.h"
#include "vtkPlaneCollection.h"
#include "vtkPointData.h"
#include "vtkRayCastImageDisplayHelper.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkTimerLog.h"
#include "vtkUnsignedCharArray.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"

#include <atomic>
#include <cstdlib>
#include <fstream>
#include <unistd.h>

#include "rbf/Bounds.h"
#include "rbf/Evaluate.h"
#include "rbf/Render.h"
#include "rbf/SceneRecord.h"
#ifdef RBF_HAVE_CUDA
#include "rbf/CudaRender.h"
#endif
#if __has_include("rbf/Fit.h")
#include "rbf/Fit.h"
#define RBF_MAPPER_HAVE_FIT 1
#endif

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

vtkStandardNewMacro(vtkRBFVolumeMapper);

struct vtkRBFVolumeMapper::Internals
{
  rbf::Octree Tree;
  bool Valid = false;
  vtkDataObject* CachedInput = nullptr;
  vtkMTimeType CachedTime = 0;
  std::vector<uint8_t> Image;
  std::vector<float> DepthLimit;
  std::vector<float> ZBuffer;
  double InteractiveScale = 1.0;
  double Bounds[6] = { 0, -1, 0, -1, 0, -1 };
  bool WarnedCudaFallback = false; // Auto fell back to the CPU: say why, once per mapper
  rbf::CudaRenderContext Gpu;      // this mapper's device octree and frame buffers
  bool TailsTried = false;         // ensureTails ran for this input (done or aborted)
  int GridDepthTried = 0;          // the SkipGridDepth ensureGrid last ran for (done or aborted)
  int Levels = 0;                  // Tree.levels(), once per input (it walks the nodes)
};

namespace
{
void transformPoint(vtkMatrix4x4* m, const double in[3], double out[3])
{
  double h[4] = { in[0], in[1], in[2], 1.0 }, r[4];
  m->MultiplyPoint(h, r);
  double w = r[3] != 0.0 ? r[3] : 1.0;
  for (int a = 0; a < 3; ++a)
    out[a] = r[a] / w;
}

bool progressHook(double f, void* user)
{
  auto* self = static_cast<vtkRBFVolumeMapper*>(user);
  self->UpdateProgress(f);
  return self->GetAbortExecute() != 0;
}
} // namespace

//------------------------------------------------------------------------------
vtkRBFVolumeMapper::vtkRBFVolumeMapper()
  : Backend(BACKEND_AUTO)
  , LastUsedBackend(-1)
  , Blend(4)
  , MaximumLevel(-1)
  , LOD(0)
  , LODDistance(0.0)
  , LODMaximumReduction(3)
  , InteractiveUpdateRate(1.0)
  , MaximumInteractiveScale(4.0)
  , SampleDistance(-1.0)
  , AutoAdjustSampleDistances(1)
  , ImageSampleDistance(1.0)
  , UseJittering(0)
  , EarlyTerminationThreshold(0.998)
  , EmptySpaceSkipping(1)
  , UseSkipGrid(1)
  , SkipGridDepth(rbf::preferredSkipGridDepth)
  , LastRenderTime(0.0)
  , ImageDisplayHelper(nullptr)
  , Internal(new Internals)
{
}

//------------------------------------------------------------------------------
vtkRBFVolumeMapper::~vtkRBFVolumeMapper()
{
  if (this->ImageDisplayHelper)
  {
    this->ImageDisplayHelper->Delete();
  }
  this->Internal->Gpu.release();
}

//------------------------------------------------------------------------------
void vtkRBFVolumeMapper::SetBlend(int b)
{
  if (b != 1 && b != 4 && b != 8)
  {
    vtkErrorMacro("Blend must be 1, 4 or 8, not " << b);
    return;
  }
  if (this->Blend != b)
  {
    this->Blend = b;
    this->Modified();
  }
}

//------------------------------------------------------------------------------
int vtkRBFVolumeMapper::FillInputPortInformation(int port, vtkInformation* info)
{
  if (port != 0)
  {
    return 0;
  }
  info->Set(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkHyperTreeGrid");
  info->Append(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkImageData");
  return 1;
}

//------------------------------------------------------------------------------
namespace
{
// The tail bounds serve the early out of the plain descent (Evaluate.h, TailCull): the CUDA
// kernel's, and on the CPU only for octrees deeper than the descent cache (the cached
// evaluation computes all depths side by side and never stops early). Without a frame
// that may use them they would cost the first frame time and 4 bytes per node for nothing.
bool tailsWanted(int backend, int levels)
{
  if (levels > rbf::SlotCache<4, true>::MaxDepth)
  {
    return true;
  }
  return backend != vtkRBFVolumeMapper::BACKEND_CPU && rbf::cudaAvailable();
}

// Where wanted, once per input (an abort leaves the octree without them: the same image,
// slower); progress 0..span. Called again before each frame: the backend may have changed
// since the input did.
void ensureTails(
  vtkRBFVolumeMapper* self, rbf::Octree& tree, int levels, bool& tried, double span)
{
  if (tried || !tailsWanted(self->GetBackend(), levels))
  {
    return;
  }
  tried = true;
  rbf::BoundsControl bounds;
  bounds.progress = [self, span](double f) {
    self->UpdateProgress(span * f);
    return self->GetAbortExecute() != 0;
  };
  if (!rbf::ensureTailBounds(tree, bounds))
  {
    vtkWarningWithObjectMacro(self, "tail bounds aborted: rendering without the early out");
  }
}

// The skip grid at the mapper's SkipGridDepth, once per input and depth (an abort leaves
// the octree without it: the same image, slower); progress base..base + span. Called again
// before each frame: SkipGridDepth may have changed since the input did.
void ensureGrid(vtkRBFVolumeMapper* self, rbf::Octree& tree, int& tried, double base, double span)
{
  const int depth = self->GetSkipGridDepth();
  if (tried == depth || self->GetAbortExecute())
  {
    return;
  }
  tried = depth;
  rbf::BoundsControl bounds;
  bounds.progress = [self, base, span](double f) {
    self->UpdateProgress(base + span * f);
    return self->GetAbortExecute() != 0;
  };
  if (!rbf::ensureSkipGrid(tree, depth, bounds))
  {
    vtkWarningWithObjectMacro(
      self, "skip grid aborted: empty-space skipping by the octree's node bounds only");
  }
}
}

//------------------------------------------------------------------------------
// Bring the octree up to date with the input: convert a hyper tree grid, or fit an image.
bool vtkRBFVolumeMapper::UpdateOctree(std::string* err)
{
  vtkRBFVolumeMapper* self = this;
  Internals& in = *this->Internal;
  if (self->GetNumberOfInputConnections(0) > 0 && self->GetInputAlgorithm())
  {
    self->GetInputAlgorithm()->Update();
  }
  vtkDataObject* obj = self->GetInputDataObject(0, 0);
  if (!obj)
  {
    *err = "no input";
    in.Valid = false;
    return false;
  }
  if (in.Valid && obj == in.CachedInput && obj->GetMTime() == in.CachedTime)
  {
    return true;
  }
  in.Valid = false;
  in.Tree = rbf::Octree();
  if (auto* htg = vtkHyperTreeGrid::SafeDownCast(obj))
  {
    if (!vtkRBFOctreeConverter::FromHyperTreeGrid(htg, in.Tree, err))
    {
      *err = "input hyper tree grid is not an RBF octree: " + *err;
      return false;
    }
  }
  else if (auto* img = vtkImageData::SafeDownCast(obj))
  {
#ifdef RBF_MAPPER_HAVE_FIT
    vtkDataArray* s = img->GetPointData()->GetScalars();
    if (!s)
    {
      *err = "input image has no point scalars";
      return false;
    }
    rbf::FitInput fin;
    fin.data = s->GetVoidPointer(0);
    fin.components = s->GetNumberOfComponents();
    fin.component = 0;
    img->GetDimensions(fin.dims);
    img->GetOrigin(fin.origin);
    img->GetSpacing(fin.spacing);
    if (!vtkRBFOctreeFitter::ScalarKindFor(s->GetDataType(), &fin.kind))
    {
      *err = std::string("unsupported scalar type ") + s->GetDataTypeAsString();
      return false;
    }
    rbf::FitControl ctl;
    ctl.progress = [self](double f, const char*) { self->UpdateProgress(f); };
    if (!rbf::fitOctree(fin, rbf::FitParameters(), in.Tree, err, ctl))
    {
      *err = "fitting the input image failed: " + *err;
      return false;
    }
#else
    *err = "this build has no fitter: give a vtkHyperTreeGrid RBF octree as input";
    return false;
#endif
  }
  else
  {
    *err = std::string("unsupported input type ") + obj->GetClassName();
    return false;
  }
  if (in.Tree.nodes.empty())
  {
    *err = "the octree is empty";
    return false;
  }
  // The fine empty-space grid (a hyper tree grid or a file carries only the node bounds)
  // and, where a frame may use them, the tail bounds: about a minute for 16M nodes on two
  // cores, so they show progress (with tails: tails 0-60 %, grid 60-100 %). Aborted, the
  // octree renders without them (the same image, slower).
  in.TailsTried = false;
  in.GridDepthTried = 0;
  in.Levels = in.Tree.levels();
  const double span = tailsWanted(self->GetBackend(), in.Levels) ? 0.6 : 0.0;
  ensureTails(self, in.Tree, in.Levels, in.TailsTried, span);
  ensureGrid(self, in.Tree, in.GridDepthTried, span, 1.0 - span);
  in.Tree.worldBounds(in.Bounds);
  in.CachedInput = obj;
  in.CachedTime = obj->GetMTime();
  in.Valid = true;
  return true;
}

//------------------------------------------------------------------------------
double* vtkRBFVolumeMapper::GetBounds()
{
  std::string err;
  if (!this->UpdateOctree(&err))
  {
    vtkMath::UninitializeBounds(this->Bounds);
    return this->Bounds;
  }
  std::copy(this->Internal->Bounds, this->Internal->Bounds + 6, this->Bounds);
  return this->Bounds;
}

//------------------------------------------------------------------------------
vtkIdType vtkRBFVolumeMapper::GetVolumeMemorySize()
{
  const rbf::Octree& t = this->Internal->Tree;
  return static_cast<vtkIdType>(
    (t.nodes.size() * sizeof(rbf::PackedNode) + t.tails.size() * sizeof(uint32_t) +
      t.skipGrid.size() * sizeof(uint32_t)));
}

//------------------------------------------------------------------------------
namespace
{
struct FrameSetup
{
  vtkRenderer* Ren;
  vtkVolume* Vol;
  vtkCamera* Cam;
  int Width, Height;
  double Aspect;
  double Scale; // interactive coarsening (1 = full quality)
};
}

// Everything but outputs and depth limit. worldToData maps world to the volume's data
// coordinates (the inverse of the prop matrix); ndcToWorld is the inverse composite
// projection of the camera.
static bool buildParams(vtkRBFVolumeMapper* self, const rbf::Octree& tree, const FrameSetup& f,
  vtkMatrix4x4* ndcToWorld, vtkMatrix4x4* worldToData, rbf::RenderParams& p, std::string* err)
{
  rbf::setDefaultParams(p);
  rbf::setOctree(p, tree);
  if (!self->GetUseSkipGrid())
  {
    p.tree.skipGrid = nullptr;
    p.tree.skipGridDepth = -1;
  }

  // Rays through the frustum corners, mapped to data coordinates.
  const double ndc[6][3] = { { -1, -1, -1 }, { 1, -1, -1 }, { -1, 1, -1 }, { -1, -1, 1 },
    { 1, -1, 1 }, { -1, 1, 1 } };
  double c[6][3];
  for (int i = 0; i < 6; ++i)
  {
    double w[3];
    transformPoint(ndcToWorld, ndc[i], w);
    transformPoint(worldToData, w, c[i]);
  }
  rbf::setFrustumCorners(p, tree, c[0], c[1], c[2], c[3], c[4], c[5], f.Width, f.Height);

  vtkVolumeProperty* prop = f.Vol->GetProperty();
  if (!prop)
  {
    *err = "the volume has no property";
    return false;
  }
  // Transfer function tables over the data range (a little beyond: the reconstruction may
  // overshoot, and the functions clamp there anyway).
  double lo = tree.info.valueMin, hi = tree.info.valueMax;
  double pad = 0.02 * (hi - lo);
  lo -= pad;
  hi += pad;
  if (!(hi > lo))
  {
    hi = lo + 1.0;
  }
  p.tf.rangeLo = static_cast<float>(lo);
  p.tf.rangeHi = static_cast<float>(hi);
  const int n = rbf::TransferTableSize;
  if (prop->GetColorChannels() == 1)
  {
    std::vector<float> g(n, 1.0f);
    if (vtkPiecewiseFunction* gray = prop->GetGrayTransferFunction())
    {
      gray->GetTable(lo, hi, n, g.data());
    }
    for (int i = 0; i < n; ++i)
    {
      p.tf.rgb[3 * i] = p.tf.rgb[3 * i + 1] = p.tf.rgb[3 * i + 2] = g[i];
    }
  }
  else if (vtkColorTransferFunction* rgb = prop->GetRGBTransferFunction())
  {
    rgb->GetTable(lo, hi, n, p.tf.rgb);
  }
  if (vtkPiecewiseFunction* op = prop->GetScalarOpacity())
  {
    op->GetTable(lo, hi, n, p.tf.opacity);
  }
  for (int i = 0; i < 3 * n; ++i)
  {
    p.tf.rgb[i] = std::min(1.0f, std::max(0.0f, p.tf.rgb[i]));
  }
  for (int i = 0; i < n; ++i)
  {
    p.tf.opacity[i] = std::min(1.0f, std::max(0.0f, p.tf.opacity[i]));
  }

  double sd = self->GetSampleDistance();
  if (!(sd > 0.0))
  {
    sd = 0.5 *
      std::min(std::fabs(tree.info.spacing[0]),
        std::min(std::fabs(tree.info.spacing[1]), std::fabs(tree.info.spacing[2])));
  }
  sd *= f.Scale;
  p.sampleDistance = static_cast<float>(sd);

  switch (self->GetBlendMode())
  {
    case vtkVolumeMapper::COMPOSITE_BLEND:
      p.blendMode = rbf::BlendMode::Composite;
      break;
    case vtkVolumeMapper::MAXIMUM_INTENSITY_BLEND:
      p.blendMode = rbf::BlendMode::MaximumIntensity;
      break;
    case vtkVolumeMapper::MINIMUM_INTENSITY_BLEND:
      p.blendMode = rbf::BlendMode::MinimumIntensity;
      break;
    case vtkVolumeMapper::ISOSURFACE_BLEND:
    {
      p.blendMode = rbf::BlendMode::Isosurface;
      vtkContourValues* iso = prop->GetIsoSurfaceValues();
      int count = iso ? iso->GetNumberOfContours() : 0;
      if (count > rbf::MaxIsoValues)
      {
        vtkWarningWithObjectMacro(self, "only the first " << rbf::MaxIsoValues << " of " << count
                                                          << " iso-surface values are rendered");
        count = rbf::MaxIsoValues;
      }
      p.isoCount = count;
      for (int i = 0; i < count; ++i)
      {
        p.isoValues[i] = static_cast<float>(iso->GetValue(i));
      }
      break;
    }
    default:
      *err = "unsupported blend mode (composite, maximum, minimum and isosurface are)";
      return false;
  }
  if (p.blendMode == rbf::BlendMode::Composite)
  {
    rbf::correctOpacity(p.tf, sd, std::max(1e-12, prop->GetScalarOpacityUnitDistance()));
  }
  rbf::updateVisibleInterval(p);

  p.shade = prop->GetShade() &&
      (p.blendMode == rbf::BlendMode::Composite || p.blendMode == rbf::BlendMode::Isosurface)
    ? 1
    : 0;
  // Gradient opacity as VTK's ray casters apply it: composite only, when the property has a
  // function (an empty one counts as none) that is not disabled. Its abscissa is VTK's
  // gradient magnitude, scalar units per average voxel spacing; sampled over [0, its last
  // point] and clamped beyond. A function that is 1 everywhere (VTK's default) costs nothing.
  if (p.blendMode == rbf::BlendMode::Composite && prop->HasGradientOpacity(0) &&
    !prop->GetDisableGradientOpacity(0))
  {
    vtkPiecewiseFunction* go = prop->GetGradientOpacity(0);
    if (go && go->GetSize() > 0)
    {
      double range[2];
      go->GetRange(range);
      const double gmax = range[1] > 0.0 ? range[1] : 1.0;
      go->GetTable(0.0, gmax, rbf::GradientTableSize, p.gradientOpacityTable);
      bool allOne = true;
      for (float& e : p.gradientOpacityTable)
      {
        e = std::isfinite(e) ? std::min(1.0f, std::max(0.0f, e)) : 0.0f;
        allOne = allOne && e == 1.0f;
      }
      const double* sp = tree.info.spacing;
      const double avgSpacing = (std::fabs(sp[0]) + std::fabs(sp[1]) + std::fabs(sp[2])) / 3.0;
      p.gradientOpacity = allOne ? 0 : 1;
      p.gradientScale = static_cast<float>(avgSpacing * (rbf::GradientTableSize - 1) / gmax);
    }
  }
  p.ambient = static_cast<float>(prop->GetAmbient());
  p.diffuse = static_cast<float>(prop->GetDiffuse());
  p.specular = static_cast<float>(prop->GetSpecular());
  p.specularPower = static_cast<float>(prop->GetSpecularPower());

  // The first light that is on (a headlight when there is none), in data coordinates.
  double ldir[3] = { 0, 0, 0 };
  bool haveLight = false;
  if (vtkLightCollection* lights = f.Ren ? f.Ren->GetLights() : nullptr)
  {
    lights->InitTraversal();
    for (vtkLight* l = lights->GetNextItem(); l; l = lights->GetNextItem())
    {
      if (!l->GetSwitch())
      {
        continue;
      }
      double lp[3], lf[3];
      l->GetTransformedPosition(lp);
      l->GetTransformedFocalPoint(lf);
      for (int a = 0; a < 3; ++a)
      {
        ldir[a] = lp[a] - lf[a];
      }
      haveLight = vtkMath::Norm(ldir) > 0.0;
      break;
    }
  }
  if (!haveLight)
  {
    double dop[3];
    f.Cam->GetDirectionOfProjection(dop);
    for (int a = 0; a < 3; ++a)
    {
      ldir[a] = -dop[a];
    }
  }
  {
    double o[3] = { 0, 0, 0 }, o2[3], e[3];
    transformPoint(worldToData, o, o2);
    transformPoint(worldToData, ldir, e);
    for (int a = 0; a < 3; ++a)
    {
      ldir[a] = e[a] - o2[a];
    }
    vtkMath::Normalize(ldir);
    p.lightDirection = rbf::make_vec3(
      static_cast<float>(ldir[0]), static_cast<float>(ldir[1]), static_cast<float>(ldir[2]));
  }

  p.blend = self->GetBlend();
  int maxLevel = self->GetMaximumLevel() < 0 ? rbf::MaxLevels : self->GetMaximumLevel();
  if (f.Scale > 1.0)
  {
    // Interactive frames also drop a level per doubling of the step.
    int deepest = std::min(maxLevel, tree.levels() - 1);
    maxLevel = std::max(0, deepest - static_cast<int>(std::floor(std::log2(f.Scale))));
  }
  p.maxLevel = maxLevel;
  p.earlyTermination = static_cast<float>(self->GetEarlyTerminationThreshold());
  p.skipEmpty = self->GetEmptySpaceSkipping() ? 1 : 0;
  p.lod = self->GetLOD() ? 1 : 0;
  {
    double b[6];
    tree.worldBounds(b);
    double diag = std::sqrt((b[1] - b[0]) * (b[1] - b[0]) + (b[3] - b[2]) * (b[3] - b[2]) +
      (b[5] - b[4]) * (b[5] - b[4]));
    double d = self->GetLODDistance() > 0.0 ? self->GetLODDistance() : 0.25 * diag;
    p.lodDistance = static_cast<float>(d > 0.0 ? d : 1.0);
  }
  p.lodMaxReduction = self->GetLODMaximumReduction();
  p.jitter = self->GetUseJittering() ? 1 : 0;
  p.jitterSeed = 12345u;

  const double N = static_cast<double>(tree.cubeSide());
  auto toU = [&](double w, int a) { return ((w - tree.info.origin[a]) / tree.info.spacing[a] + 0.5) / N; };
  if (self->GetCropping())
  {
    p.cropping = 1;
    p.croppingFlags = static_cast<uint32_t>(self->GetCroppingRegionFlags());
    const double* cp = self->GetCroppingRegionPlanes();
    for (int a = 0; a < 3; ++a)
    {
      double u0 = toU(cp[2 * a], a), u1 = toU(cp[2 * a + 1], a);
      p.croppingPlanes[2 * a] = static_cast<float>(std::min(u0, u1));
      p.croppingPlanes[2 * a + 1] = static_cast<float>(std::max(u0, u1));
    }
  }
  if (vtkPlaneCollection* planes = self->GetClippingPlanes())
  {
    int count = planes->GetNumberOfItems();
    if (count > rbf::MaxClipPlanes)
    {
      vtkWarningWithObjectMacro(self, "only the first " << rbf::MaxClipPlanes << " of " << count
                                                        << " clipping planes are used");
      count = rbf::MaxClipPlanes;
    }
    p.clipCount = count;
    for (int i = 0; i < count; ++i)
    {
      vtkPlane* pl = planes->GetItem(i);
      double o[3], nrm[3], od[3];
      pl->GetOrigin(o);
      pl->GetNormal(nrm);
      // Keep the side the normal points to: n . (x - o) >= 0 (world), mapped to octree
      // space through data coordinates (normals transform with the transpose of the
      // data-to-world matrix).
      transformPoint(worldToData, o, od);
      double nd[3];
      {
        // n_data = M^T n_world where M = data-to-world; worldToData is M^-1.
        vtkNew<vtkMatrix4x4> m;
        vtkMatrix4x4::Invert(worldToData, m);
        for (int a = 0; a < 3; ++a)
        {
          nd[a] = m->GetElement(0, a) * nrm[0] + m->GetElement(1, a) * nrm[1] +
            m->GetElement(2, a) * nrm[2];
        }
      }
      // x_data = origin + spacing * (u N - 0.5)
      double d = 0.0;
      for (int a = 0; a < 3; ++a)
      {
        p.clipPlanes[i][a] = static_cast<float>(nd[a] * tree.info.spacing[a] * N);
        d += nd[a] * (tree.info.origin[a] - 0.5 * tree.info.spacing[a] - od[a]);
      }
      p.clipPlanes[i][3] = static_cast<float>(d);
    }
  }
  return true;
}

//------------------------------------------------------------------------------
static void cameraMatrices(vtkCamera* cam, vtkVolume* vol, double aspect, vtkMatrix4x4* ndcToWorld,
  vtkMatrix4x4* worldToData)
{
  vtkMatrix4x4::Invert(cam->GetCompositeProjectionTransformMatrix(aspect, -1, 1), ndcToWorld);
  if (vol && vol->GetMatrix())
  {
    vtkMatrix4x4::Invert(vol->GetMatrix(), worldToData);
  }
  else
  {
    worldToData->Identity();
  }
}

//------------------------------------------------------------------------------
// RBF_RECORD_SCENES=<folder>: every frame is also written there as an rbf::SceneRecord, named
// after the program and its first argument (a test's scene), so it can be replayed without
// VTK (Testing/GPU/TestCudaReplay.cxx renders the records with CUDA on a GPU machine).
static void recordFrame(vtkRBFVolumeMapper* self, const rbf::RenderParams& p)
{
  const char* dir = std::getenv("RBF_RECORD_SCENES");
  if (!dir || !*dir)
  {
    return;
  }
  std::string name = "frame";
  std::ifstream cmd("/proc/self/cmdline", std::ios::binary);
  std::string arg0, arg1;
  if (cmd && std::getline(cmd, arg0, '\0'))
  {
    std::getline(cmd, arg1, '\0');
    name = arg0.substr(arg0.find_last_of('/') + 1);
    if (!arg1.empty() && arg1[0] != '-' && arg1.find('/') == std::string::npos)
    {
      name += "-" + arg1;
    }
  }
  static std::atomic<int> counter(0);
  const std::string path = std::string(dir) + "/" + name + "-" +
    std::to_string(static_cast<long>(getpid())) + "-" + std::to_string(counter++) + ".rbfscene";
  std::string err;
  if (!rbf::writeSceneRecord(path, p, &err))
  {
    vtkWarningWithObjectMacro(self, "RBF_RECORD_SCENES: " << err);
  }
}

//------------------------------------------------------------------------------
static bool runFrame(vtkRBFVolumeMapper* self, const rbf::RenderParams& p, int backend, int* used,
  double* seconds, bool* warnedFallback, rbf::CudaRenderContext* gpu)
{
  rbf::Backend b = backend == vtkRBFVolumeMapper::BACKEND_CPU
    ? rbf::Backend::CPU
    : (backend == vtkRBFVolumeMapper::BACKEND_CUDA ? rbf::Backend::CUDA : rbf::Backend::Auto);
  rbf::Backend u = rbf::Backend::CPU;
  std::string err;
  double t0 = vtkTimerLog::GetUniversalTime();
  bool ok = rbf::render(p, b, &u, &err, &progressHook, self, gpu);
  *seconds = vtkTimerLog::GetUniversalTime() - t0;
  if (!ok)
  {
    vtkErrorWithObjectMacro(self, "rendering failed: " << err);
    *used = -1;
    return false;
  }
  *used = u == rbf::Backend::CUDA ? vtkRBFVolumeMapper::BACKEND_CUDA : vtkRBFVolumeMapper::BACKEND_CPU;
  recordFrame(self, p);
#ifdef RBF_HAVE_CUDA
  if (b == rbf::Backend::Auto && u == rbf::Backend::CPU && warnedFallback && !*warnedFallback)
  {
    std::string why = gpu->lastError();
    if (why.empty())
    {
      why = rbf::cudaUnavailableReason();
    }
    vtkWarningWithObjectMacro(self, "CUDA backend not usable, rendering on the CPU: "
        << (why.empty() ? std::string("no usable device") : why));
    *warnedFallback = true;
  }
#else
  (void)warnedFallback;
#endif
  return true;
}

//------------------------------------------------------------------------------
void vtkRBFVolumeMapper::Render(vtkRenderer* ren, vtkVolume* vol)
{
  std::string err;
  if (!ren || !vol || !ren->GetRenderWindow())
  {
    vtkErrorMacro("Render needs a renderer in a render window and a volume");
    return;
  }
  if (!this->UpdateOctree(&err))
  {
    vtkErrorMacro(<< err);
    return;
  }
  Internals& in = *this->Internal;

  int vpW, vpH, vpX, vpY;
  ren->GetTiledSizeAndOrigin(&vpW, &vpH, &vpX, &vpY);
  if (vpW <= 0 || vpH <= 0)
  {
    return;
  }

  // Interactive LOD: coarsen until the frame fits the time the renderer gives the volume.
  vtkRenderWindow* win = ren->GetRenderWindow();
  const bool interactive = this->AutoAdjustSampleDistances &&
    win->GetDesiredUpdateRate() >= this->InteractiveUpdateRate && this->InteractiveUpdateRate > 0.0;
  if (interactive)
  {
    double target = vol->GetAllocatedRenderTime();
    if (!(target > 0.0) || target > 1e6)
    {
      target = 1.0 / win->GetDesiredUpdateRate();
    }
    if (this->LastRenderTime > 0.0 && target > 0.0)
    {
      // Cost grows as scale^3 (rays^2 and samples per ray).
      in.InteractiveScale *= std::cbrt(this->LastRenderTime / target);
    }
    in.InteractiveScale = std::min(this->MaximumInteractiveScale, std::max(1.0, in.InteractiveScale));
  }
  else
  {
    in.InteractiveScale = 1.0;
  }

  FrameSetup f;
  f.Ren = ren;
  f.Vol = vol;
  f.Cam = ren->GetActiveCamera();
  double isd = this->ImageSampleDistance * (interactive ? in.InteractiveScale : 1.0);
  f.Width = std::max(1, static_cast<int>(std::ceil(vpW / isd)));
  f.Height = std::max(1, static_cast<int>(std::ceil(vpH / isd)));
  f.Aspect = static_cast<double>(vpW) / static_cast<double>(vpH);
  f.Scale = interactive ? in.InteractiveScale : 1.0;

  vtkNew<vtkMatrix4x4> ndcToWorld, worldToData;
  cameraMatrices(f.Cam, vol, f.Aspect, ndcToWorld, worldToData);
  rbf::RenderParams* pp = new rbf::RenderParams;
  std::unique_ptr<rbf::RenderParams> holder(pp);
  rbf::RenderParams& p = *pp;
  // Before buildParams: the frame's view of the octree points at the tails.
  ensureTails(
    this, this->Internal->Tree, this->Internal->Levels, this->Internal->TailsTried, 1.0);
  ensureGrid(this, this->Internal->Tree, this->Internal->GridDepthTried, 0.0, 1.0);
  if (!buildParams(this, in.Tree, f, ndcToWorld, worldToData, p, &err))
  {
    vtkErrorMacro(<< err);
    return;
  }

  // Rays stop at opaque geometry already in the z-buffer.
  const size_t pixels = static_cast<size_t>(f.Width) * f.Height;
  // Filled with "far" first: what the window leaves unread limits nothing.
  in.ZBuffer.assign(static_cast<size_t>(vpW) * vpH, 1.0f);
  win->GetZbufferData(vpX, vpY, vpX + vpW - 1, vpY + vpH - 1, in.ZBuffer.data());
  in.DepthLimit.assign(pixels, 3.0e38f);
  bool anyLimit = false;
  {
    for (int y = 0; y < f.Height; ++y)
    {
      int zy = std::min(vpH - 1, static_cast<int>((y + 0.5) * vpH / f.Height));
      for (int x = 0; x < f.Width; ++x)
      {
        int zx = std::min(vpW - 1, static_cast<int>((x + 0.5) * vpW / f.Width));
        float z = in.ZBuffer[static_cast<size_t>(zy) * vpW + zx];
        if (!(z < 1.0f) || !(z >= 0.0f))
        {
          continue;
        }
        double nx = 2.0 * (x + 0.5) / f.Width - 1.0, ny = 2.0 * (y + 0.5) / f.Height - 1.0;
        double a[3] = { nx, ny, -1.0 }, b[3] = { nx, ny, 2.0 * z - 1.0 }, wa[3], wb[3], da[3], db[3];
        transformPoint(ndcToWorld, a, wa);
        transformPoint(ndcToWorld, b, wb);
        transformPoint(worldToData, wa, da);
        transformPoint(worldToData, wb, db);
        in.DepthLimit[static_cast<size_t>(y) * f.Width + x] =
          static_cast<float>(std::sqrt(vtkMath::Distance2BetweenPoints(da, db)));
        anyLimit = true;
      }
    }
  }
  p.depthLimit = anyLimit ? in.DepthLimit.data() : nullptr;
  in.Image.assign(pixels * 4, 0);
  p.rgba8Out = in.Image.data();

  int used = -1;
  double seconds = 0.0;
  bool ok = runFrame(this, p, this->Backend, &used, &seconds, &this->Internal->WarnedCudaFallback,
    &this->Internal->Gpu);
  this->LastUsedBackend = used;
  this->LastRenderTime = seconds;
  if (!ok)
  {
    return;
  }

  if (!this->ImageDisplayHelper)
  {
    this->ImageDisplayHelper = vtkRayCastImageDisplayHelper::New();
    if (!this->ImageDisplayHelper)
    {
      vtkErrorMacro("no vtkRayCastImageDisplayHelper override (is RenderingVolumeOpenGL2 "
                    "initialised?)");
      return;
    }
    this->ImageDisplayHelper->PreMultipliedColorsOn();
  }
  int size[2] = { f.Width, f.Height }, origin[2] = { 0, 0 };
  // The rays already stopped at the opaque geometry: draw the image in front of it.
  this->ImageDisplayHelper->RenderTexture(vol, ren, size, size, size, origin, 1e-6f, in.Image.data());
}

//------------------------------------------------------------------------------
bool vtkRBFVolumeMapper::RenderToImage(
  vtkRenderer* ren, vtkVolume* vol, int width, int height, vtkImageData* image)
{
  if (!ren || !vol || !image || width <= 0 || height <= 0 || width > 32768 || height > 32768)
  {
    vtkErrorMacro("RenderToImage needs a renderer, a volume, an image and a size in 1..32768");
    return false;
  }
  std::string err;
  if (!this->UpdateOctree(&err))
  {
    vtkErrorMacro(<< err);
    return false;
  }
  FrameSetup f;
  f.Ren = ren;
  f.Vol = vol;
  f.Cam = ren->GetActiveCamera();
  f.Width = width;
  f.Height = height;
  f.Aspect = static_cast<double>(width) / height;
  f.Scale = 1.0;
  vtkNew<vtkMatrix4x4> ndcToWorld, worldToData;
  cameraMatrices(f.Cam, vol, f.Aspect, ndcToWorld, worldToData);
  std::unique_ptr<rbf::RenderParams> holder(new rbf::RenderParams);
  rbf::RenderParams& p = *holder;
  // Before buildParams: the frame's view of the octree points at the tails.
  ensureTails(
    this, this->Internal->Tree, this->Internal->Levels, this->Internal->TailsTried, 1.0);
  ensureGrid(this, this->Internal->Tree, this->Internal->GridDepthTried, 0.0, 1.0);
  if (!buildParams(this, this->Internal->Tree, f, ndcToWorld, worldToData, p, &err))
  {
    vtkErrorMacro(<< err);
    return false;
  }
  image->SetDimensions(width, height, 1);
  image->SetOrigin(0, 0, 0);
  image->SetSpacing(1, 1, 1);
  vtkNew<vtkUnsignedCharArray> rgba;
  rgba->SetName("RGBA");
  rgba->SetNumberOfComponents(4);
  rgba->SetNumberOfTuples(static_cast<vtkIdType>(width) * height);
  vtkNew<vtkFloatArray> depth;
  depth->SetName("Depth");
  depth->SetNumberOfTuples(static_cast<vtkIdType>(width) * height);
  p.rgba8Out = rgba->GetPointer(0);
  p.depthOut = depth->GetPointer(0);
  int used = -1;
  double seconds = 0.0;
  bool ok = runFrame(this, p, this->Backend, &used, &seconds, &this->Internal->WarnedCudaFallback,
    &this->Internal->Gpu);
  this->LastUsedBackend = used;
  this->LastRenderTime = seconds;
  if (!ok)
  {
    return false;
  }
  image->GetPointData()->SetScalars(rgba);
  image->GetPointData()->AddArray(depth);
  return true;
}

//------------------------------------------------------------------------------
void vtkRBFVolumeMapper::ReleaseGraphicsResources(vtkWindow* w)
{
  if (this->ImageDisplayHelper)
  {
    this->ImageDisplayHelper->ReleaseGraphicsResources(w);
  }
  // The device copy of the nodes and the image buffers go with the window's resources.
  this->Internal->Gpu.release();
}

//------------------------------------------------------------------------------
void vtkRBFVolumeMapper::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  const char* names[] = { "Auto", "CPU", "CUDA" };
  os << indent << "Backend: " << names[this->Backend] << "\n";
  os << indent << "LastUsedBackend: "
     << (this->LastUsedBackend < 0 ? "none" : names[this->LastUsedBackend]) << "\n";
  os << indent << "Blend: " << this->Blend << "\n";
  os << indent << "MaximumLevel: " << this->MaximumLevel << "\n";
  os << indent << "LOD: " << (this->LOD ? "On" : "Off") << "\n";
  os << indent << "LODDistance: " << this->LODDistance << "\n";
  os << indent << "LODMaximumReduction: " << this->LODMaximumReduction << "\n";
  os << indent << "InteractiveUpdateRate: " << this->InteractiveUpdateRate << "\n";
  os << indent << "MaximumInteractiveScale: " << this->MaximumInteractiveScale << "\n";
  os << indent << "SampleDistance: " << this->SampleDistance << "\n";
  os << indent << "AutoAdjustSampleDistances: " << (this->AutoAdjustSampleDistances ? "On" : "Off")
     << "\n";
  os << indent << "ImageSampleDistance: " << this->ImageSampleDistance << "\n";
  os << indent << "UseJittering: " << (this->UseJittering ? "On" : "Off") << "\n";
  os << indent << "EarlyTerminationThreshold: " << this->EarlyTerminationThreshold << "\n";
  os << indent << "EmptySpaceSkipping: " << (this->EmptySpaceSkipping ? "On" : "Off") << "\n";
  os << indent << "UseSkipGrid: " << (this->UseSkipGrid ? "On" : "Off") << "\n";
  os << indent << "SkipGridDepth: " << this->SkipGridDepth << "\n";
  os << indent << "LastRenderTime: " << this->LastRenderTime << "\n";
  os << indent << "VolumeMemorySize: " << this->GetVolumeMemorySize() << "\n";
}
