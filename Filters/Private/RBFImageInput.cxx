// SPDX-License-Identifier: BSD-3-Clause
#include "RBFImageInput.h"

#include "vtkRBFOctreeFitter.h"

#include "vtkDataArray.h"
#include "vtkDoubleArray.h"
#include "vtkImageData.h"
#include "vtkMatrix3x3.h"
#include "vtkPointData.h"

namespace rbfvtk
{

namespace
{
bool isIdentity(vtkMatrix3x3* m)
{
  if (!m)
  {
    return true;
  }
  for (int r = 0; r < 3; ++r)
  {
    for (int c = 0; c < 3; ++c)
    {
      if (m->GetElement(r, c) != (r == c ? 1.0 : 0.0))
      {
        return false;
      }
    }
  }
  return true;
}

std::string arrayName(vtkDataArray* a)
{
  return a->GetName() ? a->GetName() : "(unnamed)";
}
}

bool ImageInput::Set(vtkImageData* image, vtkDataArray* array, int component, std::string* err)
{
  this->Input = rbf::FitInput();
  this->Copy = nullptr;
  if (!image)
  {
    *err = "no input image";
    return false;
  }
  int dims[3];
  image->GetDimensions(dims);
  if (dims[0] < 1 || dims[1] < 1 || dims[2] < 1 || image->GetNumberOfPoints() < 1)
  {
    *err = "the input image is empty";
    return false;
  }
  if (!array)
  {
    array = image->GetPointData()->GetScalars();
  }
  if (!array)
  {
    *err = "the input image has no point scalars to fit";
    return false;
  }
  if (array->GetNumberOfTuples() != image->GetNumberOfPoints())
  {
    *err = "array " + arrayName(array) + " has " + std::to_string(array->GetNumberOfTuples()) +
      " tuples for " + std::to_string(image->GetNumberOfPoints()) + " points";
    return false;
  }
  if (component < 0 || component >= array->GetNumberOfComponents())
  {
    *err = "component " + std::to_string(component) + " requested, array " + arrayName(array) +
      " has " + std::to_string(array->GetNumberOfComponents());
    return false;
  }
  if (!isIdentity(image->GetDirectionMatrix()))
  {
    *err = "the image's direction matrix is not the identity; an RBF octree stores an origin "
           "and a spacing only, so resample the image to an axis-aligned grid first (e.g. "
           "vtkImageReslice)";
    return false;
  }
  double origin[3], spacing[3];
  int extent[6];
  image->GetOrigin(origin);
  image->GetSpacing(spacing);
  image->GetExtent(extent);
  for (int a = 0; a < 3; ++a)
  {
    this->Input.dims[a] = dims[a];
    // World position of the first sample: the octree's index 0.
    this->Input.origin[a] = origin[a] + spacing[a] * extent[2 * a];
    this->Input.spacing[a] = spacing[a];
  }
  rbf::ScalarKind kind;
  if (vtkRBFOctreeFitter::ScalarKindFor(array->GetDataType(), &kind) &&
    array->HasStandardMemoryLayout())
  {
    this->Input.data = array->GetVoidPointer(0);
    this->Input.kind = kind;
    this->Input.components = array->GetNumberOfComponents();
    this->Input.component = component;
    return true;
  }
  auto copy = vtkSmartPointer<vtkDoubleArray>::New();
  copy->SetNumberOfTuples(array->GetNumberOfTuples());
  for (vtkIdType i = 0; i < array->GetNumberOfTuples(); ++i)
  {
    copy->SetValue(i, array->GetComponent(i, component));
  }
  this->Copy = copy;
  this->Input.data = copy->GetPointer(0);
  this->Input.kind = rbf::ScalarKind::Float64;
  return true;
}

} // namespace rbfvtk
