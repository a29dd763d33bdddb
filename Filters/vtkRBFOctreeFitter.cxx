// SPDX-License-Identifier: BSD-3-Clause
#include "vtkRBFOctreeFitter.h"

#include "RBFBlendSetting.h"

#include "RBFImageInput.h"
#include "RBFParallelIndex.h"
#include "vtkRBFOctreeConverter.h"

#include "rbf/Blend.h"
#include "rbf/Bounds.h"
#include "rbf/Evaluate.h"
#include "rbf/FileFormat.h"
#include "rbf/Fit.h"

#include "vtkDataArray.h"
#include "vtkDataObject.h"
#include "vtkDoubleArray.h"
#include "vtkExtentTranslator.h"
#include "vtkFieldData.h"
#include "vtkHyperTreeGrid.h"
#include "vtkIntArray.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkInformationIntegerRequestKey.h"
#include "vtkInformationVector.h"
#include "vtkMatrix3x3.h"
#include "vtkMultiProcessController.h"
#include "vtkNew.h"
#include "vtkObjectFactory.h"
#include "vtkPointData.h"
#include "vtkStreamingDemandDrivenPipeline.h"
#include "vtkStringArray.h"

#ifdef _OPENMP
#include <omp.h>
#endif

#include <algorithm>
#include <atomic>
#include <cmath>
#include <functional>
#include <string>
#include <vector>

vtkStandardNewMacro(vtkRBFOctreeFitter);

//------------------------------------------------------------------------------
bool vtkRBFOctreeFitter::ScalarKindFor(int vtkType, rbf::ScalarKind* out)
{
  switch (vtkType)
  {
    case VTK_CHAR:
    case VTK_SIGNED_CHAR:
      *out = rbf::ScalarKind::Int8;
      return true;
    case VTK_UNSIGNED_CHAR:
      *out = rbf::ScalarKind::UInt8;
      return true;
    case VTK_SHORT:
      *out = rbf::ScalarKind::Int16;
      return true;
    case VTK_UNSIGNED_SHORT:
      *out = rbf::ScalarKind::UInt16;
      return true;
    case VTK_INT:
      *out = rbf::ScalarKind::Int32;
      return true;
    case VTK_UNSIGNED_INT:
      *out = rbf::ScalarKind::UInt32;
      return true;
    case VTK_LONG:
      *out = sizeof(long) == 8 ? rbf::ScalarKind::Int64 : rbf::ScalarKind::Int32;
      return true;
    case VTK_UNSIGNED_LONG:
      *out = sizeof(unsigned long) == 8 ? rbf::ScalarKind::UInt64 : rbf::ScalarKind::UInt32;
      return true;
    case VTK_LONG_LONG:
    case VTK_ID_TYPE:
      *out = sizeof(vtkIdType) == 8 || vtkType == VTK_LONG_LONG ? rbf::ScalarKind::Int64
                                                               : rbf::ScalarKind::Int32;
      return true;
    case VTK_UNSIGNED_LONG_LONG:
      *out = rbf::ScalarKind::UInt64;
      return true;
    case VTK_FLOAT:
      *out = rbf::ScalarKind::Float32;
      return true;
    case VTK_DOUBLE:
      *out = rbf::ScalarKind::Float64;
      return true;
    default:
      return false;
  }
}

//------------------------------------------------------------------------------
namespace
{

/// The share of the progress that the skip grid at the end of a fit takes (it costs a few
/// percent of the fit's time on the volumes of Docs/Rendering.md).
constexpr double GridShare = 0.05;

/// RMS (data units) of the octree against the input over the samples of ext.
double OwnSamplesRMS(const rbf::Octree& tree, vtkImageData* input, vtkDataArray* array,
  int component, const int ext[6], int threads)
{
#ifdef _OPENMP
  if (threads <= 0)
    threads = omp_get_max_threads();
#endif
  const int* e = input->GetExtent();
  const double* origin = input->GetOrigin();
  const double* spacing = input->GetSpacing();
  const vtkIdType nx = e[1] - e[0] + 1, ny = e[3] - e[2] + 1;
  const rbf::OctreeView view = tree.view();
  const int blend = static_cast<int>(tree.info.fit.blend);
  double sse = 0;
  const int z0 = ext[4], z1 = ext[5];
#pragma omp parallel for reduction(+ : sse) schedule(dynamic, 1) num_threads(threads)
  for (int z = z0; z <= z1; ++z)
    for (int y = ext[2]; y <= ext[3]; ++y)
      for (int x = ext[0]; x <= ext[1]; ++x)
      {
        const double w[3] = { origin[0] + spacing[0] * x, origin[1] + spacing[1] * y,
          origin[2] + spacing[2] * z };
        double u[3];
        tree.worldToOctree(w, u);
        const float f = rbf::evaluate(view,
          rbf::make_vec3(static_cast<float>(u[0]), static_cast<float>(u[1]),
            static_cast<float>(u[2])),
          99, blend, nullptr);
        const vtkIdType id = (x - e[0]) + nx * ((y - e[2]) + ny * static_cast<vtkIdType>(z - e[4]));
        const double d = f - array->GetComponent(id, component);
        sse += d * d;
      }
  const double n = double(ext[1] - ext[0] + 1) * (ext[3] - ext[2] + 1) * (ext[5] - ext[4] + 1);
  return std::sqrt(sse / n);
}
/// The global controller when piece `piece` of `pieces` is this process's share of a
/// distributed fit (one piece per MPI process, ParaView's own controller); else null.
vtkMultiProcessController* DistributedController(int piece, int pieces)
{
  vtkMultiProcessController* c = vtkMultiProcessController::GetGlobalController();
  return pieces > 1 && c && c->GetNumberOfProcesses() == pieces && c->GetLocalProcessId() == piece
    ? c
    : nullptr;
}

/// Whether every process reports ok (a reduction all processes call at the same point).
bool AllProcesses(vtkMultiProcessController* c, bool ok)
{
  int mine = ok ? 1 : 0, all = 0;
  return c->AllReduce(&mine, &all, 1, vtkCommunicator::MIN_OP) != 0 && all == 1;
}

/// FitControl::reduce over the processes of c.
std::function<bool(double*, size_t, rbf::FitControl::ReduceOp)> AllReduceOf(
  vtkMultiProcessController* c)
{
  return [c](double* v, size_t n, rbf::FitControl::ReduceOp op) {
    const int vop = op == rbf::FitControl::ReduceOp::Sum
      ? vtkCommunicator::SUM_OP
      : (op == rbf::FitControl::ReduceOp::Max ? vtkCommunicator::MAX_OP : vtkCommunicator::MIN_OP);
    std::vector<double> all(n);
    if (!c->AllReduce(v, all.data(), static_cast<vtkIdType>(n), vop))
      return false;
    std::copy(all.begin(), all.end(), v);
    return true;
  };
}

/// A distributed piece's place in the whole image (extents: whole, own without ghosts, the
/// input's): the owned samples are the own extent without the plane it shares with the next
/// piece, so that the owned boxes tile the image.
void SetPieceGeometry(
  const int whole[6], const int own[6], const int input[6], bool empty, rbf::FitInput& in)
{
  for (int a = 0; a < 3; ++a)
  {
    in.wholeDims[a] = whole[2 * a + 1] - whole[2 * a] + 1;
    in.offset[a] = input[2 * a] - whole[2 * a];
    in.ownedLo[a] = empty ? 0 : own[2 * a] - whole[2 * a];
    in.ownedHi[a] =
      empty ? 0 : own[2 * a + 1] - whole[2 * a] + (own[2 * a + 1] == whole[2 * a + 1] ? 1 : 0);
  }
}

/// The input's problems as an error on self: empty, not covering the piece's own extent
/// (own: null for one piece), no array, not point data.
bool CheckInput(vtkObject* self, vtkImageData* input, const int* own, int piece, int pieces,
  vtkDataArray* array, int association)
{
  int dims[3];
  input->GetDimensions(dims);
  if (dims[0] < 1 || dims[1] < 1 || dims[2] < 1 || input->GetNumberOfPoints() < 1)
  {
    vtkErrorWithObjectMacro(self, "the input image is empty");
    return false;
  }
  const int* e = input->GetExtent();
  for (int a = 0; own && a < 3; ++a)
    if (e[2 * a] > own[2 * a] || e[2 * a + 1] < own[2 * a + 1])
    {
      vtkErrorWithObjectMacro(self, "the input's extent ("
          << e[0] << ".." << e[1] << ", " << e[2] << ".." << e[3] << ", " << e[4] << ".." << e[5]
          << ") does not cover piece " << piece << " of " << pieces
          << ": the upstream ignored the request");
      return false;
    }
  if (!array)
  {
    vtkErrorWithObjectMacro(
      self, "no input array to fit (set the point scalars or SetInputArrayToProcess)");
    return false;
  }
  if (association != vtkDataObject::FIELD_ASSOCIATION_POINTS)
  {
    vtkErrorWithObjectMacro(self,
      "the array to fit must be point data, got another association for "
        << (array->GetName() ? array->GetName() : "(unnamed)"));
    return false;
  }
  return true;
}
} // namespace

//------------------------------------------------------------------------------
vtkRBFOctreeFitter::vtkRBFOctreeFitter()
{
  this->SetNumberOfInputPorts(1);
  this->SetNumberOfOutputPorts(1);
  this->SetInputArrayToProcess(
    0, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS, vtkDataSetAttributes::SCALARS);
}

//------------------------------------------------------------------------------
static_assert(rbf::blendToInt(rbf::kDefaultBlend) == 8, "the header's Blend initialiser");

void vtkRBFOctreeFitter::SetBlend(int n)
{
  rbfvtk::SetBlendChecked(this, n, this->Blend);
}

//------------------------------------------------------------------------------
int vtkRBFOctreeFitter::FillInputPortInformation(int, vtkInformation* info)
{
  info->Set(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkImageData");
  return 1;
}

int vtkRBFOctreeFitter::FillOutputPortInformation(int, vtkInformation* info)
{
  info->Set(vtkDataObject::DATA_TYPE_NAME(), "vtkHyperTreeGrid");
  return 1;
}

//------------------------------------------------------------------------------
int vtkRBFOctreeFitter::RequestDataObject(
  vtkInformation*, vtkInformationVector**, vtkInformationVector* outputVector)
{
  vtkInformation* outInfo = outputVector->GetInformationObject(0);
  vtkHyperTreeGrid* out = vtkHyperTreeGrid::SafeDownCast(outInfo->Get(vtkDataObject::DATA_OBJECT()));
  if (!out)
  {
    vtkNew<vtkHyperTreeGrid> htg;
    outInfo->Set(vtkDataObject::DATA_OBJECT(), htg);
  }
  return 1;
}

//------------------------------------------------------------------------------
bool vtkRBFOctreeFitter::PieceExtent(
  const int whole[6], int piece, int pieces, int splitMode, int ext[6])
{
  for (int i = 0; i < 6; ++i)
    ext[i] = whole[i];
  if (whole[0] > whole[1] || whole[2] > whole[3] || whole[4] > whole[5] || pieces < 1 ||
    piece < 0 || piece >= pieces)
    return false;
  if (pieces == 1)
    return true;
  vtkNew<vtkExtentTranslator> et;
  int w[6];
  std::copy(whole, whole + 6, w);
  return et->PieceToExtentThreadSafe(piece, pieces, 0, w, ext, splitMode, 0) != 0 &&
    ext[0] <= ext[1] && ext[2] <= ext[3] && ext[4] <= ext[5];
}

void vtkRBFOctreeFitter::ExtentBounds(
  const double origin[3], const double spacing[3], const int ext[6], double bounds[6])
{
  for (int a = 0; a < 3; ++a)
  {
    const double e0 = origin[a] + spacing[a] * ext[2 * a];
    const double e1 = origin[a] + spacing[a] * ext[2 * a + 1];
    bounds[2 * a] = std::min(e0, e1);
    bounds[2 * a + 1] = std::max(e0, e1);
  }
}

struct vtkRBFOctreeFitter::PieceRequest
{
  int piece = 0, pieces = 1, ghosts = 0;
  bool empty = false;
  int whole[6] = { 0, -1, 0, -1, 0, -1 };
  int own[6] = { 0, -1, 0, -1, 0, -1 };    // the piece's extent, without ghosts
  int fitted[6] = { 0, -1, 0, -1, 0, -1 }; // own + ghosts, clamped to whole
};

bool vtkRBFOctreeFitter::GetPieceRequest(
  vtkInformation* inInfo, vtkInformation* outInfo, PieceRequest& r) const
{
  using SDDP = vtkStreamingDemandDrivenPipeline;
  if (!inInfo || !inInfo->Has(SDDP::WHOLE_EXTENT()))
    return false;
  inInfo->Get(SDDP::WHOLE_EXTENT(), r.whole);
  if (outInfo && outInfo->Has(SDDP::UPDATE_NUMBER_OF_PIECES()))
  {
    r.pieces = std::max(1, outInfo->Get(SDDP::UPDATE_NUMBER_OF_PIECES()));
    r.piece =
      outInfo->Has(SDDP::UPDATE_PIECE_NUMBER()) ? outInfo->Get(SDDP::UPDATE_PIECE_NUMBER()) : 0;
    r.ghosts = outInfo->Has(SDDP::UPDATE_NUMBER_OF_GHOST_LEVELS())
      ? outInfo->Get(SDDP::UPDATE_NUMBER_OF_GHOST_LEVELS())
      : 0;
  }
  // The split the pipeline uses for this request (vtkStreamingDemandDrivenPipeline::
  // CopyDefaultInformation): BLOCK_MODE unless the request names another.
  const int mode = outInfo && outInfo->Has(vtkExtentTranslator::UPDATE_SPLIT_MODE())
    ? outInfo->Get(vtkExtentTranslator::UPDATE_SPLIT_MODE())
    : vtkExtentTranslator::BLOCK_MODE;
  // An empty whole image is the input's error (RequestData), not an empty piece.
  const bool wholeEmpty =
    r.whole[0] > r.whole[1] || r.whole[2] > r.whole[3] || r.whole[4] > r.whole[5];
  r.empty = !wholeEmpty && !PieceExtent(r.whole, r.piece, r.pieces, mode, r.own);
  std::copy(r.own, r.own + 6, r.fitted);
  if (r.pieces > 1 && !r.empty)
  {
    // A distributed fit's fine depths read DistributedGhostWidth samples beyond the faces.
    const int dist = DistributedController(r.piece, r.pieces) ? rbf::DistributedGhostWidth : 0;
    const int g = std::max(std::max(this->PieceGhostWidth, dist), std::max(0, r.ghosts));
    for (int a = 0; a < 3; ++a)
    {
      r.fitted[2 * a] = std::max(r.whole[2 * a], r.own[2 * a] - g);
      r.fitted[2 * a + 1] = std::min(r.whole[2 * a + 1], r.own[2 * a + 1] + g);
    }
  }
  return true;
}

//------------------------------------------------------------------------------
int vtkRBFOctreeFitter::RequestInformation(
  vtkInformation*, vtkInformationVector**, vtkInformationVector* outputVector)
{
  vtkInformation* outInfo = outputVector->GetInformationObject(0);
  outInfo->Set(CAN_HANDLE_PIECE_REQUEST(), 1);
  // The executive copies the image's WHOLE_EXTENT onto the output. The output is a one-tree
  // grid (extent 0..1), which never contains that extent as the update extent, so every
  // Update would fit again (ParaView updates many times per picture). Pieces and ghost
  // levels still decide when it must.
  outInfo->Remove(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT());
  return 1;
}

//------------------------------------------------------------------------------
int vtkRBFOctreeFitter::RequestUpdateExtent(
  vtkInformation*, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  // One piece: the whole image. Piece p of n: its extent and the ghosts its border nodes
  // are fitted on; an empty piece asks for nothing.
  vtkInformation* inInfo = inputVector[0]->GetInformationObject(0);
  PieceRequest r;
  if (this->GetPieceRequest(inInfo, outputVector->GetInformationObject(0), r))
  {
    const int none[6] = { 0, -1, 0, -1, 0, -1 };
    inInfo->Set(vtkStreamingDemandDrivenPipeline::UPDATE_EXTENT(), r.empty ? none : r.fitted, 6);
    inInfo->Set(vtkStreamingDemandDrivenPipeline::EXACT_EXTENT(), 1);
    // The extent is the whole request: upstream, a piece number left on the input would be
    // split again (an image source makes piece p of n of the extent it is given).
    inInfo->Set(vtkStreamingDemandDrivenPipeline::UPDATE_PIECE_NUMBER(), 0);
    inInfo->Set(vtkStreamingDemandDrivenPipeline::UPDATE_NUMBER_OF_PIECES(), 1);
    inInfo->Set(vtkStreamingDemandDrivenPipeline::UPDATE_NUMBER_OF_GHOST_LEVELS(), 0);
  }
  return 1;
}

//------------------------------------------------------------------------------
void vtkRBFOctreeFitter::ReferenceRangeFor(
  const PieceRequest& r, const double pieceRange[2], double ref[2], double global[2])
{
  ref[0] = global[0] = pieceRange[0];
  ref[1] = global[1] = pieceRange[1];
  const bool user = this->ReferenceRange[1] > this->ReferenceRange[0];
  if (user)
  {
    ref[0] = this->ReferenceRange[0];
    ref[1] = this->ReferenceRange[1];
  }
  vtkMultiProcessController* c = DistributedController(r.piece, r.pieces);
  if (!c)
    return;
  // Every process reaches this call once per fit (RequestData calls it before any return),
  // so the reduction never waits for a process that gave up on its piece.
  double mine[2] = { -pieceRange[0], pieceRange[1] }, all[2] = { 0, 0 };
  if (!(pieceRange[1] >= pieceRange[0]))
    mine[0] = mine[1] = -VTK_DOUBLE_MAX; // no samples here: no say in the range
  c->AllReduce(mine, all, 2, vtkCommunicator::MAX_OP);
  if (all[1] >= -all[0])
  {
    global[0] = -all[0];
    global[1] = all[1];
    if (!user)
    {
      ref[0] = global[0];
      ref[1] = global[1];
    }
  }
}
//------------------------------------------------------------------------------
int vtkRBFOctreeFitter::RequestData(
  vtkInformation*, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  vtkImageData* input = vtkImageData::GetData(inputVector[0], 0);
  vtkHyperTreeGrid* output = vtkHyperTreeGrid::GetData(outputVector, 0);
  if (output)
    output->Initialize();
  this->NumberOfRBFs = 0;
  this->NumberOfWholeRBFs = 0;
  this->NumberOfLevels = 0;
  this->RMSErrorPercent = -1.0;
  this->MaxErrorPercent = -1.0;
  this->Bytes = 0;
  this->FitSeconds = 0.0;

  PieceRequest r;
  if (!this->GetPieceRequest(
        inputVector[0]->GetInformationObject(0), outputVector->GetInformationObject(0), r))
    r = PieceRequest();
  int association = vtkDataObject::FIELD_ASSOCIATION_POINTS;
  vtkDataArray* array = input ? this->GetInputArrayToProcess(0, inputVector, association) : nullptr;
  // The piece's range, then the reference range (collective over MPI processes) before any
  // return, so that no process waits in the reduction for one that gave up.
  double pieceRange[2] = { 1.0, 0.0 };
  if (array && association == vtkDataObject::FIELD_ASSOCIATION_POINTS && !r.empty &&
    this->Component < array->GetNumberOfComponents() && array->GetNumberOfTuples() > 0)
    array->GetRange(pieceRange, this->Component);
  double ref[2], global[2];
  this->ReferenceRangeFor(r, pieceRange, ref, global);
  // One piece per MPI process: the processes fit the whole image's octree together, every
  // process each piece's share (an empty piece too: it takes part in the reductions).
  vtkMultiProcessController* dist = DistributedController(r.piece, r.pieces);

  bool ready = input && output;
  if (!ready)
    vtkErrorMacro("missing input image or output grid");
  if (!dist && (!ready || r.empty))
    return ready ? 1 : 0; // empty: more pieces than the extent can be split into
  ready = ready &&
    (r.empty || CheckInput(this, input, r.pieces > 1 ? r.own : nullptr, r.piece, r.pieces, array,
                  association));
  rbfvtk::ImageInput imageInput;
  std::string err;
  if (ready && !r.empty && !imageInput.Set(input, array, this->Component, &err))
  {
    vtkErrorMacro(<< err);
    ready = false;
  }
  if (dist && !AllProcesses(dist, ready))
  {
    if (ready)
      vtkErrorMacro("another process of the distributed fit cannot fit its piece");
    return 0;
  }
  if (!ready)
    return 0;
  rbf::FitInput in = r.empty ? rbf::FitInput() : imageInput.Get();
  if (dist)
    SetPieceGeometry(r.whole, r.own, r.empty ? r.whole : input->GetExtent(), r.empty, in);

  rbf::FitParameters p;
  p.thresholdMode = static_cast<rbf::ThresholdMode>(this->ThresholdMode);
  p.widthMethod = static_cast<rbf::WidthMethod>(this->WidthMethod);
  p.constantMode = static_cast<rbf::ConstantMode>(this->ConstantMode);
  p.encoding = this->NodeEncoding == ENCODING_COMPACT ? rbf::NodeEncoding::Compact
                                                      : rbf::NodeEncoding::Paper32;
  p.blend = static_cast<uint32_t>(this->Blend);
  p.threshold = this->Threshold;
  // Threshold is a fraction of the reference range; the core measures fractions of the
  // piece's own range (a distributed fit's: the whole image's).
  const double own = pieceRange[1] - pieceRange[0], whole = ref[1] - ref[0];
  const double fitRange = dist ? global[1] - global[0] : own;
  if (fitRange > 0 && whole > 0 && std::isfinite(fitRange) && std::isfinite(whole))
    p.threshold = this->Threshold * whole / fitRange;
  p.maxLevels = static_cast<uint32_t>(this->MaximumLevels);
  p.refitIterations = static_cast<uint32_t>(this->RefitIterations);
  if (dist && p.refitIterations > 0)
  {
    // Every process sees the same setting, so all fit alike without it.
    vtkWarningMacro("the joint refit is not available in a distributed fit (its solve couples "
                    "every sample with every node): fitting without it");
    p.refitIterations = 0;
  }

  std::atomic<bool> abortFlag(false);
  rbf::FitControl control;
  control.threads = this->NumberOfThreads;
  control.memory = this->MemoryMode == MEMORY_LOW ? rbf::FitControl::Memory::Low
    : this->MemoryMode == MEMORY_RECONSTRUCTION   ? rbf::FitControl::Memory::Reconstruction
                                                  : rbf::FitControl::Memory::Auto;
  control.abort = &abortFlag;
  if (dist)
    control.reduce = AllReduceOf(dist);
  // A piece's global-RMS fit may be repeated (below): the first fit takes the first half
  // of the progress, the repeats the second.
  const bool pieceSearch = r.pieces > 1 && !dist && this->ThresholdMode == GLOBAL_RMS;
  double progressLo = 0.0, progressSpan = pieceSearch ? 0.5 : 1.0;
  // The skip grid at the end takes the last GridShare of the progress.
  const double fitShare = this->SkipGridDepth > 0 ? 1.0 - GridShare : 1.0;
  control.progress = [this, &abortFlag, &progressLo, &progressSpan, fitShare](
                       double f, const char*) {
    this->UpdateProgress(fitShare * (progressLo + progressSpan * f));
    if (this->GetAbortExecute())
      abortFlag = true;
  };
  this->UpdateProgress(0.0);
  if (this->GetAbortExecute() && !dist) // (distributed: the core reduces the abort)
    return 1;

  rbf::Octree tree;
  rbf::FitReport report;
  if (!rbf::fitOctree(in, p, tree, &err, control, &report))
  {
    if (abortFlag)
      return 1; // aborted on request: empty output, no error
    vtkErrorMacro("fit failed: " << err);
    return 0;
  }
  if (r.empty)
    return 1; // a distributed fit's empty piece: it took part, it has no samples to show
  // The global-RMS search meets its target over every fitted sample, ghosts included; the
  // piece answers for its own samples only, where the error can be higher (its ghosts hold
  // its domain boundary). Tighten the target by the measured ratio and refit, at most twice,
  // until the piece's own samples meet it.
  const double tau = this->Threshold * (whole > 0 ? whole : own);
  for (int pass = 0; pieceSearch && pass < 2 && tau > 0 && !this->GetAbortExecute(); ++pass)
  {
    const double ownRms =
      OwnSamplesRMS(tree, input, array, this->Component, r.own, this->NumberOfThreads);
    if (!(ownRms > tau))
      break;
    p.threshold *= 0.97 * tau / ownRms;
    progressLo = 0.5 + 0.25 * pass;
    progressSpan = 0.25;
    rbf::Octree refit;
    rbf::FitReport refitReport;
    if (!rbf::fitOctree(in, p, refit, &err, control, &refitReport))
    {
      if (abortFlag)
        return 1;
      vtkErrorMacro("fit failed: " << err);
      return 0;
    }
    refitReport.seconds += report.seconds;
    tree = std::move(refit);
    report = refitReport;
  }
  if (this->GetAbortExecute() || !this->MakeSkipGrid(tree))
    return 1;
  if (!vtkRBFOctreeConverter::ToHyperTreeGrid(tree, output, &err))
  {
    output->Initialize();
    vtkErrorMacro("cannot build the output grid: " << err);
    return 0;
  }
  this->AddPieceFieldData(output, tree, input, r, ref, array->GetName());
  this->NumberOfRBFs = static_cast<vtkIdType>(tree.nodes.size());
  this->NumberOfWholeRBFs = static_cast<vtkIdType>(dist ? report.wholeRbfs : tree.nodes.size());
  vtkNew<vtkDoubleArray> wholeCount;
  wholeCount->SetName("RBFWholeCount");
  wholeCount->InsertNextValue(static_cast<double>(this->NumberOfWholeRBFs));
  output->GetFieldData()->AddArray(wholeCount);
  this->NumberOfLevels = report.levels;
  this->RMSErrorPercent = tree.info.results.rmsPercent;
  this->MaxErrorPercent = tree.info.results.maxPercent;
  this->Bytes = static_cast<vtkTypeInt64>(rbf::fileSizeFor(tree) + tree.skipGridSection.size());
  this->FitSeconds = report.seconds;
  this->UpdateProgress(1.0);
  return 1;
}

//------------------------------------------------------------------------------
bool vtkRBFOctreeFitter::MakeSkipGrid(rbf::Octree& tree)
{
  const int depth = rbf::skipGridDepthFor(tree, this->SkipGridDepth);
  if (this->SkipGridDepth < 1 || depth < 1)
    return true;
  const double base = 1.0 - GridShare;
  rbf::BoundsControl bounds;
  bounds.progress = [this, base](double f) {
    this->UpdateProgress(base + GridShare * 0.9 * f);
    return this->GetAbortExecute() != 0;
  };
#ifdef _OPENMP
  const int threadsBefore = omp_get_max_threads();
  if (this->NumberOfThreads > 0)
    omp_set_num_threads(this->NumberOfThreads);
#endif
  const bool made = rbf::computeSkipGrid(tree, depth, bounds);
#ifdef _OPENMP
  omp_set_num_threads(threadsBefore);
#endif
  if (!made)
    return false; // aborted: empty output, as for an aborted fit
  // Compressed once here; the converter, the writer and the file reuse the bytes.
  std::string err;
  if (!rbf::packSkipGrid(tree, &err))
  {
    vtkWarningMacro("skip grid not stored (renderers will make it): " << err);
    tree.skipGrid.clear();
    tree.skipGridDepth = -1;
  }
  return !this->GetAbortExecute();
}

//------------------------------------------------------------------------------
void vtkRBFOctreeFitter::AddPieceFieldData(vtkHyperTreeGrid* output, const rbf::Octree& tree,
  vtkImageData* input, const PieceRequest& r, const double ref[2], const char* arrayName)
{
  double own[6], whole[6];
  if (r.pieces > 1)
  {
    ExtentBounds(input->GetOrigin(), input->GetSpacing(), r.own, own);
    ExtentBounds(input->GetOrigin(), input->GetSpacing(), r.whole, whole);
  }
  else
  {
    tree.worldBounds(own);
    std::copy(own, own + 6, whole);
  }
  const int* ownExt = r.pieces > 1 ? r.own : input->GetExtent();
  const int* wholeExt = r.pieces > 1 ? r.whole : input->GetExtent();
  rbfvtk::SetPieceFieldData(output->GetFieldData(), own, whole, ownExt, wholeExt, r.piece,
    r.pieces, ref, arrayName ? arrayName : "");
}

//------------------------------------------------------------------------------
void vtkRBFOctreeFitter::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  const char* modes[] = { "NodeRMS", "GlobalRMS", "MaxError" };
  const char* widths[] = { "MLE", "Iterative", "Isotropic" };
  const char* consts[] = { "Zero", "Minimum", "Mean" };
  os << indent << "ThresholdMode: " << modes[this->ThresholdMode] << "\n";
  os << indent << "Threshold: " << this->Threshold << " (fraction of the value range)\n";
  os << indent << "WidthMethod: " << widths[this->WidthMethod] << "\n";
  os << indent << "ConstantMode: " << consts[this->ConstantMode] << "\n";
  os << indent << "SkipGridDepth: " << this->SkipGridDepth << "\n";
  os << indent << "NodeEncoding: "
     << (this->NodeEncoding == ENCODING_COMPACT ? "Compact" : "Paper32") << "\n";
  os << indent << "Blend: " << this->Blend << "\n";
  os << indent << "MaximumLevels: " << this->MaximumLevels << "\n";
  os << indent << "RefitIterations: " << this->RefitIterations << "\n";
  os << indent << "Component: " << this->Component << "\n";
  os << indent << "NumberOfThreads: " << this->NumberOfThreads << "\n";
  os << indent << "MemoryMode: "
     << (this->MemoryMode == MEMORY_LOW ? "Low"
           : this->MemoryMode == MEMORY_RECONSTRUCTION ? "Reconstruction"
                                                       : "Auto")
     << "\n";
  os << indent << "PieceGhostWidth: " << this->PieceGhostWidth << "\n";
  os << indent << "ReferenceRange: " << this->ReferenceRange[0] << " " << this->ReferenceRange[1]
     << (this->ReferenceRange[1] > this->ReferenceRange[0] ? "\n" : " (unset)\n");
  os << indent << "NumberOfRBFs: " << this->NumberOfRBFs << "\n";
  os << indent << "NumberOfWholeRBFs: " << this->NumberOfWholeRBFs << "\n";
  os << indent << "NumberOfLevels: " << this->NumberOfLevels << "\n";
  os << indent << "RMSErrorPercent: " << this->RMSErrorPercent << "\n";
  os << indent << "MaxErrorPercent: " << this->MaxErrorPercent << "\n";
  os << indent << "Bytes: " << this->Bytes << "\n";
  os << indent << "FitSeconds: " << this->FitSeconds << "\n";
}
