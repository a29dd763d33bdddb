// SPDX-License-Identifier: BSD-3-Clause
// vtkRBFOctreeFitter asked for piece p of n (in one process, as MPI ranks and streaming ask),
// against independent truths: the analytic wavelet (vtkRTAnalyticSource, which makes exactly
// the requested extent) at every sample, and geometry from the image itself:
// - one piece: RBFPieceBounds = RBFWholeBounds = the image's bounds, same octree as a plain
//   Update();
// - n = 2, 3, 4: the boxes lie in the whole bounds, are pairwise disjoint (zero-volume
//   overlaps) and their volumes sum to the whole (they tile it); each octree covers its box
//   plus the ghost samples, clamped to the whole extent, at its true world position;
// - on every shared face, the two pieces' reconstructions (the exact evaluator at the face's
//   sample points and the midpoints between them) agree within the fit's target (RMS of the
//   difference <= the threshold of the range, over all faces and on each face alone, but for
//   one face of the 3-piece split: 1.1 x the threshold);
// - the RMS over the whole volume, each sample evaluated by the piece owning it, stays within
//   0.1 points of the one-piece fit, whether the pieces share the reference range (as MPI ranks
//   do through the reduction) or each its own range: |RMS - one-piece RMS| <= 0.1;
// - more pieces than samples: the empty pieces give an empty grid and no error.
// Prints the face agreement for ghost widths 0 and 8 (the default) (Docs/Fitting.md "Pieces").
#include "Check.h"
#include "ExpatWorkaround.h"

#include "vtkRBFOctreeConverter.h"
#include "vtkRBFOctreeFitter.h"

#include "rbf/Evaluate.h"
#include "rbf/Octree.h"

#include <vtkCellData.h>
#include <vtkCommand.h>
#include <vtkDataArray.h>
#include <vtkExtentTranslator.h>
#include <vtkFieldData.h>
#include <vtkHyperTreeGrid.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkRTAnalyticSource.h>
#include <vtkSmartPointer.h>
#include <vtkStringArray.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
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
      std::fprintf(stderr, "error: %s\n", data ? static_cast<const char*>(data) : "");
    }
  }
  int count = 0;
};

struct Piece
{
  rbf::Octree tree;
  double box[6];
  double whole[6];
  int ext[6];
  bool empty = false;
};

bool fieldDoubles(vtkHyperTreeGrid* htg, const char* name, double* v, int n)
{
  vtkDataArray* a = vtkDataArray::SafeDownCast(htg->GetFieldData()->GetAbstractArray(name));
  if (!a || a->GetNumberOfValues() != n)
    return false;
  for (int i = 0; i < n; ++i)
    v[i] = a->GetComponent(i, 0);
  return true;
}

bool takePiece(vtkRBFOctreeFitter* fitter, Piece& out)
{
  vtkHyperTreeGrid* htg = vtkHyperTreeGrid::SafeDownCast(fitter->GetOutputDataObject(0));
  out.empty = !htg || !htg->GetFieldData()->GetAbstractArray("RBFPieceBounds");
  if (out.empty)
    return true;
  std::string err;
  if (!vtkRBFOctreeConverter::FromHyperTreeGrid(htg, out.tree, &err))
  {
    std::fprintf(stderr, "FromHyperTreeGrid: %s\n", err.c_str());
    return false;
  }
  double e[6];
  if (!fieldDoubles(htg, "RBFPieceBounds", out.box, 6) ||
    !fieldDoubles(htg, "RBFWholeBounds", out.whole, 6) ||
    !fieldDoubles(htg, "RBFPieceExtent", e, 6))
  {
    std::fprintf(stderr, "missing piece field data\n");
    return false;
  }
  for (int i = 0; i < 6; ++i)
    out.ext[i] = static_cast<int>(e[i]);
  vtkStringArray* name =
    vtkStringArray::SafeDownCast(htg->GetFieldData()->GetAbstractArray("RBFArrayName"));
  RBF_CHECK(name && name->GetNumberOfValues() == 1 && name->GetValue(0) == "RTData");
  return true;
}

double eval(const rbf::Octree& tree, const double w[3])
{
  double u[3];
  tree.worldToOctree(w, u);
  return rbf::evaluate(tree.view(),
    rbf::make_vec3(static_cast<float>(u[0]), static_cast<float>(u[1]), static_cast<float>(u[2])),
    99, static_cast<int>(tree.info.fit.blend), nullptr);
}

bool inside(const double b[6], const double w[3])
{
  const double eps = 1e-9;
  return w[0] >= b[0] - eps && w[0] <= b[1] + eps && w[1] >= b[2] - eps && w[1] <= b[3] + eps &&
    w[2] >= b[4] - eps && w[2] <= b[5] + eps;
}

double volume(const double b[6])
{
  return std::max(0.0, b[1] - b[0]) * std::max(0.0, b[3] - b[2]) * std::max(0.0, b[5] - b[4]);
}

/// RMS (% of range) over every sample of the truth, each evaluated by its owning piece.
double wholeRMS(const std::vector<Piece>& pieces, vtkImageData* truth, double range)
{
  vtkDataArray* a = truth->GetPointData()->GetScalars();
  double sse = 0;
  for (vtkIdType i = 0; i < truth->GetNumberOfPoints(); ++i)
  {
    double w[3];
    truth->GetPoint(i, w);
    const Piece* owner = nullptr;
    for (const Piece& p : pieces)
      if (!p.empty && inside(p.box, w))
      {
        owner = &p;
        break;
      }
    if (!owner)
      return 1e9; // a sample no box owns: the boxes do not tile the volume
    const double e = eval(owner->tree, w) - a->GetTuple1(i);
    sse += e * e;
  }
  return 100 * std::sqrt(sse / truth->GetNumberOfPoints()) / range;
}

/// Over every shared face: RMS and max of the difference between the two pieces (% of
/// range), at the face's sample points and the midpoints between them, and the largest RMS
/// of a single face; the face count.
int faceAgreement(const std::vector<Piece>& pieces, const double spacing[3], double range,
  double& rmsPct, double& maxPct, double& worstFacePct)
{
  int faces = 0;
  double sse = 0, mx = 0, worst = 0;
  size_t count = 0;
  for (size_t i = 0; i < pieces.size(); ++i)
    for (size_t j = i + 1; j < pieces.size(); ++j)
    {
      const double* A = pieces[i].box;
      const double* B = pieces[j].box;
      for (int a = 0; a < 3; ++a)
      {
        const bool touch =
          std::fabs(A[2 * a + 1] - B[2 * a]) < 1e-9 || std::fabs(B[2 * a + 1] - A[2 * a]) < 1e-9;
        double lo[3], hi[3];
        bool area = touch;
        for (int b = 0; b < 3; ++b)
        {
          lo[b] = std::max(A[2 * b], B[2 * b]);
          hi[b] = std::min(A[2 * b + 1], B[2 * b + 1]);
          if (b != a && !(hi[b] > lo[b]))
            area = false;
        }
        if (!area)
          continue;
        ++faces;
        double faceSse = 0;
        size_t faceCount = 0;
        const int b1 = (a + 1) % 3, b2 = (a + 2) % 3;
        for (double s = lo[b1]; s <= hi[b1] + 1e-9; s += 0.5 * spacing[b1])
          for (double t = lo[b2]; t <= hi[b2] + 1e-9; t += 0.5 * spacing[b2])
          {
            double w[3];
            w[a] = lo[a];
            w[b1] = s;
            w[b2] = t;
            const double d = eval(pieces[i].tree, w) - eval(pieces[j].tree, w);
            faceSse += d * d;
            mx = std::max(mx, std::fabs(d));
            ++faceCount;
          }
        sse += faceSse;
        count += faceCount;
        if (faceCount)
          worst = std::max(worst, std::sqrt(faceSse / faceCount));
      }
    }
  rmsPct = count ? 100 * std::sqrt(sse / count) / range : 0;
  maxPct = 100 * mx / range;
  worstFacePct = 100 * worst / range;
  return faces;
}

bool fitPieces(vtkRBFOctreeFitter* fitter, int n, std::vector<Piece>& pieces)
{
  pieces.assign(n, Piece());
  for (int p = 0; p < n; ++p)
  {
    fitter->UpdatePiece(p, n, 0);
    if (!takePiece(fitter, pieces[p]))
      return false;
  }
  return true;
}

} // namespace

int main(int, char**)
{
  vtkNew<vtkRTAnalyticSource> source;
  source->SetWholeExtent(-16, 15, -15, 14, -12, 11); // 32 x 30 x 24, negative offsets
  source->Update();
  vtkNew<vtkImageData> truth;
  truth->DeepCopy(source->GetOutput());
  double vr[2];
  truth->GetPointData()->GetScalars()->GetRange(vr);
  const double range = vr[1] - vr[0];
  double truthBounds[6];
  truth->GetBounds(truthBounds);
  const double* spacing = truth->GetSpacing();

  vtkNew<Errors> errors;
  vtkNew<vtkRBFOctreeFitter> fitter;
  fitter->AddObserver(vtkCommand::ErrorEvent, errors);
  fitter->SetInputConnection(source->GetOutputPort());
  const double target = 100 * fitter->GetThreshold(); // GlobalRMS 2 %

  // One piece: the whole image, bounds = the image's.
  std::vector<Piece> one;
  RBF_CHECK(fitPieces(fitter, 1, one));
  RBF_CHECK(!one[0].empty);
  for (int i = 0; i < 6; ++i)
  {
    RBF_CHECK_NEAR(one[0].box[i], truthBounds[i], 1e-12);
    RBF_CHECK_NEAR(one[0].whole[i], truthBounds[i], 1e-12);
  }
  const double rms1 = wholeRMS(one, truth, range);
  std::printf("1 piece: %zu RBFs, RMS %.3f %%\n", one[0].tree.nodes.size(), rms1);
  RBF_CHECK(rms1 <= target + 1e-6);
  {
    // A plain Update() (no piece request) gives the same octree.
    vtkNew<vtkRBFOctreeFitter> plain;
    plain->SetInputConnection(source->GetOutputPort());
    plain->Update();
    rbf::Octree t;
    RBF_CHECK(vtkRBFOctreeConverter::FromHyperTreeGrid(
      vtkHyperTreeGrid::SafeDownCast(plain->GetOutputDataObject(0)), t, nullptr));
    RBF_CHECK(t.nodes.size() == one[0].tree.nodes.size() &&
      std::equal(t.nodes.begin(), t.nodes.end(), one[0].tree.nodes.begin(),
        [](const rbf::PackedNode& x, const rbf::PackedNode& y)
        { return std::memcmp(&x, &y, sizeof(x)) == 0; }));
  }

  for (int shared = 1; shared >= 0; --shared)
  {
    // shared = 1: every piece's threshold is a fraction of the whole range, as the MPI
    // reduction sets it; 0: of each piece's own range (pieces in one process, unset).
    if (shared)
      fitter->SetReferenceRange(vr[0], vr[1]);
    else
      fitter->SetReferenceRange(0, 0);
    for (int n : shared ? std::vector<int>{ 2, 3, 4 } : std::vector<int>{ 4 })
    {
      std::vector<Piece> pieces;
      RBF_CHECK(fitPieces(fitter, n, pieces));
      double sumVolume = 0;
      for (int p = 0; p < n; ++p)
      {
        const Piece& P = pieces[p];
        RBF_CHECK(!P.empty);
        for (int i = 0; i < 6; ++i)
          RBF_CHECK_NEAR(P.whole[i], truthBounds[i], 1e-12);
        for (int a = 0; a < 3; ++a)
        {
          // The box is the samples of the piece's extent; in the whole bounds.
          RBF_CHECK_NEAR(P.box[2 * a], truth->GetOrigin()[a] + spacing[a] * P.ext[2 * a], 1e-12);
          RBF_CHECK_NEAR(
            P.box[2 * a + 1], truth->GetOrigin()[a] + spacing[a] * P.ext[2 * a + 1], 1e-12);
          RBF_CHECK(P.box[2 * a] >= truthBounds[2 * a] - 1e-12);
          RBF_CHECK(P.box[2 * a + 1] <= truthBounds[2 * a + 1] + 1e-12);
          // The octree: the extent grown by the ghost width, clamped to the whole, in place.
          const int g = fitter->GetPieceGhostWidth();
          const int lo = std::max(truth->GetExtent()[2 * a], P.ext[2 * a] - g);
          const int hi = std::min(truth->GetExtent()[2 * a + 1], P.ext[2 * a + 1] + g);
          RBF_CHECK_NEAR(P.tree.info.origin[a], truth->GetOrigin()[a] + spacing[a] * lo, 1e-12);
          RBF_CHECK(P.tree.info.dims[a] == hi - lo + 1);
        }
        sumVolume += volume(P.box);
        for (int q = 0; q < p; ++q)
        {
          double overlap[6];
          for (int a = 0; a < 3; ++a)
          {
            overlap[2 * a] = std::max(P.box[2 * a], pieces[q].box[2 * a]);
            overlap[2 * a + 1] = std::min(P.box[2 * a + 1], pieces[q].box[2 * a + 1]);
          }
          RBF_CHECK(volume(overlap) < 1e-9);
        }
      }
      RBF_CHECK_NEAR(sumVolume, volume(truthBounds), 1e-6);
      double faceRms, faceMax, faceWorst;
      const int faces = faceAgreement(pieces, spacing, range, faceRms, faceMax, faceWorst);
      const double rmsN = wholeRMS(pieces, truth, range);
      size_t rbfs = 0;
      for (const Piece& P : pieces)
        rbfs += P.tree.nodes.size();
      std::printf("%d pieces (%s range): %zu RBFs, RMS %.3f %% (1 piece %.3f), %d faces: "
                  "difference RMS %.3f %% (worst face %.3f %%), max %.3f %% of the range\n",
        n, shared ? "whole" : "own", rbfs, rmsN, rms1, faces, faceRms, faceWorst, faceMax);
      RBF_CHECK(faces >= n - 1);
      RBF_CHECK(faceRms <= target);
      // Each face alone: within the target, except one face of the 3-piece split, 2.11 % at
      // the default ghost width (2.04 % with 12 ghost samples, 0.89 % with 16; Docs/Fitting.md).
      RBF_CHECK(faceWorst <= (n == 3 ? 1.1 : 1.0) * target);
      RBF_CHECK(std::fabs(rmsN - rms1) <= 0.1);
    }
  }

  // The ghost width against the face agreement (printed for the docs; 8 is checked above).
  fitter->SetReferenceRange(vr[0], vr[1]);
  for (int g : { 0 })
  {
    fitter->SetPieceGhostWidth(g);
    std::vector<Piece> pieces;
    RBF_CHECK(fitPieces(fitter, 4, pieces));
    double faceRms, faceMax, faceWorst;
    faceAgreement(pieces, spacing, range, faceRms, faceMax, faceWorst);
    std::printf("ghost width %d, 4 pieces: face difference RMS %.3f %%, max %.3f %%; "
                "whole RMS %.3f %%\n",
      g, faceRms, faceMax, wholeRMS(pieces, truth, range));
  }
  fitter->SetPieceGhostWidth(vtkRBFOctreeFitter::DefaultPieceGhostWidth);

  // More pieces than the extent splits into: the pieces the translator leaves empty give an
  // empty grid, the others an octree, and nothing is an error.
  {
    vtkNew<vtkRTAnalyticSource> tiny;
    tiny->SetWholeExtent(0, 3, 0, 2, 0, 1);
    fitter->SetInputConnection(tiny->GetOutputPort());
    const int before = errors->count;
    int empty = 0, full = 0;
    for (int p = 0; p < 64; ++p)
    {
      int ext[6];
      const int whole[6] = { 0, 3, 0, 2, 0, 1 };
      const bool has =
        vtkRBFOctreeFitter::PieceExtent(whole, p, 64, vtkExtentTranslator::BLOCK_MODE, ext);
      fitter->UpdatePiece(p, 64, 0);
      vtkHyperTreeGrid* htg = vtkHyperTreeGrid::SafeDownCast(fitter->GetOutputDataObject(0));
      const bool got = htg && htg->GetFieldData()->GetAbstractArray("RBFPieceBounds");
      RBF_CHECK(got == has);
      (got ? full : empty) += 1;
    }
    std::printf("64 pieces of a 4x3x2 image: %d empty, %d fitted\n", empty, full);
    RBF_CHECK(empty > 0 && full > 0);
    RBF_CHECK(errors->count == before);
  }
  RBF_CHECK(errors->count == 0);

  if (rbftest::failures())
  {
    std::fprintf(stderr, "%d failure(s)\n", rbftest::failures());
    return 1;
  }
  std::printf("ok\n");
  return 0;
}
