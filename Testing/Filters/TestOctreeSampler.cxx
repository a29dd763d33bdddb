// SPDX-License-Identifier: BSD-3-Clause
// vtkRBFOctreeSampler against the float64 brute-force reference of Testing/Core/HandBuilt.h
// (which shares no code with rbf::evaluate): a hand-built multi-level octree with a
// non-trivial geometry (origin, anisotropic and one negative spacing), sampled at the source
// geometry and at other dimensions, for every blend mode and several levels of detail; the
// output geometry against the source's; abort, and bad parameters.
#include "Check.h"
#include "ErrorObserver.h"
#include "HandBuilt.h"

#include "vtkRBFOctreeConverter.h"
#include "vtkRBFOctreeReader.h"
#include "vtkRBFOctreeSampler.h"
#include "vtkRBFOctreeWriter.h"

#include "vtkCommand.h"
#include "vtkDataArray.h"
#include "vtkFloatArray.h"
#include "vtkHyperTreeGrid.h"
#include "vtkHyperTreeGridAlgorithm.h"
#include "vtkImageData.h"
#include "vtkImageShiftScale.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkNew.h"
#include "vtkObjectFactory.h"
#include "vtkPointData.h"
#include "vtkStreamingDemandDrivenPipeline.h"

#include "rbf/Bounds.h"

#include <cstdio>
#include <cstring>
#include <string>

// An HTG pass-through that, like most HTG filters, does not forward the SOURCE_GEOMETRY key:
// the sampler must then find the geometry by itself.
class PassHTG : public vtkHyperTreeGridAlgorithm
{
public:
  static PassHTG* New();
  vtkTypeMacro(PassHTG, vtkHyperTreeGridAlgorithm);

protected:
  PassHTG() { this->AppropriateOutput = true; }
  int ProcessTrees(vtkHyperTreeGrid* in, vtkDataObject* out) override
  {
    out->ShallowCopy(in);
    return 1;
  }
};
vtkStandardNewMacro(PassHTG);

namespace
{

class AbortAtHalf : public vtkCommand
{
public:
  static AbortAtHalf* New() { return new AbortAtHalf; }
  void Execute(vtkObject* caller, unsigned long, void* data) override
  {
    double p = *static_cast<double*>(data);
    ++this->Calls;
    if (p >= 0.5 && p < 1.0)
      static_cast<vtkAlgorithm*>(caller)->SetAbortExecute(1);
  }
  int Calls = 0;
};

// World position of output sample (i, j, k) and the octree coordinate the documented
// mapping gives: index = (world - origin) / spacing of the source, u = (index + 0.5) / N.
void expectedU(const rbf::Octree& t, const double world[3], double u[3])
{
  for (int a = 0; a < 3; ++a)
    u[a] = ((world[a] - t.info.origin[a]) / t.info.spacing[a] + 0.5) / t.cubeSide();
}

double compare(vtkImageData* img, const rbf::Octree& t, int maxLevel, int blend, long* count)
{
  vtkDataArray* s = img->GetPointData()->GetScalars();
  if (!s || !vtkFloatArray::SafeDownCast(s) || std::strcmp(s->GetName(), "scalars") != 0)
    return 1e30;
  int d[3];
  img->GetDimensions(d);
  double worst = 0;
  for (int k = 0; k < d[2]; ++k)
    for (int j = 0; j < d[1]; ++j)
      for (int i = 0; i < d[0]; ++i)
      {
        double w[3], u[3];
        int ijk[3] = { i, j, k };
        img->GetPoint(img->ComputePointId(ijk), w);
        expectedU(t, w, u);
        // The sampler evaluates at float coordinates: compare at the same (rounded) point,
        // so the check is on the value, not on the 1e-8 float rounding of the position.
        for (int a = 0; a < 3; ++a)
          u[a] = static_cast<float>(u[a]);
        double truth = rbftest::referenceValue(t, u, maxLevel, blend);
        double got = s->GetComponent(img->ComputePointId(ijk), 0);
        worst = std::max(worst, std::fabs(got - truth) / std::max(1.0, std::fabs(truth)));
        ++*count;
      }
  return worst;
}

} // namespace

int main(int argc, char* argv[])
{
  const std::string tmp = argc > 1 ? argv[1] : ".";
  rbf::Octree t = rbftest::randomTree(/*levels*/ 5, /*seed*/ 9, /*p*/ 0.5);
  t.info.dims[0] = 27;
  t.info.dims[1] = 32;
  t.info.dims[2] = 14;
  t.info.origin[0] = 10.0;
  t.info.origin[1] = -2.0;
  t.info.origin[2] = 5.0;
  t.info.spacing[0] = 0.5;
  t.info.spacing[1] = 1.5;
  t.info.spacing[2] = -2.0; // slices stored top-down
  rbf::computeConservativeBounds(t);
  vtkNew<vtkHyperTreeGrid> htg;
  RBF_CHECK(vtkRBFOctreeConverter::ToHyperTreeGrid(t, htg));

  vtkNew<vtkRBFOctreeSampler> sampler;
  sampler->SetInputData(htg);

  // 1. Source geometry: the same world points as the input samples.
  sampler->Update();
  vtkImageData* img = sampler->GetOutput();
  {
    int d[3];
    img->GetDimensions(d);
    RBF_CHECK(d[0] == 27 && d[1] == 32 && d[2] == 14);
    double* o = img->GetOrigin();
    double* sp = img->GetSpacing();
    RBF_CHECK(o[0] == 10.0 && o[1] == -2.0 && o[2] == 5.0 - 2.0 * 13);
    RBF_CHECK(sp[0] == 0.5 && sp[1] == 1.5 && sp[2] == 2.0);
    // Source sample (i, j, k) sits at u = (i + 0.5) / N exactly.
    double w[3], u[3];
    int ijk[3] = { 3, 7, 13 };
    img->GetPoint(img->ComputePointId(ijk), w);
    expectedU(t, w, u);
    RBF_CHECK_NEAR(u[0], 3.5 / 32, 1e-12);
    RBF_CHECK_NEAR(u[1], 7.5 / 32, 1e-12);
    RBF_CHECK_NEAR(u[2], 0.5 / 32, 1e-12); // k = 13 of the output is source slice 0
  }

  // 2. Values against the float64 reference, every blend mode, several levels of detail,
  //    source geometry and resampled.
  double worstAll = 0;
  long count = 0;
  const int dimsList[3][3] = { { 0, 0, 0 }, { 17, 9, 23 }, { 1, 40, 5 } };
  for (const auto& dims : dimsList)
    for (int blend : { 1, 4, 8 })
      for (int level : { -1, 0, 2, 4 })
      {
        sampler->SetDimensions(dims[0], dims[1], dims[2]);
        sampler->SetBlend(blend);
        sampler->SetMaximumLevel(level);
        sampler->Update();
        img = sampler->GetOutput();
        int d[3];
        img->GetDimensions(d);
        if (dims[0] > 0)
          RBF_CHECK(d[0] == dims[0] && d[1] == dims[1] && d[2] == dims[2]);
        double worst = compare(img, t, level < 0 ? 99 : level, blend, &count);
        worstAll = std::max(worstAll, worst);
        if (worst > 1e-6)
          std::fprintf(stderr, "dims %d %d %d blend %d level %d: relative deviation %.3g\n", d[0],
            d[1], d[2], blend, level, worst);
        RBF_CHECK(worst <= 1e-6);
      }
  std::printf("sampler vs float64 reference: %ld samples, max relative deviation %.3g\n", count,
    worstAll);

  // 3. Resampled output covers the source's world bounds exactly.
  {
    sampler->SetDimensions(17, 9, 23);
    sampler->Update();
    double b[6], src[6];
    sampler->GetOutput()->GetBounds(b);
    t.worldBounds(src);
    for (int i = 0; i < 6; ++i)
      RBF_CHECK_NEAR(b[i], src[i], 1e-9);
  }

  // 4. In a pipeline (reader -> sampler -> image filter), the whole extent is known before
  //    the data exists: from the reader's SOURCE_GEOMETRY key, and, behind an HTG filter that
  //    drops the key, by the sampler updating its producer. Values equal the direct result.
  {
    sampler->SetDimensions(0, 0, 0);
    sampler->SetBlend(8);
    sampler->SetMaximumLevel(-1);
    sampler->Update();
    vtkNew<vtkImageData> direct;
    direct->DeepCopy(sampler->GetOutput());
    const std::string file = tmp + "/sampler-pipeline.rbf";
    vtkNew<vtkRBFOctreeWriter> w;
    w->SetInputData(htg);
    w->SetFileName(file.c_str());
    RBF_CHECK(w->Write() == 1);
    for (int behindFilter = 0; behindFilter < 2; ++behindFilter)
    {
      vtkNew<vtkRBFOctreeReader> r;
      r->SetFileName(file.c_str());
      vtkNew<PassHTG> pass;
      pass->SetInputConnection(r->GetOutputPort());
      vtkNew<vtkRBFOctreeSampler> s;
      s->SetInputConnection(behindFilter ? pass->GetOutputPort() : r->GetOutputPort());
      vtkNew<vtkImageShiftScale> scale;
      scale->SetInputConnection(s->GetOutputPort());
      scale->SetScale(2.0);
      scale->SetOutputScalarTypeToFloat();
      scale->UpdateInformation();
      int* we = scale->GetOutputInformation(0)->Get(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT());
      RBF_CHECK(we && we[1] == 26 && we[3] == 31 && we[5] == 13);
      // The reader announces the geometry; the pass-through filter does not forward it.
      RBF_CHECK(s->GetInputInformation(0, 0)->Has(vtkRBFOctreeConverter::SOURCE_GEOMETRY()) == !behindFilter);
      scale->Update();
      vtkDataArray* a = scale->GetOutput()->GetPointData()->GetScalars();
      vtkDataArray* b = direct->GetPointData()->GetScalars();
      bool same = a && b && a->GetNumberOfTuples() == b->GetNumberOfTuples();
      for (vtkIdType i = 0; same && i < a->GetNumberOfTuples(); ++i)
        same = a->GetTuple1(i) == 2.0 * b->GetTuple1(i);
      std::printf("pipeline%s: whole extent %d %d %d, values %s\n", behindFilter ? " behind an HTG filter" : "",
        we ? we[1] + 1 : -1, we ? we[3] + 1 : -1, we ? we[5] + 1 : -1, same ? "equal" : "DIFFER");
      RBF_CHECK(same);
    }
    std::remove(file.c_str());
  }

  // 5. Abort half way: an empty output, no crash; progress was reported.
  {
    vtkNew<vtkRBFOctreeSampler> s;
    vtkNew<AbortAtHalf> abortCb;
    s->SetInputData(htg);
    s->SetDimensions(64, 64, 64);
    s->AddObserver(vtkCommand::ProgressEvent, abortCb);
    s->Update();
    vtkImageData* o = s->GetOutput();
    std::printf("abort: %d progress calls, output has %lld points\n", abortCb->Calls,
      static_cast<long long>(o->GetNumberOfPoints()));
    RBF_CHECK(abortCb->Calls >= 2);
    RBF_CHECK(o->GetPointData()->GetScalars() == nullptr);
    // The filter is reusable once the application clears the flag (VTK 9.1's executive
    // clears it itself; 9.3's abort protocol, in ParaView 5.11's VTK, leaves it to the caller).
    s->RemoveAllObservers();
    s->SetAbortExecute(0);
    s->Modified();
    s->Update();
    RBF_CHECK(s->GetOutput()->GetNumberOfPoints() == 64 * 64 * 64);
    RBF_CHECK(s->GetOutput()->GetPointData()->GetScalars() != nullptr);
  }

  // 6. Bad parameters and bad input: an error, an empty output.
  {
    vtkNew<ErrorObserver> errors;
    vtkNew<vtkRBFOctreeSampler> s;
    s->AddObserver(vtkCommand::ErrorEvent, errors);
    s->SetInputData(htg);
    // A bad blend is refused when set and the setting stays valid (the typed 1/4/8 setting):
    // the sampler still samples, with the blend it had.
    s->SetBlend(3);
    std::printf("blend 3 -> %s\n", errors->Last.c_str());
    RBF_CHECK(errors->Count == 1);
    RBF_CHECK(s->GetBlend() == 8);
    s->Update();
    RBF_CHECK(errors->Count == 1);
    RBF_CHECK(s->GetOutput()->GetNumberOfPoints() > 0);
    errors->Reset();
    vtkNew<vtkHyperTreeGrid> empty;
    s->SetBlend(8);
    s->SetInputData(empty);
    s->Update();
    std::printf("empty grid -> %s\n", errors->Last.c_str());
    RBF_CHECK(errors->Count >= 1);
    RBF_CHECK(s->GetOutput()->GetNumberOfPoints() == 0);
  }
  return RBF_TEST_RESULT();
}
