// SPDX-License-Identifier: BSD-3-Clause
// The benchmarks' volume input (RenderBenchmark, QualityBenchmark): a .vti with point
// scalars, and the paper's z resampling of the UNC head.
#pragma once

#include <vtkDataArray.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkSmartPointer.h>
#include <vtkUnsignedShortArray.h>
#include <vtkXMLImageDataReader.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <unistd.h>

namespace rbfbench
{

/// The image of a .vti file, or null when it is unreadable or has no point scalars.
inline vtkSmartPointer<vtkImageData> loadVti(const std::string& path)
{
  if (access(path.c_str(), R_OK) != 0)
    return nullptr;
  vtkNew<vtkXMLImageDataReader> r;
  r->SetFileName(path.c_str());
  r->Update();
  if (!r->GetOutput()->GetPointData()->GetScalars())
    return nullptr;
  auto img = vtkSmartPointer<vtkImageData>::New();
  img->ShallowCopy(r->GetOutput());
  return img;
}

/// The paper's preparation of the UNC head: slices linearly interpolated to nz, spacing kept
/// consistent with the original extent.
inline vtkSmartPointer<vtkImageData> resampleZ(vtkImageData* in, int nz)
{
  int d[3];
  in->GetDimensions(d);
  double sp[3];
  in->GetSpacing(sp);
  vtkDataArray* a = in->GetPointData()->GetScalars();
  auto out = vtkSmartPointer<vtkImageData>::New();
  out->SetDimensions(d[0], d[1], nz);
  out->SetOrigin(in->GetOrigin());
  out->SetSpacing(sp[0], sp[1], sp[2] * (d[2] - 1) / double(nz - 1));
  vtkNew<vtkUnsignedShortArray> o;
  o->SetName("scalars");
  const size_t slice = size_t(d[0]) * d[1];
  o->SetNumberOfTuples(vtkIdType(slice * nz));
  for (int z = 0; z < nz; ++z)
  {
    double t = z * (d[2] - 1.0) / (nz - 1.0);
    int z0 = std::min(int(t), d[2] - 2);
    double f = t - z0;
    for (size_t i = 0; i < slice; ++i)
      o->SetValue(vtkIdType(slice * z + i),
        static_cast<unsigned short>(std::lround((1 - f) * a->GetComponent(vtkIdType(slice * z0 + i), 0) +
          f * a->GetComponent(vtkIdType(slice * (z0 + 1) + i), 0))));
  }
  out->GetPointData()->SetScalars(o);
  return out;
}

} // namespace rbfbench
