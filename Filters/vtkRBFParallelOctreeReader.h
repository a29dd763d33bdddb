// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   vtkRBFParallelOctreeReader
 * @brief   reads a parallel RBF octree (.prbf index + one .rbf file per piece) on M ranks
 *
 * The index (rbfvtk::ParallelIndex, Docs/FileFormat.md "Parallel octrees") lists N pieces;
 * asked for piece r of M (UPDATE_PIECE_NUMBER / UPDATE_NUMBER_OF_PIECES, any M), the reader
 * reads index pieces [r*N/M, (r+1)*N/M): contiguous blocks, so with the fitter's bisection
 * (BLOCK_MODE) a rank's pieces form one box when N/M is a power of two. The output is always
 * a vtkPartitionedDataSet with one partition per piece read (none for a rank beyond the
 * pieces), each a vtkHyperTreeGrid as vtkRBFOctreeConverter makes it, with the piece field
 * data of the fitter (rbfvtk::SetPieceFieldData: RBFPieceBounds, RBFWholeBounds, ...). A
 * piece octree cannot be merged with another (each has its own power-of-two cube), hence
 * partitions. A missing, corrupt or inconsistent piece file (one that does not cover its
 * box) is an error naming the file; the output is then empty.
 */

#ifndef vtkRBFParallelOctreeReader_h
#define vtkRBFParallelOctreeReader_h

#include "RBFVolumeFiltersModule.h" // For export macro
#include "vtkDataObjectAlgorithm.h"

class RBFVOLUMEFILTERS_EXPORT vtkRBFParallelOctreeReader : public vtkDataObjectAlgorithm
{
public:
  static vtkRBFParallelOctreeReader* New();
  vtkTypeMacro(vtkRBFParallelOctreeReader, vtkDataObjectAlgorithm);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  ///@{
  /**
   * The index file (.prbf). Default: none (an error on update).
   */
  vtkSetStringMacro(FileName);
  vtkGetStringMacro(FileName);
  ///@}

  ///@{
  /**
   * Read only the first MaximumLevel levels of every piece (0 = all), as
   * vtkRBFOctreeReader::SetMaximumLevel. Initial value is 0.
   */
  vtkSetClampMacro(MaximumLevel, int, 0, 24);
  vtkGetMacro(MaximumLevel, int);
  ///@}

  /// 1 when the file looks like a parallel octree index (cheap).
  static int CanReadFile(const char* fileName);

protected:
  vtkRBFParallelOctreeReader();
  ~vtkRBFParallelOctreeReader() override;

  int FillInputPortInformation(int, vtkInformation*) override { return 1; }
  int FillOutputPortInformation(int port, vtkInformation* info) override;
  int RequestDataObject(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  int RequestInformation(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;

  char* FileName = nullptr;
  int MaximumLevel = 0;

private:
  vtkRBFParallelOctreeReader(const vtkRBFParallelOctreeReader&) = delete;
  void operator=(const vtkRBFParallelOctreeReader&) = delete;
};

#endif
