// SPDX-License-Identifier: BSD-3-Clause
/**
 * @class   rbfvtk::ImageInput
 * @brief   the one conversion of a vtkImageData array into the core fitter's input
 *
 * vtkRBFOctreeFitter, `rbf fit` and the benchmarks hand images to rbf::fitOctree through
 * this class, so they agree on where the samples are and how they are read:
 *
 * - position: the world position of the extent's first index (origin + spacing * extent
 *   minimum, so a sub-extent lands at its true bounds), the spacing, and the direction
 *   matrix, which must be the identity (the octree format stores origin and spacing only:
 *   an oriented image is refused with a message, not fitted in the wrong place);
 * - values: one component of a point-data array (the chosen Component; a component beyond
 *   the array's is refused), read in place for plain arrays of the types
 *   vtkRBFOctreeFitter::ScalarKindFor knows, else copied to float64 (bit arrays, implicit
 *   or structure-of-arrays layouts).
 *
 * The input points into the array (or the copy this object keeps): keep both alive while
 * fitting.
 */
#pragma once

#include "RBFVolumeFiltersModule.h" // for export macro

#include "rbf/Fit.h"

#include "vtkSmartPointer.h"

#include <string>

class vtkDataArray;
class vtkImageData;

namespace rbfvtk
{

class RBFVOLUMEFILTERS_EXPORT ImageInput
{
public:
  /**
   * Describe component of array (point data of image; null: the image's active point
   * scalars) as the fit's input. False with a message naming the problem in *err (no
   * scalars, an empty image, a tuple count other than the point count, a component out of
   * range, a direction other than the identity).
   */
  bool Set(vtkImageData* image, vtkDataArray* array, int component, std::string* err);

  /// The fit's input (valid after a successful Set()).
  const rbf::FitInput& Get() const { return this->Input; }

  /// True when Set() copied the values (their memory layout or type is not read in place).
  bool IsCopy() const { return this->Copy != nullptr; }

private:
  rbf::FitInput Input;
  vtkSmartPointer<vtkDataArray> Copy;
};

} // namespace rbfvtk
