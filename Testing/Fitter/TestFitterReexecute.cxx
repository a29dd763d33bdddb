// SPDX-License-Identifier: BSD-3-Clause
// vtkRBFOctreeFitter fits once per request, not once per Update: ParaView updates a pipeline
// many times for one picture (UpdatePipeline, Show, every view update, Fetch), and each
// re-execution is a whole fit (minutes at 512^3). The output is a one-tree vtkHyperTreeGrid,
// whose data extent (0..1 per axis) never contains the image's whole extent: an output that
// kept the input's WHOLE_EXTENT was refitted on every Update. Counts RequestData calls
// (EndEvent) on a 24^3 Wavelet: repeated Update and UpdatePiece requests reuse the output;
// another piece, more ghost levels, or a modified parameter fit again, and a repeated piece
// request gives the same octree as before.
#include "Check.h"
#include "ExpatWorkaround.h"

#include "vtkRBFOctreeFitter.h"

#include <vtkCommand.h>
#include <vtkHyperTree.h>
#include <vtkHyperTreeGrid.h>
#include <vtkNew.h>
#include <vtkRTAnalyticSource.h>

#include <cstdio>

namespace
{

struct Counter : public vtkCommand
{
  static Counter* New() { return new Counter; }
  void Execute(vtkObject*, unsigned long, void*) override { ++count; }
  int count = 0;
};

} // namespace

int main(int, char**)
{
  vtkNew<vtkRTAnalyticSource> src;
  src->SetWholeExtent(0, 23, 0, 23, 0, 23);
  vtkNew<vtkRBFOctreeFitter> fit;
  fit->SetInputConnection(src->GetOutputPort());
  fit->SetThresholdModeToNodeRMS();
  fit->SetThreshold(0.05);
  vtkNew<Counter> runs;
  fit->AddObserver(vtkCommand::EndEvent, runs);

  struct Step
  {
    const char* what;
    int piece, pieces, ghosts; // pieces 0: plain Update()
    int expectRuns;            // RequestData calls so far
  };
  const Step steps[] = {
    { "Update", 0, 0, 0, 1 },
    { "Update again", 0, 0, 0, 1 },
    { "UpdatePiece(0, 1, 0)", 0, 1, 0, 1 },
    { "piece 0 of 2", 0, 2, 0, 2 },
    { "piece 1 of 2", 1, 2, 0, 3 },
    { "piece 1 of 2 again", 1, 2, 0, 3 },
    { "piece 1 of 2, 2 ghost levels", 1, 2, 2, 4 },
    { "piece 1 of 2, 2 ghost levels again", 1, 2, 2, 4 },
    { "one piece", 0, 1, 0, 5 },
  };
  long long rbfs[2] = { -1, -1 }; // piece 1 of 2 and one piece, first time
  for (const Step& s : steps)
  {
    if (s.pieces == 0)
      fit->Update();
    else
      fit->UpdatePiece(s.piece, s.pieces, s.ghosts);
    std::printf("%-36s %d fits (expected %d), %lld RBFs\n", s.what, runs->count, s.expectRuns,
      static_cast<long long>(fit->GetNumberOfRBFs()));
    RBF_CHECK(runs->count == s.expectRuns);
    RBF_CHECK(fit->GetNumberOfRBFs() > 1);
    if (s.pieces == 2 && s.piece == 1 && s.ghosts == 0)
    {
      if (rbfs[0] < 0)
        rbfs[0] = fit->GetNumberOfRBFs();
      RBF_CHECK(fit->GetNumberOfRBFs() == rbfs[0]);
    }
    if (s.pieces != 2)
    {
      if (rbfs[1] < 0)
        rbfs[1] = fit->GetNumberOfRBFs();
      RBF_CHECK(fit->GetNumberOfRBFs() == rbfs[1]);
    }
  }
  fit->SetThreshold(0.04); // modified: fits again
  fit->Update();
  RBF_CHECK(runs->count == 6);
  vtkHyperTreeGrid* htg = vtkHyperTreeGrid::SafeDownCast(fit->GetOutputDataObject(0));
  RBF_CHECK(htg && htg->GetTree(0) &&
    htg->GetTree(0)->GetNumberOfVertices() == fit->GetNumberOfRBFs());
  return RBF_TEST_RESULT();
}
