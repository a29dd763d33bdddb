// SPDX-License-Identifier: BSD-3-Clause
#include "vtkRBFVolumeMapper.h"

#include "RBFBlendSetting.h"

#include "vtkRBFOctreeConverter.h"

#include "Private/ImageDisplay.h"
#include "Private/MapperParams.h"
#include "Private/SceneRecording.h"

#include "vtkFloatArray.h"
#include "vtkHyperTreeGrid.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkLogger.h"
#include "vtkMath.h"
#include "vtkMatrix4x4.h"
#include "vtkNew.h"
#include "vtkObjectFactory.h"
#include "vtkPointData.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkTimerLog.h"
#include "vtkUnsignedCharArray.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"

#include "rbf/Blend.h"
#include "rbf/Bounds.h"
#include "rbf/CompactNode.h"
#include "rbf/Evaluate.h"
#include "rbf/Render.h"
#include "rbf/RenderMemory.h"
#ifdef RBF_HAVE_CUDA
#include "rbf/CudaRender.h"
#endif

#include <algorithm>
#include <atomic>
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
  rbf::CudaRenderContext Gpu;      // this mapper's device octree and frame buffers
  bool TailsTried = false;         // ensureTails ran for this input (done or aborted)
  int GridDepthTried = 0;          // the SkipGridDepth ensureGrid last ran for (done or aborted)
  double GridBudgetTried = -1.0;   // and the SkipGridBudget
  int Levels = 0;                  // Tree.levels(), once per input (it walks the nodes)
  bool OffLattice = false;         // compactOctreeNodes refused this input: 32-byte nodes
  rbfmapper::PieceClip Piece;      // the box this piece of a split volume renders
  rbfmapper::ImageDisplay Display; // Render()'s image onto the viewport
};

namespace
{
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
  , Blend(rbf::blendToInt(rbf::kDefaultBlend))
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
  , ExactEvaluation(0)
  , SkipGridDepth(rbf::preferredSkipGridDepth)
  , SkipGridBudget(rbf::preferredSkipGridBudget)
  , CompactDeviceNodes(0)
  , ShadingNormal(NORMAL_CENTRAL_DIFFERENCE)
  , LastRenderTime(0.0)
  , SceneRecordDirectory(nullptr)
  , Internal(new Internals)
{
}

//------------------------------------------------------------------------------
vtkRBFVolumeMapper::~vtkRBFVolumeMapper()
{
  this->SetSceneRecordDirectory(nullptr);
  this->Internal->Gpu.release();
}

//------------------------------------------------------------------------------
void vtkRBFVolumeMapper::SetBlend(int b)
{
  rbfvtk::SetBlendChecked(this, b, this->Blend);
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
  return rbf::tailBoundsWanted(
    backend != vtkRBFVolumeMapper::BACKEND_CPU && rbf::cudaAvailable(), levels);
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

// The node form the next frame reads: the compact 12-byte nodes where the octree is on the
// compact lattice, except for CUDA frames without CompactDeviceNodes, which upload the 32-byte
// nodes with their terms (the faster kernels). Switching forms drops the tail bounds of the
// other form (compact ones bound subdivided nodes only), so they are made again.
void ensureNodeForm(vtkRBFVolumeMapper* self, rbf::Octree& tree, bool& tailsTried, bool& offLattice)
{
  const int backend = self->GetBackend();
  const bool cudaFrame = backend == vtkRBFVolumeMapper::BACKEND_CUDA ||
    (backend == vtkRBFVolumeMapper::BACKEND_AUTO && rbf::cudaAvailable());
  const bool packedWanted = cudaFrame && !self->GetCompactDeviceNodes();
  const bool isCompact = !tree.compact.nodes.empty();
  if (packedWanted && isCompact)
  {
    rbf::expandCompactNodes(tree);
    tree.compact = rbf::CompactNodes();
    tailsTried = false;
  }
  else if (!packedWanted && !isCompact && !offLattice)
  {
    offLattice = !rbf::compactOctreeNodes(tree, true, nullptr);
  }
}

// The skip grid at the mapper's SkipGridDepth, once per input and depth (an abort leaves
// the octree without it: the same image, slower); progress base..base + span. Called again
// before each frame: SkipGridDepth may have changed since the input did.
void ensureGrid(vtkRBFVolumeMapper* self, rbf::Octree& tree, int& tried, double& triedBudget,
  double base, double span)
{
  const int depth = self->GetSkipGridDepth();
  const double budget = self->GetSkipGridBudget();
  if ((tried == depth && triedBudget == budget) || self->GetAbortExecute())
  {
    return;
  }
  if (tree.skipGridSparse > 0 && triedBudget != budget)
  {
    // A sparse grid cannot be made again under another budget: from the nodes it is.
    tree.skipGrid.clear();
    tree.skipGridDepth = -1;
    tree.skipGridSparse = 0;
  }
  tried = depth;
  triedBudget = budget;
  rbf::BoundsControl bounds;
  bounds.progress = [self, base, span](double f) {
    self->UpdateProgress(base + span * f);
    return self->GetAbortExecute() != 0;
  };
  if (!rbf::ensureRenderSkipGrid(tree, depth, budget, bounds))
  {
    vtkWarningWithObjectMacro(
      self, "skip grid aborted: empty-space skipping by the octree's node bounds only");
  }
}
}

//------------------------------------------------------------------------------
// Bring the octree up to date with the input, a hyper tree grid in vtkRBFOctreeConverter's
// layout. Images are fitted by vtkRBFOctreeFitter upstream: the fit's parameters and its
// cost belong in the pipeline, where they are visible and cached.
bool vtkRBFVolumeMapper::UpdateOctree(std::string* err)
{
  Internals& in = *this->Internal;
  if (this->GetNumberOfInputConnections(0) > 0 && this->GetInputAlgorithm())
  {
    this->GetInputAlgorithm()->Update();
  }
  vtkDataObject* obj = this->GetInputDataObject(0, 0);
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
  if (vtkImageData::SafeDownCast(obj))
  {
    *err = "the input is a vtkImageData: vtkRBFVolumeMapper renders RBF octrees; fit the image "
           "with vtkRBFOctreeFitter first (fitter->SetInputData(image); "
           "mapper->SetInputConnection(fitter->GetOutputPort()))";
    return false;
  }
  auto* htg = vtkHyperTreeGrid::SafeDownCast(obj);
  if (!htg)
  {
    *err = std::string("unsupported input type ") + obj->GetClassName();
    return false;
  }
  std::string gridProblem;
  if (!vtkRBFOctreeConverter::FromHyperTreeGrid(htg, in.Tree, err, &gridProblem))
  {
    *err = "input hyper tree grid is not an RBF octree: " + *err;
    return false;
  }
  if (!gridProblem.empty())
  {
    vtkWarningMacro("the input's stored skip grid is not used (" << gridProblem
                                                                << "); making one");
  }
  if (in.Tree.nodes.empty())
  {
    *err = "the octree is empty";
    return false;
  }
  // The fine empty-space grid (unless the input carries it: the fitter's, a file's) and,
  // where a frame may use them, the tail bounds: about a minute for 16M nodes on two
  // cores, so they show progress (with tails: tails 0-60 %, grid 60-100 %). Aborted, the
  // octree renders without them (the same image, slower).
  in.TailsTried = false;
  in.OffLattice = false;
  in.GridDepthTried = 0;
  in.GridBudgetTried = -1.0;
  in.Levels = in.Tree.levels();
  const double span = tailsWanted(this->Backend, in.Levels) ? 0.6 : 0.0;
  ensureTails(this, in.Tree, in.Levels, in.TailsTried, span);
  ensureGrid(this, in.Tree, in.GridDepthTried, in.GridBudgetTried, span, 1.0 - span);
  // An octree on the compact lattice (every default fit, every version-2 file) is rendered
  // from its 12-byte nodes and the 32-byte ones are freed (Docs/Rendering.md, "Render-time
  // memory"), but for CUDA frames without CompactDeviceNodes; any other octree keeps its
  // 32-byte nodes (compactOctreeNodes says no).
  ensureNodeForm(this, in.Tree, in.TailsTried, in.OffLattice);
  in.Tree.worldBounds(in.Bounds);
  in.Piece = rbfmapper::pieceClipFromFieldData(htg->GetFieldData());
  for (int i = 0; i < 6 && in.Piece.Faces; ++i)
  {
    // What is drawn: the ghost layers beyond the piece's box are not.
    if ((in.Piece.Faces >> i) & 1u)
    {
      in.Bounds[i] = in.Piece.Box[i];
    }
  }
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
  return static_cast<vtkIdType>(rbf::renderMemory(this->Internal->Tree).octree());
}

//------------------------------------------------------------------------------
vtkIdType vtkRBFVolumeMapper::GetHostMemoryBytes()
{
  const Internals& in = *this->Internal;
  rbf::RenderMemory m = rbf::renderMemory(in.Tree);
  m.frame = in.Image.capacity() * sizeof(uint8_t) +
    (in.DepthLimit.capacity() + in.ZBuffer.capacity()) * sizeof(float);
  return static_cast<vtkIdType>(m.total());
}

//------------------------------------------------------------------------------
vtkIdType vtkRBFVolumeMapper::GetDeviceMemoryBytes()
{
  return static_cast<vtkIdType>(this->Internal->Gpu.deviceBytes());
}

//------------------------------------------------------------------------------
namespace
{
rbf::Backend coreBackend(int backend)
{
  switch (backend)
  {
    case vtkRBFVolumeMapper::BACKEND_CPU:
      return rbf::Backend::CPU;
    case vtkRBFVolumeMapper::BACKEND_CUDA:
      return rbf::Backend::CUDA;
    default:
      return rbf::Backend::Auto;
  }
}

// Auto falling back to the CPU is the normal case on a machine without an NVIDIA driver: it
// is said once per process in the log, not as a warning (ParaView would pop its Output
// Messages up for every session). Asking for CUDA explicitly makes a failure an error.
void noteCudaFallback(const rbf::CudaRenderContext& gpu)
{
#ifdef RBF_HAVE_CUDA
  static std::atomic<bool> said(false);
  if (said.exchange(true))
  {
    return;
  }
  std::string why = gpu.lastError();
  if (why.empty())
  {
    why = rbf::cudaUnavailableReason();
  }
  vtkLog(INFO,
    "CUDA backend not usable, rendering on the CPU: "
      << (why.empty() ? std::string("no usable device") : why));
#endif
}

// Render's frames stop at the opaque geometry already in the window's z-buffer: per ray,
// the data-space distance from the near plane to the depth there. Null where nothing
// limits any ray.
float* depthLimitFromZBuffer(vtkRenderer* ren, const rbfmapper::FrameView& v,
  std::vector<float>& zbuffer, std::vector<float>& limit)
{
  int vpW, vpH, vpX, vpY;
  ren->GetTiledSizeAndOrigin(&vpW, &vpH, &vpX, &vpY);
  // Filled with "far" first: what the window leaves unread limits nothing.
  zbuffer.assign(static_cast<size_t>(vpW) * vpH, 1.0f);
  ren->GetRenderWindow()->GetZbufferData(vpX, vpY, vpX + vpW - 1, vpY + vpH - 1, zbuffer.data());
  limit.assign(static_cast<size_t>(v.Width) * v.Height, 3.0e38f);
  bool any = false;
  for (int y = 0; y < v.Height; ++y)
  {
    const int zy = std::min(vpH - 1, static_cast<int>((y + 0.5) * vpH / v.Height));
    for (int x = 0; x < v.Width; ++x)
    {
      const int zx = std::min(vpW - 1, static_cast<int>((x + 0.5) * vpW / v.Width));
      const float z = zbuffer[static_cast<size_t>(zy) * vpW + zx];
      if (!(z < 1.0f) || !(z >= 0.0f))
      {
        continue;
      }
      const double nx = 2.0 * (x + 0.5) / v.Width - 1.0, ny = 2.0 * (y + 0.5) / v.Height - 1.0;
      double a[3] = { nx, ny, -1.0 }, b[3] = { nx, ny, 2.0 * z - 1.0 }, wa[3], wb[3], da[3],
                  db[3];
      rbfmapper::transformPoint(v.NdcToWorld, a, wa);
      rbfmapper::transformPoint(v.NdcToWorld, b, wb);
      rbfmapper::transformPoint(v.WorldToData, wa, da);
      rbfmapper::transformPoint(v.WorldToData, wb, db);
      limit[static_cast<size_t>(y) * v.Width + x] =
        static_cast<float>(std::sqrt(vtkMath::Distance2BetweenPoints(da, db)));
      any = true;
    }
  }
  return any ? limit.data() : nullptr;
}
}

//------------------------------------------------------------------------------
double vtkRBFVolumeMapper::UpdateInteractiveScale(vtkRenderer* ren, vtkVolume* vol)
{
  // Coarsen until the frame fits the time the renderer gives the volume.
  Internals& in = *this->Internal;
  vtkRenderWindow* win = ren->GetRenderWindow();
  const bool interactive = this->AutoAdjustSampleDistances && this->InteractiveUpdateRate > 0.0 &&
    win->GetDesiredUpdateRate() >= this->InteractiveUpdateRate;
  if (!interactive)
  {
    in.InteractiveScale = 1.0;
    return 1.0;
  }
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
  return in.InteractiveScale;
}

//------------------------------------------------------------------------------
bool vtkRBFVolumeMapper::RenderFrame(vtkRenderer* ren, vtkVolume* vol, int width, int height,
  double aspect, double scale, bool useZBuffer, unsigned char* rgba, float* depth)
{
  std::string err;
  if (!this->UpdateOctree(&err))
  {
    vtkErrorMacro(<< err);
    return false;
  }
  Internals& in = *this->Internal;
  vtkNew<vtkMatrix4x4> ndcToWorld, worldToData;
  rbfmapper::FrameView v;
  v.Renderer = ren;
  v.Camera = ren->GetActiveCamera();
  v.Width = width;
  v.Height = height;
  v.Scale = scale;
  v.NdcToWorld = ndcToWorld;
  v.WorldToData = worldToData;
  rbfmapper::cameraMatrices(v.Camera, vol->GetMatrix(), aspect, ndcToWorld, worldToData);

  // Before the parameters: the frame's view of the octree points at the tails and the grid.
  ensureNodeForm(this, in.Tree, in.TailsTried, in.OffLattice);
  ensureTails(this, in.Tree, in.Levels, in.TailsTried, 1.0);
  ensureGrid(this, in.Tree, in.GridDepthTried, in.GridBudgetTried, 0.0, 1.0);
  std::unique_ptr<rbf::RenderParams> params(new rbf::RenderParams);
  rbf::RenderParams& p = *params;
  if (!rbfmapper::buildParams(this, vol->GetProperty(), in.Tree, in.Piece, v, p, &err))
  {
    vtkErrorMacro(<< err);
    return false;
  }
  p.depthLimit = useZBuffer ? depthLimitFromZBuffer(ren, v, in.ZBuffer, in.DepthLimit) : nullptr;
  p.rgba8Out = rgba;
  p.depthOut = depth;

  const rbf::Backend asked = coreBackend(this->Backend);
  rbf::Backend used = rbf::Backend::CPU;
  const double t0 = vtkTimerLog::GetUniversalTime();
  const bool ok = rbf::render(p, asked, &used, &err, &progressHook, this, &in.Gpu);
  this->LastRenderTime = vtkTimerLog::GetUniversalTime() - t0;
  if (!ok)
  {
    vtkErrorMacro("rendering failed: " << err);
    this->LastUsedBackend = -1;
    return false;
  }
  this->LastUsedBackend = used == rbf::Backend::CUDA ? BACKEND_CUDA : BACKEND_CPU;
  if (asked == rbf::Backend::Auto && used == rbf::Backend::CPU)
  {
    noteCudaFallback(in.Gpu);
  }
  if (this->SceneRecordDirectory && *this->SceneRecordDirectory &&
    !rbfmapper::recordScene(this->SceneRecordDirectory, p, &err))
  {
    vtkWarningMacro("SceneRecordDirectory: " << err);
  }
  return true;
}

//------------------------------------------------------------------------------
void vtkRBFVolumeMapper::Render(vtkRenderer* ren, vtkVolume* vol)
{
  if (!ren || !vol || !ren->GetRenderWindow())
  {
    vtkErrorMacro("Render needs a renderer in a render window and a volume");
    return;
  }
  int vpW, vpH, vpX, vpY;
  ren->GetTiledSizeAndOrigin(&vpW, &vpH, &vpX, &vpY);
  if (vpW <= 0 || vpH <= 0)
  {
    return;
  }
  const double scale = this->UpdateInteractiveScale(ren, vol);
  const double isd = this->ImageSampleDistance * scale;
  const int width = std::max(1, static_cast<int>(std::ceil(vpW / isd)));
  const int height = std::max(1, static_cast<int>(std::ceil(vpH / isd)));
  std::vector<uint8_t>& image = this->Internal->Image;
  image.assign(static_cast<size_t>(width) * height * 4, 0);
  const double aspect = static_cast<double>(vpW) / static_cast<double>(vpH);
  if (!this->RenderFrame(ren, vol, width, height, aspect, scale, true, image.data(), nullptr))
  {
    return;
  }
  if (!this->Internal->Display.draw(ren, width, height, image.data()))
  {
    vtkErrorMacro("Render needs an OpenGL render window (RenderToImage renders without one)");
  }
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
  const vtkIdType pixels = static_cast<vtkIdType>(width) * height;
  vtkNew<vtkUnsignedCharArray> rgba;
  rgba->SetName("RGBA");
  rgba->SetNumberOfComponents(4);
  rgba->SetNumberOfTuples(pixels);
  vtkNew<vtkFloatArray> depth;
  depth->SetName("Depth");
  depth->SetNumberOfTuples(pixels);
  const double aspect = static_cast<double>(width) / height;
  if (!this->RenderFrame(
        ren, vol, width, height, aspect, 1.0, false, rgba->GetPointer(0), depth->GetPointer(0)))
  {
    return false;
  }
  image->SetDimensions(width, height, 1);
  image->SetOrigin(0, 0, 0);
  image->SetSpacing(1, 1, 1);
  image->GetPointData()->SetScalars(rgba);
  image->GetPointData()->AddArray(depth);
  return true;
}

//------------------------------------------------------------------------------
void vtkRBFVolumeMapper::ReleaseGraphicsResources(vtkWindow* w)
{
  this->Internal->Display.release(w);
  // The device copy of the nodes and the image buffers go with the window's resources.
  this->Internal->Gpu.release();
}

//------------------------------------------------------------------------------
const char* vtkRBFVolumeMapper::GetShadingNormalAsString()
{
  switch (this->ShadingNormal)
  {
    case NORMAL_ANALYTIC:
      return "Analytic";
    default:
      return "CentralDifference";
  }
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
  os << indent << "ExactEvaluation: " << (this->ExactEvaluation ? "On" : "Off") << "\n";
  os << indent << "SkipGridDepth: " << this->SkipGridDepth << "\n";
  os << indent << "SkipGridBudget: " << this->SkipGridBudget << "\n";
  os << indent << "CompactDeviceNodes: " << (this->CompactDeviceNodes ? "On" : "Off") << "\n";
  os << indent << "ShadingNormal: " << this->GetShadingNormalAsString() << "\n";
  os << indent << "SceneRecordDirectory: "
     << (this->SceneRecordDirectory ? this->SceneRecordDirectory : "(none)") << "\n";
  os << indent << "LastRenderTime: " << this->LastRenderTime << "\n";
  os << indent << "VolumeMemorySize: " << this->GetVolumeMemorySize() << "\n";
  os << indent << "HostMemoryBytes: " << this->GetHostMemoryBytes() << "\n";
  os << indent << "DeviceMemoryBytes: " << this->GetDeviceMemoryBytes() << "\n";
}
