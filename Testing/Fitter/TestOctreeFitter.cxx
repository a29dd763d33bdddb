// SPDX-License-Identifier: BSD-3-Clause
// vtkRBFOctreeFitter against independent truths: every VTK scalar type holding the same
// values gives the same octree; the reported RMS/max equal the errors recomputed here from
// the output grid (FromHyperTreeGrid + the evaluator at each input point's world position,
// so origin, spacing and extent are honoured); array and component selection; errors for
// NaN, Inf, empty input and cell data; progress per level and abort with empty output;
// the max-error bound on real volumes in Data/ (skipped when absent).
#include "Check.h"
#include "ExpatWorkaround.h"

#include "vtkRBFOctreeConverter.h"
#include "vtkRBFOctreeFitter.h"

#include "rbf/Evaluate.h"
#include "rbf/FileFormat.h"
#include "rbf/Octree.h"

#include <vtkAbstractArray.h>
#include <vtkCallbackCommand.h>
#include <vtkCellData.h>
#include <vtkCharArray.h>
#include <vtkCommand.h>
#include <vtkDoubleArray.h>
#include <vtkExecutive.h>
#include <vtkFloatArray.h>
#include <vtkFieldData.h>
#include <vtkHyperTreeGrid.h>
#include <vtkIdTypeArray.h>
#include <vtkImageData.h>
#include <vtkIntArray.h>
#include <vtkLongArray.h>
#include <vtkLongLongArray.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkCellData.h>
#include <vtkShortArray.h>
#include <vtkSignedCharArray.h>
#include <vtkSmartPointer.h>
#include <vtkUnsignedCharArray.h>
#include <vtkUnsignedIntArray.h>
#include <vtkUnsignedLongArray.h>
#include <vtkUnsignedLongLongArray.h>
#include <vtkUnsignedShortArray.h>
#include <vtkXMLImageDataReader.h>

#include <cmath>
#include <cstring>
#include <string>
#include <unistd.h>
#include <vector>

namespace
{

struct Errors : public vtkCommand
{
  static Errors* New() { return new Errors; }
  void Execute(vtkObject*, unsigned long event, void* data) override
  {
    if (event == vtkCommand::ErrorEvent)
    {
      ++count;
      last += data ? static_cast<const char*>(data) : "";
    }
  }
  int count = 0;
  std::string last;
};

/// 2 blobs on a 23x17x12 image, integer values 0..120.
std::vector<double> field(const int dims[3])
{
  std::vector<double> v;
  for (int z = 0; z < dims[2]; ++z)
    for (int y = 0; y < dims[1]; ++y)
      for (int x = 0; x < dims[0]; ++x)
      {
        double a = (x - 7.0) / 4.0, b = (y - 8.0) / 3.0, c = (z - 5.0) / 2.5;
        double d = (x - 16.0) / 3.0, e = (y - 4.0) / 5.0, f = (z - 8.0) / 2.0;
        v.push_back(std::round(100 * std::exp(-0.5 * (a * a + b * b + c * c)) +
          60 * std::exp(-0.5 * (d * d + e * e + f * f)) + 3));
      }
  return v;
}

vtkSmartPointer<vtkImageData> image(const int dims[3], vtkDataArray* a)
{
  auto img = vtkSmartPointer<vtkImageData>::New();
  // A non-zero extent start, origin and anisotropic spacing: world = origin + spacing * ijk.
  img->SetExtent(2, 2 + dims[0] - 1, -3, -3 + dims[1] - 1, 5, 5 + dims[2] - 1);
  img->SetOrigin(10.0, -5.0, 3.0);
  img->SetSpacing(0.5, 2.0, 1.5);
  img->GetPointData()->SetScalars(a);
  return img;
}

/// RMS / max (% of range) of the output grid against the image's array, evaluated at each
/// input point's world position.
bool independent(vtkHyperTreeGrid* htg, vtkImageData* img, vtkDataArray* a, int comp, int blend,
  double& rmsPct, double& maxPct, rbf::Octree& tree)
{
  std::string err;
  if (!vtkRBFOctreeConverter::FromHyperTreeGrid(htg, tree, &err))
  {
    std::fprintf(stderr, "FromHyperTreeGrid: %s\n", err.c_str());
    return false;
  }
  const rbf::OctreeView view = tree.view();
  double lo = 1e300, hi = -1e300, sse = 0, mx = 0;
  for (vtkIdType i = 0; i < img->GetNumberOfPoints(); ++i)
  {
    lo = std::min(lo, a->GetComponent(i, comp));
    hi = std::max(hi, a->GetComponent(i, comp));
  }
  for (vtkIdType i = 0; i < img->GetNumberOfPoints(); ++i)
  {
    double w[3], u[3];
    img->GetPoint(i, w);
    tree.worldToOctree(w, u);
    float f = rbf::evaluate(view, rbf::make_vec3(static_cast<float>(u[0]), static_cast<float>(u[1]),
      static_cast<float>(u[2])), 99, blend, nullptr);
    double e = f - a->GetComponent(i, comp);
    sse += e * e;
    mx = std::max(mx, std::fabs(e));
  }
  rmsPct = 100 * std::sqrt(sse / img->GetNumberOfPoints()) / (hi - lo);
  maxPct = 100 * mx / (hi - lo);
  return true;
}

} // namespace

int main(int, char**)
{
  const int dims[3] = { 23, 17, 12 };
  const std::vector<double> values = field(dims);
  const vtkIdType n = static_cast<vtkIdType>(values.size());

  // 1. Every scalar type: the same octree, and the reported errors are the evaluator's.
  std::vector<vtkSmartPointer<vtkDataArray>> arrays = { vtkSmartPointer<vtkCharArray>::New(),
    vtkSmartPointer<vtkSignedCharArray>::New(), vtkSmartPointer<vtkUnsignedCharArray>::New(),
    vtkSmartPointer<vtkShortArray>::New(), vtkSmartPointer<vtkUnsignedShortArray>::New(),
    vtkSmartPointer<vtkIntArray>::New(), vtkSmartPointer<vtkUnsignedIntArray>::New(),
    vtkSmartPointer<vtkLongArray>::New(), vtkSmartPointer<vtkUnsignedLongArray>::New(),
    vtkSmartPointer<vtkLongLongArray>::New(), vtkSmartPointer<vtkUnsignedLongLongArray>::New(),
    vtkSmartPointer<vtkIdTypeArray>::New(), vtkSmartPointer<vtkFloatArray>::New(),
    vtkSmartPointer<vtkDoubleArray>::New() };
  std::vector<rbf::PackedNode> reference;
  for (auto& a : arrays)
  {
    a->SetName("f");
    a->SetNumberOfTuples(n);
    for (vtkIdType i = 0; i < n; ++i)
      a->SetComponent(i, 0, values[i]);
    vtkSmartPointer<vtkImageData> img = image(dims, a);
    vtkNew<vtkRBFOctreeFitter> fit;
    fit->SetInputData(img);
    fit->SetThresholdModeToGlobalRMS();
    fit->SetThreshold(0.03);
    fit->Update();
    vtkHyperTreeGrid* htg = vtkHyperTreeGrid::SafeDownCast(fit->GetOutputDataObject(0));
    RBF_CHECK(htg != nullptr);
    if (!htg)
      continue;
    double rms, mx;
    rbf::Octree t;
    RBF_CHECK(independent(htg, img, a, 0, 8, rms, mx, t));
    RBF_CHECK(fit->GetNumberOfRBFs() == static_cast<vtkIdType>(t.nodes.size()));
    RBF_CHECK(fit->GetNumberOfLevels() == t.levels());
    // Bytes: the .rbf file of the fit, compact nodes by default (12 bytes and a child bit a
    // node after the 576-byte header), then the skip-grid section the fit carries (field
    // data RBFSkipGrid: the section's bytes).
    RBF_CHECK(t.info.encoding == rbf::NodeEncoding::Compact);
    vtkAbstractArray* grid = htg->GetFieldData()->GetAbstractArray("RBFSkipGrid");
    RBF_CHECK(grid != nullptr);
    const vtkTypeInt64 gridBytes = grid ? grid->GetNumberOfValues() : 0;
    RBF_CHECK(gridBytes > 44); // the section's frame and some payload
    RBF_CHECK(fit->GetBytes() == static_cast<vtkTypeInt64>(rbf::fileSizeFor(t)) + gridBytes);
    RBF_CHECK(fit->GetBytes() - gridBytes < 576 + 13 * fit->GetNumberOfRBFs());
    RBF_CHECK_NEAR(fit->GetRMSErrorPercent(), rms, 1e-6);
    RBF_CHECK_NEAR(fit->GetMaxErrorPercent(), mx, 1e-5);
    RBF_CHECK(fit->GetRMSErrorPercent() <= 3.0);
    RBF_CHECK_NEAR(t.info.origin[0], 11.0, 1e-12); // 10 + 0.5 * 2
    RBF_CHECK_NEAR(t.info.origin[1], -11.0, 1e-12); // -5 + 2 * -3
    RBF_CHECK_NEAR(t.info.spacing[2], 1.5, 1e-12);
    if (reference.empty())
    {
      reference = t.nodes;
      std::printf("%s: %lld RBFs, %d levels, RMS %.4f%%, max %.4f%%\n", a->GetClassName(),
        static_cast<long long>(fit->GetNumberOfRBFs()), fit->GetNumberOfLevels(),
        fit->GetRMSErrorPercent(), fit->GetMaxErrorPercent());
    }
    else
      RBF_CHECK(reference.size() == t.nodes.size() &&
        std::memcmp(reference.data(), t.nodes.data(), 32 * reference.size()) == 0);
  }

  // 2. Array and component selection: component 2 of a 3-component second array equals a
  //    1-component array of the same values.
  {
    vtkNew<vtkFloatArray> decoy, three;
    decoy->SetName("decoy");
    three->SetName("three");
    three->SetNumberOfComponents(3);
    decoy->SetNumberOfTuples(n);
    three->SetNumberOfTuples(n);
    for (vtkIdType i = 0; i < n; ++i)
    {
      decoy->SetValue(i, static_cast<float>(i % 7));
      three->SetComponent(i, 0, -1);
      three->SetComponent(i, 1, 1000);
      three->SetComponent(i, 2, values[i]);
    }
    vtkSmartPointer<vtkImageData> img = image(dims, decoy);
    img->GetPointData()->AddArray(three);
    vtkNew<vtkRBFOctreeFitter> fit;
    fit->SetInputData(img);
    fit->SetThresholdModeToGlobalRMS();
    fit->SetThreshold(0.03);
    fit->SetInputArrayToProcess(0, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS, "three");
    fit->SetComponent(2);
    fit->Update();
    rbf::Octree t;
    std::string err;
    RBF_CHECK(vtkRBFOctreeConverter::FromHyperTreeGrid(
      vtkHyperTreeGrid::SafeDownCast(fit->GetOutputDataObject(0)), t, &err));
    RBF_CHECK(reference.size() == t.nodes.size() &&
      std::memcmp(reference.data(), t.nodes.data(), 32 * reference.size()) == 0);
    // MemoryMode changes only time and peak memory: the same nodes without the float
    // reconstruction of the volume.
    RBF_CHECK(fit->GetMemoryMode() == vtkRBFOctreeFitter::MEMORY_AUTO);
    fit->SetMemoryMode(vtkRBFOctreeFitter::MEMORY_LOW);
    fit->Update();
    rbf::Octree tl;
    RBF_CHECK(vtkRBFOctreeConverter::FromHyperTreeGrid(
      vtkHyperTreeGrid::SafeDownCast(fit->GetOutputDataObject(0)), tl, &err));
    RBF_CHECK(reference.size() == tl.nodes.size() &&
      std::memcmp(reference.data(), tl.nodes.data(), 32 * reference.size()) == 0);
    fit->SetMemoryMode(vtkRBFOctreeFitter::MEMORY_AUTO);
    // A component the array does not have: an error.
    vtkNew<Errors> errs;
    fit->AddObserver(vtkCommand::ErrorEvent, errs);
    fit->GetExecutive()->AddObserver(vtkCommand::ErrorEvent, errs);
    fit->SetComponent(3);
    fit->Update();
    RBF_CHECK(errs->count > 0);
  }

  // 3. Bad input: NaN, Inf, cell data only, empty image -> vtkErrorMacro, no output.
  {
    for (double bad : { std::nan(""), HUGE_VAL })
    {
      vtkNew<vtkDoubleArray> a;
      a->SetName("f");
      a->SetNumberOfTuples(n);
      for (vtkIdType i = 0; i < n; ++i)
        a->SetValue(i, i == n / 3 ? bad : values[i]);
      vtkNew<vtkRBFOctreeFitter> fit;
      vtkNew<Errors> errs;
      fit->AddObserver(vtkCommand::ErrorEvent, errs);
      fit->GetExecutive()->AddObserver(vtkCommand::ErrorEvent, errs);
      fit->SetInputData(image(dims, a));
      fit->Update();
      RBF_CHECK(errs->count > 0);
      RBF_CHECK(errs->last.find("NaN") != std::string::npos);
      vtkHyperTreeGrid* htg = vtkHyperTreeGrid::SafeDownCast(fit->GetOutputDataObject(0));
      RBF_CHECK(!htg || htg->GetCellData()->GetNumberOfTuples() == 0);
    }
    {
      vtkNew<vtkImageData> img;
      img->SetDimensions(4, 4, 4);
      vtkNew<vtkFloatArray> c;
      c->SetName("c");
      c->SetNumberOfTuples(27);
      c->Fill(1.0);
      img->GetCellData()->SetScalars(c);
      vtkNew<vtkRBFOctreeFitter> fit;
      vtkNew<Errors> errs;
      fit->AddObserver(vtkCommand::ErrorEvent, errs);
      fit->GetExecutive()->AddObserver(vtkCommand::ErrorEvent, errs);
      fit->SetInputData(img);
      fit->Update();
      RBF_CHECK(errs->count > 0);
    }
    {
      vtkNew<vtkImageData> img;
      vtkNew<vtkRBFOctreeFitter> fit;
      vtkNew<Errors> errs;
      fit->AddObserver(vtkCommand::ErrorEvent, errs);
      fit->GetExecutive()->AddObserver(vtkCommand::ErrorEvent, errs);
      fit->SetInputData(img);
      fit->Update();
      RBF_CHECK(errs->count > 0);
    }
  }

  // 4. Progress per level, and abort from a progress observer: empty output, no error.
  {
    vtkNew<vtkFloatArray> a;
    a->SetName("f");
    a->SetNumberOfTuples(n);
    for (vtkIdType i = 0; i < n; ++i)
      a->SetValue(i, static_cast<float>(values[i]));
    struct State
    {
      int events = 0;
      int abortAt = -1;
    } state;
    vtkNew<vtkCallbackCommand> progress;
    progress->SetClientData(&state);
    progress->SetCallback([](vtkObject* caller, unsigned long, void* cd, void*) {
      State* s = static_cast<State*>(cd);
      ++s->events;
      if (s->abortAt >= 0 && s->events >= s->abortAt)
        static_cast<vtkAlgorithm*>(caller)->SetAbortExecute(1);
    });
    vtkNew<vtkRBFOctreeFitter> fit;
    fit->SetInputData(image(dims, a));
    fit->SetThresholdModeToNodeRMS(); // one fit: an event per level
    fit->SetThreshold(0.001);
    fit->AddObserver(vtkCommand::ProgressEvent, progress);
    fit->Update();
    std::printf("progress events: %d for %d levels\n", state.events, fit->GetNumberOfLevels());
    RBF_CHECK(state.events >= fit->GetNumberOfLevels());
    RBF_CHECK(fit->GetNumberOfRBFs() > 1);

    vtkNew<Errors> errs;
    fit->AddObserver(vtkCommand::ErrorEvent, errs);
    state.events = 0;
    state.abortAt = 3;
    fit->SetThreshold(0.0005); // modified: runs again
    fit->Update();
    vtkHyperTreeGrid* htg = vtkHyperTreeGrid::SafeDownCast(fit->GetOutputDataObject(0));
    RBF_CHECK(htg && htg->GetCellData()->GetNumberOfTuples() == 0);
    RBF_CHECK(fit->GetNumberOfRBFs() == 0);
    RBF_CHECK(errs->count == 0);
    fit->SetAbortExecute(0);
  }

  // 5. Max-error mode on the real volumes of Data/: the max |error| recomputed here over
  //    every sample is within the bound.
  {
    const char* dir = std::getenv("RBF_TEST_DATA_DIR");
    struct Case
    {
      const char* file;
      double bound;
    };
    for (Case c : { Case{ "headsq.vti", 0.5 }, Case{ "neghip.vti", 0.75 } })
    {
      std::string path = std::string(dir ? dir : ".") + "/" + c.file;
      if (access(path.c_str(), R_OK) != 0)
      {
        std::printf("skipped: %s not present\n", path.c_str());
        continue;
      }
      vtkNew<vtkXMLImageDataReader> r;
      r->SetFileName(path.c_str());
      r->Update();
      vtkImageData* img = r->GetOutput();
      vtkDataArray* a = img->GetPointData()->GetScalars();
      if (!a)
        a = img->GetPointData()->GetArray(0);
      RBF_CHECK(a != nullptr);
      if (!a)
        continue;
      vtkNew<vtkRBFOctreeFitter> fit;
      fit->SetInputConnection(r->GetOutputPort());
      fit->SetInputArrayToProcess(0, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS, a->GetName());
      fit->SetThresholdModeToMaxError();
      fit->SetThreshold(c.bound);
      fit->Update();
      double rms, mx;
      rbf::Octree t;
      RBF_CHECK(independent(vtkHyperTreeGrid::SafeDownCast(fit->GetOutputDataObject(0)), img, a, 0, 8, rms, mx, t));
      std::printf("%s max-error %.0f%%: %lld RBFs, max %.3f%% (independent %.3f%%), RMS %.3f%%\n",
        c.file, 100 * c.bound, static_cast<long long>(fit->GetNumberOfRBFs()),
        fit->GetMaxErrorPercent(), mx, rms);
      RBF_CHECK(mx <= 100 * c.bound);
      RBF_CHECK_NEAR(fit->GetMaxErrorPercent(), mx, 1e-5);
    }
  }
  return RBF_TEST_RESULT();
}
