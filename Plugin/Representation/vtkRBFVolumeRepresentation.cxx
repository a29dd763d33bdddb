// SPDX-License-Identifier: BSD-3-Clause
#include "vtkRBFVolumeRepresentation.h"

#include "vtkActor.h"
#include "vtkAlgorithmOutput.h"
#include "vtkBoundingBox.h"
#include "vtkCamera.h"
#include "vtkContourValues.h"
#include "vtkDataArray.h"
#include "vtkDoubleArray.h"
#include "vtkFieldData.h"
#include "vtkHyperTreeGrid.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkMath.h"
#include "vtkMatrix4x4.h"
#include "vtkObjectFactory.h"
#include "vtkOutlineSource.h"
#include "vtkPVRenderView.h"
#include "vtkPartitionedDataSet.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPointData.h"
#include "vtkPoints.h"
#include "vtkPolyData.h"
#include "vtkPolyDataMapper.h"
#include "vtkProperty.h"
#include "vtkRBFOctreeConverter.h"
#include "vtkRBFVolumeMapper.h"
#include "vtkRenderer.h"
#include "vtkStringArray.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

vtkStandardNewMacro(vtkRBFVolumeRepresentation);

namespace
{
// World bounds of the source volume's samples from the octree's field data. The grid itself
// spans the whole power-of-two cube the octree lives in, padding included, which would make
// ParaView's camera reset and the outline far larger than the data.
bool sourceBounds(vtkHyperTreeGrid* htg, double bounds[6])
{
  vtkFieldData* fd = htg->GetFieldData();
  vtkDataArray* dims = fd ? fd->GetArray("RBFDimensions") : nullptr;
  vtkDataArray* origin = fd ? fd->GetArray("RBFOrigin") : nullptr;
  vtkDataArray* spacing = fd ? fd->GetArray("RBFSpacing") : nullptr;
  // One tuple of three components each (vtkRBFOctreeConverter::InfoToFieldData).
  if (!dims || !origin || !spacing || dims->GetNumberOfComponents() < 3 ||
    origin->GetNumberOfComponents() < 3 || spacing->GetNumberOfComponents() < 3 ||
    dims->GetNumberOfTuples() < 1 || origin->GetNumberOfTuples() < 1 ||
    spacing->GetNumberOfTuples() < 1)
  {
    return false;
  }
  for (int a = 0; a < 3; ++a)
  {
    const double n = dims->GetComponent(0, a);
    const double o = origin->GetComponent(0, a);
    const double e = o + spacing->GetComponent(0, a) * (n - 1.0);
    if (!(n >= 1.0) || !std::isfinite(o) || !std::isfinite(e))
    {
      return false;
    }
    bounds[2 * a] = std::min(o, e);
    bounds[2 * a + 1] = std::max(o, e);
  }
  return true;
}

// The box this process renders: the piece's own (RBFPieceBounds, ghost layers excluded) when
// the octree is one piece of a split volume.
bool pieceBounds(vtkHyperTreeGrid* htg, double bounds[6])
{
  vtkFieldData* fd = htg->GetFieldData();
  vtkDataArray* pb = fd ? fd->GetArray("RBFPieceBounds") : nullptr;
  if (!pb || pb->GetNumberOfTuples() * pb->GetNumberOfComponents() != 6)
  {
    return false;
  }
  const int nc = pb->GetNumberOfComponents();
  for (int i = 0; i < 6; ++i)
  {
    bounds[i] = pb->GetComponent(i / nc, i % nc);
    if (!std::isfinite(bounds[i]))
    {
      return false;
    }
  }
  return bounds[0] <= bounds[1] && bounds[2] <= bounds[3] && bounds[4] <= bounds[5];
}

// The name and value range the fit was made from (RBFArrayName, RBFValueRange).
void fittedArray(vtkHyperTreeGrid* htg, std::string& name, double range[2])
{
  vtkFieldData* fd = htg->GetFieldData();
  auto* names = vtkStringArray::SafeDownCast(fd ? fd->GetAbstractArray("RBFArrayName") : nullptr);
  name = names && names->GetNumberOfValues() > 0 && !names->GetValue(0).empty()
    ? names->GetValue(0)
    : std::string(vtkRBFVolumeRepresentation::FallbackArrayName);
  // The reference range is the whole volume's (reduced over the ranks by the fitter); the
  // value range is the piece's own input range.
  vtkDataArray* vr = fd ? fd->GetArray("RBFReferenceRange") : nullptr;
  if (!vr || vr->GetNumberOfTuples() * vr->GetNumberOfComponents() != 2)
  {
    vr = fd ? fd->GetArray("RBFValueRange") : nullptr;
  }
  range[0] = 0.0;
  range[1] = 1.0;
  if (vr && vr->GetNumberOfTuples() * vr->GetNumberOfComponents() == 2)
  {
    const int nc = vr->GetNumberOfComponents();
    const double lo = vr->GetComponent(0, 0), hi = vr->GetComponent(1 / nc, 1 % nc);
    if (std::isfinite(lo) && std::isfinite(hi) && lo <= hi)
    {
      range[0] = lo;
      range[1] = hi;
    }
  }
}

// The RBF octrees of an input: a vtkHyperTreeGrid, or the partitions of a
// vtkPartitionedDataSet (vtkRBFParallelOctreeReader gives a rank one or more pieces).
// Empty grids are skipped; false when a non-empty one is not an RBF octree.
bool collectOctrees(vtkDataObject* obj, std::vector<vtkHyperTreeGrid*>& out)
{
  out.clear();
  std::vector<vtkDataObject*> items;
  if (auto* pds = vtkPartitionedDataSet::SafeDownCast(obj))
  {
    for (unsigned int i = 0; i < pds->GetNumberOfPartitions(); ++i)
    {
      items.push_back(pds->GetPartitionAsDataObject(i));
    }
  }
  else
  {
    items.push_back(obj);
  }
  bool ok = true;
  for (vtkDataObject* item : items)
  {
    auto* htg = vtkHyperTreeGrid::SafeDownCast(item);
    if (!htg || htg->GetNumberOfCells() == 0)
    {
      continue;
    }
    if (!vtkRBFOctreeConverter::IsRBFOctree(htg))
    {
      ok = false;
      continue;
    }
    out.push_back(htg);
  }
  return ok;
}

// What one octree draws: its piece's box, else the source volume's.
void drawnBounds(vtkHyperTreeGrid* htg, double b[6])
{
  if (!pieceBounds(htg, b) && !sourceBounds(htg, b))
  {
    htg->GetBounds(b);
  }
}

void copyMapperSettings(vtkRBFVolumeMapper* from, vtkRBFVolumeMapper* to)
{
  to->SetBlendMode(from->GetBlendMode());
  to->SetBackend(from->GetBackend());
  to->SetBlend(from->GetBlend());
  to->SetMaximumLevel(from->GetMaximumLevel());
  to->SetLOD(from->GetLOD());
  to->SetLODDistance(from->GetLODDistance());
  to->SetLODMaximumReduction(from->GetLODMaximumReduction());
  to->SetSampleDistance(from->GetSampleDistance());
  to->SetAutoAdjustSampleDistances(from->GetAutoAdjustSampleDistances());
  to->SetUseJittering(from->GetUseJittering());
  to->SetSkipGridDepth(from->GetSkipGridDepth());
  to->SetSkipGridBudget(from->GetSkipGridBudget());
  to->SetCompactDeviceNodes(from->GetCompactDeviceNodes());
  to->SetInteractiveUpdateRate(from->GetInteractiveUpdateRate());
  to->SetMaximumInteractiveScale(from->GetMaximumInteractiveScale());
  to->SetImageSampleDistance(from->GetImageSampleDistance());
  to->SetEarlyTerminationThreshold(from->GetEarlyTerminationThreshold());
  to->SetEmptySpaceSkipping(from->GetEmptySpaceSkipping());
  to->SetUseSkipGrid(from->GetUseSkipGrid());
}

// Back-to-front order of disjoint boxes that tile a region (a kd split): of two boxes that
// a face plane separates, the one on the far side of the plane from the eye comes first.
std::vector<size_t> backToFront(const std::vector<std::vector<double>>& boxes, const double eye[3])
{
  const size_t n = boxes.size();
  auto before = [&](size_t i, size_t j) {
    const std::vector<double>& a = boxes[i];
    const std::vector<double>& b = boxes[j];
    for (int ax = 0; ax < 3; ++ax)
    {
      const double tol = 1e-9 * std::max(1.0, std::fabs(a[2 * ax + 1] - a[2 * ax]));
      if (a[2 * ax + 1] <= b[2 * ax] + tol)
      {
        return eye[ax] >= b[2 * ax]; // a below b on this axis: behind b when the eye is above
      }
      if (b[2 * ax + 1] <= a[2 * ax] + tol)
      {
        return eye[ax] < a[2 * ax];
      }
    }
    return false; // overlapping boxes: no constraint
  };
  std::vector<size_t> order;
  std::vector<bool> done(n, false);
  for (size_t k = 0; k < n; ++k)
  {
    size_t pick = n;
    for (size_t i = 0; i < n && pick == n; ++i)
    {
      bool free = !done[i];
      for (size_t j = 0; j < n && free; ++j)
      {
        free = done[j] || j == i || !before(j, i);
      }
      pick = free ? i : n;
    }
    if (pick == n) // a cycle (not a kd tiling): keep the remaining ones in input order
    {
      for (size_t i = 0; i < n; ++i)
      {
        pick = done[i] ? pick : (pick == n ? i : pick);
      }
    }
    done[pick] = true;
    order.push_back(pick);
  }
  return order;
}
}

constexpr const char* vtkRBFVolumeRepresentation::FallbackArrayName;

// Volumes for the second and later octrees of this process (the first uses Volume).
struct vtkRBFVolumeRepresentation::vtkInternals
{
  std::vector<vtkSmartPointer<vtkRBFVolumeMapper>> Mappers;
  std::vector<vtkSmartPointer<vtkVolume>> Volumes;
  vtkRenderer* Renderer = nullptr;
};

//------------------------------------------------------------------------------
vtkRBFVolumeRepresentation::vtkRBFVolumeRepresentation()
  : Internals(new vtkInternals)
{
  this->Volume->SetMapper(this->VolumeMapper);
  this->Volume->SetProperty(this->Property);
  this->Property->SetDisableGradientOpacity(1); // UseGradientOpacity's default
  this->OutlineActor->SetMapper(this->OutlineMapper);
  this->OutlineActor->GetProperty()->SetRepresentationToWireframe();
  this->OutlineActor->GetProperty()->SetAmbient(1.0);
  this->OutlineActor->GetProperty()->SetDiffuse(0.0);
  this->UpdatePropVisibility();
}

//------------------------------------------------------------------------------
void vtkRBFVolumeRepresentation::UpdatePropVisibility()
{
  const bool visible = this->GetVisibility();
  this->Volume->SetVisibility(visible && this->HaveOctree);
  for (auto& v : this->Internals->Volumes)
  {
    v->SetVisibility(visible && this->HaveOctree);
  }
  // The outline stands in for the volume where the octree is not delivered.
  this->OutlineActor->SetVisibility(visible && !this->HaveOctree);
}

//------------------------------------------------------------------------------
void vtkRBFVolumeRepresentation::SetVisibility(bool visible)
{
  this->Superclass::SetVisibility(visible);
  this->UpdatePropVisibility();
}

//------------------------------------------------------------------------------
void vtkRBFVolumeRepresentation::SetOrientation(double x, double y, double z)
{
  this->Volume->SetOrientation(x, y, z);
  this->OutlineActor->SetOrientation(x, y, z);
}
void vtkRBFVolumeRepresentation::SetOrigin(double x, double y, double z)
{
  this->Volume->SetOrigin(x, y, z);
  this->OutlineActor->SetOrigin(x, y, z);
}
void vtkRBFVolumeRepresentation::SetPickable(int pickable)
{
  this->Volume->SetPickable(pickable);
  this->OutlineActor->SetPickable(pickable);
}
void vtkRBFVolumeRepresentation::SetPosition(double x, double y, double z)
{
  this->Volume->SetPosition(x, y, z);
  this->OutlineActor->SetPosition(x, y, z);
}
void vtkRBFVolumeRepresentation::SetScale(double x, double y, double z)
{
  this->Volume->SetScale(x, y, z);
  this->OutlineActor->SetScale(x, y, z);
}

//------------------------------------------------------------------------------
vtkRBFVolumeRepresentation::~vtkRBFVolumeRepresentation() = default;

//------------------------------------------------------------------------------
int vtkRBFVolumeRepresentation::FillInputPortInformation(int, vtkInformation* info)
{
  info->Set(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkHyperTreeGrid");
  info->Append(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkPartitionedDataSet");
  info->Set(vtkAlgorithm::INPUT_IS_OPTIONAL(), 1);
  return 1;
}

//------------------------------------------------------------------------------
int vtkRBFVolumeRepresentation::RequestData(
  vtkInformation* request, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  vtkMath::UninitializeBounds(this->DataBounds);
  this->DataSize = 0;
  this->Cache = nullptr;
  this->ColoringInfo->Initialize();

  vtkDataObject* input = inputVector[0]->GetNumberOfInformationObjects() == 1
    ? vtkDataObject::GetData(inputVector[0], 0)
    : nullptr;
  std::vector<vtkHyperTreeGrid*> octrees;
  if (input && !collectOctrees(input, octrees))
  {
    vtkErrorMacro("The input is a vtkHyperTreeGrid but not an RBF octree (it lacks the arrays"
                  " and field data of vtkRBFOctreeConverter): nothing to draw.");
    octrees.clear();
  }
  if (!octrees.empty())
  {
    this->Cache = vtkSmartPointer<vtkPartitionedDataSet>::New();
    vtkBoundingBox box;
    for (vtkHyperTreeGrid* htg : octrees)
    {
      vtkNew<vtkHyperTreeGrid> copy;
      copy->ShallowCopy(htg);
      this->Cache->SetPartition(this->Cache->GetNumberOfPartitions(), copy);
      double b[6];
      drawnBounds(copy, b);
      box.AddBounds(b);
      this->DataSize += copy->GetActualMemorySize();
    }
    box.GetBounds(this->DataBounds);
    this->UpdateColoringInfo();
    this->OutlineSource->SetBounds(this->DataBounds);
    this->OutlineSource->Update();
  }
  if (!this->Cache)
  {
    // No octree on this process (client or render server): draw the delivered outline only.
    this->VolumeMapper->RemoveAllInputConnections(0);
    this->SetExtraVolumes(0);
  }
  return this->Superclass::RequestData(request, inputVector, outputVector);
}

//------------------------------------------------------------------------------
int vtkRBFVolumeRepresentation::ProcessViewRequest(
  vtkInformationRequestKey* requestType, vtkInformation* inInfo, vtkInformation* outInfo)
{
  if (!this->Superclass::ProcessViewRequest(requestType, inInfo, outInfo))
  {
    return 0;
  }
  if (requestType == vtkPVView::REQUEST_UPDATE())
  {
    // The size reported is the octree's, so ParaView's remote-rendering threshold sees what
    // rendering would have to move.
    vtkPVRenderView::SetPiece(inInfo, this, this->Cache, this->DataSize, 0);
    vtkPVRenderView::SetPiece(inInfo, this, this->OutlineSource->GetOutputDataObject(0), 0, 1);
    outInfo->Set(vtkPVRenderView::NEED_ORDERED_COMPOSITING(), 1);
    vtkPVRenderView::SetGeometryBounds(inInfo, this, this->DataBounds);
    // The ray caster needs the octree where it renders: render on the server in
    // client-server mode instead of shipping the octree to the client.
    vtkPVRenderView::SetRequiresDistributedRendering(inInfo, this, true);
    // The octree stays where it was fitted or read: the view orders the processes' images
    // by the boxes given above (disjoint pieces tile the volume; each rank's mapper clips its
    // rays to its box) and moves other representations' data to match.
    vtkPVRenderView::SetOrderedCompositingConfiguration(
      inInfo, this, vtkPVRenderView::USE_BOUNDS_FOR_REDISTRIBUTION);
  }
  else if (requestType == vtkPVView::REQUEST_UPDATE_LOD())
  {
    vtkPVRenderView::SetRequiresDistributedRenderingLOD(inInfo, this, true);
  }
  else if (requestType == vtkPVView::REQUEST_RENDER())
  {
    vtkAlgorithmOutput* volume = vtkPVRenderView::GetPieceProducer(inInfo, this, 0);
    std::vector<vtkHyperTreeGrid*> octrees;
    if (volume && volume->GetProducer())
    {
      volume->GetProducer()->Update(volume->GetIndex());
      collectOctrees(volume->GetProducer()->GetOutputDataObject(volume->GetIndex()), octrees);
    }
    this->HaveOctree = !octrees.empty();
    if (this->HaveOctree)
    {
      this->VolumeMapper->SetInputDataObject(0, octrees[0]);
    }
    else
    {
      this->VolumeMapper->RemoveAllInputConnections(0);
    }
    this->SetExtraVolumes(octrees.size() > 1 ? octrees.size() - 1 : 0);
    for (size_t i = 1; i < octrees.size(); ++i)
    {
      this->Internals->Mappers[i - 1]->SetInputDataObject(0, octrees[i]);
    }
    if (octrees.size() > 1)
    {
      this->OrderVolumes(vtkPVRenderView::SafeDownCast(this->GetView()), octrees);
    }
    this->UpdatePropVisibility();
    this->OutlineMapper->SetInputConnection(vtkPVRenderView::GetPieceProducer(inInfo, this, 1));
  }
  return 1;
}

//------------------------------------------------------------------------------
void vtkRBFVolumeRepresentation::SetExtraVolumes(size_t count)
{
  vtkInternals& in = *this->Internals;
  while (in.Volumes.size() > count)
  {
    if (in.Renderer)
    {
      in.Renderer->RemoveVolume(in.Volumes.back());
    }
    in.Volumes.pop_back();
    in.Mappers.pop_back();
  }
  while (in.Volumes.size() < count)
  {
    auto mapper = vtkSmartPointer<vtkRBFVolumeMapper>::New();
    auto vol = vtkSmartPointer<vtkVolume>::New();
    vol->SetMapper(mapper);
    vol->SetProperty(this->Property);
    vol->SetUserMatrix(this->Volume->GetMatrix());
    in.Mappers.push_back(mapper);
    in.Volumes.push_back(vol);
    if (in.Renderer)
    {
      in.Renderer->AddVolume(vol);
    }
  }
  for (size_t i = 0; i < count; ++i)
  {
    copyMapperSettings(this->VolumeMapper, in.Mappers[i]);
    in.Volumes[i]->SetUserMatrix(this->Volume->GetMatrix());
    in.Volumes[i]->SetPickable(this->Volume->GetPickable());
  }
  this->UpdatePropVisibility();
}

//------------------------------------------------------------------------------
void vtkRBFVolumeRepresentation::OrderVolumes(
  vtkPVRenderView* view, const std::vector<vtkHyperTreeGrid*>& octrees)
{
  vtkInternals& in = *this->Internals;
  vtkRenderer* ren = view ? view->GetRenderer() : nullptr;
  if (!ren || !ren->GetActiveCamera() || octrees.size() != in.Volumes.size() + 1)
  {
    return;
  }
  // The eye in the octrees' data coordinates.
  double eye[4] = { 0, 0, 0, 1 };
  ren->GetActiveCamera()->GetPosition(eye);
  vtkNew<vtkMatrix4x4> toData;
  vtkMatrix4x4::Invert(this->Volume->GetMatrix(), toData);
  toData->MultiplyPoint(eye, eye);
  for (int a = 0; a < 3 && eye[3] != 0.0; ++a)
  {
    eye[a] /= eye[3];
  }
  std::vector<std::vector<double>> boxes;
  for (vtkHyperTreeGrid* htg : octrees)
  {
    std::vector<double> b(6);
    drawnBounds(htg, b.data());
    boxes.push_back(b);
  }
  // The renderer draws volumes in the order they were added: re-add them back to front, each
  // drawn over the ones behind it.
  std::vector<vtkVolume*> volumes{ this->Volume.GetPointer() };
  for (auto& v : in.Volumes)
  {
    volumes.push_back(v);
  }
  for (vtkVolume* v : volumes)
  {
    ren->RemoveVolume(v);
  }
  for (size_t i : backToFront(boxes, eye))
  {
    ren->AddVolume(volumes[i]);
  }
}

//------------------------------------------------------------------------------
void vtkRBFVolumeRepresentation::UpdateColoringInfo()
{
  this->ColoringInfo->Initialize();
  std::string name;
  double range[2] = { VTK_DOUBLE_MAX, -VTK_DOUBLE_MAX };
  for (unsigned int i = 0; i < this->Cache->GetNumberOfPartitions(); ++i)
  {
    auto* htg = vtkHyperTreeGrid::SafeDownCast(this->Cache->GetPartitionAsDataObject(i));
    double r[2];
    std::string n;
    fittedArray(htg, n, r);
    name = i == 0 ? n : name;
    range[0] = std::min(range[0], r[0]);
    range[1] = std::max(range[1], r[1]);
  }
  // Two points at the corners of the box drawn, carrying the two ends of the value range:
  // ParaView's data information of this object (reduced over the ranks) lists the array for
  // colouring, with the range over all pieces.
  vtkNew<vtkPoints> pts;
  pts->InsertNextPoint(this->DataBounds[0], this->DataBounds[2], this->DataBounds[4]);
  pts->InsertNextPoint(this->DataBounds[1], this->DataBounds[3], this->DataBounds[5]);
  vtkNew<vtkDoubleArray> values;
  values->SetName(name.c_str());
  values->InsertNextValue(range[0]);
  values->InsertNextValue(range[1]);
  this->ColoringInfo->SetPoints(pts);
  this->ColoringInfo->GetPointData()->AddArray(values);
}

//------------------------------------------------------------------------------
vtkDataObject* vtkRBFVolumeRepresentation::GetRenderedDataObject(int)
{
  // Scripts colour right after choosing the representation (ColorBy rescales to the range at
  // once), before the view has updated it: then the input the fitter or reader made already
  // holds what is needed.
  vtkDataObject* input =
    this->GetNumberOfInputConnections(0) > 0 ? this->GetInputDataObject(0, 0) : nullptr;
  std::vector<vtkHyperTreeGrid*> octrees;
  if (!this->Cache && input && collectOctrees(input, octrees) && !octrees.empty())
  {
    this->Cache = vtkSmartPointer<vtkPartitionedDataSet>::New();
    vtkBoundingBox box;
    for (vtkHyperTreeGrid* htg : octrees)
    {
      this->Cache->SetPartition(this->Cache->GetNumberOfPartitions(), htg);
      double b[6];
      drawnBounds(htg, b);
      box.AddBounds(b);
    }
    box.GetBounds(this->DataBounds);
    this->UpdateColoringInfo();
    this->Cache = nullptr;
    vtkMath::UninitializeBounds(this->DataBounds);
  }
  return this->ColoringInfo;
}

//------------------------------------------------------------------------------
bool vtkRBFVolumeRepresentation::AddToView(vtkView* view)
{
  vtkPVRenderView* rview = vtkPVRenderView::SafeDownCast(view);
  if (!rview)
  {
    return false;
  }
  rview->GetRenderer()->AddVolume(this->Volume);
  rview->GetRenderer()->AddActor(this->OutlineActor);
  this->Internals->Renderer = rview->GetRenderer();
  for (auto& v : this->Internals->Volumes)
  {
    rview->GetRenderer()->AddVolume(v);
  }
  return this->Superclass::AddToView(view);
}

//------------------------------------------------------------------------------
bool vtkRBFVolumeRepresentation::RemoveFromView(vtkView* view)
{
  vtkPVRenderView* rview = vtkPVRenderView::SafeDownCast(view);
  if (!rview)
  {
    return false;
  }
  rview->GetRenderer()->RemoveVolume(this->Volume);
  rview->GetRenderer()->RemoveActor(this->OutlineActor);
  for (auto& v : this->Internals->Volumes)
  {
    rview->GetRenderer()->RemoveVolume(v);
  }
  this->Internals->Renderer = nullptr;
  return this->Superclass::RemoveFromView(view);
}

//------------------------------------------------------------------------------
void vtkRBFVolumeRepresentation::SetAmbient(double v)
{
  this->Property->SetAmbient(v);
}
void vtkRBFVolumeRepresentation::SetDiffuse(double v)
{
  this->Property->SetDiffuse(v);
}
void vtkRBFVolumeRepresentation::SetSpecular(double v)
{
  this->Property->SetSpecular(v);
}
void vtkRBFVolumeRepresentation::SetSpecularPower(double v)
{
  this->Property->SetSpecularPower(v);
}
void vtkRBFVolumeRepresentation::SetShade(bool v)
{
  this->Property->SetShade(v);
}
void vtkRBFVolumeRepresentation::SetGradientOpacityFunction(vtkPiecewiseFunction* f)
{
  this->Property->SetGradientOpacity(f);
}
void vtkRBFVolumeRepresentation::SetUseGradientOpacity(bool v)
{
  this->UseGradientOpacity = v;
  this->Property->SetDisableGradientOpacity(v ? 0 : 1);
}
void vtkRBFVolumeRepresentation::SetIsosurfaceValue(int i, double value)
{
  this->Property->GetIsoSurfaceValues()->SetValue(i, value);
}
void vtkRBFVolumeRepresentation::SetNumberOfIsosurfaces(int number)
{
  this->Property->GetIsoSurfaceValues()->SetNumberOfContours(number);
}

//------------------------------------------------------------------------------
void vtkRBFVolumeRepresentation::SetBlendMode(int mode)
{
  this->VolumeMapper->SetBlendMode(mode);
}
void vtkRBFVolumeRepresentation::SetBackend(int backend)
{
  this->VolumeMapper->SetBackend(backend);
}
void vtkRBFVolumeRepresentation::SetReconstructionBlend(int samples)
{
  this->VolumeMapper->SetBlend(samples);
}
void vtkRBFVolumeRepresentation::SetMaximumLevel(int level)
{
  this->VolumeMapper->SetMaximumLevel(level);
}
void vtkRBFVolumeRepresentation::SetLevelOfDetail(bool on)
{
  this->VolumeMapper->SetLOD(on);
}
void vtkRBFVolumeRepresentation::SetLODDistance(double distance)
{
  this->VolumeMapper->SetLODDistance(distance);
}
void vtkRBFVolumeRepresentation::SetSampleDistance(double distance)
{
  this->VolumeMapper->SetSampleDistance(distance);
}
void vtkRBFVolumeRepresentation::SetLODMaximumReduction(int levels)
{
  this->VolumeMapper->SetLODMaximumReduction(levels);
}
void vtkRBFVolumeRepresentation::SetCompactDeviceNodes(int on)
{
  this->VolumeMapper->SetCompactDeviceNodes(on);
}
void vtkRBFVolumeRepresentation::SetSkipGridDepth(int depth)
{
  this->VolumeMapper->SetSkipGridDepth(depth);
}
void vtkRBFVolumeRepresentation::SetSkipGridBudget(double fraction)
{
  this->VolumeMapper->SetSkipGridBudget(fraction);
}
void vtkRBFVolumeRepresentation::SetShadingNormal(int normal)
{
  this->VolumeMapper->SetShadingNormal(normal);
}
void vtkRBFVolumeRepresentation::SetAutoAdjustSampleDistances(bool on)
{
  this->VolumeMapper->SetAutoAdjustSampleDistances(on);
}
void vtkRBFVolumeRepresentation::SetJittering(bool on)
{
  this->VolumeMapper->SetUseJittering(on);
}
void vtkRBFVolumeRepresentation::SetExactEvaluation(bool on)
{
  this->VolumeMapper->SetExactEvaluation(on);
}
vtkRBFVolumeMapper* vtkRBFVolumeRepresentation::GetVolumeMapper()
{
  return this->VolumeMapper;
}
const char* vtkRBFVolumeRepresentation::GetLastBackendUsed()
{
  switch (this->VolumeMapper->GetLastUsedBackend())
  {
    case vtkRBFVolumeMapper::BACKEND_CPU:
      return "CPU";
    case vtkRBFVolumeMapper::BACKEND_CUDA:
      return "CUDA";
    default:
      return "";
  }
}

//------------------------------------------------------------------------------
void vtkRBFVolumeRepresentation::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "Cache: " << this->Cache.GetPointer() << "\n";
  os << indent << "HaveOctree: " << this->HaveOctree << "\n";
  os << indent << "FallbackArrayName: " << FallbackArrayName << "\n";
  os << indent << "UseGradientOpacity: " << this->UseGradientOpacity << "\n";
  os << indent << "VolumeMapper:\n";
  this->VolumeMapper->PrintSelf(os, indent.GetNextIndent());
}
