// SPDX-License-Identifier: BSD-3-Clause
// The skip grid that vtkRBFOctreeFitter makes at the end of a fit travels with the octree:
//  1. the fitter's output carries it (field data RBFSkipGrid), and it equals the grid that
//     rbf::computeSkipGrid makes from the output's own nodes;
//  2. vtkRBFOctreeWriter writes it into the .rbf file and vtkRBFOctreeReader reads it back:
//     the same section bytes; a file written without it reads and renders too;
//  3. vtkRBFVolumeMapper renders the same image, pixel for pixel, from the stored grid as
//     from the one it makes itself (the input without RBFSkipGrid), on a composite scene
//     whose transfer function leaves most cells skippable;
//  4. a stale grid (one node changed after the fit) is not used: the converter drops it
//     with a reason, the mapper warns and renders what it renders with its own grid.
#include "Check.h"
#include "RenderTestUtil.h"

#include "vtkRBFOctreeConverter.h"
#include "vtkRBFOctreeFitter.h"
#include "vtkRBFOctreeReader.h"
#include "vtkRBFOctreeWriter.h"
#include "vtkRBFVolumeMapper.h"

#include "rbf/Bounds.h"
#include "rbf/FileFormat.h"

#include "vtkCamera.h"
#include "vtkCellData.h"
#include "vtkColorTransferFunction.h"
#include "vtkCommand.h"
#include "vtkFieldData.h"
#include "vtkFloatArray.h"
#include "vtkHyperTreeGrid.h"
#include "vtkNew.h"
#include "vtkPiecewiseFunction.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkUnsignedCharArray.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"

#include <cstdio>
#include <cstring>
#include <string>
#include <unistd.h>
#include <vector>

namespace
{

class WarningCount : public vtkCommand
{
public:
  static WarningCount* New() { return new WarningCount; }
  void Execute(vtkObject*, unsigned long, void* data) override
  {
    ++this->Count;
    this->Last = data ? static_cast<const char*>(data) : "";
  }
  int Count = 0;
  std::string Last;
};

std::vector<unsigned char> gridBytes(vtkHyperTreeGrid* htg)
{
  auto* a =
    vtkUnsignedCharArray::SafeDownCast(htg->GetFieldData()->GetAbstractArray("RBFSkipGrid"));
  if (!a)
    return {};
  return std::vector<unsigned char>(a->GetPointer(0), a->GetPointer(0) + a->GetNumberOfValues());
}

vtkSmartPointer<vtkHyperTreeGrid> withoutGrid(vtkHyperTreeGrid* htg)
{
  auto copy = vtkSmartPointer<vtkHyperTreeGrid>::New();
  copy->DeepCopy(htg);
  copy->GetFieldData()->RemoveArray("RBFSkipGrid");
  return copy;
}

/// The RGBA frame of a mapper on htg (a fresh mapper: it loads the input as a first frame).
std::vector<unsigned char> frame(vtkHyperTreeGrid* htg, WarningCount* warnings = nullptr)
{
  vtkNew<vtkPiecewiseFunction> opacity;
  opacity->AddPoint(0, 0);
  opacity->AddPoint(380, 0);
  opacity->AddPoint(1100, 0.7);
  vtkNew<vtkColorTransferFunction> color;
  color->AddRGBPoint(0, 0, 0, 0);
  color->AddRGBPoint(500, 0.9, 0.5, 0.2);
  color->AddRGBPoint(1100, 1, 1, 0.9);
  vtkNew<vtkVolumeProperty> prop;
  prop->SetScalarOpacity(opacity);
  prop->SetColor(color);
  prop->SetInterpolationTypeToLinear();
  vtkNew<vtkRBFVolumeMapper> mapper;
  mapper->SetBackend(vtkRBFVolumeMapper::BACKEND_CPU);
  mapper->SetInputDataObject(htg);
  if (warnings)
    mapper->AddObserver(vtkCommand::WarningEvent, warnings);
  vtkNew<vtkVolume> vol;
  vol->SetMapper(mapper);
  vol->SetProperty(prop);
  vtkNew<vtkRenderer> ren;
  vtkNew<vtkRenderWindow> win;
  win->SetOffScreenRendering(1);
  win->AddRenderer(ren);
  ren->AddVolume(vol);
  vtkCamera* cam = ren->GetActiveCamera();
  cam->SetFocalPoint(22, 37, 36);
  cam->SetPosition(22, -110, 95);
  cam->SetViewUp(0, 0, 1);
  cam->SetViewAngle(30);
  ren->ResetCameraClippingRange(-20, 80, -20, 100, -20, 100);
  vtkNew<vtkImageData> img;
  RBF_CHECK(mapper->RenderToImage(ren, vol, 160, 120, img));
  auto* px = vtkUnsignedCharArray::SafeDownCast(img->GetPointData()->GetScalars());
  RBF_CHECK(px != nullptr);
  if (!px)
    return {};
  return std::vector<unsigned char>(px->GetPointer(0), px->GetPointer(0) + px->GetNumberOfValues());
}

size_t lit(const std::vector<unsigned char>& rgba)
{
  size_t n = 0;
  for (size_t i = 3; i < rgba.size(); i += 4)
    n += rgba[i] > 0;
  return n;
}

} // namespace

int main(int argc, char* argv[])
{
  const std::string dir = argc > 1 ? argv[1] : "/tmp";
  vtkSmartPointer<vtkImageData> img = rbfrender::syntheticVolume();
  vtkNew<vtkRBFOctreeFitter> fitter;
  fitter->SetInputData(img);
  fitter->SetThreshold(0.03);
  fitter->Update();
  vtkHyperTreeGrid* fitted = vtkHyperTreeGrid::SafeDownCast(fitter->GetOutputDataObject(0));
  const std::vector<unsigned char> stored = gridBytes(fitted);
  RBF_CHECK(!stored.empty());

  // 1. The carried grid is the one made from the output's nodes.
  rbf::Octree tree, made;
  std::string err, why;
  RBF_CHECK(vtkRBFOctreeConverter::FromHyperTreeGrid(fitted, tree, &err, &why));
  RBF_CHECK(why.empty() && rbf::hasSkipGrid(tree));
  RBF_CHECK(tree.skipGridDepth == rbf::defaultSkipGridDepth(tree));
  RBF_CHECK(vtkRBFOctreeConverter::FromHyperTreeGrid(withoutGrid(fitted), made, &err));
  RBF_CHECK(!rbf::hasSkipGrid(made));
  RBF_CHECK(rbf::ensureSkipGrid(made) && made.skipGrid == tree.skipGrid);
  std::printf("fit: %zu RBFs, grid depth %d, %zu bytes stored for %zu decoded\n", tree.nodes.size(),
    tree.skipGridDepth, stored.size(), 2 * tree.skipGrid.size());

  // 2. Writer and reader carry it; a file without it reads too.
  const std::string with = dir + "/storedgrid-with.rbf", without = dir + "/storedgrid-without.rbf";
  vtkNew<vtkRBFOctreeWriter> writer;
  writer->SetInputData(fitted);
  writer->SetFileName(with.c_str());
  RBF_CHECK(writer->Write() == 1);
  writer->SetInputData(withoutGrid(fitted));
  writer->SetFileName(without.c_str());
  RBF_CHECK(writer->Write() == 1);
  vtkNew<vtkRBFOctreeReader> reader;
  reader->SetFileName(with.c_str());
  reader->Update();
  auto readWith = vtkSmartPointer<vtkHyperTreeGrid>::New();
  readWith->ShallowCopy(reader->GetOutputDataObject(0));
  RBF_CHECK(gridBytes(readWith) == stored);
  vtkNew<vtkRBFOctreeReader> reader2;
  reader2->SetFileName(without.c_str());
  reader2->Update();
  vtkHyperTreeGrid* readWithout = vtkHyperTreeGrid::SafeDownCast(reader2->GetOutputDataObject(0));
  RBF_CHECK(gridBytes(readWithout).empty() && readWithout->GetTree(0) != nullptr);

  // 3. The same image from the stored grid as from one made at load.
  vtkNew<WarningCount> warnings;
  const std::vector<unsigned char> a = frame(readWith, warnings);
  const std::vector<unsigned char> b = frame(readWithout);
  RBF_CHECK(warnings->Count == 0);
  RBF_CHECK(!a.empty() && a == b);
  std::printf("stored vs made grid: %s, %zu lit pixels of %zu\n", a == b ? "same image" : "DIFFER",
    lit(a), a.size() / 4);
  RBF_CHECK(lit(a) > a.size() / 40);

  // 4. A stale grid: one weight changed after the fit.
  auto stale = vtkSmartPointer<vtkHyperTreeGrid>::New();
  stale->DeepCopy(readWith);
  auto* w1 = vtkFloatArray::SafeDownCast(stale->GetCellData()->GetArray("w1"));
  RBF_CHECK(w1 != nullptr);
  if (w1)
    w1->SetValue(0, w1->GetValue(0) + 25.0f);
  rbf::Octree st;
  why.clear();
  RBF_CHECK(vtkRBFOctreeConverter::FromHyperTreeGrid(stale, st, &err, &why));
  RBF_CHECK(!rbf::hasSkipGrid(st) && why.find("other nodes") != std::string::npos);
  vtkNew<WarningCount> staleWarnings;
  const std::vector<unsigned char> s = frame(stale, staleWarnings);
  const std::vector<unsigned char> sMade = frame(withoutGrid(stale));
  RBF_CHECK(staleWarnings->Count == 1 &&
    staleWarnings->Last.find("skip grid is not used") != std::string::npos);
  RBF_CHECK(s == sMade);
  std::printf("stale grid: dropped (%s)\n", why.c_str());
  unlink(with.c_str());
  unlink(without.c_str());
  return RBF_TEST_RESULT();
}
