// SPDX-License-Identifier: BSD-3-Clause
// rbf::Octree <-> vtkHyperTreeGrid: the HTG's geometry (VTK's own geometric cursor) and
// global indices against the octree's BFS numbering and cell layout computed independently
// here, the cell arrays against the nodes, bit-exact round trips (direct and through VTK's
// XML HTG writer/reader), and rejection of malformed grids.
#include "Check.h"
#include "HandBuilt.h"

#include "vtkRBFOctreeConverter.h"

#include "vtkBitArray.h"
#include "vtkCellData.h"
#include "vtkDataArray.h"
#include "vtkFieldData.h"
#include "vtkFloatArray.h"
#include "vtkHyperTree.h"
#include "vtkHyperTreeGrid.h"
#include "vtkHyperTreeGridNonOrientedGeometryCursor.h"
#include "vtkIntArray.h"
#include "vtkNew.h"
#include "vtkStringArray.h"
#include "vtkXMLHyperTreeGridReader.h"
#include "vtkXMLHyperTreeGridWriter.h"

#include "rbf/Bounds.h"
#include "rbf/CompactNode.h"
#include "rbf/FileFormat.h"

#include <cstring>
#include <string>

namespace
{

rbf::Octree makeTree()
{
  rbf::Octree t = rbftest::randomTree(/*levels*/ 5, /*seed*/ 11, /*p*/ 0.45);
  t.info.dims[0] = 30;
  t.info.dims[1] = 17;
  t.info.dims[2] = 32;
  t.info.origin[0] = -3.0;
  t.info.origin[1] = 2.0;
  t.info.origin[2] = 10.0;
  t.info.spacing[0] = 0.5;
  t.info.spacing[1] = 2.0;
  t.info.spacing[2] = -1.25; // a flipped axis: decreasing HTG coordinates
  t.info.fit.widthMethod = rbf::WidthMethod::Iterative;
  t.info.fit.thresholdMode = rbf::ThresholdMode::GlobalRMS;
  t.info.fit.constantMode = rbf::ConstantMode::Mean;
  t.info.fit.blend = 4;
  t.info.fit.threshold = 0.015;
  t.info.fit.maxLevels = 4;
  t.info.results.rmsPercent = 0.7;
  t.info.results.maxPercent = 9.5;
  t.info.results.seconds = 1.25;
  rbf::computeConservativeBounds(t);
  return t;
}

bool sameInfo(const rbf::OctreeInfo& a, const rbf::OctreeInfo& b)
{
  bool ok = a.log2N == b.log2N && a.valueMin == b.valueMin && a.valueMax == b.valueMax &&
    a.boundLo == b.boundLo && a.boundHi == b.boundHi && a.fit.widthMethod == b.fit.widthMethod &&
    a.fit.thresholdMode == b.fit.thresholdMode && a.fit.constantMode == b.fit.constantMode &&
    a.fit.blend == b.fit.blend && a.fit.threshold == b.fit.threshold &&
    a.fit.maxLevels == b.fit.maxLevels && a.results.rmsPercent == b.results.rmsPercent &&
    a.results.maxPercent == b.results.maxPercent && a.results.seconds == b.results.seconds &&
    a.encoding == b.encoding;
  for (int i = 0; i < 3; ++i)
    ok = ok && a.dims[i] == b.dims[i] && a.origin[i] == b.origin[i] && a.spacing[i] == b.spacing[i];
  return ok;
}

bool sameNodes(const rbf::Octree& a, const rbf::Octree& b)
{
  return a.nodes.size() == b.nodes.size() &&
    std::memcmp(a.nodes.data(), b.nodes.data(), a.nodes.size() * sizeof(rbf::PackedNode)) == 0;
}

struct Walk
{
  const rbf::Octree* tree;
  std::vector<int> depth, cell;
  int visited = 0;
  double worstGeom = 0;
  int badIndex = 0;
};

// Depth-first through VTK's geometric cursor: the cursor's origin/size must be the octree
// cell [k, k+1) / 2^d mapped to world, and its global index the node's BFS index.
void visit(vtkHyperTreeGridNonOrientedGeometryCursor* c, uint32_t node, Walk& w)
{
  ++w.visited;
  if (c->GetGlobalNodeIndex() != static_cast<vtkIdType>(node))
    ++w.badIndex;
  const int d = w.depth[node];
  double lo[3], hi[3], wlo[3], whi[3];
  for (int a = 0; a < 3; ++a)
  {
    lo[a] = double(w.cell[3 * node + a]) / (1 << d);
    hi[a] = double(w.cell[3 * node + a] + 1) / (1 << d);
  }
  w.tree->octreeToWorld(lo, wlo);
  w.tree->octreeToWorld(hi, whi);
  const double* o = c->GetOrigin();
  const double* s = c->GetSize();
  for (int a = 0; a < 3; ++a)
  {
    w.worstGeom = std::max(w.worstGeom, std::fabs(o[a] - wlo[a]));
    w.worstGeom = std::max(w.worstGeom, std::fabs(o[a] + s[a] - whi[a]));
  }
  const rbf::PackedNode& n = w.tree->nodes[node];
  if (c->IsLeaf() != (n.firstChild == 0))
  {
    ++w.badIndex;
    return;
  }
  if (n.firstChild == 0)
    return;
  for (int ch = 0; ch < 8; ++ch)
  {
    c->ToChild(static_cast<unsigned char>(ch));
    visit(c, n.firstChild + ch, w);
    c->ToParent();
  }
}

} // namespace

int main(int argc, char* argv[])
{
  const std::string tmp = argc > 1 ? argv[1] : ".";
  const rbf::Octree tree = makeTree();
  RBF_CHECK(tree.validate().empty());
  const vtkIdType count = static_cast<vtkIdType>(tree.nodes.size());
  std::printf("octree: %lld nodes, %d levels\n", static_cast<long long>(count), tree.levels());

  vtkNew<vtkHyperTreeGrid> htg;
  std::string err;
  RBF_CHECK(vtkRBFOctreeConverter::ToHyperTreeGrid(tree, htg, &err));
  RBF_CHECK(err.empty());
  RBF_CHECK(vtkRBFOctreeConverter::IsRBFOctree(htg));

  // 1. Structure and geometry through VTK's own cursor.
  {
    RBF_CHECK(htg->GetDimension() == 3 && htg->GetBranchFactor() == 2);
    RBF_CHECK(htg->GetMaxNumberOfTrees() == 1);
    RBF_CHECK(htg->GetTree(0)->GetNumberOfVertices() == count);
    RBF_CHECK(htg->GetNumberOfLevels(0) == static_cast<unsigned int>(tree.levels()));
    Walk w;
    w.tree = &tree;
    rbftest::nodeCells(tree, w.depth, w.cell);
    vtkNew<vtkHyperTreeGridNonOrientedGeometryCursor> cursor;
    htg->InitializeNonOrientedGeometryCursor(cursor, 0);
    visit(cursor, 0, w);
    std::printf("geometry: visited %d cells, worst corner deviation %.3g\n", w.visited, w.worstGeom);
    RBF_CHECK(w.visited == count);
    RBF_CHECK(w.badIndex == 0);
    RBF_CHECK(w.worstGeom < 1e-9);

    // Bounds: the octree cube, half a voxel outside the first and last sample.
    double b[6];
    htg->GetBounds(b);
    for (int a = 0; a < 3; ++a)
    {
      double n = tree.cubeSide();
      double e0 = tree.info.origin[a] - 0.5 * tree.info.spacing[a];
      double e1 = tree.info.origin[a] + (n - 0.5) * tree.info.spacing[a];
      RBF_CHECK_NEAR(b[2 * a], std::min(e0, e1), 1e-9);
      RBF_CHECK_NEAR(b[2 * a + 1], std::max(e0, e1), 1e-9);
    }
  }

  // 2. Cell arrays against the nodes (display arrays in world units).
  {
    vtkCellData* cd = htg->GetCellData();
    vtkDataArray* w0 = cd->GetArray("w0");
    vtkDataArray* w1 = cd->GetArray("w1");
    vtkDataArray* centre = cd->GetArray("Centre");
    vtkDataArray* sigma = cd->GetArray("Sigma");
    vtkDataArray* mn = cd->GetArray("Minimum");
    vtkDataArray* mx = cd->GetArray("Maximum");
    vtkDataArray* depth = cd->GetArray("Depth");
    RBF_CHECK(w0 && w1 && centre && sigma && mn && mx && depth);
    RBF_CHECK(cd->GetArray("CentreCode") && cd->GetArray("BoundCode") && cd->GetArray("OctreeSigma"));
    if (w0 && w1 && centre && sigma && mn && mx && depth)
    {
      std::vector<int> dep, cell;
      rbftest::nodeCells(tree, dep, cell);
      double worstCentre = 0, worstSigma = 0;
      int bad = 0;
      const double scale = (tree.info.boundHi - tree.info.boundLo) / 65535.0;
      for (vtkIdType i = 0; i < count; ++i)
      {
        const rbf::PackedNode& n = tree.nodes[i];
        bad += w0->GetTuple1(i) != n.w0 || w1->GetTuple1(i) != n.w1;
        bad += depth->GetTuple1(i) != dep[i];
        bad += std::fabs(mn->GetTuple1(i) - (tree.info.boundLo + n.vmin * scale)) > 1e-5;
        bad += std::fabs(mx->GetTuple1(i) - (tree.info.boundLo + n.vmax * scale)) > 1e-5;
        for (int a = 0; a < 3; ++a)
        {
          double muU = (cell[3 * i + a] + n.mu[a] / 256.0) / (1 << dep[i]);
          double muW = tree.info.origin[a] + tree.info.spacing[a] * (muU * tree.cubeSide() - 0.5);
          worstCentre = std::max(worstCentre, std::fabs(centre->GetComponent(i, a) - muW));
          double sW = n.sigma[a] * tree.cubeSide() * std::fabs(tree.info.spacing[a]);
          worstSigma = std::max(worstSigma, std::fabs(sigma->GetComponent(i, a) - sW) / sW);
        }
      }
      std::printf("arrays: worst centre deviation %.3g (world), worst relative sigma %.3g\n",
        worstCentre, worstSigma);
      RBF_CHECK(bad == 0);
      RBF_CHECK(worstCentre < 1e-4);
      RBF_CHECK(worstSigma < 1e-6);
    }
    vtkFieldData* fd = htg->GetFieldData();
    RBF_CHECK(fd->GetArray("RBFCount") && fd->GetArray("RBFCount")->GetTuple1(0) == count);
    RBF_CHECK(fd->GetArray("RBFLevels") && fd->GetArray("RBFLevels")->GetTuple1(0) == tree.levels());
    RBF_CHECK(fd->GetArray("RBFNodesPerLevel") &&
      fd->GetArray("RBFNodesPerLevel")->GetNumberOfTuples() == tree.levels());
    RBF_CHECK(fd->GetAbstractArray("RBFDescription") != nullptr);
    // Render memory (the Information panel's figure): the nodes at 32 bytes and the skip
    // grid the mapper makes at its default depth and budget: the tree holds no grid, so the
    // figure is the sparse grid's most bytes, at least what the one made here takes.
    rbf::Octree gridded = tree;
    RBF_CHECK(rbf::ensureRenderSkipGrid(gridded, rbf::defaultSkipGridDepth(gridded),
                rbf::preferredSkipGridBudget) &&
      !gridded.skipGrid.empty());
    const double gridBytes = static_cast<double>(rbf::sparseSkipGridMostBytes(gridded.skipGridDepth,
      rbf::skipGridBudgetBytes(tree, rbf::preferredSkipGridBudget)));
    RBF_CHECK(gridBytes >= 2.0 * static_cast<double>(gridded.skipGrid.size()));
    RBF_CHECK(fd->GetArray("RBFSkipGridBytes") &&
      fd->GetArray("RBFSkipGridBytes")->GetTuple1(0) == gridBytes);
    RBF_CHECK(fd->GetArray("RBFRenderMemoryBytes") &&
      fd->GetArray("RBFRenderMemoryBytes")->GetTuple1(0) == 32.0 * count + gridBytes);
  }

  // 3. Bit-exact round trip, for both file versions: .rbf -> HTG -> .rbf gives the same
  //    bytes (the compact file's encoding travels as RBFNodeEncoding; its per-level weight
  //    scales follow from the values). RBFNodeBytes is the nodes in memory (32 bytes each),
  //    RBFFileBytes the file.
  {
    rbf::Octree back;
    RBF_CHECK(vtkRBFOctreeConverter::FromHyperTreeGrid(htg, back, &err));
    RBF_CHECK(sameNodes(tree, back));
    RBF_CHECK(sameInfo(tree.info, back.info));
    rbf::Octree compactTree = tree;
    RBF_CHECK(rbf::quantizeOctree(compactTree, &err));
    const rbf::Octree* both[2] = { &tree, &compactTree };
    for (const rbf::Octree* t : both)
    {
      const std::vector<unsigned char> file = rbf::serializeOctree(*t, &err);
      rbf::Octree read, again;
      RBF_CHECK(rbf::readOctreeFromMemory(file.data(), file.size(), read, 0, &err));
      vtkNew<vtkHyperTreeGrid> g;
      RBF_CHECK(vtkRBFOctreeConverter::ToHyperTreeGrid(read, g, &err));
      RBF_CHECK(vtkRBFOctreeConverter::FromHyperTreeGrid(g, again, &err));
      RBF_CHECK(sameNodes(read, again) && sameInfo(read.info, again.info));
      RBF_CHECK(rbf::serializeOctree(again, &err) == file);
      vtkFieldData* gfd = g->GetFieldData();
      RBF_CHECK(gfd->GetArray("RBFNodeEncoding")->GetTuple1(0) ==
        static_cast<double>(t->info.encoding));
      RBF_CHECK(gfd->GetArray("RBFFileBytes")->GetTuple1(0) == static_cast<double>(file.size()));
      RBF_CHECK(gfd->GetArray("RBFNodeBytes")->GetTuple1(0) == 32.0 * read.nodes.size());
      std::printf("%s file: %zu bytes, through the HTG and back byte for byte\n",
        t->info.encoding == rbf::NodeEncoding::Compact ? "compact" : "32-byte", file.size());
    }
  }

  // 4. Through VTK's XML HTG writer and reader (another numbering of the same tree may come
  //    back; the structure walk must still recover the BFS buffer bit-exactly).
  {
    const std::string path = tmp + "/converter_roundtrip.htg";
    vtkNew<vtkXMLHyperTreeGridWriter> wr;
    wr->SetInputData(htg);
    wr->SetFileName(path.c_str());
    wr->SetDataModeToBinary();
    RBF_CHECK(wr->Write() == 1);
    vtkNew<vtkXMLHyperTreeGridReader> rd;
    rd->SetFileName(path.c_str());
    rd->Update();
    vtkHyperTreeGrid* in = rd->GetOutput();
    rbf::Octree back;
    // VTK 9.2's vtkXMLHyperTreeGridReader never calls ReadFieldData (the writer does write
    // it), so the OctreeInfo is lost: that must be reported, then supply it and go on.
    std::string e0;
    bool ok0 = vtkRBFOctreeConverter::FromHyperTreeGrid(in, back, &e0);
    std::printf("XML read without field data: %s\n", ok0 ? "accepted" : e0.c_str());
    if (!in->GetFieldData()->GetArray("RBFLog2N"))
    {
      RBF_CHECK(!ok0 && !e0.empty());
      in->GetFieldData()->ShallowCopy(htg->GetFieldData());
    }
    // VTK 9.2's reader also reads only one value per cell of multi-component cell arrays
    // (ReadArrayValues gets the vertex count, not vertices x components): detect it, then
    // require either a bit-exact octree or a clean rejection.
    vtkDataArray* osIn = in->GetCellData()->GetArray("OctreeSigma");
    vtkDataArray* osRef = htg->GetCellData()->GetArray("OctreeSigma");
    bool complete = osIn && osIn->GetNumberOfTuples() == count;
    for (vtkIdType i = 0; complete && i < count; ++i)
      for (int a = 0; a < 3; ++a)
        complete = complete && osIn->GetComponent(i, a) == osRef->GetComponent(i, a);
    bool ok = vtkRBFOctreeConverter::FromHyperTreeGrid(in, back, &err);
    std::printf("XML round trip (multi-component arrays %s): %s\n",
      complete ? "complete" : "truncated by the reader", ok ? "bit exact" : err.c_str());
    RBF_CHECK(ok == complete);
    if (complete)
    {
      RBF_CHECK(sameNodes(tree, back));
      RBF_CHECK(sameInfo(tree.info, back.info));
    }
    else
      RBF_CHECK(!err.empty());
    // Single-component arrays survive on every version, through VTK's renumbering.
    vtkDataArray* w1In = in->GetCellData()->GetArray("w1");
    RBF_CHECK(w1In && w1In->GetNumberOfTuples() == count);
    if (w1In && in->GetTree(0))
    {
      int bad = 0;
      for (vtkIdType v = 0; v < in->GetTree(0)->GetNumberOfVertices(); ++v)
        bad += w1In->GetTuple1(in->GetTree(0)->GetGlobalIndexFromLocal(v)) !=
          htg->GetCellData()->GetArray("w1")->GetTuple1(htg->GetTree(0)->GetGlobalIndexFromLocal(v));
      RBF_CHECK(bad == 0);
    }
  }

  // 5. Malformed grids are rejected with a message, never accepted or crashed on.
  auto expectReject = [&](vtkHyperTreeGrid* g, const char* what) {
    rbf::Octree o;
    std::string e;
    bool ok = vtkRBFOctreeConverter::FromHyperTreeGrid(g, o, &e);
    std::printf("  %-28s -> %s\n", what, ok ? "ACCEPTED" : e.c_str());
    RBF_CHECK(!ok);
    RBF_CHECK(!e.empty());
  };
  std::printf("malformed grids:\n");
  expectReject(nullptr, "null grid");
  {
    vtkNew<vtkHyperTreeGrid> g;
    expectReject(g, "empty grid");
  }
  {
    vtkNew<vtkHyperTreeGrid> g;
    g->DeepCopy(htg);
    g->GetCellData()->RemoveArray("OctreeSigma");
    expectReject(g, "missing OctreeSigma");
  }
  {
    vtkNew<vtkHyperTreeGrid> g;
    g->DeepCopy(htg);
    vtkNew<vtkFloatArray> shortW0;
    shortW0->SetName("w0");
    shortW0->SetNumberOfTuples(3);
    shortW0->FillValue(0.0f);
    g->GetCellData()->RemoveArray("w0");
    g->GetCellData()->AddArray(shortW0);
    expectReject(g, "too few w0 tuples");
  }
  {
    vtkNew<vtkHyperTreeGrid> g;
    g->DeepCopy(htg);
    g->GetFieldData()->RemoveArray("RBFLog2N");
    expectReject(g, "missing RBFLog2N");
  }
  {
    vtkNew<vtkHyperTreeGrid> g;
    g->DeepCopy(htg);
    vtkFloatArray::SafeDownCast(g->GetCellData()->GetArray("w1"))->SetValue(5, std::nanf(""));
    expectReject(g, "NaN weight");
  }
  {
    vtkNew<vtkHyperTreeGrid> g;
    g->DeepCopy(htg);
    vtkFloatArray::SafeDownCast(g->GetCellData()->GetArray("OctreeSigma"))->SetComponent(3, 1, 0.0f);
    expectReject(g, "zero width");
  }
  {
    vtkNew<vtkHyperTreeGrid> g;
    g->DeepCopy(htg);
    vtkNew<vtkBitArray> mask;
    mask->SetNumberOfTuples(count);
    for (vtkIdType i = 0; i < count; ++i)
      mask->SetValue(i, i == count - 1);
    g->SetMask(mask);
    expectReject(g, "masked cell");
  }
  {
    // A tree one level deeper than log2N allows.
    vtkNew<vtkHyperTreeGrid> g;
    g->DeepCopy(htg);
    vtkNew<vtkIntArray> l2;
    l2->SetName("RBFLog2N");
    l2->InsertNextValue(2);
    g->GetFieldData()->RemoveArray("RBFLog2N");
    g->GetFieldData()->AddArray(l2);
    vtkNew<vtkIntArray> dims;
    dims->SetName("RBFDimensions");
    dims->SetNumberOfComponents(3);
    dims->InsertNextTuple3(4, 4, 4);
    g->GetFieldData()->RemoveArray("RBFDimensions");
    g->GetFieldData()->AddArray(dims);
    expectReject(g, "deeper than log2N");
  }
  {
    vtkNew<vtkHyperTreeGrid> g;
    g->SetDimensions(3, 2, 2);
    g->SetBranchFactor(2);
    expectReject(g, "two root cells");
  }

  // 6. An invalid octree is refused on the way in too.
  {
    rbf::Octree bad = tree;
    bad.nodes[0].firstChild = 2;
    vtkNew<vtkHyperTreeGrid> g;
    std::string e;
    RBF_CHECK(!vtkRBFOctreeConverter::ToHyperTreeGrid(bad, g, &e));
    std::printf("  %-28s -> %s\n", "ToHyperTreeGrid bad child", e.c_str());
    std::fflush(stdout);
    RBF_CHECK(!e.empty());
  }
  return RBF_TEST_RESULT();
}
