// SPDX-License-Identifier: BSD-3-Clause
// vtkRBFOctreeFitter's progress (what ParaView's progress bar and the Python example show)
// rises once from 0 to 1 over the whole job, through every fit of the global-RMS search and
// the bounds pass, on the bundled head CT (Data/headsq.vti) with the filter's defaults;
// the defaults are `rbf fit`'s (global RMS, 2 %); SetAbortExecute(1) from a progress
// observer still stops the fit with an empty output and no error.
#include "Check.h"
#include "ExpatWorkaround.h"

#include "vtkRBFOctreeFitter.h"

#include <vtkCallbackCommand.h>
#include <vtkCellData.h>
#include <vtkCommand.h>
#include <vtkExecutive.h>
#include <vtkHyperTreeGrid.h>
#include <vtkNew.h>
#include <vtkXMLImageDataReader.h>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <unistd.h>
#include <vector>

namespace
{

struct Recorder
{
  std::vector<double> values;
  int abortAt = -1; // abort at this event (-1: never)
};

void onProgress(vtkObject* caller, unsigned long, void* cd, void* data)
{
  Recorder* r = static_cast<Recorder*>(cd);
  auto* alg = static_cast<vtkAlgorithm*>(caller);
  r->values.push_back(data ? *static_cast<double*>(data) : alg->GetProgress());
  if (r->abortAt >= 0 && static_cast<int>(r->values.size()) >= r->abortAt)
    alg->SetAbortExecute(1);
}

struct Errors : public vtkCommand
{
  static Errors* New() { return new Errors; }
  void Execute(vtkObject*, unsigned long, void*) override { ++count; }
  int count = 0;
};

} // namespace

int main(int, char**)
{
  const char* dir = std::getenv("RBF_TEST_DATA_DIR");
  const std::string path = std::string(dir ? dir : ".") + "/headsq.vti";
  if (access(path.c_str(), R_OK) != 0)
  {
    std::printf("skipped: %s not present\n", path.c_str());
    return 0;
  }
  vtkNew<vtkXMLImageDataReader> reader;
  reader->SetFileName(path.c_str());
  reader->Update();

  vtkNew<vtkRBFOctreeFitter> fit;
  RBF_CHECK(fit->GetThresholdMode() == vtkRBFOctreeFitter::GLOBAL_RMS);
  RBF_CHECK(fit->GetThreshold() == 0.02);
  fit->SetInputConnection(reader->GetOutputPort());
  Recorder rec;
  vtkNew<vtkCallbackCommand> cb;
  cb->SetClientData(&rec);
  cb->SetCallback(onProgress);
  fit->AddObserver(vtkCommand::ProgressEvent, cb);
  // The defaults (the reconstruction memory mode here), then the low-memory mode, whose
  // passes end with a whole-volume error pass.
  for (int memory : { vtkRBFOctreeFitter::MEMORY_AUTO, vtkRBFOctreeFitter::MEMORY_LOW })
  {
    rec.values.clear();
    fit->SetMemoryMode(memory);
    fit->Update();
    RBF_CHECK(fit->GetNumberOfRBFs() > 1);
    int drops = 0;
    for (size_t i = 1; i < rec.values.size(); ++i)
      if (rec.values[i] < rec.values[i - 1])
      {
        ++drops;
        std::printf("progress fell from %.4f to %.4f at event %zu\n", rec.values[i - 1],
          rec.values[i], i);
      }
    std::printf("headsq, memory mode %d: %zu progress events, %d falls, last %.4f; %lld RBFs, "
                "RMS %.3f %%\n",
      memory, rec.values.size(), drops, rec.values.empty() ? -1.0 : rec.values.back(),
      static_cast<long long>(fit->GetNumberOfRBFs()), fit->GetRMSErrorPercent());
    RBF_CHECK(rec.values.size() > 10);
    RBF_CHECK(drops == 0);
    RBF_CHECK(!rec.values.empty() && rec.values.front() == 0.0);
    RBF_CHECK(!rec.values.empty() && rec.values.back() == 1.0);
    RBF_CHECK(fit->GetRMSErrorPercent() <= 2.0);
  }

  // Abort in the middle of the search: empty output, no error, and the progress so far
  // never fell either.
  vtkNew<Errors> errs;
  fit->AddObserver(vtkCommand::ErrorEvent, errs);
  fit->GetExecutive()->AddObserver(vtkCommand::ErrorEvent, errs);
  rec.values.clear();
  rec.abortAt = 8;
  fit->SetThreshold(0.015); // modified: runs again
  fit->Update();
  vtkHyperTreeGrid* htg = vtkHyperTreeGrid::SafeDownCast(fit->GetOutputDataObject(0));
  RBF_CHECK(htg && htg->GetCellData()->GetNumberOfTuples() == 0);
  RBF_CHECK(fit->GetNumberOfRBFs() == 0);
  RBF_CHECK(errs->count == 0);
  std::printf("aborted after %zu progress events\n", rec.values.size());
  for (size_t i = 1; i < rec.values.size(); ++i)
    RBF_CHECK(rec.values[i] >= rec.values[i - 1]);
  fit->SetAbortExecute(0);
  return RBF_TEST_RESULT();
}
