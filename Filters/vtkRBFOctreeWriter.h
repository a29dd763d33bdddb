// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   vtkRBFOctreeWriter
 * @brief   writes an RBF octree (vtkHyperTreeGrid from vtkRBFOctreeConverter) as a .rbf file
 *
 * The input is converted back to the packed node buffer (validated) and written with
 * rbf::writeOctree: atomically (temporary file in the target's folder, fsync, rename), so
 * the target is never left partial. Errors are reported with vtkErrorMacro and the error
 * code; Write() then returns 0. Format: Docs/FileFormat.md.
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

  /// The input as a hyper tree grid (nullptr if none or of another type).
  vtkHyperTreeGrid* GetHyperTreeGridInput();

protected:
  vtkRBFOctreeWriter();
  ~vtkRBFOctreeWriter() override;

  void WriteData() override;
  int FillInputPortInformation(int port, vtkInformation* info) override;

  char* FileName = nullptr;

private:
  vtkRBFOctreeWriter(const vtkRBFOctreeWriter&) = delete;
  void operator=(const vtkRBFOctreeWriter&) = delete;
};

#endif
