// SPDX-License-Identifier: BSD-3-Clause
#include "vtkRBFOctreeWriter.h"

#include "vtkErrorCode.h"
#include "vtkHyperTreeGrid.h"
#include "vtkInformation.h"
#include "vtkObjectFactory.h"
#include "vtkRBFOctreeConverter.h"

#include "rbf/FileFormat.h"
#include "rbf/Octree.h"

#include <string>

vtkStandardNewMacro(vtkRBFOctreeWriter);

//------------------------------------------------------------------------------
vtkRBFOctreeWriter::vtkRBFOctreeWriter() = default;

//------------------------------------------------------------------------------
vtkRBFOctreeWriter::~vtkRBFOctreeWriter()
{
  this->SetFileName(nullptr);
}

//------------------------------------------------------------------------------
void vtkRBFOctreeWriter::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "FileName: " << (this->FileName ? this->FileName : "(none)") << "\n";
  const char* encodings[] = { "AsInput", "Paper32", "Compact" };
  os << indent << "NodeEncoding: " << encodings[this->NodeEncoding] << "\n";
}

//------------------------------------------------------------------------------
int vtkRBFOctreeWriter::FillInputPortInformation(int, vtkInformation* info)
{
  info->Set(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkHyperTreeGrid");
  return 1;
}

//------------------------------------------------------------------------------
vtkHyperTreeGrid* vtkRBFOctreeWriter::GetHyperTreeGridInput()
{
  return vtkHyperTreeGrid::SafeDownCast(this->GetInput());
}

//------------------------------------------------------------------------------
void vtkRBFOctreeWriter::WriteData()
{
  this->SetErrorCode(vtkErrorCode::NoError);
  if (!this->FileName || !*this->FileName)
  {
    vtkErrorMacro("No FileName given.");
    this->SetErrorCode(vtkErrorCode::NoFileNameError);
    return;
  }
  vtkHyperTreeGrid* htg = this->GetHyperTreeGridInput();
  if (!htg)
  {
    vtkErrorMacro("The input is not a vtkHyperTreeGrid.");
    this->SetErrorCode(vtkErrorCode::UnknownError);
    return;
  }
  this->UpdateProgress(0.0);
  rbf::Octree tree;
  std::string err;
  if (!vtkRBFOctreeConverter::FromHyperTreeGrid(htg, tree, &err))
  {
    vtkErrorMacro("The input is not a valid RBF octree: " << err);
    this->SetErrorCode(vtkErrorCode::UnknownError);
    return;
  }
  this->UpdateProgress(0.5);
  const rbf::NodeEncoding encoding = this->NodeEncoding == ENCODING_COMPACT
    ? rbf::NodeEncoding::Compact
    : this->NodeEncoding == ENCODING_PAPER32 ? rbf::NodeEncoding::Paper32
                                             : tree.info.encoding;
  if (!rbf::writeOctree(tree, this->FileName, encoding, &err))
  {
    vtkErrorMacro("Cannot write " << this->FileName << ": " << err);
    this->SetErrorCode(vtkErrorCode::CannotOpenFileError);
    return;
  }
  this->UpdateProgress(1.0);
}
