// SPDX-License-Identifier: BSD-3-Clause
// rbfvtk::ImageInput, the one vtkImageData -> rbf::FitInput conversion: an image whose
// extent does not start at 0 fits to an octree at its true world bounds (the fitter filter
// and the reconstruction agree with the samples there), the chosen component of a
// multi-component array is the one fitted, non-plain arrays are copied, and an oriented
// image, a missing component or an empty image are refused with a message.
#include "Check.h"

#include "RBFImageInput.h"
#include "vtkRBFOctreeConverter.h"
#include "vtkRBFOctreeFitter.h"

#include "rbf/Evaluate.h"
#include "rbf/Octree.h"

#include "vtkFloatArray.h"
#include "vtkHyperTreeGrid.h"
#include "vtkImageData.h"
#include "vtkMatrix3x3.h"
#include "vtkNew.h"
#include "vtkPointData.h"
#include "vtkSOADataArrayTemplate.h"

#include <cmath>
#include <cstdio>
#include <string>

namespace
{
const int kExtent[6] = { 5, 20, -3, 12, 2, 13 };
const double kOrigin[3] = { 1.0, -2.0, 3.0 };
const double kSpacing[3] = { 0.5, 1.0, 2.0 };

double field(const double w[3])
{
  // A smooth blob centred in the sub-extent's world box.
  const double c[3] = { 7.25, 2.5, 18.0 };
  double r2 = 0;
  for (int a = 0; a < 3; ++a)
  {
    r2 += (w[a] - c[a]) * (w[a] - c[a]) / ((a == 2 ? 6.0 : 3.0) * (a == 2 ? 6.0 : 3.0));
  }
  return 100.0 * std::exp(-0.5 * r2);
}

vtkNew<vtkImageData> subExtentImage(int components)
{
  vtkNew<vtkImageData> img;
  img->SetExtent(const_cast<int*>(kExtent));
  img->SetOrigin(kOrigin[0], kOrigin[1], kOrigin[2]);
  img->SetSpacing(kSpacing[0], kSpacing[1], kSpacing[2]);
  vtkNew<vtkFloatArray> a;
  a->SetName("f");
  a->SetNumberOfComponents(components);
  a->SetNumberOfTuples(img->GetNumberOfPoints());
  for (vtkIdType id = 0; id < img->GetNumberOfPoints(); ++id)
  {
    double w[3];
    img->GetPoint(id, w);
    for (int c = 0; c < components; ++c)
    {
      // Component 1 carries the field; the others are decoys.
      a->SetComponent(id, c, c == 1 || components == 1 ? field(w) : 1000.0 + c);
    }
  }
  img->GetPointData()->SetScalars(a);
  return img;
}
}

int main()
{
  // The conversion itself.
  {
    vtkNew<vtkImageData> img = subExtentImage(3);
    rbfvtk::ImageInput in;
    std::string err;
    RBF_CHECK(in.Set(img, nullptr, 1, &err));
    const rbf::FitInput& f = in.Get();
    for (int a = 0; a < 3; ++a)
    {
      RBF_CHECK(f.dims[a] == kExtent[2 * a + 1] - kExtent[2 * a] + 1);
      RBF_CHECK_NEAR(f.origin[a], kOrigin[a] + kSpacing[a] * kExtent[2 * a], 0.0);
      RBF_CHECK_NEAR(f.spacing[a], kSpacing[a], 0.0);
    }
    RBF_CHECK(f.kind == rbf::ScalarKind::Float32 && f.components == 3 && f.component == 1);
    RBF_CHECK(!in.IsCopy());

    RBF_CHECK(!in.Set(img, nullptr, 3, &err) && err.find("component 3 requested") == 0);
    vtkNew<vtkMatrix3x3> rot;
    rot->SetElement(0, 0, 0.0);
    rot->SetElement(0, 1, -1.0);
    rot->SetElement(1, 0, 1.0);
    rot->SetElement(1, 1, 0.0);
    img->SetDirectionMatrix(rot);
    RBF_CHECK(!in.Set(img, nullptr, 1, &err) && err.find("direction matrix") != std::string::npos);
    vtkNew<vtkImageData> empty;
    RBF_CHECK(!in.Set(empty, nullptr, 0, &err) && err.find("empty") != std::string::npos);

    // A structure-of-arrays array is copied: the chosen component, as float64.
    vtkNew<vtkImageData> img2 = subExtentImage(1);
    vtkNew<vtkSOADataArrayTemplate<float>> soa;
    soa->SetNumberOfComponents(2);
    soa->SetNumberOfTuples(img2->GetNumberOfPoints());
    vtkDataArray* plain = img2->GetPointData()->GetScalars();
    for (vtkIdType i = 0; i < img2->GetNumberOfPoints(); ++i)
    {
      soa->SetComponent(i, 0, -1.0);
      soa->SetComponent(i, 1, plain->GetComponent(i, 0));
    }
    RBF_CHECK(in.Set(img2, soa, 1, &err) && in.IsCopy());
    RBF_CHECK(in.Get().kind == rbf::ScalarKind::Float64 && in.Get().components == 1);
    RBF_CHECK_NEAR(static_cast<const double*>(in.Get().data)[7], plain->GetComponent(7, 0), 0.0);
  }

  // The fitter filter places the octree at the sub-extent's bounds, and its reconstruction
  // matches the samples there.
  {
    vtkNew<vtkImageData> img = subExtentImage(3);
    vtkNew<vtkRBFOctreeFitter> fitter;
    fitter->SetInputData(img);
    fitter->SetComponent(1);
    fitter->SetThreshold(0.01);
    fitter->Update();
    auto* htg = vtkHyperTreeGrid::SafeDownCast(fitter->GetOutputDataObject(0));
    rbf::Octree tree;
    std::string err;
    RBF_CHECK(htg && vtkRBFOctreeConverter::FromHyperTreeGrid(htg, tree, &err));
    double b[6];
    tree.worldBounds(b);
    for (int a = 0; a < 3; ++a)
    {
      RBF_CHECK_NEAR(b[2 * a], kOrigin[a] + kSpacing[a] * kExtent[2 * a], 1e-9);
      RBF_CHECK_NEAR(b[2 * a + 1], kOrigin[a] + kSpacing[a] * kExtent[2 * a + 1], 1e-9);
    }
    RBF_CHECK(tree.info.valueMax > 50.0 && tree.info.valueMax <= 100.0);
    const rbf::OctreeView view = tree.view();
    double worst = 0.0;
    for (vtkIdType id = 0; id < img->GetNumberOfPoints(); id += 7)
    {
      double w[3], u[3];
      img->GetPoint(id, w);
      tree.worldToOctree(w, u);
      const float v = rbf::evaluate(view,
        rbf::make_vec3(float(u[0]), float(u[1]), float(u[2])), rbf::MaxLevels, 8, nullptr);
      worst = std::max(worst, std::fabs(v - field(w)));
    }
    std::printf("sub-extent fit: bounds %.2f..%.2f %.2f..%.2f %.2f..%.2f, max |error| %.3f\n",
      b[0], b[1], b[2], b[3], b[4], b[5], worst);
    RBF_CHECK(worst < 10.0); // placed anywhere else the blob misses its samples by ~100
  }
  if (rbftest::failures())
  {
    std::fprintf(stderr, "%d failures\n", rbftest::failures());
    return 1;
  }
  return 0;
}
