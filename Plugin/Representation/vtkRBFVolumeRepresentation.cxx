// SPDX-License-Identifier: BSD-3-Clause
#include "vtkRBFVolumeRepresentation.h"

#include "vtkActor.h"
#include "vtkAlgorithmOutput.h"
#include "vtkContourValues.h"
#include "vtkDataArray.h"
#include "vtkFieldData.h"
#include "vtkHyperTreeGrid.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkMath.h"
#include "vtkObjectFactory.h"
#include "vtkOutlineSource.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPVRenderView.h"
#include "vtkPolyDataMapper.h"
#include "vtkProperty.h"
#include "vtkRBFOctreeConverter.h"
#include "vtkRBFVolumeMapper.h"
#include "vtkRenderer.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"

#include <algorithm>
#include <cmath>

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
}

//------------------------------------------------------------------------------
vtkRBFVolumeRepresentation::vtkRBFVolumeRepresentation()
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

  vtkHyperTreeGrid* input = inputVector[0]->GetNumberOfInformationObjects() == 1
    ? vtkHyperTreeGrid::GetData(inputVector[0], 0)
    : nullptr;
  if (input && input->GetNumberOfCells() > 0)
  {
    if (!vtkRBFOctreeConverter::IsRBFOctree(input))
    {
      vtkErrorMacro("The input is a vtkHyperTreeGrid but not an RBF octree (it lacks the arrays"
                    " and field data of vtkRBFOctreeConverter): nothing to draw.");
    }
    else
    {
      this->Cache = vtkSmartPointer<vtkHyperTreeGrid>::New();
      this->Cache->ShallowCopy(input);
      if (!sourceBounds(this->Cache, this->DataBounds))
      {
        this->Cache->GetBounds(this->DataBounds);
      }
      this->DataSize = this->Cache->GetActualMemorySize();
      this->OutlineSource->SetBounds(this->DataBounds);
      this->OutlineSource->Update();
    }
  }
  if (!this->Cache)
  {
    // No octree on this process (client or render server): draw the delivered outline only.
    this->VolumeMapper->RemoveAllInputConnections(0);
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
  }
  else if (requestType == vtkPVView::REQUEST_UPDATE_LOD())
  {
    vtkPVRenderView::SetRequiresDistributedRenderingLOD(inInfo, this, true);
  }
  else if (requestType == vtkPVView::REQUEST_RENDER())
  {
    vtkAlgorithmOutput* volume = vtkPVRenderView::GetPieceProducer(inInfo, this, 0);
    vtkHyperTreeGrid* delivered = nullptr;
    if (volume && volume->GetProducer())
    {
      volume->GetProducer()->Update(volume->GetIndex());
      delivered = vtkHyperTreeGrid::SafeDownCast(
        volume->GetProducer()->GetOutputDataObject(volume->GetIndex()));
    }
    this->HaveOctree = delivered && delivered->GetNumberOfCells() > 0;
    if (this->HaveOctree)
    {
      this->VolumeMapper->SetInputConnection(volume);
    }
    else
    {
      this->VolumeMapper->RemoveAllInputConnections(0);
    }
    this->UpdatePropVisibility();
    this->OutlineMapper->SetInputConnection(vtkPVRenderView::GetPieceProducer(inInfo, this, 1));
  }
  return 1;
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
void vtkRBFVolumeRepresentation::SetSkipGridDepth(int depth)
{
  this->VolumeMapper->SetSkipGridDepth(depth);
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
  os << indent << "UseGradientOpacity: " << this->UseGradientOpacity << "\n";
  os << indent << "VolumeMapper:\n";
  this->VolumeMapper->PrintSelf(os, indent.GetNextIndent());
}
