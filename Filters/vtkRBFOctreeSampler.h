// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   vtkRBFOctreeSampler
 * @brief   samples an RBF octree (vtkHyperTreeGrid) on a vtkImageData
 *
 * Every output sample is rbf::evaluate() of the octree at the sample's world position
 * (mapped with rbf::Octree::worldToOctree): this is the truth every error figure of the
 * project is measured with. By default the output has the source volume's geometry
 * (dimensions, origin, spacing from the octree's field data; a negative source spacing is
 * flipped to the same points with positive spacing). SetDimensions() samples the same world
 * bounds with other dimensions. The output point array "scalars" (float) is the active
 * scalars. Slices run in parallel (OpenMP); progress is reported and AbortExecute honoured
 * (an aborted run leaves an empty output).
 */

#ifndef vtkRBFOctreeSampler_h
#define vtkRBFOctreeSampler_h

#include "RBFVolumeFiltersModule.h" // For export macro
#include "vtkImageAlgorithm.h"

class RBFVOLUMEFILTERS_EXPORT vtkRBFOctreeSampler : public vtkImageAlgorithm
{
public:
  static vtkRBFOctreeSampler* New();
  vtkTypeMacro(vtkRBFOctreeSampler, vtkImageAlgorithm);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  ///@{
  /**
   * Output dimensions covering the source's world bounds; any component <= 0 means the
   * source geometry. Default: 0, 0, 0 (source geometry).
   */
  vtkSetVector3Macro(Dimensions, int);
  vtkGetVector3Macro(Dimensions, int);
  ///@}

  ///@{
  /**
   * Blending across neighbouring cells: 1, 4 or 8 samples (paper 4.3). Any other value is
   * an error and leaves the setting unchanged. Default: 8 (rbf::kDefaultBlend, as for the
   * fitter and the mapper).
   */
  virtual void SetBlend(int);
  vtkGetMacro(Blend, int);
  ///@}

  ///@{
  /**
   * Deepest octree level used (0 = root only, level of detail); -1 uses every level.
   * Default: -1.
   */
  vtkSetClampMacro(MaximumLevel, int, -1, 24);
  vtkGetMacro(MaximumLevel, int);
  ///@}

protected:
  vtkRBFOctreeSampler();
  ~vtkRBFOctreeSampler() override = default;

  int FillInputPortInformation(int port, vtkInformation* info) override;
  int RequestInformation(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  int RequestUpdateExtent(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;
  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;

  int Dimensions[3] = { 0, 0, 0 };
  int Blend;
  int MaximumLevel = -1;

private:
  vtkRBFOctreeSampler(const vtkRBFOctreeSampler&) = delete;
  void operator=(const vtkRBFOctreeSampler&) = delete;
};

#endif
