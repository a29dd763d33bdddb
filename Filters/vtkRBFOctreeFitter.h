// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   vtkRBFOctreeFitter
 * @brief   fits a volume (vtkImageData) with an octree of anisotropic Gaussian RBFs
 *
 * The multiresolution fit of Juba & Varshney (2007), section 3: one RBF per octree node,
 * fitted level by level to a box-downsampled pyramid, nodes refined where the error of the
 * reconstruction the renderer uses (Blend) is above the threshold. The output is a
 * vtkHyperTreeGrid in the layout of vtkRBFOctreeConverter, in world space (the input's
 * origin and spacing). The algorithm is rbf::fitOctree (Core/include/rbf/Fit.h); see
 * Docs/Fitting.md.
 *
 * Input: point data of a vtkImageData, any VTK scalar type, the array chosen with
 * SetInputArrayToProcess(0, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS, name) (default:
 * the active scalars) and the tuple Component, placed at the extent's first index (a
 * sub-extent fits at its true bounds; rbfvtk::ImageInput, RBFImageInput.h, is the one
 * conversion). NaN/Inf samples, an empty image, cell data, a direction matrix other than
 * the identity or an unreachable max-error bound are errors (no output). The progress
 * (UpdateProgress) rises once from 0 to 1 over the whole job, every fit of a search and the
 * bounds pass included; SetAbortExecute(1) from a progress observer stops the fit with an
 * empty output.
 *
 * The results of the last fit are readable on the filter (GetNumberOfRBFs, ...) and are
 * also in the output's field data.
 *
 * Pieces (MPI ranks under pvbatch / pvserver, streaming): asked for piece p of n
 * (UPDATE_PIECE_NUMBER, UPDATE_NUMBER_OF_PIECES, UPDATE_NUMBER_OF_GHOST_LEVELS), the filter
 * asks upstream for the piece's extent from the image's extent translator (PieceExtent)
 * grown by max(PieceGhostWidth, the requested ghost levels) samples on every side, clamped
 * to the whole extent. With one piece per process of ParaView's global controller (MPI ranks
 * of pvbatch / pvserver) the processes fit the octree of the whole image together
 * (vtkMultiProcessController::AllReduce; at least rbf::DistributedGhostWidth ghost samples):
 * every piece's octree has the whole image's geometry and, inside its own box, the function a
 * single process would fit, so the pieces meet without seams. Otherwise (streaming pieces in
 * one process) each piece is an independent fit of its ghosted extent at its true world
 * position. The output's field data
 * then says which region the piece is authoritative for: RBFPieceBounds (6 doubles, world,
 * the piece's own extent without ghosts; the boxes of all pieces tile RBFWholeBounds and
 * meet on shared sample planes), RBFWholeBounds, RBFPieceExtent and RBFWholeExtent (6 ints
 * each), RBFPiece (piece, pieces) and RBFReferenceRange (the range Threshold is a fraction
 * of). RBFArrayName names the fitted array. One piece: the bounds are the octree's own
 * (Octree::worldBounds) and the fit is the whole image, as without pieces. A piece the
 * translator cannot make (more pieces than samples) gives an empty grid without an error.
 * Docs/Fitting.md, "Pieces and streaming".
 */

#ifndef vtkRBFOctreeFitter_h
#define vtkRBFOctreeFitter_h

#include "RBFVolumeFiltersModule.h" // For export macro
#include "vtkDataObjectAlgorithm.h"

#include <cstdint>

#ifndef __VTK_WRAP__
namespace rbf
{
enum class ScalarKind : uint32_t; // rbf/Fit.h
class Octree;
}
#endif

class vtkHyperTreeGrid;
class vtkImageData;

class RBFVOLUMEFILTERS_EXPORT vtkRBFOctreeFitter : public vtkDataObjectAlgorithm
{
public:
  static vtkRBFOctreeFitter* New();
  vtkTypeMacro(vtkRBFOctreeFitter, vtkDataObjectAlgorithm);
  void PrintSelf(ostream& os, vtkIndent indent) override;

#ifndef __VTK_WRAP__
  /**
   * The core's sample type for a VTK scalar type (VTK_CHAR ... VTK_DOUBLE, the platform's
   * long and vtkIdType sizes honoured). False for types the fitter cannot read in place.
   * The one mapping used by this filter, vtkRBFVolumeMapper's image input and `rbf fit`.
   */
  static bool ScalarKindFor(int vtkType, rbf::ScalarKind* kind);
#endif

  /**
   * The extent of piece `piece` of `pieces` of the whole extent `whole`, without ghosts, as
   * vtkStreamingDemandDrivenPipeline splits it (vtkExtentTranslator, splitMode one of its
   * modes; BLOCK_MODE is the pipeline's default). False when the piece is empty. The one
   * split used by this filter, the parallel octree writer and `rbf fit --pieces`.
   */
  static bool PieceExtent(const int whole[6], int piece, int pieces, int splitMode, int ext[6]);

  /// World bounds (xmin, xmax, ...) of the samples of ext on an image of origin / spacing.
  static void ExtentBounds(
    const double origin[3], const double spacing[3], const int ext[6], double bounds[6]);

  /// Initial PieceGhostWidth (see there for why).
  static constexpr int DefaultPieceGhostWidth = 8;

  enum ThresholdModes
  {
    NODE_RMS = 0,  ///< paper: per-node RMS over the node's cell
    GLOBAL_RMS = 1, ///< RMS of the whole volume, with as few RBFs as the search finds
    MAX_ERROR = 2   ///< max |error| over every input sample
  };
  enum WidthMethods
  {
    MLE = 0,
    ITERATIVE = 1, ///< anisotropic 'balloon' growth (paper 3.3)
    ISOTROPIC = 2  ///< iterative, one width for all axes (paper 3.2)
  };
  enum ConstantModes
  {
    CONSTANT_ZERO = 0,
    CONSTANT_MINIMUM = 1,
    CONSTANT_MEAN = 2
  };
  enum NodeEncodings
  {
    ENCODING_PAPER32 = 0, ///< the paper's 32-byte node, float values (.rbf version 1)
    ENCODING_COMPACT = 1  ///< 12-byte nodes on the compact lattice (.rbf version 2)
  };
  enum MemoryModes
  {
    MEMORY_AUTO = 0,           ///< LOW for large 8/16-bit volumes (>= 2^26 samples), else RECONSTRUCTION
    MEMORY_RECONSTRUCTION = 1, ///< keep a float reconstruction of every sample (fastest)
    MEMORY_LOW = 2             ///< no whole-volume array (peak near the input's size, ~2x time)
  };

  ///@{
  /**
   * What Threshold bounds. Initial value is GLOBAL_RMS, as `rbf fit` (the same input gives
   * the same octree in ParaView and on the command line): the RMS error of the whole volume
   * at most Threshold, a per-node threshold searched over several complete fits. NODE_RMS is
   * the paper's rule (one fit, a few times faster); MAX_ERROR bounds the largest error.
   */
  vtkSetClampMacro(ThresholdMode, int, NODE_RMS, MAX_ERROR);
  vtkGetMacro(ThresholdMode, int);
  void SetThresholdModeToNodeRMS() { this->SetThresholdMode(NODE_RMS); }
  void SetThresholdModeToGlobalRMS() { this->SetThresholdMode(GLOBAL_RMS); }
  void SetThresholdModeToMaxError() { this->SetThresholdMode(MAX_ERROR); }
  ///@}

  ///@{
  /**
   * The error threshold as a fraction of the input array's value range (max - min):
   * 0.02 = 2 %. Initial value is 0.02.
   */
  vtkSetClampMacro(Threshold, double, 0.0, 1.0);
  vtkGetMacro(Threshold, double);
  ///@}

  ///@{
  /**
   * How RBF widths are chosen. Initial value is MLE (fast; the iterative methods fit a
   * little better at 3-5 times the cost, as in the paper's Table 1).
   */
  vtkSetClampMacro(WidthMethod, int, MLE, ISOTROPIC);
  vtkGetMacro(WidthMethod, int);
  ///@}

  ///@{
  /**
   * Initial constant term before the root is fitted (zero, data minimum or mean).
   * Initial value is CONSTANT_ZERO, as in the paper.
   */
  vtkSetClampMacro(ConstantMode, int, CONSTANT_ZERO, CONSTANT_MEAN);
  vtkGetMacro(ConstantMode, int);
  ///@}

  ///@{
  /**
   * The node values the fit produces (rbf::FitParameters::encoding). ENCODING_COMPACT puts
   * widths, weights and bounds on the compact lattice during the fit, so the output writes
   * as 12-byte nodes (.rbf version 2) and the reported errors are those of the stored
   * function; ENCODING_PAPER32 keeps float values (the paper's 32-byte node, version 1).
   * Either way the output holds 32-byte nodes in memory. Initial value is ENCODING_COMPACT.
   */
  vtkSetClampMacro(NodeEncoding, int, ENCODING_PAPER32, ENCODING_COMPACT);
  vtkGetMacro(NodeEncoding, int);
  ///@}

  ///@{
  /**
   * Reconstruction the error is measured with, and that the renderer should use: 1, 4 or
   * 8 blended samples (paper 4.3). Any other value is an error and leaves the setting
   * unchanged. Initial value is 8 (rbf::kDefaultBlend, as for the sampler and the mapper).
   */
  void SetBlend(int n);
  vtkGetMacro(Blend, int);
  ///@}

  ///@{
  /**
   * Deepest level fitted (1 = root only); 0 fits down to the full resolution.
   * Initial value is 0.
   */
  vtkSetClampMacro(MaximumLevels, int, 0, 24);
  vtkGetMacro(MaximumLevels, int);
  ///@}

  ///@{
  /**
   * Finest depth of the skip grid (the renderers' empty-space grid, rbf::computeSkipGrid)
   * made at the end of the fit and carried with the output (field data RBFSkipGrid, the
   * .rbf file's skip-grid section), so that vtkRBFVolumeMapper loads it instead of making
   * it (1-2 CPU s for the UNC head). Clamped to the octree as the mapper's SkipGridDepth is
   * (rbf::skipGridDepthFor); 0 makes none. Initial value is rbf::preferredSkipGridDepth (6),
   * the mapper's default.
   */
  vtkSetClampMacro(SkipGridDepth, int, 0, 8);
  vtkGetMacro(SkipGridDepth, int);
  ///@}

  ///@{
  /**
   * Conjugate-gradient iterations of the joint least-squares refit of every node's weights
   * (w0, w1) over the input's samples, run at the end of each fit once its structure and
   * widths are fixed (rbf::FitParameters::refitIterations, Docs/Fitting.md "Joint refit");
   * with the global-RMS threshold the search then meets the target with fewer RBFs. 0 keeps
   * the level-by-level weights. Needs Blend 1 or 8. A distributed fit (several MPI
   * processes) runs without it and warns. Initial value is 0.
   */
  vtkSetClampMacro(RefitIterations, int, 0, 10000);
  vtkGetMacro(RefitIterations, int);
  ///@}

  ///@{
  /**
   * Component of the input array to fit. Initial value is 0.
   */
  vtkSetClampMacro(Component, int, 0, VTK_INT_MAX);
  vtkGetMacro(Component, int);
  ///@}

  ///@{
  /**
   * OpenMP threads; 0 uses the OpenMP default (all cores). The result is the same for any
   * value. Initial value is 0.
   */
  vtkSetClampMacro(NumberOfThreads, int, 0, 4096);
  vtkGetMacro(NumberOfThreads, int);
  ///@}

  ///@{
  /**
   * Peak memory against time of the error passes (Docs/Fitting.md, "Memory"). The octree
   * and the reported errors are the same, bit for bit, in every mode. Initial value is
   * MEMORY_AUTO: MEMORY_LOW where a float reconstruction would be larger than the input
   * (1- and 2-byte samples) and at least 2^26 samples (e.g. 512^3 uint8: 1.27x the input
   * instead of 5.24x, at about 1.9x the time), MEMORY_RECONSTRUCTION otherwise.
   */
  vtkSetClampMacro(MemoryMode, int, MEMORY_AUTO, MEMORY_LOW);
  vtkGetMacro(MemoryMode, int);
  ///@}

  ///@{
  /**
   * Ghost samples fitted beyond every face of a piece that touches another piece, when the
   * pipeline asks for one piece of several (the request's ghost levels are used when
   * larger). Initial value is 8 (DefaultPieceGhostWidth). Why 8: a node of depth d is fitted
   * on its cell plus one level-d sample (half a cell) per side and blends over the same
   * region; a piece's own domain boundary changes the nodes whose fit blocks it clips (their
   * blocks lose samples, and the blending gives the own cell full weight there). With 8
   * ghost samples the nodes of the finest two levels (cells of 2 and 4 samples, fit blocks
   * reaching 1.5 cells = 6 samples from the face) whose support holds a face sample are
   * fitted on unclipped blocks, so on a shared face both pieces reconstruct the same data
   * with interior nodes; coarser levels are refined down to those where the face needs it.
   * Testing/Fitter/TestFitPieces measures the faces for 0 and 8 (Docs/Fitting.md "Pieces and
   * streaming"). A distributed fit (one piece per MPI process) asks for at least
   * rbf::DistributedGhostWidth (16): what its two finest depths depend on.
   */
  vtkSetClampMacro(PieceGhostWidth, int, 0, 1024);
  vtkGetMacro(PieceGhostWidth, int);
  ///@}

  ///@{
  /**
   * The value range (min, max) Threshold is a fraction of. Initial value (0, 0), i.e. unset:
   * the input's own range for one piece; for piece p of n > 1 the range of the whole input,
   * reduced over the processes of vtkMultiProcessController's global controller when it has
   * n processes and this is process p (MPI: every piece then fits to the same absolute
   * target, as one process fitting the whole volume would), else the piece's own range (the
   * piece then fits at least as tightly in absolute terms). A streaming driver that knows
   * the whole range sets it (`rbf fit --pieces`). Set also for one piece.
   */
  vtkSetVector2Macro(ReferenceRange, double);
  vtkGetVector2Macro(ReferenceRange, double);
  ///@}

  ///@{
  /**
   * Results of the last successful fit (0 / -1 before one; for a piece, of that piece's
   * octree, errors as % of the piece's own value range).
   */
  vtkGetMacro(NumberOfRBFs, vtkIdType);
  /**
   * RBFs of the whole image's octree: under a distributed fit (several ranks fitting one
   * image) each rank's output repeats the depths the ranks share and holds the two finest
   * only near its piece, so NumberOfRBFs summed over the ranks overcounts; this is the
   * count of the one octree they fitted together (field data `RBFWholeCount`). Equal to
   * NumberOfRBFs otherwise. 0 before a fit.
   */
  vtkGetMacro(NumberOfWholeRBFs, vtkIdType);
  vtkGetMacro(NumberOfLevels, int);
  vtkGetMacro(RMSErrorPercent, double);
  vtkGetMacro(MaxErrorPercent, double);
  /// Size of the octree as a .rbf file in its NodeEncoding, with its skip-grid section.
  vtkGetMacro(Bytes, vtkTypeInt64);
  vtkGetMacro(FitSeconds, double);
  ///@}

protected:
  vtkRBFOctreeFitter();
  ~vtkRBFOctreeFitter() override = default;

  int FillInputPortInformation(int port, vtkInformation* info) override;
  int FillOutputPortInformation(int port, vtkInformation* info) override;
  int RequestDataObject(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  int RequestInformation(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  int RequestUpdateExtent(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;

  int ThresholdMode = GLOBAL_RMS;
  double Threshold = 0.02;
  int WidthMethod = MLE;
  int ConstantMode = CONSTANT_ZERO;
  int NodeEncoding = ENCODING_COMPACT;
  int Blend = 8;
  int MaximumLevels = 0;
  int SkipGridDepth = 6; // rbf::preferredSkipGridDepth
  int RefitIterations = 0;
  int Component = 0;
  int NumberOfThreads = 0;
  int MemoryMode = MEMORY_AUTO;
  int PieceGhostWidth = DefaultPieceGhostWidth;
  double ReferenceRange[2] = { 0.0, 0.0 };

  vtkIdType NumberOfRBFs = 0;
  vtkIdType NumberOfWholeRBFs = 0;
  int NumberOfLevels = 0;
  double RMSErrorPercent = -1.0;
  double MaxErrorPercent = -1.0;
  vtkTypeInt64 Bytes = 0;
  double FitSeconds = 0.0;

private:
#ifndef __VTK_WRAP__
  /// Piece p of n requested on the output, its own extent and the fitted (ghosted) extent.
  struct PieceRequest;
  bool GetPieceRequest(vtkInformation* inInfo, vtkInformation* outInfo, PieceRequest& r) const;
  void ReferenceRangeFor(
    const PieceRequest& r, const double pieceRange[2], double ref[2], double global[2]);
  /// The skip grid at SkipGridDepth, compressed for the output; false when aborted.
  bool MakeSkipGrid(rbf::Octree& tree);
  void AddPieceFieldData(vtkHyperTreeGrid* output, const rbf::Octree& tree, vtkImageData* input,
    const PieceRequest& r, const double ref[2], const char* arrayName);
#endif

  vtkRBFOctreeFitter(const vtkRBFOctreeFitter&) = delete;
  void operator=(const vtkRBFOctreeFitter&) = delete;
};

#endif
