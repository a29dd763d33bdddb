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
}
#endif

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
   * Results of the last successful fit (0 / -1 before one).
   */
  vtkGetMacro(NumberOfRBFs, vtkIdType);
  vtkGetMacro(NumberOfLevels, int);
  vtkGetMacro(RMSErrorPercent, double);
  vtkGetMacro(MaxErrorPercent, double);
  /// Size of the octree as a .rbf file (header + 32 bytes per node).
  vtkGetMacro(Bytes, vtkTypeInt64);
  vtkGetMacro(FitSeconds, double);
  ///@}

protected:
  vtkRBFOctreeFitter();
  ~vtkRBFOctreeFitter() override = default;

  int FillInputPortInformation(int port, vtkInformation* info) override;
  int FillOutputPortInformation(int port, vtkInformation* info) override;
  int RequestDataObject(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  int RequestUpdateExtent(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;

  int ThresholdMode = GLOBAL_RMS;
  double Threshold = 0.02;
  int WidthMethod = MLE;
  int ConstantMode = CONSTANT_ZERO;
  int Blend = 8;
  int MaximumLevels = 0;
  int Component = 0;
  int NumberOfThreads = 0;
  int MemoryMode = MEMORY_AUTO;

  vtkIdType NumberOfRBFs = 0;
  int NumberOfLevels = 0;
  double RMSErrorPercent = -1.0;
  double MaxErrorPercent = -1.0;
  vtkTypeInt64 Bytes = 0;
  double FitSeconds = 0.0;

private:
  vtkRBFOctreeFitter(const vtkRBFOctreeFitter&) = delete;
  void operator=(const vtkRBFOctreeFitter&) = delete;
};

#endif
