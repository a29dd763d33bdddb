// SPDX-License-Identifier: BSD-3-Clause
#include "vtkRBFParallelOctreeWriter.h"

#include "RBFParallelIndex.h"
#include "vtkRBFOctreeConverter.h"
#include "vtkRBFOctreeFitter.h"

#include "rbf/FileFormat.h"
#include "rbf/Octree.h"

#include "vtkDataArray.h"
#include "vtkErrorCode.h"
#include "vtkExtentTranslator.h"
#include "vtkFieldData.h"
#include "vtkHyperTreeGrid.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkMultiProcessController.h"
#include "vtkObjectFactory.h"
#include "vtkStreamingDemandDrivenPipeline.h"
#include "vtkStringArray.h"

vtkStandardNewMacro(vtkRBFParallelOctreeWriter);

namespace
{
bool fieldValues(vtkFieldData* fd, const char* name, double* v, int n)
{
  vtkDataArray* a = vtkDataArray::SafeDownCast(fd ? fd->GetAbstractArray(name) : nullptr);
  if (!a || a->GetNumberOfValues() != n)
    return false;
  for (int i = 0; i < n; ++i)
    v[i] = a->GetComponent(i, 0);
  return true;
}
} // namespace

//------------------------------------------------------------------------------
vtkRBFParallelOctreeWriter::vtkRBFParallelOctreeWriter() = default;

vtkRBFParallelOctreeWriter::~vtkRBFParallelOctreeWriter()
{
  this->SetFileName(nullptr);
}

void vtkRBFParallelOctreeWriter::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "FileName: " << (this->FileName ? this->FileName : "(none)") << "\n";
  os << indent << "NumberOfStreamingPieces: " << this->NumberOfStreamingPieces << "\n";
  os << indent << "NumberOfPiecesWritten: " << this->NumberOfPiecesWritten << "\n";
}

int vtkRBFParallelOctreeWriter::FillInputPortInformation(int, vtkInformation* info)
{
  info->Set(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkHyperTreeGrid");
  return 1;
}

//------------------------------------------------------------------------------
int vtkRBFParallelOctreeWriter::Write()
{
  this->NumberOfPiecesWritten = 0;
  this->Ok = true;
  this->HaveWhole = false;
  this->SetErrorCode(vtkErrorCode::NoError);
  vtkMultiProcessController* c = vtkMultiProcessController::GetGlobalController();
  const int procs = c ? std::max(1, c->GetNumberOfProcesses()) : 1;
  const int rank = c ? c->GetLocalProcessId() : 0;
  this->Count = this->NumberOfStreamingPieces;
  this->Total = procs * this->Count;
  this->First = rank * this->Count;
  this->Next = 0;
  if (!this->FileName || !*this->FileName)
  {
    vtkErrorMacro("No FileName given.");
    this->SetErrorCode(vtkErrorCode::NoFileNameError);
    this->Ok = false;
  }
  else if (this->GetNumberOfInputConnections(0) < 1)
  {
    vtkErrorMacro("No input.");
    this->Ok = false;
  }
  else
  {
    this->Modified(); // write even if nothing changed
    this->UpdateWholeExtent();
  }
  // Every process reaches this reduction (nothing above returns early), so the index is
  // written only once all the pieces are, and no process waits for one that gave up.
  int ok = this->Ok ? 1 : 0, all = ok;
  if (procs > 1)
    c->AllReduce(&ok, &all, 1, vtkCommunicator::MIN_OP);
  if (all && rank == 0)
    all = this->WriteIndex() ? 1 : 0;
  else if (!all && this->Ok)
  {
    vtkErrorMacro("another process failed to write its pieces: no index written");
  }
  if (!all && this->GetErrorCode() == vtkErrorCode::NoError)
    this->SetErrorCode(vtkErrorCode::UnknownError);
  return all;
}

//------------------------------------------------------------------------------
vtkTypeBool vtkRBFParallelOctreeWriter::ProcessRequest(
  vtkInformation* request, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  // vtkWriter answers REQUEST_DATA only; the piece to fit next is asked here.
  if (request->Has(vtkStreamingDemandDrivenPipeline::REQUEST_UPDATE_EXTENT()))
    return this->RequestUpdateExtent(request, inputVector, outputVector);
  return this->Superclass::ProcessRequest(request, inputVector, outputVector);
}

int vtkRBFParallelOctreeWriter::RequestUpdateExtent(
  vtkInformation*, vtkInformationVector** inputVector, vtkInformationVector*)
{
  vtkInformation* inInfo = inputVector[0]->GetInformationObject(0);
  inInfo->Set(vtkStreamingDemandDrivenPipeline::UPDATE_PIECE_NUMBER(), this->First + this->Next);
  inInfo->Set(vtkStreamingDemandDrivenPipeline::UPDATE_NUMBER_OF_PIECES(), this->Total);
  inInfo->Set(vtkStreamingDemandDrivenPipeline::UPDATE_NUMBER_OF_GHOST_LEVELS(), 0);
  return 1;
}

//------------------------------------------------------------------------------
int vtkRBFParallelOctreeWriter::RequestData(
  vtkInformation* request, vtkInformationVector** inputVector, vtkInformationVector*)
{
  const int piece = this->First + this->Next;
  this->UpdateProgress(static_cast<double>(this->Next) / this->Count);
  if (this->Ok && !this->WritePiece(vtkHyperTreeGrid::GetData(inputVector[0], 0), piece))
    this->Ok = false;
  ++this->Next;
  if (this->Ok && this->Next < this->Count && !this->GetAbortExecute())
    request->Set(vtkStreamingDemandDrivenPipeline::CONTINUE_EXECUTING(), 1);
  else
  {
    request->Remove(vtkStreamingDemandDrivenPipeline::CONTINUE_EXECUTING());
    if (this->Next < this->Count)
      this->Ok = false; // aborted: no index
    this->UpdateProgress(1.0);
  }
  return 1;
}

//------------------------------------------------------------------------------
bool vtkRBFParallelOctreeWriter::WritePiece(vtkHyperTreeGrid* htg, int piece)
{
  if (!htg)
  {
    vtkErrorMacro("The input is not a vtkHyperTreeGrid.");
    return false;
  }
  vtkFieldData* fd = htg->GetFieldData();
  double pieceOf[2], ownBounds[6], ownExt[6], wholeExt[6], ref[2];
  const bool pieceData = fieldValues(fd, "RBFPiece", pieceOf, 2) &&
    fieldValues(fd, "RBFPieceBounds", ownBounds, 6) &&
    fieldValues(fd, "RBFPieceExtent", ownExt, 6) && fieldValues(fd, "RBFWholeExtent", wholeExt, 6);
  if (pieceData && (pieceOf[0] != piece || pieceOf[1] != this->Total))
  {
    vtkErrorMacro("the input is piece " << pieceOf[0] << " of " << pieceOf[1] << ", not " << piece
                                        << " of " << this->Total);
    return false;
  }
  if (!pieceData && this->Total > 1)
  {
    if (!fd || !fd->GetAbstractArray("RBFLog2N"))
      return true; // an empty piece (more pieces than samples): nothing to write
    vtkErrorMacro("the input has no piece field data (RBFPiece ...): connect the fitter "
                  "(vtkRBFOctreeFitter), which fits the piece asked for");
    return false;
  }
  rbf::Octree tree;
  std::string err;
  if (!vtkRBFOctreeConverter::FromHyperTreeGrid(htg, tree, &err))
  {
    vtkErrorMacro("The input is not a valid RBF octree: " << err);
    return false;
  }
  const std::string path = rbfvtk::ParallelIndex::PieceFileName(this->FileName, piece);
  if (!rbf::writeOctree(tree, path, &err))
  {
    vtkErrorMacro("Cannot write " << path << ": " << err);
    this->SetErrorCode(vtkErrorCode::CannotOpenFileError);
    return false;
  }
  ++this->NumberOfPiecesWritten;
  if (!this->HaveWhole)
  {
    this->HaveWhole = true;
    for (int a = 0; a < 3; ++a)
      this->Spacing[a] = tree.info.spacing[a];
    if (pieceData)
    {
      for (int i = 0; i < 6; ++i)
        this->WholeExtent[i] = static_cast<int>(wholeExt[i]);
      // Index (0, 0, 0)'s position from the piece's first sample.
      for (int a = 0; a < 3; ++a)
        this->Origin[a] = (this->Spacing[a] > 0 ? ownBounds[2 * a] : ownBounds[2 * a + 1]) -
          this->Spacing[a] * ownExt[2 * a];
      if (!fieldValues(fd, "RBFReferenceRange", this->ReferenceRange, 2))
      {
        this->ReferenceRange[0] = tree.info.valueMin;
        this->ReferenceRange[1] = tree.info.valueMax;
      }
      vtkStringArray* name = vtkStringArray::SafeDownCast(fd->GetAbstractArray("RBFArrayName"));
      this->ArrayName = name && name->GetNumberOfValues() > 0 ? name->GetValue(0) : "";
    }
    else
    {
      for (int a = 0; a < 3; ++a)
      {
        this->WholeExtent[2 * a] = 0;
        this->WholeExtent[2 * a + 1] = tree.info.dims[a] - 1;
        this->Origin[a] = tree.info.origin[a];
      }
      this->ReferenceRange[0] = tree.info.valueMin;
      this->ReferenceRange[1] = tree.info.valueMax;
      this->ArrayName.clear();
    }
  }
  return true;
}

//------------------------------------------------------------------------------
bool vtkRBFParallelOctreeWriter::WriteIndex()
{
  if (!this->HaveWhole)
  {
    vtkErrorMacro("process 0 wrote no piece: nothing to index");
    return false;
  }
  rbfvtk::ParallelIndex index;
  std::string err;
  if (!index.Make(this->FileName, this->WholeExtent, this->Origin, this->Spacing, this->Total,
        vtkExtentTranslator::BLOCK_MODE, this->ArrayName, this->ReferenceRange, &err) ||
    !index.Write(this->FileName, &err))
  {
    vtkErrorMacro("Cannot write the index " << this->FileName << ": " << err);
    this->SetErrorCode(vtkErrorCode::CannotOpenFileError);
    return false;
  }
  return true;
}
