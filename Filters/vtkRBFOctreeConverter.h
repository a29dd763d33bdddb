// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   vtkRBFOctreeConverter
 * @brief   converts between rbf::Octree (the packed node buffer) and vtkHyperTreeGrid
 *
 * The RBF octree travels through VTK and ParaView pipelines as a vtkHyperTreeGrid with one
 * root cell (dimensions 2,2,2), branch factor 2, 3D, whose coordinates are the octree's unit
 * cube in world space (Octree::octreeToWorld of u = 0 and 1, i.e. half a voxel outside the
 * first and last input sample; decreasing along an axis of negative spacing). The global cell index of every HTG cell equals its node's
 * breadth-first index in the packed buffer, and VTK's child numbering (x fastest) equals the
 * octant order x + 2y + 4z of rbf::PackedNode.
 *
 * Cell arrays (one tuple per node):
 * - w0, w1 (float): constant term and RBF weight
 * - Centre (3 x float, world), Sigma (3 x float, world units: what a user can read)
 * - Minimum, Maximum (float): the node's conservative bounds of the function over its cell
 * - Depth (int)
 * - CentreCode (3 x uint8), BoundCode (2 x uint16: vmin, vmax), OctreeSigma (3 x float,
 *   octree units): the exact stored values, so HyperTreeGrid -> Octree is bit exact.
 *
 * Field data carries the OctreeInfo (RBFDimensions, RBFOrigin, RBFSpacing, RBFLog2N,
 * RBFValueRange, RBFBoundRange, fit parameters and results, RBFCount, RBFNodeBytes), a
 * human-readable RBFDescription string and, where the octree has a skip grid (the fitter's,
 * or a file's skip-grid section), the grid as RBFSkipGrid (uint8: the section's bytes).
 *
 * FromHyperTreeGrid reads only the exact arrays and the field data, rebuilds the breadth-
 * first buffer from the tree's structure (so it also accepts grids whose global indices
 * were renumbered, e.g. after an XML round trip) and validates the result with
 * rbf::Octree::validate().
 *
 * HTG API relied on (present in both VTK 9.1 and 9.2): SetDimensions, SetBranchFactor,
 * Set[XYZ]Coordinates, GetTree(0, true), vtkHyperTree::SetGlobalIndexStart,
 * SubdivideLeaf, IsLeaf, GetElderChildIndex, GetGlobalIndexFromLocal, GetNumberOfVertices,
 * vtkHyperTreeGrid::GetCellData, GetMaxNumberOfTrees, GetCellDims, HasMask/GetMask.
 * Differences between 9.1 and 9.2 found in VTK's history and avoided: the grid's
 * GetNumberOfVertices() is deprecated in 9.2 for GetNumberOfCells() (9.2 only), so the
 * tree's GetNumberOfVertices() is used; 9.1's CopyStructure() also copies the cell-data
 * structure (9.2's does not), which nothing here relies on. Checked on 9.2 (ParaView 5.11)
 * by vtk.TestOctreeConverter through VTK's own geometric cursor; child numbering (x
 * fastest) and SubdivideLeaf's append-at-the-end numbering are the same code in 9.1.
 * VTK's XML .htg reader (9.1 and 9.2) drops field data and truncates multi-component cell
 * arrays, so .htg files cannot carry an RBF octree: use .rbf (vtkRBFOctreeWriter).
 */

#ifndef vtkRBFOctreeConverter_h
#define vtkRBFOctreeConverter_h

#include "RBFVolumeFiltersModule.h" // For export macro
#include "vtkObject.h"

#ifndef __VTK_WRAP__
#include <string>
namespace rbf
{
class Octree;
struct OctreeInfo;
}
#endif

class vtkFieldData;
class vtkHyperTreeGrid;
class vtkInformation;
class vtkInformationDoubleVectorKey;

class RBFVOLUMEFILTERS_EXPORT vtkRBFOctreeConverter : public vtkObject
{
public:
  static vtkRBFOctreeConverter* New();
  vtkTypeMacro(vtkRBFOctreeConverter, vtkObject);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /**
   * True when the grid looks like an RBF octree (one 3D binary tree and the field data and
   * arrays this class writes). Cheap: does not validate every node.
   */
  static bool IsRBFOctree(vtkHyperTreeGrid* htg);

  /**
   * Pipeline information key (9 doubles: dims, origin, spacing of the source volume) that a
   * producer of RBF octree grids sets on its output in RequestInformation, so consumers that
   * make image data (vtkRBFOctreeSampler) can announce their extent before the data exists.
   * vtkRBFOctreeReader sets it from the file header.
   */
  static vtkInformationDoubleVectorKey* SOURCE_GEOMETRY();

#ifndef __VTK_WRAP__
  /**
   * Replace the contents of htg with the octree (structure, cell arrays, field data).
   * Returns false (with a message in err when given) if the octree fails validate().
   */
  static bool ToHyperTreeGrid(const rbf::Octree& tree, vtkHyperTreeGrid* htg, std::string* err = nullptr);

  /**
   * Rebuild the octree from a grid written by ToHyperTreeGrid (or any grid with the same
   * arrays and field data). Returns false with a message in err for anything malformed.
   * The field data's skip grid (RBFSkipGrid, the .rbf file's skip-grid section) is kept
   * only where it checks out for the rebuilt nodes (rbf::decodeSkipGridSection: checksums,
   * depth, window, the key of the nodes); otherwise the octree has no grid and gridProblem
   * says why (empty when there was none or it was kept).
   */
  static bool FromHyperTreeGrid(vtkHyperTreeGrid* htg, rbf::Octree& tree,
    std::string* err = nullptr, std::string* gridProblem = nullptr);

  /// Write / read only the OctreeInfo as field data arrays.
  static void InfoToFieldData(const rbf::OctreeInfo& info, vtkFieldData* fd);
  static bool InfoFromFieldData(vtkFieldData* fd, rbf::OctreeInfo& info, std::string* err = nullptr);

  /// Set / read SOURCE_GEOMETRY (only dims, origin and spacing of info are used / filled).
  static void SetSourceGeometry(vtkInformation* outInfo, const rbf::OctreeInfo& info);
  static bool GetSourceGeometry(vtkInformation* inInfo, rbf::OctreeInfo& info);
#endif

protected:
  vtkRBFOctreeConverter() = default;
  ~vtkRBFOctreeConverter() override = default;

private:
  vtkRBFOctreeConverter(const vtkRBFOctreeConverter&) = delete;
  void operator=(const vtkRBFOctreeConverter&) = delete;
};

#endif
