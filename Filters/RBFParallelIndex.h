// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   rbfvtk::ParallelIndex
 * @brief   the index of a parallel RBF octree (.prbf): one .rbf file per piece
 *
 * Like VTK's .pvti: a small XML file that lists the pieces of a volume fitted in pieces
 * (MPI ranks, or `rbf fit --pieces K` streaming in one process), each an ordinary .rbf file,
 * with the piece's extent and the world box it is authoritative for (RBFPieceBounds: the
 * samples of its extent without ghosts; the boxes tile the whole bounds). The layout is in
 * Docs/FileFormat.md ("Parallel octrees"). vtkRBFParallelOctreeWriter, the reader of the
 * same name, `rbf fit --pieces`, `rbf info` and `rbf render` use this one implementation.
 *
 * Read() is strict: a malformed, truncated or inconsistent index (counts, indices, extents
 * outside the whole, boxes that do not tile it, more than MaxPieces pieces, a file larger
 * than MaxIndexBytes) is refused with a message; piece files are checked when they are
 * read (rbf::readOctree).
 */
#pragma once

#include "RBFVolumeFiltersModule.h" // for export macro

#include <string>
#include <vector>

class vtkFieldData;

namespace rbfvtk
{

/**
 * The field data of one piece of an RBF octree (vtkRBFOctreeFitter and
 * vtkRBFParallelOctreeReader write it; the representation crops to RBFPieceBounds):
 * RBFPieceBounds, RBFWholeBounds (6 doubles, world), RBFPieceExtent, RBFWholeExtent
 * (6 ints), RBFPiece (piece, pieces), RBFReferenceRange (2 doubles, the range the fit's
 * threshold is a fraction of) and RBFArrayName (one string). Replaces arrays of those names.
 */
RBFVOLUMEFILTERS_EXPORT void SetPieceFieldData(vtkFieldData* fd, const double pieceBounds[6],
  const double wholeBounds[6], const int pieceExtent[6], const int wholeExtent[6], int piece,
  int pieces, const double referenceRange[2], const std::string& arrayName);

struct RBFVOLUMEFILTERS_EXPORT ParallelPiece
{
  std::string source; // the piece file, relative to the index's folder
  int extent[6] = { 0, -1, 0, -1, 0, -1 };
  double bounds[6] = { 0, 0, 0, 0, 0, 0 };
};

class RBFVOLUMEFILTERS_EXPORT ParallelIndex
{
public:
  static constexpr size_t MaxPieces = 1u << 20;
  static constexpr size_t MaxIndexBytes = 64u << 20;

  int WholeExtent[6] = { 0, -1, 0, -1, 0, -1 };
  double WholeBounds[6] = { 0, 0, 0, 0, 0, 0 };
  double Origin[3] = { 0, 0, 0 };  // world position of index (0, 0, 0)
  double Spacing[3] = { 1, 1, 1 };
  std::string ArrayName;
  double ReferenceRange[2] = { 0, 0 }; // the range the fit's threshold is a fraction of
  std::vector<ParallelPiece> Pieces;

  /**
   * The index of `pieces` pieces of whole extent `whole` on an image of origin / spacing,
   * split as the fitter splits (vtkRBFOctreeFitter::PieceExtent, splitMode), piece files
   * named PieceFileName(indexPath, p). Empty pieces (more pieces than the extent splits
   * into) are left out. False with a message when nothing can be split.
   */
  bool Make(const std::string& indexPath, const int whole[6], const double origin[3],
    const double spacing[3], int pieces, int splitMode, const std::string& arrayName,
    const double referenceRange[2], std::string* err);

  /// "<folder>/<stem>_<piece>.rbf" for index "<folder>/<stem>.prbf" (any extension).
  static std::string PieceFileName(const std::string& indexPath, int piece);

  /// Full path of piece i's file (its source resolved against the index's folder).
  std::string PiecePath(const std::string& indexPath, size_t i) const;

  /// True when the file starts like an index (cheap; Read() checks everything).
  static bool IsIndexFile(const std::string& path);

  bool Read(const std::string& path, std::string* err);
  /// Written atomically (temporary file, fsync, rename).
  bool Write(const std::string& path, std::string* err) const;
  /// The same checks Read() applies, on this object.
  bool Check(std::string* err) const;
};

} // namespace rbfvtk
