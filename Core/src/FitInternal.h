// SPDX-License-Identifier: BSD-3-Clause
// Shared pieces of the fitter's translation units (Fit*.cxx): the typed input reader, the
// per-fit set-up, the per-level cell sets and the per-pass state. Not installed.
//
// The files follow the paper's sections (Docs/Fitting.md): FitPyramid.cxx (3.1, the
// box-downsampled pyramid and the residuals at a level's sample positions), FitNode.cxx
// (3.2, a node's centre and widths), FitWeights.cxx (3.3, the weights' least squares),
// FitError.cxx (3.4, the full-resolution error and the subdivision), FitDriver.cxx (the
// level loop of one fit and the threshold modes' searches over fits).
//
// Memory: the input is read in place through a typed reader (never copied to float); the
// pyramid levels 0..L-3 (about n/56 floats; level L-2 is made from the input where needed),
// the current level's residuals for its needed cells only and the octree; in the
// Reconstruction memory mode also the running full-resolution reconstruction (float, one
// value per input sample), which the Low mode does without (FitControl::Memory).
#pragma once

#include "rbf/Evaluate.h"
#include "rbf/Fit.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace rbf
{
namespace fit
{

template <class T>
struct Reader
{
  const T* p;
  size_t stride;
  double operator()(size_t i) const { return static_cast<double>(p[i * stride]); }
};

/// Call f(Reader<T>) for the input's sample type.
template <class F>
void withReader(const FitInput& in, F&& f)
{
  const size_t stride = static_cast<size_t>(in.components);
  const char* base = static_cast<const char*>(in.data) + scalarKindSize(in.kind) * in.component;
  switch (in.kind)
  {
    case ScalarKind::Int8:
      f(Reader<int8_t>{ reinterpret_cast<const int8_t*>(base), stride });
      break;
    case ScalarKind::UInt8:
      f(Reader<uint8_t>{ reinterpret_cast<const uint8_t*>(base), stride });
      break;
    case ScalarKind::Int16:
      f(Reader<int16_t>{ reinterpret_cast<const int16_t*>(base), stride });
      break;
    case ScalarKind::UInt16:
      f(Reader<uint16_t>{ reinterpret_cast<const uint16_t*>(base), stride });
      break;
    case ScalarKind::Int32:
      f(Reader<int32_t>{ reinterpret_cast<const int32_t*>(base), stride });
      break;
    case ScalarKind::UInt32:
      f(Reader<uint32_t>{ reinterpret_cast<const uint32_t*>(base), stride });
      break;
    case ScalarKind::Int64:
      f(Reader<int64_t>{ reinterpret_cast<const int64_t*>(base), stride });
      break;
    case ScalarKind::UInt64:
      f(Reader<uint64_t>{ reinterpret_cast<const uint64_t*>(base), stride });
      break;
    case ScalarKind::Float32:
      f(Reader<float>{ reinterpret_cast<const float*>(base), stride });
      break;
    case ScalarKind::Float64:
      f(Reader<double>{ reinterpret_cast<const double*>(base), stride });
      break;
  }
}

struct Cell
{
  uint32_t x, y, z;
};

/// Bit set over the cells of one depth that intersect the input.
struct CellBits
{
  int ext[3] = { 0, 0, 0 };
  std::vector<uint64_t> words;
  void reset(const int e[3])
  {
    for (int a = 0; a < 3; ++a)
      ext[a] = e[a];
    size_t n = static_cast<size_t>(e[0]) * e[1] * e[2];
    words.assign((n + 63) / 64, 0);
  }
  size_t index(int x, int y, int z) const
  {
    return static_cast<size_t>(x) + static_cast<size_t>(ext[0]) * (y + static_cast<size_t>(ext[1]) * z);
  }
  bool inside(int x, int y, int z) const
  {
    return x >= 0 && y >= 0 && z >= 0 && x < ext[0] && y < ext[1] && z < ext[2];
  }
  void set(size_t i) { words[i >> 6] |= 1ull << (i & 63); }
  bool test(size_t i) const { return (words[i >> 6] >> (i & 63)) & 1; }
};

/// Everything one complete fit needs that does not change between passes.
struct Setup
{
  FitInput in;
  FitParameters params;
  int threads = 1;
  // No whole-volume reconstruction: every error pass evaluates F_{0..d} from scratch and a
  // last pass the whole-volume error (FitControl::Memory::Low).
  bool lowMemory = false;
  bool subsetProofs = true; // FitControl::subsetProofs
  int L = 1;      // log2N: number of possible levels
  int N = 2;      // cube side
  int dims[3];
  size_t count = 0;     // the volume's samples
  size_t dataCount = 0; // the input's (count without pieces)
  double vmin = 0, vmax = 0, mean = 0;
  // pyr[d] for d <= L-3: level d box-averaged over valid samples, extents pext[d] (level L-2
  // is made from the input where needed: finestLevelValue).
  std::vector<std::vector<float>> pyr;
  std::vector<std::array<int, 3>> pext;
  const FitControl* control = nullptr;
  // Distributed (FitInput::wholeDims): dims, count and the cells are the whole volume's;
  // the input holds the data box [dataLo, dataHi) (whole-volume indices), the piece answers
  // for [ownLo, ownHi). Depths below firstLocal are decided by every piece alike (the
  // pyramid levels they read reduced whole, their error sums reduced over the owned
  // boxes); depths from firstLocal on are fitted from the data box alone.
  bool dist = false;
  int dataLo[3] = { 0, 0, 0 }, dataHi[3] = { 0, 0, 0 };
  int ownLo[3] = { 0, 0, 0 }, ownHi[3] = { 0, 0, 0 };
  int firstLocal = 0;
};

/// Full-resolution samples of a level-d sample j along an axis of n input samples.
inline double axisCount(int j, int s, int n)
{
  long lo = static_cast<long>(j) * s, hi = std::min<long>(static_cast<long>(j + 1) * s, n);
  return hi > lo ? static_cast<double>(hi - lo) : 0.0;
}

/// Progress: the fit passes end here, the bounds pass takes the rest.
constexpr double FitPassesEnd = 0.95;

inline bool aborted(const Setup& S)
{
  return S.control && S.control->abort && S.control->abort->load(std::memory_order_relaxed);
}

/// One node's 4^3 bordered block of residuals.
struct Block
{
  int n = 0;
  double r[64], w[64], x[3][64];
  double lw[64]; // least-squares weight: w times the node's blend weight at the sample
  int core[64]; // 1 when the sample is inside the node's own 2^3 block
};

struct LsqResult
{
  double w0, w1, sse;
};

struct NodeError
{
  double sse = 0, maxAbs = 0, count = 0;
};

/// The subdivision rule of a pass: subdivide when the node's error is above the threshold.
struct Rule
{
  enum class Kind
  {
    NodeRMS,  // sqrt(sse / count) > t
    MaxAbs,   // maxAbs > t
    SumSquare // sse > t (the global-RMS search's lambda)
  };
  Kind kind = Kind::NodeRMS;
  double t = 0;
  bool operator()(const NodeError& e, int) const
  {
    switch (kind)
    {
      case Kind::NodeRMS:
        return std::sqrt(e.sse / e.count) > t;
      case Kind::MaxAbs:
        return e.maxAbs > t;
      default:
        return e.sse > t;
    }
  }
};

/// The global-RMS search's bracket (lo, hi] of lambda: a node whose squared-error sum lies in
/// it may be decided differently by a later pass that resumes from this one's snapshot. The
/// empty bracket (0, 0] holds nothing.
struct Bracket
{
  double lo = 0, hi = 0;
  bool unstable(const NodeError& e) const { return e.sse > lo && e.sse <= hi; }
};

struct PassResult
{
  Octree tree;
  double sse = 0, maxAbs = 0;
  uint64_t nodes = 0; // nodes of the whole volume's octree (tree.nodes.size() without pieces)
  bool ok = false;
  bool saturated = true; // every node that could be subdivided was: more refinement is impossible
  RefitStats refit;       // the joint refit of this pass, if any
  bool refitKept = false;
};

/// State of a pass after one level's error pass, before its subdivision: a later pass
/// whose decisions on all shallower levels are the same can resume from it.
struct Snapshot
{
  bool valid = false;
  int depth = 0;
  std::vector<PackedNode> nodes;
  std::vector<Cell> cells;
  size_t levelBegin = 0;
  std::vector<float> recon;
  std::vector<NodeError> nodeErr;
  std::vector<uint8_t> pend;      // per node of `depth`: first depth its samples lack
  std::vector<uint8_t> postponed; // per node of `depth`: its increment was postponed
  uint64_t wholeNodes = 0;        // PassResult::nodes at the snapshot
};

/// What one pass carries from level to level: the nodes of the current depth are
/// tree.nodes[levelBegin..] with cells `cells`.
struct PassState
{
  std::vector<Cell> cells;
  // pend[i]: the first depth whose terms the samples of node i's cell do not have yet in
  // recon (i's depth unless an ancestor's increment was postponed, see subsetRow).
  std::vector<uint8_t> pend, postponed;
  size_t levelBegin = 0;
};

/// The cells of one depth: `active` holds the depth's nodes, `needed` also the cells whose
/// samples a node reads (block border) or changes (blending); `ring` = needed - active.
struct LevelCells
{
  int d = 0;
  int cs = 1; // full-resolution samples per cell edge
  int cext[3] = { 0, 0, 0 };
  CellBits active, needed;
  std::vector<Cell> neededList, ringList;
  // Residuals of the current level, only for the needed cells' samples: slot
  // rank(cell) * 8 + octant, rank = the cell's position among the needed cells.
  std::vector<float> res;
  std::vector<uint32_t> neededRank; // set bits of needed.words before each word
  /// Slot of level sample (x, y, z) in res.
  size_t slot(int x, int y, int z) const
  {
    const size_t i = needed.index(x >> 1, y >> 1, z >> 1), w = i >> 6;
    const uint64_t below = needed.words[w] & ((1ull << (i & 63)) - 1);
    return 8 * (static_cast<size_t>(neededRank[w]) +
                 static_cast<size_t>(__builtin_popcountll(below))) +
      static_cast<size_t>((x & 1) | ((y & 1) << 1) | ((z & 1) << 2));
  }
};

/// Index in the input of (whole-volume) sample (x, y, z).
inline size_t sampleIndex(const Setup& S, int x, int y, int z)
{
  const size_t nx = static_cast<size_t>(S.dataHi[0] - S.dataLo[0]),
               ny = static_cast<size_t>(S.dataHi[1] - S.dataLo[1]);
  return static_cast<size_t>(x - S.dataLo[0]) +
    nx * (static_cast<size_t>(y - S.dataLo[1]) + ny * static_cast<size_t>(z - S.dataLo[2]));
}

/// Whether sample (x, y, z) is in the input (always, without pieces).
inline bool inData(const Setup& S, int x, int y, int z)
{
  return x >= S.dataLo[0] && y >= S.dataLo[1] && z >= S.dataLo[2] && x < S.dataHi[0] &&
    y < S.dataHi[1] && z < S.dataHi[2];
}

/// Whether the box [lo, lo + size) meets the box [blo, bhi) on every axis.
inline bool boxesMeet(const int lo[3], int size, const int blo[3], const int bhi[3])
{
  for (int a = 0; a < 3; ++a)
    if (lo[a] + size <= blo[a] || lo[a] >= bhi[a])
      return false;
  return true;
}

/// Whether a depth-d node of cell c is counted by this piece: without pieces every node; in a
/// distributed fit the shallow depths' nodes (every piece has them all) or, from firstLocal
/// on, the nodes whose cell's first sample is owned here (the owned boxes tile the volume,
/// so each node of the whole fit is counted by one piece).
inline bool anchoredHere(const Setup& S, const Cell& c, int d)
{
  if (!S.dist || d < S.firstLocal)
    return true;
  // Cells beyond the volume (padding children) count where the volume's last sample does.
  const int cs = S.N >> d;
  const int p[3] = { static_cast<int>(c.x) * cs, static_cast<int>(c.y) * cs,
    static_cast<int>(c.z) * cs };
  for (int a = 0; a < 3; ++a)
  {
    const int q = std::min(p[a], S.dims[a] - 1);
    if (q < S.ownLo[a] || q >= S.ownHi[a])
      return false;
  }
  return true;
}

/// A distributed fit's reduction (FitControl::reduce); false when it failed.
inline bool reduce(const Setup& S, double* v, size_t n, FitControl::ReduceOp op)
{
  return S.control->reduce(v, n, op);
}

/// Whether this piece or (distributed) any piece reports `mine`: a reduction every piece
/// calls at the same point.
inline bool anyPiece(const Setup& S, bool mine)
{
  if (!S.dist)
    return mine;
  double v = mine ? 1.0 : 0.0;
  return !reduce(S, &v, 1, FitControl::ReduceOp::Max) || v > 0;
}

/// Blend count of the fit as the templates take it.
inline int blendOf(const Setup& S)
{
  return S.params.blend == 1 ? 1 : (S.params.blend == 4 ? 4 : 8);
}

/// Deepest depth a pass may reach.
inline int maxDepthOf(const Setup& S)
{
  return (S.params.maxLevels > 0 ? std::min<int>(S.params.maxLevels, S.L) : S.L) - 1;
}

/**
 * Value of level-d pyramid sample (x, y, z): the mean of the (up to) 2^3 samples of level
 * d+1 below it, weighted by how many valid input samples each averages (axisCount), so
 * padding never biases a mean. fine(fx, fy, fz) gives a level-(d+1) value.
 */
template <class Fine>
inline float boxMean(const Setup& S, int d, int x, int y, int z, const Fine& fine)
{
  const std::array<int, 3>& f = S.pext[d + 1];
  const int sf = S.N >> (d + 2); // full-res samples per finer-level sample
  double sw = 0, sv = 0;
  for (int c = 0; c < 8; ++c)
  {
    int fx = 2 * x + (c & 1), fy = 2 * y + ((c >> 1) & 1), fz = 2 * z + (c >> 2);
    if (fx >= f[0] || fy >= f[1] || fz >= f[2])
      continue;
    double w =
      axisCount(fx, sf, S.dims[0]) * axisCount(fy, sf, S.dims[1]) * axisCount(fz, sf, S.dims[2]);
    // A distributed piece's level-(L-1) samples outside its input are left out (the value
    // is then not the whole fit's: only read where no node of the owned box depends on it).
    if (w <= 0 || (S.dist && d == S.L - 2 && !inData(S, fx, fy, fz)))
      continue;
    sw += w;
    sv += w * fine(fx, fy, fz);
  }
  return sw > 0 ? static_cast<float>(sv / sw) : 0.0f;
}

/// Level L-2 (the finest below full resolution) is not stored: its sample is the mean of
/// at most 8 input samples, computed where it is needed (the same value a stored one had).
template <class Rd>
inline float finestLevelValue(const Setup& S, const Rd& rd, int x, int y, int z)
{
  return boxMean(
    S, S.L - 2, x, y, z, [&](int fx, int fy, int fz) { return rd(sampleIndex(S, fx, fy, fz)); });
}

// FitPyramid.cxx
/// Value range and mean of the input into S; false (and *err) on NaN/Inf samples.
bool scanInput(Setup& S, std::string* err);
/// False when a distributed fit's reduction failed.
bool buildPyramid(Setup& S);
/// Marks the depth's active and needed cells and lists the needed and ring cells.
void markCells(const Setup& S, const std::vector<Cell>& cells, int d, LevelCells& lc);
/// Residuals at the level's sample positions of the needed cells: pyramid - F_{<d}; at full
/// resolution in low-memory mode F_{<d} itself (the fit reads input - F there).
void computeResiduals(const Setup& S, const Octree& tree, LevelCells& lc);

// FitWeights.cxx
/// Weighted least squares for (w0, w1) given phi; robust when phi is (nearly) constant.
LsqResult solveWeights(const Block& b, const double* phi, bool fixW0, double w0Fixed);
/// The Gaussian of centre mu and widths sg at the block's samples.
void gaussian(const Block& b, const double mu[3], const double sg[3], double* phi);

// FitNode.cxx
/// Fit one node to its block; h is the level's sample spacing (octree units).
void fitNode(const Block& b, const Cell& c, int d, double h, const FitParameters& P,
  bool root, double rootConst, PackedNode& n);
/// Fits every node of the depth into tree.nodes[ps.levelBegin..]; false when aborted.
bool fitLevelNodes(const Setup& S, const PassState& ps, const LevelCells& lc,
  const std::vector<float>& recon, double rootConst, Octree& tree);

// FitError.cxx
/**
 * The error pass of depth d: adds the depth's terms onto the running reconstruction
 * (Reconstruction mode) and measures every node's error on its cell's full-resolution
 * samples into nodeErr; sets ps.postponed for nodes whose subdivision a subset of their
 * samples proved. False when aborted; `failed` (a distributed piece that failed at this
 * depth): only takes part in the pass's reductions and returns false.
 */
bool levelErrorPass(const Setup& S, const Rule& rule, const Bracket& bracket, const Octree& tree,
  const LevelCells& lc, PassState& ps, std::vector<float>& recon, std::vector<NodeError>& nodeErr,
  int d, bool failed);
/// Whole-volume squared-error sum and max |error| of the finished tree into out; false when
/// aborted.
bool wholeVolumeError(const Setup& S, const std::vector<float>& recon, double progressLo,
  double progressHi, PassResult& out);

// FitDistributed.cxx
/// Why a piece of a distributed fit (FitInput::wholeDims) is inconsistent; empty when not.
std::string checkPiece(const FitInput& in);
/// Puts depth d's weights on the compact lattice (a distributed piece: with the exponents of
/// the whole level, reduced); false when they are beyond it.
bool quantizeLevel(const Setup& S, int d, Octree& tree, const PassState& ps, bool failed);
/// The end of a distributed piece's depth d (one reduction); false (with *err) when any
/// piece failed.
bool syncDepth(const Setup& S, int d, const PassState& ps, bool failed, bool unstable,
  bool& stable, PassResult& out, std::string* err);
/// A distributed piece's octree without the fine depths' nodes beyond its input.
void pruneToData(const Setup& S, Octree& tree);

// FitRefit.cxx
/**
 * The joint refit of nodes' weights to the input's samples (dims, cube 2^log2N, blend 1 or 8;
 * refitOctree); compact: the result is put on the lattice. stats gets the float64 errors of
 * the weights before and after (as stored). False when aborted, or when the result is not
 * finite or beyond the lattice (nodes unchanged then).
 */
bool refitWeights(const FitInput& in, const int dims[3], int log2N, int blend, int iterations,
  bool compact, int threads, const FitControl* control, std::vector<PackedNode>& nodes,
  RefitStats* stats, double progressLo, double progressHi);
/// Every level's weights onto the compact lattice; false when beyond it.
bool quantizeAllLevels(std::vector<PackedNode>& nodes);
/**
 * The end of a pass with FitParameters::refitIterations: the joint refit (compact:
 * requantised) and the weights with the lower error kept in out, out.sse/maxAbs from the
 * refit's float64 evaluation (exactError gives the evaluator's). False when aborted.
 */
bool refitPassResult(const Setup& S, double progressLo, double progressHi, PassResult& out);
/// out.sse/maxAbs of out.tree by the evaluator from scratch (what the sampler computes).
bool exactError(const Setup& S, PassResult& out);

// FitDriver.cxx
/**
 * One complete fit with a fixed subdivision rule. Builds the octree level by level in BFS
 * order and keeps the full-resolution reconstruction in recon. maxNodes > 0 abandons the
 * pass once it has more nodes (a bisection step that can no longer win). Snapshots are
 * saved at the deepest level above which no decision was unstable in the bracket.
 */
bool fitPass(const Setup& S, const Rule& rule, PassResult& out, std::vector<float>& recon,
  double progressLo, double progressHi, uint64_t maxNodes, std::string* err,
  const Snapshot* resume, Snapshot* save, const Bracket& bracket);

} // namespace fit
} // namespace rbf
