// SPDX-License-Identifier: BSD-3-Clause
/**
 * @file   RBFBlendSetting.h
 * @brief  The one validating setter behind every SetBlend of the VTK classes.
 *
 * The fitter, the sampler and the mapper take the blend count as an int (1, 4 or 8,
 * rbf::Blend); anything else is an error that leaves the setting as it was, never a silent
 * coercion.
 */
#ifndef RBFBlendSetting_h
#define RBFBlendSetting_h

#include "rbf/Blend.h"

#include "vtkObject.h"
#include "vtkSetGet.h"

namespace rbfvtk
{
/// Store n in blend (and mark self modified when it changes) if n is 1, 4 or 8; else report
/// an error on self and keep blend.
inline void SetBlendChecked(vtkObject* self, int n, int& blend)
{
  if (!rbf::blendFromInt(n, nullptr))
  {
    vtkErrorWithObjectMacro(self, "Blend must be 1, 4 or 8, not " << n << "; it stays " << blend);
    return;
  }
  if (n != blend)
  {
    blend = n;
    self->Modified();
  }
}
} // namespace rbfvtk

#endif
