// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   vtkRBFOctreeWriter
 * @brief   writes an RBF octree (vtkHyperTreeGrid from vtkRBFOctreeConverter) as a .rbf file
 *
 * The input is converted back to the packed node buffer (validated) and written with
 * rbf::writeOctree: atomically (temporary file in the target's folder, fsync, rename), so
 * the target is never left partial. Errors are reported with vtkErrorMacro and the error
 * code; Write() then returns 0. Format: Docs/FileFormat.md. NodeEncoding picks the node
 * layout of the file (compact 12-byte nodes, format version 2, or the paper's 32-byte node,
 * version 1).
 */

#ifndef vtkRBFOctreeWriter_h
#define vtkRBFOctreeWriter_h

#include "RBFVolumeFiltersModule.h" // For export macro
#include "vtkWriter.h"

class vtkHyperTreeGrid;

class RBFVOLUMEFILTERS_EXPORT vtkRBFOctreeWriter : public vtkWriter
{
public:
  static vtkRBFOctreeWriter* New();
  vtkTypeMacro(vtkRBFOctreeWriter, vtkWriter);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  ///@{
  /**
   * Name of the file to write. Default: none (Write() fails with an error).
   */
  vtkSetStringMacro(FileName);
  vtkGetStringMacro(FileName);
  ///@}

  enum NodeEncodings
  {
    ENCODING_AS_INPUT = 0, ///< as the octree's values are (compact when fitted so)
    ENCODING_PAPER32 = 1,  ///< the paper's 32-byte node (version 1): any octree
    ENCODING_COMPACT = 2   ///< 12-byte nodes (version 2): octrees on the compact lattice only
  };

  ///@{
  /**
   * Node layout of the file. ENCODING_AS_INPUT writes compact nodes where the octree is on
   * the compact lattice by construction (the fitter's default, a version-2 file) and 32-byte
   * nodes otherwise; ENCODING_PAPER32 exports the paper's layout; ENCODING_COMPACT fails
   * with an error for an octree that is not on the lattice (nothing is rounded silently).
   * Initial value is ENCODING_AS_INPUT.
   */
  vtkSetClampMacro(NodeEncoding, int, ENCODING_AS_INPUT, ENCODING_COMPACT);
  vtkGetMacro(NodeEncoding, int);
  ///@}

  /// The input as a hyper tree grid (nullptr if none or of another type).
  vtkHyperTreeGrid* GetHyperTreeGridInput();

protected:
  vtkRBFOctreeWriter();
  ~vtkRBFOctreeWriter() override;

  void WriteData() override;
  int FillInputPortInformation(int port, vtkInformation* info) override;

  char* FileName = nullptr;
  int NodeEncoding = ENCODING_AS_INPUT;

private:
  vtkRBFOctreeWriter(const vtkRBFOctreeWriter&) = delete;
  void operator=(const vtkRBFOctreeWriter&) = delete;
};

#endif
