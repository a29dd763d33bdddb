// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   vtkRBFParallelOctreeWriter
 * @brief   writes an RBF octree fitted in pieces: one .rbf file per piece plus a .prbf index
 *
 * The parallel counterpart of vtkRBFOctreeWriter, in the way .pvti works
 * (rbfvtk::ParallelIndex, Docs/FileFormat.md "Parallel octrees"). The pieces are those of
 * vtkRBFOctreeFitter: process r of P (vtkMultiProcessController's global controller; one
 * process without MPI) asks its input for pieces r*K .. r*K+K-1 of P*K, K =
 * NumberOfStreamingPieces, one after the other (the pipeline streams: only one piece's
 * input and octree are in memory at a time), and writes each as "<stem>_<piece>.rbf" next
 * to FileName. When every process has written its pieces (an AllReduce of the outcome),
 * process 0 writes the index. Every file is written atomically (temporary file, fsync,
 * rename). The input must carry the fitter's piece field data (RBFPiece, RBFPieceExtent,
 * ...) for the piece asked; a single octree without it (e.g. from the .rbf reader) is
 * written as an index of one piece.
 */

#ifndef vtkRBFParallelOctreeWriter_h
#define vtkRBFParallelOctreeWriter_h

#include "RBFVolumeFiltersModule.h" // For export macro
#include "vtkWriter.h"

#include <string>

class vtkHyperTreeGrid;

class RBFVOLUMEFILTERS_EXPORT vtkRBFParallelOctreeWriter : public vtkWriter
{
public:
  static vtkRBFParallelOctreeWriter* New();
  vtkTypeMacro(vtkRBFParallelOctreeWriter, vtkWriter);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  ///@{
  /**
   * The index file to write (.prbf); the piece files go next to it. Default: none (Write()
   * fails with an error).
   */
  vtkSetStringMacro(FileName);
  vtkGetStringMacro(FileName);
  ///@}

  ///@{
  /**
   * Pieces each process fits and writes one after the other (streaming: peak memory is
   * about one piece's input and octree). Initial value is 1.
   */
  vtkSetClampMacro(NumberOfStreamingPieces, int, 1, 65536);
  vtkGetMacro(NumberOfStreamingPieces, int);
  ///@}

  /// Pieces written by the last Write() on this process (0 before one).
  vtkGetMacro(NumberOfPiecesWritten, int);

  int Write() override;

protected:
  vtkRBFParallelOctreeWriter();
  ~vtkRBFParallelOctreeWriter() override;

  int FillInputPortInformation(int port, vtkInformation* info) override;
  vtkTypeBool ProcessRequest(vtkInformation* request, vtkInformationVector** inputVector,
    vtkInformationVector* outputVector) override;
  int RequestUpdateExtent(vtkInformation*, vtkInformationVector**, vtkInformationVector*);
  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  void WriteData() override {}

  char* FileName = nullptr;
  int NumberOfStreamingPieces = 1;
  int NumberOfPiecesWritten = 0;

private:
  vtkRBFParallelOctreeWriter(const vtkRBFParallelOctreeWriter&) = delete;
  void operator=(const vtkRBFParallelOctreeWriter&) = delete;

  bool WritePiece(vtkHyperTreeGrid* htg, int piece);
  bool WriteIndex();

  // The job of one Write(): pieces First .. First + Count - 1 of Total, the next one, and
  // what the first written piece says about the whole (for the index).
  int First = 0, Count = 1, Total = 1, Next = 0;
  bool Ok = true, HaveWhole = false;
  int WholeExtent[6] = { 0, -1, 0, -1, 0, -1 };
  double Origin[3] = { 0, 0, 0 }, Spacing[3] = { 1, 1, 1 }, ReferenceRange[2] = { 0, 0 };
  std::string ArrayName;
};

#endif
