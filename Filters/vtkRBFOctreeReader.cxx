// SPDX-License-Identifier: BSD-3-Clause
#include "vtkRBFOctreeReader.h"

#include "RBFParallelIndex.h"

#include "vtkDataObject.h"
#include "vtkHyperTreeGrid.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkObjectFactory.h"
#include "vtkRBFOctreeConverter.h"

#include "rbf/FileFormat.h"
#include "rbf/Octree.h"

#include <fstream>
#include <string>

vtkStandardNewMacro(vtkRBFOctreeReader);

//------------------------------------------------------------------------------
vtkRBFOctreeReader::vtkRBFOctreeReader()
{
  this->SetNumberOfInputPorts(0);
  this->SetNumberOfOutputPorts(1);
}

//------------------------------------------------------------------------------
vtkRBFOctreeReader::~vtkRBFOctreeReader()
{
  this->SetFileName(nullptr);
}

//------------------------------------------------------------------------------
void vtkRBFOctreeReader::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "FileName: " << (this->FileName ? this->FileName : "(none)") << "\n";
  os << indent << "MaximumLevel: " << this->MaximumLevel << "\n";
}

//------------------------------------------------------------------------------
int vtkRBFOctreeReader::FillOutputPortInformation(int, vtkInformation* info)
{
  info->Set(vtkDataObject::DATA_TYPE_NAME(), "vtkHyperTreeGrid");
  return 1;
}

//------------------------------------------------------------------------------
int vtkRBFOctreeReader::CanReadFile(const char* fileName)
{
  if (!fileName)
    return 0;
  std::ifstream f(fileName, std::ios::binary);
  if (!f)
    return 0;
  // Up to the largest header: a small version-1 file may end before that.
  unsigned char header[rbf::MaxFileHeaderSize];
  f.read(reinterpret_cast<char*>(header), sizeof(header));
  rbf::FileSummary summary;
  return rbf::readFileHeader(header, static_cast<size_t>(f.gcount()), summary, nullptr) ? 1 : 0;
}

//------------------------------------------------------------------------------
int vtkRBFOctreeReader::RequestInformation(
  vtkInformation*, vtkInformationVector**, vtkInformationVector* outputVector)
{
  // Announce the source geometry from the header alone, so image consumers downstream
  // (vtkRBFOctreeSampler) know their extent before the octree is read. A bad header is
  // reported by RequestData; nothing is announced then.
  vtkInformation* outInfo = outputVector->GetInformationObject(0);
  outInfo->Remove(vtkRBFOctreeConverter::SOURCE_GEOMETRY());
  if (!this->FileName || !*this->FileName)
    return 1;
  std::ifstream f(this->FileName, std::ios::binary);
  unsigned char header[rbf::MaxFileHeaderSize];
  f.read(reinterpret_cast<char*>(header), sizeof(header));
  rbf::FileSummary summary;
  if (rbf::readFileHeader(header, static_cast<size_t>(f.gcount()), summary, nullptr))
    vtkRBFOctreeConverter::SetSourceGeometry(outInfo, summary.info);
  return 1;
}

//------------------------------------------------------------------------------
int vtkRBFOctreeReader::RequestData(
  vtkInformation*, vtkInformationVector**, vtkInformationVector* outputVector)
{
  vtkHyperTreeGrid* output = vtkHyperTreeGrid::GetData(outputVector, 0);
  if (!output)
  {
    vtkErrorMacro("No vtkHyperTreeGrid output.");
    return 0;
  }
  output->Initialize();
  if (!this->FileName || !*this->FileName)
  {
    vtkErrorMacro("No FileName given.");
    return 0;
  }
  this->UpdateProgress(0.0);
  rbf::Octree tree;
  std::string err;
  if (!rbf::readOctree(this->FileName, tree, this->MaximumLevel, &err))
  {
    vtkErrorMacro("Cannot read an RBF octree: " << err);
    return 0;
  }
  this->UpdateProgress(0.5);
  if (!vtkRBFOctreeConverter::ToHyperTreeGrid(tree, output, &err))
  {
    vtkErrorMacro("Cannot convert the octree of " << this->FileName << ": " << err);
    output->Initialize();
    return 0;
  }
  // The piece field data of a single octree (one piece owning all of it), as the fitter
  // writes it, so consumers of pieces need no special case.
  double bounds[6];
  tree.worldBounds(bounds);
  const int ext[6] = { 0, tree.info.dims[0] - 1, 0, tree.info.dims[1] - 1, 0,
    tree.info.dims[2] - 1 };
  const double range[2] = { tree.info.valueMin, tree.info.valueMax };
  rbfvtk::SetPieceFieldData(output->GetFieldData(), bounds, bounds, ext, ext, 0, 1, range, "");
  this->UpdateProgress(1.0);
  return 1;
}
