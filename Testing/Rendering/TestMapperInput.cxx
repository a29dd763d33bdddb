// SPDX-License-Identifier: BSD-3-Clause
// vtkRBFVolumeMapper renders octrees and does not fit: a vtkImageData input is an error
// naming vtkRBFOctreeFitter (and renders nothing); the same image through the fitter
// renders. SetSceneRecordDirectory writes one scene record per frame, and nothing when
// unset.
#include "Check.h"
#include "ErrorObserver.h"
#include "RenderTestUtil.h"

#include "vtkRBFOctreeFitter.h"
#include "vtkRBFVolumeMapper.h"

#include "vtkColorTransferFunction.h"
#include "vtkDirectory.h"
#include "vtkNew.h"
#include "vtkPiecewiseFunction.h"
#include "vtkRenderer.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"

#include <cstdio>
#include <string>

namespace
{
int countRecords(const std::string& dir)
{
  vtkNew<vtkDirectory> d;
  if (!d->Open(dir.c_str()))
  {
    return 0;
  }
  int n = 0;
  for (vtkIdType i = 0; i < d->GetNumberOfFiles(); ++i)
  {
    const std::string f = d->GetFile(i);
    n += f.size() > 9 && f.compare(f.size() - 9, 9, ".rbfscene") == 0 ? 1 : 0;
  }
  return n;
}
}

int main(int argc, char* argv[])
{
  const std::string tmp = argc > 1 ? argv[1] : ".";
  const std::string records = tmp + "/mapper-input-scenes";
  vtkDirectory::DeleteDirectory(records.c_str()); // the records of an earlier run
  vtkDirectory::MakeDirectory(records.c_str());
  vtkSmartPointer<vtkImageData> img = rbfrender::syntheticVolume();

  vtkNew<vtkPiecewiseFunction> opacity;
  opacity->AddPoint(0, 0);
  opacity->AddPoint(1100, 0.5);
  vtkNew<vtkColorTransferFunction> color;
  color->AddRGBPoint(0, 0, 0, 0);
  color->AddRGBPoint(1100, 1, 1, 1);
  vtkNew<vtkVolumeProperty> prop;
  prop->SetScalarOpacity(opacity);
  prop->SetColor(color);
  vtkNew<vtkRenderer> ren;

  // An image straight into the mapper: an error that names the fitter.
  {
    vtkNew<vtkRBFVolumeMapper> mapper;
    vtkNew<ErrorObserver> errors;
    mapper->AddObserver(vtkCommand::ErrorEvent, errors);
    mapper->SetInputData(img);
    vtkNew<vtkVolume> vol;
    vol->SetMapper(mapper);
    vol->SetProperty(prop);
    ren->AddVolume(vol);
    ren->ResetCamera();
    vtkNew<vtkImageData> out;
    RBF_CHECK(!mapper->RenderToImage(ren, vol, 32, 24, out));
    RBF_CHECK(errors->Count >= 1);
    RBF_CHECK(errors->Last.find("vtkRBFOctreeFitter") != std::string::npos);
    RBF_CHECK(mapper->GetSceneRecordDirectory() == nullptr);
    std::printf("image input: %s\n", errors->Last.c_str());
    ren->RemoveVolume(vol);
  }

  // Through the fitter it renders; with a record directory each frame leaves a record.
  {
    vtkNew<vtkRBFOctreeFitter> fitter;
    fitter->SetInputData(img);
    vtkNew<vtkRBFVolumeMapper> mapper;
    mapper->SetInputConnection(fitter->GetOutputPort());
    mapper->SetBackendToCPU();
    vtkNew<vtkVolume> vol;
    vol->SetMapper(mapper);
    vol->SetProperty(prop);
    ren->AddVolume(vol);
    ren->ResetCamera();
    vtkNew<vtkImageData> out;
    RBF_CHECK(mapper->RenderToImage(ren, vol, 32, 24, out));
    RBF_CHECK(countRecords(records) == 0);
    mapper->SetSceneRecordDirectory(records.c_str());
    const int before = countRecords(records);
    RBF_CHECK(mapper->RenderToImage(ren, vol, 32, 24, out));
    RBF_CHECK(mapper->RenderToImage(ren, vol, 32, 24, out));
    RBF_CHECK(countRecords(records) == before + 2);
    mapper->SetSceneRecordDirectory(nullptr);
    RBF_CHECK(mapper->RenderToImage(ren, vol, 32, 24, out));
    RBF_CHECK(countRecords(records) == before + 2);
  }
  if (rbftest::failures())
  {
    std::fprintf(stderr, "%d failures\n", rbftest::failures());
    return 1;
  }
  return 0;
}
