// SPDX-License-Identifier: BSD-3-Clause
// Parallel octree files (.prbf index + .rbf pieces): the wavelet fitted in 2 pieces
// (vtkRBFParallelOctreeWriter streaming 2 pieces in one process, the way 2 MPI ranks write
// theirs) and read back by 1 and by 4 readers (explicit piece requests): every piece is read
// exactly once, node for node equal to the octree the fitter made for that piece (fitted
// again here through its own piece request), with the index's boxes equal to the fitter's
// RBFPieceBounds. A single octree without piece data writes an index of one piece. Errors,
// each with a message and an empty output: a missing piece file, a corrupt one (one byte
// flipped: the CRC), a truncated index, an index whose pieces overlap, a piece file from
// another fit.
#include "Check.h"
#include "ErrorObserver.h"

#include "RBFParallelIndex.h"
#include "vtkRBFOctreeConverter.h"
#include "vtkRBFOctreeFitter.h"
#include "vtkRBFParallelOctreeReader.h"
#include "vtkRBFParallelOctreeWriter.h"

#include "rbf/Octree.h"

#include <vtkDataArray.h>
#include <vtkExecutive.h>
#include <vtkFieldData.h>
#include <vtkHyperTreeGrid.h>
#include <vtkNew.h>
#include <vtkPartitionedDataSet.h>
#include <vtkRTAnalyticSource.h>
#include <vtkStringArray.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace
{

bool sameNodes(const rbf::Octree& a, const rbf::Octree& b)
{
  return a.nodes.size() == b.nodes.size() &&
    std::memcmp(a.nodes.data(), b.nodes.data(), a.nodes.size() * sizeof(rbf::PackedNode)) == 0;
}

bool fieldDoubles(vtkFieldData* fd, const char* name, double* v, int n)
{
  vtkDataArray* a = vtkDataArray::SafeDownCast(fd->GetAbstractArray(name));
  if (!a || a->GetNumberOfValues() != n)
    return false;
  for (int i = 0; i < n; ++i)
    v[i] = a->GetComponent(i, 0);
  return true;
}

struct Read
{
  rbf::Octree tree;
  double bounds[6];
  int piece = -1;
};

/// Read the index as piece r of m; false on a reader error.
bool readAs(const std::string& index, int r, int m, std::vector<Read>& out, ErrorObserver* errs)
{
  vtkNew<vtkRBFParallelOctreeReader> reader;
  reader->AddObserver(vtkCommand::ErrorEvent, errs);
  vtkNew<ErrorObserver> executiveErrors; // "returned failure": expected with the reader's
  reader->GetExecutive()->AddObserver(vtkCommand::ErrorEvent, executiveErrors);
  reader->SetFileName(index.c_str());
  const int before = errs->Count;
  reader->UpdatePiece(r, m, 0);
  vtkPartitionedDataSet* pds = vtkPartitionedDataSet::SafeDownCast(reader->GetOutputDataObject(0));
  if (errs->Count != before || !pds)
    return false;
  for (unsigned int i = 0; i < pds->GetNumberOfPartitions(); ++i)
  {
    vtkHyperTreeGrid* htg = vtkHyperTreeGrid::SafeDownCast(pds->GetPartitionAsDataObject(i));
    Read rd;
    double pieceOf[2];
    if (!htg || !vtkRBFOctreeConverter::FromHyperTreeGrid(htg, rd.tree, nullptr) ||
      !fieldDoubles(htg->GetFieldData(), "RBFPieceBounds", rd.bounds, 6) ||
      !fieldDoubles(htg->GetFieldData(), "RBFPiece", pieceOf, 2))
      return false;
    vtkStringArray* name =
      vtkStringArray::SafeDownCast(htg->GetFieldData()->GetAbstractArray("RBFArrayName"));
    RBF_CHECK(name && name->GetNumberOfValues() == 1 && name->GetValue(0) == "RTData");
    rd.piece = static_cast<int>(pieceOf[0]);
    out.push_back(std::move(rd));
  }
  return true;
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

} // namespace

int main(int argc, char** argv)
{
  const std::string dir = argc > 1 ? argv[1] : ".";
  const std::string index = dir + "/wavelet2.prbf";
  std::remove(index.c_str());

  vtkNew<vtkRTAnalyticSource> source;
  source->SetWholeExtent(-12, 11, -10, 9, -8, 7);
  vtkNew<vtkRBFOctreeFitter> fitter;
  fitter->SetInputConnection(source->GetOutputPort());
  fitter->SetThresholdModeToNodeRMS();
  fitter->SetThreshold(0.03);
  vtkNew<ErrorObserver> errs;

  // The fitter's own pieces, the truth the files must hold.
  std::vector<rbf::Octree> truth(2);
  std::vector<std::vector<double>> boxes(2, std::vector<double>(6));
  for (int p = 0; p < 2; ++p)
  {
    fitter->UpdatePiece(p, 2, 0);
    vtkHyperTreeGrid* htg = vtkHyperTreeGrid::SafeDownCast(fitter->GetOutputDataObject(0));
    RBF_CHECK(vtkRBFOctreeConverter::FromHyperTreeGrid(htg, truth[p], nullptr));
    RBF_CHECK(fieldDoubles(htg->GetFieldData(), "RBFPieceBounds", boxes[p].data(), 6));
  }

  vtkNew<vtkRBFParallelOctreeWriter> writer;
  writer->AddObserver(vtkCommand::ErrorEvent, errs);
  writer->SetInputConnection(fitter->GetOutputPort());
  writer->SetFileName(index.c_str());
  writer->SetNumberOfStreamingPieces(2);
  RBF_CHECK(writer->Write() == 1);
  RBF_CHECK(writer->GetNumberOfPiecesWritten() == 2);
  RBF_CHECK(errs->Count == 0);
  RBF_CHECK(vtkRBFParallelOctreeReader::CanReadFile(index.c_str()) == 1);

  rbfvtk::ParallelIndex idx;
  std::string err;
  RBF_CHECK(idx.Read(index, &err));
  RBF_CHECK(idx.Pieces.size() == 2);
  for (size_t p = 0; p < idx.Pieces.size() && p < 2; ++p)
    for (int k = 0; k < 6; ++k)
      RBF_CHECK_NEAR(idx.Pieces[p].bounds[k], boxes[p][k], 1e-12);

  // Read by 1 and by 4 readers: every piece exactly once, equal to the fitter's.
  for (int m : { 1, 2, 4 })
  {
    std::vector<Read> all;
    for (int r = 0; r < m; ++r)
    {
      std::vector<Read> mine;
      RBF_CHECK(readAs(index, r, m, mine, errs));
      std::printf("%d readers: reader %d has %zu piece(s)\n", m, r, mine.size());
      for (Read& rd : mine)
        all.push_back(std::move(rd));
    }
    RBF_CHECK(all.size() == 2);
    std::vector<int> seen(2, 0);
    for (const Read& rd : all)
    {
      RBF_CHECK(rd.piece >= 0 && rd.piece < 2);
      if (rd.piece < 0 || rd.piece >= 2)
        continue;
      ++seen[rd.piece];
      RBF_CHECK(sameNodes(rd.tree, truth[rd.piece]));
      for (int k = 0; k < 6; ++k)
        RBF_CHECK_NEAR(rd.bounds[k], boxes[rd.piece][k], 1e-12);
    }
    RBF_CHECK(seen[0] == 1 && seen[1] == 1);
  }

  // One octree without piece data: an index of one piece.
  {
    const std::string one = dir + "/wavelet1.prbf";
    vtkNew<vtkRBFOctreeFitter> whole;
    whole->SetInputConnection(source->GetOutputPort());
    whole->SetThresholdModeToNodeRMS();
    whole->SetThreshold(0.03);
    vtkNew<vtkRBFParallelOctreeWriter> w1;
    w1->SetInputConnection(whole->GetOutputPort());
    w1->SetFileName(one.c_str());
    RBF_CHECK(w1->Write() == 1);
    std::vector<Read> got;
    RBF_CHECK(readAs(one, 0, 1, got, errs));
    RBF_CHECK(got.size() == 1);
    rbf::Octree ref;
    RBF_CHECK(vtkRBFOctreeConverter::FromHyperTreeGrid(
      vtkHyperTreeGrid::SafeDownCast(whole->GetOutputDataObject(0)), ref, nullptr));
    RBF_CHECK(got.size() == 1 && sameNodes(got[0].tree, ref));
  }

  // Errors: each a message, no partitions.
  const std::string piece1 = idx.PiecePath(index, 1);
  const std::string saved = slurp(piece1);
  const std::string savedIndex = slurp(index);
  auto expectError = [&](const char* what, const char* needle) {
    std::vector<Read> got;
    errs->Reset();
    const bool ok = readAs(index, 0, 1, got, errs);
    std::printf("%s: %s\n", what, errs->Last.c_str());
    RBF_CHECK(!ok);
    RBF_CHECK(errs->Last.find(needle) != std::string::npos);
  };
  std::remove(piece1.c_str());
  expectError("missing piece", "wavelet2_1.rbf");
  std::string corrupt = saved;
  corrupt[corrupt.size() / 2] ^= 0x40;
  spit(piece1, corrupt);
  expectError("corrupt piece", "wavelet2_1.rbf");
  spit(piece1, saved);
  spit(index, savedIndex.substr(0, savedIndex.size() / 2));
  expectError("truncated index", "index");
  {
    std::string overlap = savedIndex;
    const size_t at = overlap.find("Index=\"1\"");
    const size_t ext = overlap.find("Extent=\"", at) + 8;
    overlap.replace(ext, overlap.find(' ', ext) - ext, "-12");
    const size_t bnd = overlap.find("Bounds=\"", at) + 8;
    overlap.replace(bnd, overlap.find(' ', bnd) - bnd, "-12");
    spit(index, overlap);
    expectError("overlapping pieces", "tile");
  }
  {
    // Piece 1's file replaced by piece 0's (a file from elsewhere).
    spit(index, savedIndex);
    spit(piece1, slurp(idx.PiecePath(index, 0)));
    expectError("foreign piece file", "does not cover");
    spit(piece1, saved);
  }
  std::vector<Read> again;
  errs->Reset();
  RBF_CHECK(readAs(index, 0, 1, again, errs) && again.size() == 2);

  if (rbftest::failures())
  {
    std::fprintf(stderr, "%d failure(s)\n", rbftest::failures());
    return 1;
  }
  std::printf("ok\n");
  return 0;
}
