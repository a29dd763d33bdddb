// SPDX-License-Identifier: BSD-3-Clause
// The multiresolution RBF octree fitter (paper section 3): one anisotropic Gaussian per
// octree node, fitted level by level to a box-downsampled pyramid, refined where the
// full-resolution error of the reconstruction the renderer uses is above a threshold.
#pragma once

#include "rbf/Octree.h"

#include <atomic>
#include <cstddef>
#include <functional>
#include <string>

namespace rbf
{

/// Sample types the fitter reads without converting the input to a float copy.
enum class ScalarKind : uint32_t
{
  Int8,
  UInt8,
  Int16,
  UInt16,
  Int32,
  UInt32,
  Int64,
  UInt64,
  Float32,
  Float64
};

/// Bytes of one value of the kind.
size_t scalarKindSize(ScalarKind kind);

/**
 * The input volume: dims[0] * dims[1] * dims[2] tuples, x fastest, each of `components`
 * values of `kind`; the fitter reads value number `component` of every tuple. The memory is
 * only read, and only during the fit.
 */
struct FitInput
{
  const void* data = nullptr;
  ScalarKind kind = ScalarKind::Float32;
  int components = 1;
  int component = 0;
  int dims[3] = { 0, 0, 0 };
  double origin[3] = { 0, 0, 0 };
  double spacing[3] = { 1, 1, 1 };
  /**
   * One piece of a volume that several processes fit together into the octree a single
   * fit of the whole volume gives (FitControl::reduce; Docs/Fitting.md "Pieces and
   * streaming"). wholeDims[0] == 0 (the default): the input is the whole volume.
   * Otherwise wholeDims are the whole volume's samples per axis, offset the whole-volume
   * index of the input's first sample (origin is that sample's world position), and
   * ownedLo/ownedHi (whole-volume indices, half open) the samples this piece answers for:
   * the pieces' owned boxes tile the whole volume, each sample in exactly one. The input
   * holds the owned box plus at least DistributedGhostWidth samples beyond every face that
   * is not the whole volume's. A piece with an empty owned box (and no data) still takes part
   * in every reduction.
   */
  int wholeDims[3] = { 0, 0, 0 };
  int offset[3] = { 0, 0, 0 };
  int ownedLo[3] = { 0, 0, 0 };
  int ownedHi[3] = { 0, 0, 0 };
};

/**
 * Ghost samples a piece of a distributed fit needs beyond its owned box: the depths
 * finer than the cells of 8 samples are fitted from the piece's own samples, and a node of
 * those depths, its subdivision and its neighbours' terms at the owned box depend on
 * samples up to 15 away (Docs/Fitting.md "Pieces and streaming").
 */
constexpr int DistributedGhostWidth = 16;

/// Threads, progress and abort for a long fit.
struct FitControl
{
  /// OpenMP threads; <= 0 uses the OpenMP default. The result does not depend on it.
  int threads = 0;
  /// Called from the calling thread with the fraction done in [0, 1] and a short phase name.
  std::function<void(double fraction, const char* phase)> progress;
  /// Polled during the fit; when it becomes true the fit stops and returns false.
  const std::atomic<bool>* abort = nullptr;
  /**
   * Memory layout of the error passes (the octree and the reported errors are the same,
   * bit for bit, in every mode; only time and peak memory differ; Docs/Fitting.md "Memory"):
   *   Reconstruction: a running float reconstruction of every input sample (n floats, 4x
   *                   an 8-bit input), each level adding its terms onto it;
   *   Low:            no whole-volume array: each level evaluates F_{0..d} from scratch on the
   *                   samples it measures (a cell's pass stops once its subdivision is
   *                   proven), and a last pass evaluates F on every sample for the
   *                   whole-volume RMS/max (about 1.5-2x the time of Reconstruction);
   *   Auto:           Low where the reconstruction would be larger than the input (samples
   *                   of 1 or 2 bytes) and at least AutoLowSamples floats (256 MiB, e.g.
   *                   512^3 uint8: 1.27x the input instead of 5.24x, 1.9x the time);
   *                   Reconstruction otherwise (float input, and volumes whose fit is small
   *                   in absolute terms, where the longer fit would matter more).
   */
  enum class Memory
  {
    Auto,
    Reconstruction,
    Low
  };
  Memory memory = Memory::Auto;
  static constexpr size_t AutoLowSamples = size_t(1) << 26;
  /**
   * Prove subdivisions on subsets of a cell's samples (every 4th, then every 2nd sample per
   * axis; in the Low memory mode also on the rows measured so far) and skip the rest of
   * that cell's error pass. The octree and the reported errors are the same, bit for bit,
   * either way; false measures every node on all its samples (slower; it is what the tests
   * compare against). Default true.
   */
  bool subsetProofs = true;
  /**
   * In the GlobalRMS search, let a fit resume from the deepest level of an earlier fit above
   * which no subdivision depended on where in the bracket lambda lies. The octree is the
   * same, bit for bit, either way; false fits every pass from the root (slower; what the
   * tests compare against). Default true.
   */
  bool resumeSearch = true;
  /// The operation of a reduction over the pieces of a distributed fit.
  enum class ReduceOp
  {
    Sum,
    Max,
    Min
  };
  /**
   * Distributed fit (FitInput::wholeDims set): combines v[0..n) element-wise over all
   * pieces with op and leaves the result in v on every piece (MPI_Allreduce). Every piece
   * calls it the same number of times in the same order, also a piece that failed or was
   * aborted (failures and aborts are reduced too: then every piece's fit returns false).
   * Returns false when the communication failed. Unused without pieces.
   */
  std::function<bool(double* v, size_t n, ReduceOp op)> reduce;
};

/// Statistics of a finished fit (besides tree.info.results).
struct FitReport
{
  uint64_t rbfs = 0;
  int levels = 0;
  double rmsAbsolute = 0.0; // in data units, over the input's samples
  double maxAbsolute = 0.0;
  double valueRange = 0.0;  // valueMax - valueMin
  double seconds = 0.0;
  int passes = 1;           // full fits run (GlobalRMS bisects, MaxAbsolute may tighten)
  bool lowMemory = false;   // the error passes ran without the whole-volume reconstruction
  double nodeThreshold = 0; // the per-node threshold actually used, fraction of the range
  uint64_t wholeRbfs = 0;   // nodes of the whole volume's octree (a piece's out has fewer)
  int refitIterations = 0;  // conjugate-gradient iterations the kept fit's refit ran
  bool refitKept = false;   // the refitted weights were kept (they lowered the error)
  size_t refitBytes = 0;    // memory the refit allocated (FitParameters::refitIterations)
};

/// What one joint refit did (refitOctree, FitParameters::refitIterations).
struct RefitStats
{
  int iterations = 0;    // conjugate-gradient iterations run
  double residual0 = 0;  // preconditioned normal-equation residual at the start ...
  double residual = 0;   // ... and at the end
  size_t bytes = 0;      // memory the refit allocated
  double sseBefore = 0, maxBefore = 0; // float64 error of the weights before (sum of squares,
  double sseAfter = 0, maxAfter = 0;   // max |F - v| over the samples) and after the refit
};

/**
 * Fit the octree. params.thresholdMode selects the refinement rule (all thresholds are
 * fractions of the input's value range):
 *   NodeRMS:     a node is subdivided while the RMS error over its cell's full-resolution
 *                samples is above params.threshold (the paper).
 *   GlobalRMS:   the RMS over the whole volume must come out at or under params.threshold;
 *                nodes are subdivided when their squared-error contribution is above a
 *                level-independent threshold, which is bisected over complete fits so that
 *                the target is met with the fewest RBFs found.
 *   MaxAbsolute: the reconstruction's max |error| over every input sample must come out at
 *                or under params.threshold; the per-node max-error threshold is tightened
 *                and the fit repeated when blending with finer neighbours breaks the bound.
 * On success `out` holds the octree with conservative bounds and info.results filled;
 * returns false with *err set on bad input, NaN/Inf samples, values the format's float32
 * cannot hold (magnitudes or a range beyond float32's largest value, or a variation of fewer
 * than 8 float32 steps at the values' magnitude), abort, or an unreachable max-error bound
 * (then `out` is left empty).
 *
 * Distributed (FitInput::wholeDims and FitControl::reduce set): every piece returns the
 * octree of the whole volume (its geometry, value range, results and shallow depths are
 * those of one fit of the whole volume, to the rounding of the reductions' summation
 * order) with the finer depths only where the piece's input reaches; inside the owned box
 * its function is the whole fit's. The memory mode is chosen by the size of the piece's
 * input.
 */
bool fitOctree(const FitInput& input, const FitParameters& params, Octree& out,
  std::string* err, const FitControl& control = FitControl(), FitReport* report = nullptr);

/**
 * The joint least-squares refit of the weights alone (Docs/Fitting.md "Joint refit"): keeps
 * the octree's structure, centres and widths and solves every node's (w0, w1) together,
 * minimising the squared error of F (with the octree's fit blend, 1 or 8) over the input's
 * samples plus a ridge of 1e-6 of each weight's diagonal towards its current value, by
 * `iterations` steps of block-Jacobi preconditioned conjugate gradients (fewer when converged).
 * A compact octree's weights are put back on its lattice; the bounds are recomputed; the
 * fit results become unknown (-1). input.dims must be the octree's. False (tree unchanged,
 * *err) on bad input, blend 4, abort.
 */
bool refitOctree(const FitInput& input, Octree& tree, int iterations, std::string* err,
  const FitControl& control = FitControl(), RefitStats* stats = nullptr);

} // namespace rbf
