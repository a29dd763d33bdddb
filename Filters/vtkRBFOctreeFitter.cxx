// SPDX-License-Identifier: BSD-3-Clause
#include "vtkRBFOctreeFitter.h"

#include "RBFBlendSetting.h"

#include "RBFImageInput.h"
#include "vtkRBFOctreeConverter.h"

#include "rbf/Blend.h"
#include "rbf/FileFormat.h"
#include "rbf/Fit.h"

#include "vtkDataArray.h"
#include "vtkDataObject.h"
#include "vtkDoubleArray.h"
#include "vtkHyperTreeGrid.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkMatrix3x3.h"
#include "vtkNew.h"
#include "vtkObjectFactory.h"
#include "vtkPointData.h"
#include "vtkStreamingDemandDrivenPipeline.h"

#include <atomic>
#include <string>

vtkStandardNewMacro(vtkRBFOctreeFitter);

//------------------------------------------------------------------------------
bool vtkRBFOctreeFitter::ScalarKindFor(int vtkType, rbf::ScalarKind* out)
{
  switch (vtkType)
  {
    case VTK_CHAR:
    case VTK_SIGNED_CHAR:
      *out = rbf::ScalarKind::Int8;
      return true;
    case VTK_UNSIGNED_CHAR:
      *out = rbf::ScalarKind::UInt8;
      return true;
    case VTK_SHORT:
      *out = rbf::ScalarKind::Int16;
      return true;
    case VTK_UNSIGNED_SHORT:
      *out = rbf::ScalarKind::UInt16;
      return true;
    case VTK_INT:
      *out = rbf::ScalarKind::Int32;
      return true;
    case VTK_UNSIGNED_INT:
      *out = rbf::ScalarKind::UInt32;
      return true;
    case VTK_LONG:
      *out = sizeof(long) == 8 ? rbf::ScalarKind::Int64 : rbf::ScalarKind::Int32;
      return true;
    case VTK_UNSIGNED_LONG:
      *out = sizeof(unsigned long) == 8 ? rbf::ScalarKind::UInt64 : rbf::ScalarKind::UInt32;
      return true;
    case VTK_LONG_LONG:
    case VTK_ID_TYPE:
      *out = sizeof(vtkIdType) == 8 || vtkType == VTK_LONG_LONG ? rbf::ScalarKind::Int64
                                                               : rbf::ScalarKind::Int32;
      return true;
    case VTK_UNSIGNED_LONG_LONG:
      *out = rbf::ScalarKind::UInt64;
      return true;
    case VTK_FLOAT:
      *out = rbf::ScalarKind::Float32;
      return true;
    case VTK_DOUBLE:
      *out = rbf::ScalarKind::Float64;
      return true;
    default:
      return false;
  }
}

//------------------------------------------------------------------------------
vtkRBFOctreeFitter::vtkRBFOctreeFitter()
{
  this->SetNumberOfInputPorts(1);
  this->SetNumberOfOutputPorts(1);
  this->SetInputArrayToProcess(
    0, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS, vtkDataSetAttributes::SCALARS);
}

//------------------------------------------------------------------------------
static_assert(rbf::blendToInt(rbf::kDefaultBlend) == 8, "the header's Blend initialiser");

void vtkRBFOctreeFitter::SetBlend(int n)
{
  rbfvtk::SetBlendChecked(this, n, this->Blend);
}

//------------------------------------------------------------------------------
int vtkRBFOctreeFitter::FillInputPortInformation(int, vtkInformation* info)
{
  info->Set(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkImageData");
  return 1;
}

int vtkRBFOctreeFitter::FillOutputPortInformation(int, vtkInformation* info)
{
  info->Set(vtkDataObject::DATA_TYPE_NAME(), "vtkHyperTreeGrid");
  return 1;
}

//------------------------------------------------------------------------------
int vtkRBFOctreeFitter::RequestDataObject(
  vtkInformation*, vtkInformationVector**, vtkInformationVector* outputVector)
{
  vtkInformation* outInfo = outputVector->GetInformationObject(0);
  vtkHyperTreeGrid* out = vtkHyperTreeGrid::SafeDownCast(outInfo->Get(vtkDataObject::DATA_OBJECT()));
  if (!out)
  {
    vtkNew<vtkHyperTreeGrid> htg;
    outInfo->Set(vtkDataObject::DATA_OBJECT(), htg);
  }
  return 1;
}

//------------------------------------------------------------------------------
int vtkRBFOctreeFitter::RequestUpdateExtent(
  vtkInformation*, vtkInformationVector** inputVector, vtkInformationVector*)
{
  // The fit needs the whole image.
  vtkInformation* inInfo = inputVector[0]->GetInformationObject(0);
  if (inInfo && inInfo->Has(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT()))
  {
    int ext[6];
    inInfo->Get(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), ext);
    inInfo->Set(vtkStreamingDemandDrivenPipeline::UPDATE_EXTENT(), ext, 6);
    inInfo->Set(vtkStreamingDemandDrivenPipeline::EXACT_EXTENT(), 1);
  }
  return 1;
}

//------------------------------------------------------------------------------
int vtkRBFOctreeFitter::RequestData(
  vtkInformation*, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  vtkImageData* input = vtkImageData::GetData(inputVector[0], 0);
  vtkHyperTreeGrid* output = vtkHyperTreeGrid::GetData(outputVector, 0);
  if (!input || !output)
  {
    vtkErrorMacro("missing input image or output grid");
    return 0;
  }
  output->Initialize();
  this->NumberOfRBFs = 0;
  this->NumberOfLevels = 0;
  this->RMSErrorPercent = -1.0;
  this->MaxErrorPercent = -1.0;
  this->Bytes = 0;
  this->FitSeconds = 0.0;

  int dims[3];
  input->GetDimensions(dims);
  if (dims[0] < 1 || dims[1] < 1 || dims[2] < 1 || input->GetNumberOfPoints() < 1)
  {
    vtkErrorMacro("the input image is empty");
    return 0;
  }
  int association = vtkDataObject::FIELD_ASSOCIATION_POINTS;
  vtkDataArray* array = this->GetInputArrayToProcess(0, inputVector, association);
  if (!array)
  {
    vtkErrorMacro("no input array to fit (set the point scalars or SetInputArrayToProcess)");
    return 0;
  }
  if (association != vtkDataObject::FIELD_ASSOCIATION_POINTS)
  {
    vtkErrorMacro("the array to fit must be point data, got another association for "
      << (array->GetName() ? array->GetName() : "(unnamed)"));
    return 0;
  }
  rbfvtk::ImageInput imageInput;
  std::string err;
  if (!imageInput.Set(input, array, this->Component, &err))
  {
    vtkErrorMacro(<< err);
    return 0;
  }
  const rbf::FitInput& in = imageInput.Get();

  rbf::FitParameters p;
  p.thresholdMode = static_cast<rbf::ThresholdMode>(this->ThresholdMode);
  p.widthMethod = static_cast<rbf::WidthMethod>(this->WidthMethod);
  p.constantMode = static_cast<rbf::ConstantMode>(this->ConstantMode);
  p.blend = static_cast<uint32_t>(this->Blend);
  p.threshold = this->Threshold;
  p.maxLevels = static_cast<uint32_t>(this->MaximumLevels);

  std::atomic<bool> abortFlag(false);
  rbf::FitControl control;
  control.threads = this->NumberOfThreads;
  control.memory = this->MemoryMode == MEMORY_LOW ? rbf::FitControl::Memory::Low
    : this->MemoryMode == MEMORY_RECONSTRUCTION   ? rbf::FitControl::Memory::Reconstruction
                                                  : rbf::FitControl::Memory::Auto;
  control.abort = &abortFlag;
  control.progress = [this, &abortFlag](double f, const char*) {
    this->UpdateProgress(f);
    if (this->GetAbortExecute())
      abortFlag = true;
  };
  this->UpdateProgress(0.0);
  if (this->GetAbortExecute())
    return 1;

  rbf::Octree tree;
  rbf::FitReport report;
  if (!rbf::fitOctree(in, p, tree, &err, control, &report))
  {
    if (abortFlag)
      return 1; // aborted on request: empty output, no error
    vtkErrorMacro("fit failed: " << err);
    return 0;
  }
  if (this->GetAbortExecute())
    return 1;
  if (!vtkRBFOctreeConverter::ToHyperTreeGrid(tree, output, &err))
  {
    output->Initialize();
    vtkErrorMacro("cannot build the output grid: " << err);
    return 0;
  }
  this->NumberOfRBFs = static_cast<vtkIdType>(tree.nodes.size());
  this->NumberOfLevels = report.levels;
  this->RMSErrorPercent = tree.info.results.rmsPercent;
  this->MaxErrorPercent = tree.info.results.maxPercent;
  this->Bytes = static_cast<vtkTypeInt64>(rbf::fileSizeFor(tree));
  this->FitSeconds = report.seconds;
  this->UpdateProgress(1.0);
  return 1;
}

//------------------------------------------------------------------------------
void vtkRBFOctreeFitter::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  const char* modes[] = { "NodeRMS", "GlobalRMS", "MaxError" };
  const char* widths[] = { "MLE", "Iterative", "Isotropic" };
  const char* consts[] = { "Zero", "Minimum", "Mean" };
  os << indent << "ThresholdMode: " << modes[this->ThresholdMode] << "\n";
  os << indent << "Threshold: " << this->Threshold << " (fraction of the value range)\n";
  os << indent << "WidthMethod: " << widths[this->WidthMethod] << "\n";
  os << indent << "ConstantMode: " << consts[this->ConstantMode] << "\n";
  os << indent << "Blend: " << this->Blend << "\n";
  os << indent << "MaximumLevels: " << this->MaximumLevels << "\n";
  os << indent << "Component: " << this->Component << "\n";
  os << indent << "NumberOfThreads: " << this->NumberOfThreads << "\n";
  os << indent << "MemoryMode: "
     << (this->MemoryMode == MEMORY_LOW ? "Low"
           : this->MemoryMode == MEMORY_RECONSTRUCTION ? "Reconstruction"
                                                       : "Auto")
     << "\n";
  os << indent << "NumberOfRBFs: " << this->NumberOfRBFs << "\n";
  os << indent << "NumberOfLevels: " << this->NumberOfLevels << "\n";
  os << indent << "RMSErrorPercent: " << this->RMSErrorPercent << "\n";
  os << indent << "MaxErrorPercent: " << this->MaxErrorPercent << "\n";
  os << indent << "Bytes: " << this->Bytes << "\n";
  os << indent << "FitSeconds: " << this->FitSeconds << "\n";
}
