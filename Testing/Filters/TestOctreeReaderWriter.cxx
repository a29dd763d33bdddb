// SPDX-License-Identifier: BSD-3-Clause
// vtkRBFOctreeWriter / vtkRBFOctreeReader: a hand-built octree through HTG -> .rbf -> HTG
// comes back bit-exact (compared as packed nodes and against the core reader), the file's
// bytes are exactly rbf::serializeOctree's, MaximumLevel equals Octree::truncateLevels,
// CanReadFile, and bad files / bad input raise vtkErrorMacro with an empty output, leaving an
// existing target file untouched.
#include "Check.h"
#include "ErrorObserver.h"
#include "HandBuilt.h"

#include "vtkRBFOctreeConverter.h"
#include "vtkRBFOctreeReader.h"
#include "vtkRBFOctreeWriter.h"

#include "vtkCellData.h"
#include "vtkDataArray.h"
#include "vtkHyperTree.h"
#include "vtkHyperTreeGrid.h"
#include "vtkNew.h"

#include "rbf/Bounds.h"
#include "rbf/FileFormat.h"

#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>

namespace
{

std::vector<unsigned char> slurp(const std::string& path)
{
  std::ifstream f(path, std::ios::binary);
  return std::vector<unsigned char>(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

void spit(const std::string& path, const std::vector<unsigned char>& b)
{
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

bool sameNodes(const rbf::Octree& a, const rbf::Octree& b)
{
  return a.nodes.size() == b.nodes.size() &&
    std::memcmp(a.nodes.data(), b.nodes.data(), a.nodes.size() * sizeof(rbf::PackedNode)) == 0;
}

} // namespace

int main(int argc, char* argv[])
{
  const std::string tmp = argc > 1 ? argv[1] : ".";
  const std::string path = tmp + "/readerwriter.rbf";
  std::remove(path.c_str());

  rbf::Octree tree = rbftest::randomTree(/*levels*/ 5, /*seed*/ 31, /*p*/ 0.5);
  tree.info.dims[0] = 32;
  tree.info.dims[1] = 20;
  tree.info.dims[2] = 9;
  tree.info.origin[2] = -4.0;
  tree.info.spacing[0] = 0.75;
  tree.info.results.rmsPercent = 0.5;
  tree.info.results.maxPercent = 4.0;
  rbf::computeConservativeBounds(tree);
  vtkNew<vtkHyperTreeGrid> htg;
  RBF_CHECK(vtkRBFOctreeConverter::ToHyperTreeGrid(tree, htg));

  // 1. Write through VTK; the bytes are the core serialisation.
  vtkNew<vtkRBFOctreeWriter> writer;
  writer->SetInputData(htg);
  writer->SetFileName(path.c_str());
  RBF_CHECK(writer->Write() == 1);
  const std::vector<unsigned char> bytes = slurp(path);
  RBF_CHECK(bytes == rbf::serializeOctree(tree));
  RBF_CHECK(vtkRBFOctreeReader::CanReadFile(path.c_str()) == 1);

  // 2. Read through VTK: same HTG arrays, same packed octree.
  vtkNew<vtkRBFOctreeReader> reader;
  reader->SetFileName(path.c_str());
  reader->Update();
  vtkHyperTreeGrid* out = reader->GetHyperTreeGridOutput();
  RBF_CHECK(out && out->GetTree(0) && out->GetTree(0)->GetNumberOfVertices() ==
      static_cast<vtkIdType>(tree.nodes.size()));
  rbf::Octree back;
  std::string err;
  RBF_CHECK(vtkRBFOctreeConverter::FromHyperTreeGrid(out, back, &err));
  RBF_CHECK(sameNodes(tree, back));
  RBF_CHECK(back.info.dims[1] == 20 && back.info.origin[2] == -4.0 && back.info.spacing[0] == 0.75 &&
    back.info.boundLo == tree.info.boundLo && back.info.results.maxPercent == 4.0);
  for (const char* name : { "w0", "w1", "Centre", "Sigma", "Minimum", "Maximum", "Depth" })
  {
    vtkDataArray* a = htg->GetCellData()->GetArray(name);
    vtkDataArray* b = out->GetCellData()->GetArray(name);
    bool same = a && b && a->GetNumberOfTuples() == b->GetNumberOfTuples() &&
      a->GetNumberOfComponents() == b->GetNumberOfComponents();
    for (vtkIdType i = 0; same && i < a->GetNumberOfTuples(); ++i)
      for (int c = 0; c < a->GetNumberOfComponents(); ++c)
        same = same && a->GetComponent(i, c) == b->GetComponent(i, c);
    if (!same)
      std::fprintf(stderr, "array %s differs after the file round trip\n", name);
    RBF_CHECK(same);
  }

  // 3. MaximumLevel: the first k levels, as Octree::truncateLevels (k = 0 is everything).
  for (int k = 0; k <= tree.levels() + 1; ++k)
  {
    reader->SetMaximumLevel(k);
    reader->Update();
    rbf::Octree lod, expect = tree;
    if (k > 0)
      expect.truncateLevels(k);
    RBF_CHECK(vtkRBFOctreeConverter::FromHyperTreeGrid(reader->GetHyperTreeGridOutput(), lod, &err));
    RBF_CHECK(sameNodes(expect, lod));
    RBF_CHECK(lod.levels() == (k == 0 ? tree.levels() : std::min(k, tree.levels())));
  }
  reader->SetMaximumLevel(0);

  // 4. Bad files: an error event, an empty output, no crash.
  vtkNew<ErrorObserver> errors;
  reader->AddObserver(vtkCommand::ErrorEvent, errors);
  auto expectBad = [&](const std::vector<unsigned char>& b, const char* what) {
    const std::string bad = tmp + "/bad.rbf";
    spit(bad, b);
    errors->Reset();
    reader->SetFileName(bad.c_str());
    reader->Modified();
    reader->Update();
    vtkHyperTreeGrid* o = reader->GetHyperTreeGridOutput();
    const bool empty = !o || !o->GetTree(0);
    std::printf("  %-22s -> %d error(s): %s\n", what, errors->Count, errors->Last.c_str());
    RBF_CHECK(errors->Count >= 1);
    RBF_CHECK(empty);
    RBF_CHECK(vtkRBFOctreeReader::CanReadFile(bad.c_str()) == (b.size() >= 512 && !std::memcmp(b.data(), bytes.data(), 512)));
  };
  std::printf("bad files:\n");
  expectBad({}, "empty");
  expectBad(std::vector<unsigned char>(bytes.begin(), bytes.begin() + 300), "truncated header");
  expectBad(std::vector<unsigned char>(bytes.begin(), bytes.end() - 32), "one node missing");
  {
    std::vector<unsigned char> b = bytes;
    b[0] = 'P';
    expectBad(b, "bad magic");
  }
  {
    std::vector<unsigned char> b = bytes;
    b[512 + 32 * 3 + 9] ^= 0x40;
    expectBad(b, "corrupt level 1");
  }
  {
    errors->Reset();
    reader->SetFileName((tmp + "/does-not-exist.rbf").c_str());
    reader->Update();
    std::printf("  %-22s -> %d error(s): %s\n", "missing file", errors->Count, errors->Last.c_str());
    RBF_CHECK(errors->Count >= 1);
    RBF_CHECK(vtkRBFOctreeReader::CanReadFile((tmp + "/does-not-exist.rbf").c_str()) == 0);
    errors->Reset();
    reader->SetFileName(nullptr);
    reader->Update();
    RBF_CHECK(errors->Count >= 1);
  }

  // 5. The writer refuses a grid that is not an RBF octree, and the target keeps its bytes.
  {
    vtkNew<vtkHyperTreeGrid> g;
    g->DeepCopy(htg);
    g->GetCellData()->RemoveArray("CentreCode");
    vtkNew<ErrorObserver> werr;
    vtkNew<vtkRBFOctreeWriter> w;
    w->AddObserver(vtkCommand::ErrorEvent, werr);
    w->SetInputData(g);
    w->SetFileName(path.c_str());
    RBF_CHECK(w->Write() == 0);
    std::printf("writer, bad grid -> %s\n", werr->Last.c_str());
    RBF_CHECK(werr->Count >= 1);
    RBF_CHECK(slurp(path) == bytes);
    werr->Reset();
    w->SetInputData(htg);
    w->SetFileName((tmp + "/no/such/folder/x.rbf").c_str());
    RBF_CHECK(w->Write() == 0);
    std::printf("writer, missing folder -> %s\n", werr->Last.c_str());
    RBF_CHECK(werr->Count >= 1);
  }
  std::remove(path.c_str());
  std::remove((tmp + "/bad.rbf").c_str());
  return RBF_TEST_RESULT();
}
