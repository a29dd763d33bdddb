// SPDX-License-Identifier: BSD-3-Clause
#include "vtkRBFParallelOctreeReader.h"

#include "RBFParallelIndex.h"
#include "vtkRBFOctreeConverter.h"

#include "rbf/FileFormat.h"
#include "rbf/Octree.h"

#include "vtkHyperTreeGrid.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkNew.h"
#include "vtkObjectFactory.h"
#include "vtkPartitionedDataSet.h"
#include "vtkStreamingDemandDrivenPipeline.h"

#include <cmath>
#include <string>

vtkStandardNewMacro(vtkRBFParallelOctreeReader);

//------------------------------------------------------------------------------
vtkRBFParallelOctreeReader::vtkRBFParallelOctreeReader()
{
  this->SetNumberOfInputPorts(0);
  this->SetNumberOfOutputPorts(1);
}

vtkRBFParallelOctreeReader::~vtkRBFParallelOctreeReader()
{
  this->SetFileName(nullptr);
}

void vtkRBFParallelOctreeReader::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "FileName: " << (this->FileName ? this->FileName : "(none)") << "\n";
  os << indent << "MaximumLevel: " << this->MaximumLevel << "\n";
}

int vtkRBFParallelOctreeReader::CanReadFile(const char* fileName)
{
  return fileName && rbfvtk::ParallelIndex::IsIndexFile(fileName) ? 1 : 0;
}

int vtkRBFParallelOctreeReader::FillOutputPortInformation(int, vtkInformation* info)
{
  info->Set(vtkDataObject::DATA_TYPE_NAME(), "vtkPartitionedDataSet");
  return 1;
}

int vtkRBFParallelOctreeReader::RequestDataObject(
  vtkInformation*, vtkInformationVector**, vtkInformationVector* outputVector)
{
  vtkInformation* outInfo = outputVector->GetInformationObject(0);
  if (!vtkPartitionedDataSet::SafeDownCast(outInfo->Get(vtkDataObject::DATA_OBJECT())))
  {
    vtkNew<vtkPartitionedDataSet> pds;
    outInfo->Set(vtkDataObject::DATA_OBJECT(), pds);
  }
  return 1;
}

int vtkRBFParallelOctreeReader::RequestInformation(
  vtkInformation*, vtkInformationVector**, vtkInformationVector* outputVector)
{
  outputVector->GetInformationObject(0)->Set(CAN_HANDLE_PIECE_REQUEST(), 1);
  return 1;
}

//------------------------------------------------------------------------------
int vtkRBFParallelOctreeReader::RequestData(
  vtkInformation*, vtkInformationVector**, vtkInformationVector* outputVector)
{
  vtkInformation* outInfo = outputVector->GetInformationObject(0);
  vtkPartitionedDataSet* output = vtkPartitionedDataSet::GetData(outputVector, 0);
  if (!output)
  {
    vtkErrorMacro("No vtkPartitionedDataSet output.");
    return 0;
  }
  output->Initialize();
  if (!this->FileName || !*this->FileName)
  {
    vtkErrorMacro("No FileName given.");
    return 0;
  }
  rbfvtk::ParallelIndex index;
  std::string err;
  if (!index.Read(this->FileName, &err))
  {
    vtkErrorMacro("Cannot read the parallel octree index: " << err);
    return 0;
  }
  using SDDP = vtkStreamingDemandDrivenPipeline;
  const long long ranks = outInfo->Has(SDDP::UPDATE_NUMBER_OF_PIECES())
    ? std::max(1, outInfo->Get(SDDP::UPDATE_NUMBER_OF_PIECES()))
    : 1;
  const long long rank =
    outInfo->Has(SDDP::UPDATE_PIECE_NUMBER()) ? outInfo->Get(SDDP::UPDATE_PIECE_NUMBER()) : 0;
  const long long n = static_cast<long long>(index.Pieces.size());
  const long long lo = rank * n / ranks, hi = (rank + 1) * n / ranks;
  this->UpdateProgress(0.0);
  for (long long i = lo; i < hi; ++i)
  {
    const rbfvtk::ParallelPiece& piece = index.Pieces[static_cast<size_t>(i)];
    const std::string path = index.PiecePath(this->FileName, static_cast<size_t>(i));
    rbf::Octree tree;
    if (!rbf::readOctree(path, tree, this->MaximumLevel, &err))
    {
      output->Initialize();
      vtkErrorMacro("Cannot read piece " << i << " of " << this->FileName << ": " << err);
      return 0;
    }
    // The piece file must hold the samples of its box (a file from another fit would not).
    double have[6];
    tree.worldBounds(have);
    for (int k = 0; k < 3; ++k)
    {
      const double tol = 1e-6 * std::max(1.0, std::fabs(index.Spacing[k]));
      if (have[2 * k] > piece.bounds[2 * k] + tol || have[2 * k + 1] < piece.bounds[2 * k + 1] - tol ||
        std::fabs(std::fabs(tree.info.spacing[k]) - std::fabs(index.Spacing[k])) > tol)
      {
        output->Initialize();
        vtkErrorMacro("Piece file " << path << " does not cover the box the index gives it "
                                    << "(another fit's file?)");
        return 0;
      }
    }
    vtkNew<vtkHyperTreeGrid> htg;
    if (!vtkRBFOctreeConverter::ToHyperTreeGrid(tree, htg, &err))
    {
      output->Initialize();
      vtkErrorMacro("Cannot convert piece " << path << ": " << err);
      return 0;
    }
    rbfvtk::SetPieceFieldData(htg->GetFieldData(), piece.bounds, index.WholeBounds,
      piece.extent, index.WholeExtent, static_cast<int>(i), static_cast<int>(n),
      index.ReferenceRange, index.ArrayName);
    output->SetPartition(output->GetNumberOfPartitions(), htg);
    this->UpdateProgress(static_cast<double>(i - lo + 1) / static_cast<double>(hi - lo));
  }
  this->UpdateProgress(1.0);
  return 1;
}
