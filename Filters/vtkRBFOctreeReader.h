// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   vtkRBFOctreeReader
 * @brief   reads a .rbf RBF octree file into a vtkHyperTreeGrid
 *
 * The file is read and fully verified with rbf::readOctree (header and per-level CRC-32s,
 * structure, finite parameters) and converted with vtkRBFOctreeConverter. MaximumLevel
 * reads only the first levels' bytes (progressive transmission: breadth-first order makes
 * every prefix of levels a coarser octree). A malformed file gives vtkErrorMacro and an
 * empty output, never a crash. Format: Docs/FileFormat.md. The output carries the piece
 * field data of one piece owning the whole octree (rbfvtk::SetPieceFieldData:
 * RBFPieceBounds = RBFWholeBounds = the octree's sample bounds), as the fitter's output does.
 * A parallel octree (.prbf) is read by vtkRBFParallelOctreeReader.
 */

#ifndef vtkRBFOctreeReader_h
#define vtkRBFOctreeReader_h

#include "RBFVolumeFiltersModule.h" // For export macro
#include "vtkHyperTreeGridAlgorithm.h"

class RBFVOLUMEFILTERS_EXPORT vtkRBFOctreeReader : public vtkHyperTreeGridAlgorithm
{
public:
  static vtkRBFOctreeReader* New();
  vtkTypeMacro(vtkRBFOctreeReader, vtkHyperTreeGridAlgorithm);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  ///@{
  /**
   * Name of the .rbf file to read. Default: none.
   */
  vtkSetStringMacro(FileName);
  vtkGetStringMacro(FileName);
  ///@}

  ///@{
  /**
   * Number of levels to read from the top (1 = the root only); 0 reads them all.
   * Default: 0.
   */
  vtkSetClampMacro(MaximumLevel, int, 0, 24);
  vtkGetMacro(MaximumLevel, int);
  ///@}

  /**
   * 1 if the file starts with a valid .rbf header (magic, version, header checksum), else 0.
   */
  static int CanReadFile(const char* fileName);

protected:
  vtkRBFOctreeReader();
  ~vtkRBFOctreeReader() override;

  int FillOutputPortInformation(int port, vtkInformation* info) override;
  int RequestInformation(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  int ProcessTrees(vtkHyperTreeGrid*, vtkDataObject*) override { return 1; }

  char* FileName = nullptr;
  int MaximumLevel = 0;

private:
  vtkRBFOctreeReader(const vtkRBFOctreeReader&) = delete;
  void operator=(const vtkRBFOctreeReader&) = delete;
};

#endif
