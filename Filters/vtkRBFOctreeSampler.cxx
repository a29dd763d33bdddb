// SPDX-License-Identifier: BSD-3-Clause
#include "vtkRBFOctreeSampler.h"

#include "RBFBlendSetting.h"

#include "vtkAlgorithmOutput.h"
#include "vtkFieldData.h"
#include "vtkFloatArray.h"
#include "vtkHyperTreeGrid.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkObjectFactory.h"
#include "vtkPointData.h"
#include "vtkRBFOctreeConverter.h"
#include "vtkStreamingDemandDrivenPipeline.h"

#include "rbf/Blend.h"
#include "rbf/Evaluate.h"
#include "rbf/Octree.h"

#include <atomic>
#include <type_traits>
#include <utility>
#include <cmath>
#include <string>
#include <vector>

#include <unistd.h>

#ifdef _OPENMP
#include <omp.h>
#endif

vtkStandardNewMacro(vtkRBFOctreeSampler);

namespace
{

struct Geometry
{
  int dims[3];
  double origin[3];
  double spacing[3];
};

// Source geometry, or the requested dimensions over the same world bounds.
Geometry outputGeometry(const rbf::OctreeInfo& info, const int requested[3])
{
  Geometry g;
  const bool useSource = requested[0] <= 0 || requested[1] <= 0 || requested[2] <= 0;
  for (int a = 0; a < 3; ++a)
  {
    const double sp = std::fabs(info.spacing[a]);
    const double lo = info.spacing[a] >= 0 ? info.origin[a]
                                           : info.origin[a] + info.spacing[a] * (info.dims[a] - 1);
    const double extent = sp * (info.dims[a] - 1);
    if (useSource)
    {
      g.dims[a] = info.dims[a];
      g.origin[a] = lo;
      g.spacing[a] = sp;
    }
    else
    {
      g.dims[a] = requested[a];
      if (requested[a] == 1)
      {
        g.origin[a] = lo + 0.5 * extent;
        g.spacing[a] = extent > 0 ? extent : sp;
      }
      else
      {
        g.origin[a] = lo;
        g.spacing[a] = extent > 0 ? extent / (requested[a] - 1) : sp;
      }
    }
  }
  return g;
}

// VTK 9.3's abort protocol (also in ParaView 5.11's 9.2 snapshot): CheckAbort() marks the
// output ABORTED so the executive re-runs the filter next time. Plain 9.1/9.2 have only the
// flag (which their executive clears before each run).
template <class A, class = void>
struct HasCheckAbort : std::false_type
{
};
template <class A>
struct HasCheckAbort<A, std::void_t<decltype(std::declval<A&>().CheckAbort())>> : std::true_type
{
};
template <class A>
bool abortRequested(A* algorithm)
{
  if constexpr (HasCheckAbort<A>::value)
    return algorithm->CheckAbort();
  else
    return algorithm->GetAbortExecute() != 0;
}

void setInformation(vtkInformation* outInfo, const Geometry& g)
{
  int ext[6] = { 0, g.dims[0] - 1, 0, g.dims[1] - 1, 0, g.dims[2] - 1 };
  outInfo->Set(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), ext, 6);
  outInfo->Set(vtkDataObject::ORIGIN(), g.origin, 3);
  outInfo->Set(vtkDataObject::SPACING(), g.spacing, 3);
}

} // namespace

//------------------------------------------------------------------------------
vtkRBFOctreeSampler::vtkRBFOctreeSampler()
  : Blend(rbf::blendToInt(rbf::kDefaultBlend))
{
  this->SetNumberOfInputPorts(1);
  this->SetNumberOfOutputPorts(1);
}

//------------------------------------------------------------------------------
void vtkRBFOctreeSampler::SetBlend(int n)
{
  rbfvtk::SetBlendChecked(this, n, this->Blend);
}

//------------------------------------------------------------------------------
void vtkRBFOctreeSampler::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "Dimensions: " << this->Dimensions[0] << " " << this->Dimensions[1] << " "
     << this->Dimensions[2] << "\n";
  os << indent << "Blend: " << this->Blend << "\n";
  os << indent << "MaximumLevel: " << this->MaximumLevel << "\n";
}

//------------------------------------------------------------------------------
int vtkRBFOctreeSampler::FillInputPortInformation(int, vtkInformation* info)
{
  info->Set(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkHyperTreeGrid");
  return 1;
}

//------------------------------------------------------------------------------
int vtkRBFOctreeSampler::RequestInformation(
  vtkInformation*, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  // The output's extent depends on the source geometry. Found, in order: the pipeline key
  // a producer sets (vtkRBFOctreeReader does), the input data when already present
  // (SetInputData, or a producer that ran before), else by updating the producer now, so
  // image consumers downstream (writers, filters) always see the right whole extent.
  vtkInformation* inInfo = inputVector[0]->GetInformationObject(0);
  rbf::OctreeInfo info;
  bool have = vtkRBFOctreeConverter::GetSourceGeometry(inInfo, info);
  if (!have)
  {
    vtkHyperTreeGrid* in = vtkHyperTreeGrid::GetData(inputVector[0], 0);
    have = in && vtkRBFOctreeConverter::InfoFromFieldData(in->GetFieldData(), info, nullptr);
  }
  if (!have && this->GetNumberOfInputConnections(0) > 0)
  {
    vtkAlgorithmOutput* conn = this->GetInputConnection(0, 0);
    vtkAlgorithm* producer = conn ? conn->GetProducer() : nullptr;
    if (producer)
    {
      producer->Update(conn->GetIndex());
      vtkHyperTreeGrid* in = vtkHyperTreeGrid::SafeDownCast(producer->GetOutputDataObject(conn->GetIndex()));
      have = in && vtkRBFOctreeConverter::InfoFromFieldData(in->GetFieldData(), info, nullptr);
    }
  }
  vtkInformation* outInfo = outputVector->GetInformationObject(0);
  if (have)
    setInformation(outInfo, outputGeometry(info, this->Dimensions));
  else
    outInfo->Remove(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT());
  return 1;
}

//------------------------------------------------------------------------------
int vtkRBFOctreeSampler::RequestUpdateExtent(
  vtkInformation*, vtkInformationVector** inputVector, vtkInformationVector*)
{
  // The executive copies the image's update extent upstream; an octree is needed whole, so
  // ask for the input's own whole extent instead.
  vtkInformation* inInfo = inputVector[0]->GetInformationObject(0);
  if (inInfo && inInfo->Has(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT()))
    inInfo->Set(vtkStreamingDemandDrivenPipeline::UPDATE_EXTENT(),
      inInfo->Get(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT()), 6);
  else if (inInfo)
    inInfo->Remove(vtkStreamingDemandDrivenPipeline::UPDATE_EXTENT());
  return 1;
}

//------------------------------------------------------------------------------
int vtkRBFOctreeSampler::RequestData(
  vtkInformation*, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  vtkHyperTreeGrid* input = vtkHyperTreeGrid::GetData(inputVector[0], 0);
  vtkInformation* outInfo = outputVector->GetInformationObject(0);
  vtkImageData* output = vtkImageData::SafeDownCast(outInfo->Get(vtkDataObject::DATA_OBJECT()));
  if (!output)
  {
    vtkErrorMacro("No vtkImageData output.");
    return 0;
  }
  output->Initialize();
  if (!input)
  {
    vtkErrorMacro("The input is not a vtkHyperTreeGrid.");
    return 0;
  }
  rbf::Octree tree;
  std::string err;
  if (!vtkRBFOctreeConverter::FromHyperTreeGrid(input, tree, &err))
  {
    vtkErrorMacro("The input is not a valid RBF octree: " << err);
    return 0;
  }
  const Geometry g = outputGeometry(tree.info, this->Dimensions);
  const uint64_t total = uint64_t(g.dims[0]) * uint64_t(g.dims[1]) * uint64_t(g.dims[2]);
  // VTK aborts the process when an array allocation fails, so refuse sizes this machine
  // cannot hold before asking for them.
  const double bytes = 4.0 * static_cast<double>(total);
  const long pages = sysconf(_SC_PHYS_PAGES), pageSize = sysconf(_SC_PAGE_SIZE);
  const double physical = pages > 0 && pageSize > 0 ? double(pages) * double(pageSize) : 0.0;
  if (total == 0 || total > (uint64_t(1) << 40) || (physical > 0 && bytes > 0.75 * physical))
  {
    vtkErrorMacro("Refusing an output of " << g.dims[0] << "x" << g.dims[1] << "x" << g.dims[2]
                                           << " samples (" << bytes / 1e9 << " GB; this machine has "
                                           << physical / 1e9 << " GB of memory).");
    return 0;
  }
  setInformation(outInfo, g);
  output->SetExtent(0, g.dims[0] - 1, 0, g.dims[1] - 1, 0, g.dims[2] - 1);
  output->SetOrigin(g.origin);
  output->SetSpacing(g.spacing);
  vtkNew<vtkFloatArray> scalars;
  scalars->SetName("scalars");
  // An impossible allocation must be an error, not a null pointer written to.
  if (!scalars->SetNumberOfValues(static_cast<vtkIdType>(total)) || !scalars->GetPointer(0))
  {
    vtkErrorMacro("Cannot allocate " << total << " output samples.");
    output->Initialize();
    return 0;
  }
  float* out = scalars->GetPointer(0);

  // worldToOctree is separable: map each axis once.
  std::vector<float> axisU[3];
  for (int a = 0; a < 3; ++a)
  {
    axisU[a].resize(g.dims[a]);
    for (int i = 0; i < g.dims[a]; ++i)
    {
      double w[3] = { g.origin[0], g.origin[1], g.origin[2] }, u[3];
      w[a] = g.origin[a] + g.spacing[a] * i;
      tree.worldToOctree(w, u);
      axisU[a][i] = static_cast<float>(u[a]);
    }
  }
  const rbf::OctreeView view = tree.view();
  const int maxLevel = this->MaximumLevel < 0 ? tree.levels() : this->MaximumLevel;
  const int blend = this->Blend;
  const int nx = g.dims[0], ny = g.dims[1], nz = g.dims[2];
  std::atomic<int> done(0);
  std::atomic<bool> aborted(false);
  this->UpdateProgress(0.0);

#pragma omp parallel for schedule(dynamic, 1)
  for (int z = 0; z < nz; ++z)
  {
    if (aborted.load(std::memory_order_relaxed))
      continue;
    float* slice = out + static_cast<size_t>(z) * nx * ny;
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x)
        slice[static_cast<size_t>(y) * nx + x] = rbf::evaluate(
          view, rbf::make_vec3(axisU[0][x], axisU[1][y], axisU[2][z]), maxLevel, blend, nullptr);
    const int n = ++done;
#ifdef _OPENMP
    const bool master = omp_get_thread_num() == 0;
#else
    const bool master = true;
#endif
    // Observers and the abort flag belong to the calling thread (OpenMP's thread 0).
    if (master)
    {
      this->UpdateProgress(static_cast<double>(n) / nz);
      if (abortRequested(this))
        aborted = true;
    }
  }
  if (aborted || abortRequested(this))
  {
    output->Initialize();
    return 1;
  }
  output->GetPointData()->SetScalars(scalars);
  output->GetFieldData()->ShallowCopy(input->GetFieldData());
  this->UpdateProgress(1.0);
  return 1;
}
