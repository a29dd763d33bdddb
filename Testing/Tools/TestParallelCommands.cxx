// SPDX-License-Identifier: BSD-3-Clause
// The parallel octree on the command line, end to end:
// - `rbf fit IN.vti --pieces 3 -o X.prbf` (streaming) writes an index and 3 piece files
//   whose octrees are, node for node, the fitter's pieces fitted here through vtk piece
//   requests with the whole range as reference; `rbf fit RAW --dims ... --pieces 2` too;
// - `rbf info X.prbf` verifies every piece (a corrupt piece: non-zero exit naming it);
// - `rbf render` of an index of 2 pieces that both hold the same whole-volume octree (each
//   cropped to its half) equals the render of that octree alone (PSNR >= 40 dB): the crop,
//   the visibility order and the "over" compositing, from 4 view directions;
// - bad --pieces values are refused.
#include "Check.h"

#include "RBFParallelIndex.h"
#include "vtkRBFOctreeConverter.h"
#include "vtkRBFOctreeFitter.h"

#include "rbf/FileFormat.h"
#include "rbf/Octree.h"

#include <vtkExtentTranslator.h>
#include <vtkHyperTreeGrid.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPNGReader.h>
#include <vtkPointData.h>
#include <vtkRTAnalyticSource.h>
#include <vtkUnsignedCharArray.h>
#include <vtkXMLImageDataWriter.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <vector>

namespace
{
int run(const std::string& cmd)
{
  const int rc = std::system((cmd + " >>rbf-parallel-test.log 2>&1").c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : 128;
}

std::string slurp(const std::string& p)
{
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

void spit(const std::string& p, const std::string& t)
{
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f << t;
}

double psnr(const std::string& a, const std::string& b)
{
  vtkNew<vtkPNGReader> ra, rb;
  ra->SetFileName(a.c_str());
  rb->SetFileName(b.c_str());
  ra->Update();
  rb->Update();
  auto* pa = vtkUnsignedCharArray::SafeDownCast(ra->GetOutput()->GetPointData()->GetScalars());
  auto* pb = vtkUnsignedCharArray::SafeDownCast(rb->GetOutput()->GetPointData()->GetScalars());
  if (!pa || !pb || pa->GetNumberOfValues() != pb->GetNumberOfValues())
    return -1;
  double se = 0, lit = 0;
  for (vtkIdType i = 0; i < pa->GetNumberOfValues(); ++i)
  {
    const double d = double(pa->GetValue(i)) - pb->GetValue(i);
    se += d * d;
    lit += pa->GetValue(i) > 8;
  }
  if (lit < 0.05 * pa->GetNumberOfValues())
    return -2; // nearly blank: the comparison would prove nothing
  const double mse = se / pa->GetNumberOfValues();
  return mse > 0 ? 10 * std::log10(255.0 * 255.0 / mse) : 99;
}
} // namespace

int main(int argc, char** argv)
{
  if (argc < 3)
  {
    std::fprintf(stderr, "usage: %s SCRATCH RBF\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1], tool = argv[2];
  if (chdir(dir.c_str()) != 0)
    return 2;

  // The input: the wavelet as .vti and as raw float32.
  vtkNew<vtkRTAnalyticSource> source;
  source->SetWholeExtent(0, 27, 0, 23, 0, 19);
  source->Update();
  {
    vtkNew<vtkXMLImageDataWriter> w;
    w->SetInputConnection(source->GetOutputPort());
    w->SetFileName("wave.vti");
    w->Write();
    vtkDataArray* a = source->GetOutput()->GetPointData()->GetScalars();
    std::ofstream raw("wave.raw", std::ios::binary);
    for (vtkIdType i = 0; i < a->GetNumberOfTuples(); ++i)
    {
      const float v = static_cast<float>(a->GetTuple1(i));
      raw.write(reinterpret_cast<const char*>(&v), sizeof(v));
    }
  }
  double range[2];
  source->GetOutput()->GetPointData()->GetScalars()->GetRange(range);

  // Streaming fit: the files hold the fitter's pieces.
  RBF_CHECK(run(tool + " fit wave.vti -o wave3.prbf --pieces 3 --node-rms 3") == 0);
  rbfvtk::ParallelIndex index;
  std::string err;
  RBF_CHECK(index.Read("wave3.prbf", &err));
  RBF_CHECK(index.Pieces.size() == 3);
  vtkNew<vtkRBFOctreeFitter> fitter;
  fitter->SetInputConnection(source->GetOutputPort());
  fitter->SetThresholdModeToNodeRMS();
  fitter->SetThreshold(0.03);
  fitter->SetReferenceRange(range[0], range[1]);
  for (int p = 0; p < 3 && index.Pieces.size() == 3; ++p)
  {
    fitter->UpdatePiece(p, 3, 0);
    rbf::Octree mine, file;
    RBF_CHECK(vtkRBFOctreeConverter::FromHyperTreeGrid(
      vtkHyperTreeGrid::SafeDownCast(fitter->GetOutputDataObject(0)), mine, nullptr));
    RBF_CHECK(rbf::readOctree(index.PiecePath("wave3.prbf", p), file, 0, &err));
    RBF_CHECK(mine.nodes.size() == file.nodes.size() &&
      std::memcmp(mine.nodes.data(), file.nodes.data(),
        mine.nodes.size() * sizeof(rbf::PackedNode)) == 0);
  }
  RBF_CHECK(run(tool + " fit wave.raw --dims 28 24 20 --type float32 -o raw2.prbf --pieces 2 "
                       "--node-rms 3") == 0);
  rbfvtk::ParallelIndex rawIndex;
  RBF_CHECK(rawIndex.Read("raw2.prbf", &err) && rawIndex.Pieces.size() == 2);
  RBF_CHECK(run(tool + " info wave3.prbf") == 0);

  // Bad values.
  RBF_CHECK(run(tool + " fit wave.vti -o bad.prbf --pieces 0") == 2);
  RBF_CHECK(run(tool + " fit wave.vti -o bad.prbf --pieces x") == 2);

  // A corrupt piece: info fails and names it.
  {
    const std::string piece = index.PiecePath("wave3.prbf", 1);
    const std::string saved = slurp(piece);
    std::string bad = saved;
    bad[bad.size() - 3] ^= 0x10;
    spit(piece, bad);
    std::remove("rbf-parallel-test.log");
    RBF_CHECK(run(tool + " info wave3.prbf") == 1);
    RBF_CHECK(slurp("rbf-parallel-test.log").find("wave3_1.rbf") != std::string::npos);
    spit(piece, saved);
  }

  // Compositing: 2 halves that both hold the whole octree = the whole octree.
  RBF_CHECK(run(tool + " fit wave.vti -o whole.rbf --node-rms 3") == 0);
  {
    rbfvtk::ParallelIndex two;
    const int whole[6] = { 0, 27, 0, 23, 0, 19 };
    const double origin[3] = { 0, 0, 0 }, spacing[3] = { 1, 1, 1 };
    RBF_CHECK(two.Make("halves.prbf", whole, origin, spacing, 2, vtkExtentTranslator::BLOCK_MODE,
      "RTData", range, &err));
    RBF_CHECK(two.Write("halves.prbf", &err));
    const std::string bytes = slurp("whole.rbf");
    for (size_t i = 0; i < two.Pieces.size(); ++i)
      spit(two.PiecePath("halves.prbf", i), bytes);
  }
  for (const char* view : { "--azimuth 30 --elevation 20", "--azimuth 210 --elevation -20",
         "--azimuth 90", "--azimuth 270 --elevation 60" })
  {
    const std::string v = std::string(" --size 160 160 ") + view;
    RBF_CHECK(run(tool + " render whole.rbf -o one.png" + v) == 0);
    RBF_CHECK(run(tool + " render halves.prbf -o two.png" + v) == 0);
    const double db = psnr("one.png", "two.png");
    std::printf("render %s: 2 halves against the whole: PSNR %.1f dB\n", view, db);
    RBF_CHECK(db >= 40);
  }

  if (rbftest::failures())
  {
    std::fprintf(stderr, "%d failure(s)\n", rbftest::failures());
    return 1;
  }
  std::printf("ok\n");
  return 0;
}
