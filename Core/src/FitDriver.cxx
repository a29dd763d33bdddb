// SPDX-License-Identifier: BSD-3-Clause
// The fitter's driver: the level loop of one complete fit (fitPass) and the threshold
// modes' searches over fits (fitOctree). Docs/Fitting.md describes the design.
#include "FitInternal.h"

#include "rbf/Bounds.h"
#include "rbf/CompactNode.h"

#include <cfloat>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#ifdef _OPENMP
#include <omp.h>
#endif

namespace rbf
{

size_t scalarKindSize(ScalarKind kind)
{
  switch (kind)
  {
    case ScalarKind::Int8:
    case ScalarKind::UInt8:
      return 1;
    case ScalarKind::Int16:
    case ScalarKind::UInt16:
      return 2;
    case ScalarKind::Int32:
    case ScalarKind::UInt32:
    case ScalarKind::Float32:
      return 4;
    default:
      return 8;
  }
}

namespace fit
{

namespace
{

/// Subdivide the depth's nodes whose error breaks the rule (BFS: the children of this
/// depth's nodes are the next depth, in order); ps moves on to the next depth.
void subdivide(const Setup& S, const Rule& rule, int d, const std::vector<NodeError>& nodeErr,
  Octree& tree, PassState& ps, PassResult& out)
{
  const size_t count = ps.cells.size();
  std::vector<Cell> next;
  std::vector<uint8_t> nextPend;
  if (d < maxDepthOf(S))
    for (size_t i = 0; i < count; ++i)
    {
      if (nodeErr[i].count <= 0)
        continue;
      if (!rule(nodeErr[i], d))
      {
        if (anchoredHere(S, ps.cells[i], d))
          out.saturated = false;
        continue;
      }
      tree.nodes[ps.levelBegin + i].firstChild =
        static_cast<uint32_t>(tree.nodes.size() + next.size());
      for (int k = 0; k < 8; ++k)
        next.push_back(Cell{ 2 * ps.cells[i].x + (k & 1), 2 * ps.cells[i].y + ((k >> 1) & 1),
          2 * ps.cells[i].z + (k >> 2) });
      nextPend.insert(nextPend.end(), 8,
        static_cast<uint8_t>(ps.postponed[i] ? ps.pend[i] : static_cast<uint8_t>(d + 1)));
    }
  ps.levelBegin = tree.nodes.size();
  tree.nodes.resize(tree.nodes.size() + next.size(), PackedNode{});
  ps.cells.swap(next);
  ps.pend.swap(nextPend);
}

/**
 * Steps 1-3 of depth d: residuals, node fits, error pass. A distributed piece that failed
 * (`failed`, or failing here) skips the work but still takes part in the depth's
 * reductions; false (with *err) only without pieces, or when a reduction failed.
 */
bool fitLevel(const Setup& S, const Rule& rule, const Bracket& bracket, int d, double rootConst,
  Octree& tree, PassState& ps, LevelCells& lc, std::vector<float>& recon,
  std::vector<NodeError>& nodeErr, bool& failed, std::string* err)
{
  if (!failed)
  {
    markCells(S, ps.cells, d, lc);
    // 1. Residuals at this level's sample positions: pyramid - F_{<d}.
    computeResiduals(S, tree, lc);
    // 2. Fit every node of this depth (independent: deterministic for any thread count).
    failed = !fitLevelNodes(S, ps, lc, recon, rootConst, tree);
    if (failed && !S.dist)
      return false;
  }
  // Compact: the level's weights onto the lattice before anything measures or builds on
  // them, so every error below (and every finer level's residual) is the stored function's.
  if (S.params.encoding == NodeEncoding::Compact && !quantizeLevel(S, d, tree, ps, failed))
  {
    if (err)
      *err = "weights beyond the compact encoding's range (32767 * 2^112): fit with the "
             "32-byte encoding";
    if (!S.dist)
      return false;
    failed = true;
  }
  // 3. Error pass on the full-resolution samples.
  if (!levelErrorPass(S, rule, bracket, tree, lc, ps, recon, nodeErr, d, failed))
  {
    if (!S.dist)
      return false;
    failed = true;
  }
  if (S.dist && d < S.firstLocal)
  {
    // The shallow depths' decisions are every piece's: the error sums over the owned boxes.
    const size_t n = ps.cells.size();
    nodeErr.resize(n);
    std::vector<double> sums(2 * n), mx(n);
    for (size_t i = 0; i < n; ++i)
    {
      sums[2 * i] = nodeErr[i].sse;
      sums[2 * i + 1] = nodeErr[i].count;
      mx[i] = nodeErr[i].maxAbs;
    }
    if (!reduce(S, sums.data(), sums.size(), FitControl::ReduceOp::Sum) ||
      !reduce(S, mx.data(), n, FitControl::ReduceOp::Max))
      return false;
    for (size_t i = 0; i < n; ++i)
      nodeErr[i] = NodeError{ sums[2 * i], mx[i], sums[2 * i + 1] };
  }
  return true;
}

} // namespace

bool fitPass(const Setup& S, const Rule& rule, PassResult& out, std::vector<float>& recon,
  double progressLo, double progressHi, uint64_t maxNodes, std::string* err,
  const Snapshot* resume, Snapshot* save, const Bracket& bracket)
{
  const int maxDepth = maxDepthOf(S);
  const double rootConst = S.params.constantMode == ConstantMode::Minimum
    ? S.vmin
    : (S.params.constantMode == ConstantMode::Mean ? S.mean : 0.0);

  Octree& tree = out.tree;
  tree.nodes.clear();
  PassState ps;
  ps.cells.assign(1, Cell{ 0, 0, 0 });
  ps.pend.assign(1, 0);
  int firstDepth = 0;
  const bool resumed = resume && resume->valid;
  if (resumed)
  {
    tree.nodes = resume->nodes;
    ps.cells = resume->cells;
    ps.levelBegin = resume->levelBegin;
    if (!S.lowMemory)
      recon = resume->recon;
    firstDepth = resume->depth;
    ps.pend = resume->pend;
    ps.postponed = resume->postponed;
    out.nodes = resume->wholeNodes;
  }
  else
  {
    tree.nodes.push_back(PackedNode{});
    if (!S.lowMemory)
      std::fill(recon.begin(), recon.end(), 0.0f);
    out.nodes = 1;
  }
  bool stable = true; // no decision so far depends on where in the bracket lambda is
  LevelCells lc;
  // A distributed fit visits every depth on every piece (each depth ends in a reduction).
  for (int d = firstDepth; d <= maxDepth && (S.dist || !ps.cells.empty()); ++d)
  {
    bool failed = aborted(S);
    if (failed && !S.dist)
      return false;
    if (S.control && S.control->progress)
      S.control->progress(progressLo + (progressHi - progressLo) * d / (maxDepth + 1.0), "fit");
    std::vector<NodeError> nodeErr;
    if (resumed && d == firstDepth)
      nodeErr = resume->nodeErr;
    else if (!fitLevel(S, rule, bracket, d, rootConst, tree, ps, lc, recon, nodeErr, failed, err))
      return false;
    if (save && stable)
    {
      save->valid = true;
      save->depth = d;
      save->nodes = tree.nodes;
      save->cells = ps.cells;
      save->levelBegin = ps.levelBegin;
      if (!S.lowMemory)
        save->recon = recon; // (low memory: nothing to keep, the next pass recomputes)
      save->nodeErr = nodeErr;
      save->pend = ps.pend;
      save->postponed = ps.postponed;
      save->wholeNodes = out.nodes;
    }
    bool unstable = false;
    for (size_t i = 0; i < nodeErr.size() && !unstable; ++i)
      unstable = nodeErr[i].count > 0 && bracket.unstable(nodeErr[i]) &&
        anchoredHere(S, ps.cells[i], d);
    // 4. Subdivide.
    if (!failed)
      subdivide(S, rule, d, nodeErr, tree, ps, out);
    if (!S.dist)
    {
      stable = stable && !unstable;
      out.nodes = tree.nodes.size();
    }
    else if (!syncDepth(S, d, ps, failed, unstable, stable, out, err))
      return false;
    if (maxNodes > 0 && out.nodes > maxNodes)
    {
      out.ok = false;
      return true; // abandoned, not an error
    }
    if (out.nodes >= 0xFFFFFFF0ull)
    {
      if (err)
        *err = "the octree would exceed 2^32 nodes";
      return false;
    }
  }
  if (S.params.refitIterations > 0)
  {
    const double lo = progressLo + (progressHi - progressLo) * maxDepth / (maxDepth + 1.0);
    if (!refitPassResult(S, lo, progressHi, out))
      return false;
  }
  else if (!wholeVolumeError(S, recon, progressLo, progressHi, out))
    return false;
  out.ok = true;
  return true;
}

} // namespace fit

namespace
{

using namespace fit;

/// Why the input or the parameters cannot be fitted; empty when they can.
std::string checkInput(const FitInput& input, const FitParameters& params)
{
  if (input.wholeDims[0] != 0)
  {
    const std::string w = checkPiece(input);
    if (!w.empty())
      return w;
  }
  else
  {
    if (!input.data)
      return "no input samples";
    for (int a = 0; a < 3; ++a)
      if (input.dims[a] < 1)
        return "the input is empty (a dimension is < 1)";
  }
  if (input.components < 1 || input.component < 0 || input.component >= input.components)
    return "component index outside the tuple";
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(input.origin[a]) || !std::isfinite(input.spacing[a]) || input.spacing[a] == 0)
      return "origin and spacing must be finite and spacing non-zero";
  if (!(params.threshold >= 0) || !std::isfinite(params.threshold))
    return "the threshold must be a finite number >= 0";
  if (params.blend != 1 && params.blend != 4 && params.blend != 8)
    return "blend must be 1, 4 or 8";
  if (params.encoding != NodeEncoding::Paper32 && params.encoding != NodeEncoding::Compact)
    return "unknown node encoding";
  if (params.refitIterations > 0 && input.wholeDims[0] != 0)
    return "the joint refit (refit iterations > 0) is not available in a distributed fit: "
           "its solve couples every sample with every node; set the refit iterations to 0";
  if (params.refitIterations > 0 && params.blend == 4)
    return "the joint refit needs 1- or 8-sample blending (4-sample weights are renormalised "
           "per sample): use blend 8 or set the refit iterations to 0";
  if (params.refitIterations > MaxRefitIterations)
    return "refit iterations must be at most 10000";
  return std::string();
}

/**
 * Why the scanned values cannot be stored in the format, empty when they can: the weights
 * and the reconstruction are float32, so values (or a range) beyond float32's largest value
 * would overflow, and a variation of fewer than 8 float32 steps at the values' magnitude
 * would be fitted as noise around one float32 value (the error measured against the input
 * would be most of the range, whatever the threshold).
 */
std::string unrepresentable(const Setup& S)
{
  const double magnitude = std::max(std::fabs(S.vmin), std::fabs(S.vmax));
  const double range = S.vmax - S.vmin;
  std::ostringstream m;
  if (magnitude > FLT_MAX || range > FLT_MAX)
  {
    m << "the values (" << S.vmin << " to " << S.vmax << ") exceed what the .rbf format stores "
      << "(float32, magnitudes up to " << FLT_MAX << "): rescale the data before fitting";
    return m.str();
  }
  const double step = magnitude * FLT_EPSILON; // float32 spacing at the magnitude, within 2x
  if (range > 0 && range < 8 * step)
  {
    m << "the values vary by " << range << " around " << magnitude
      << ", below the float32 resolution the .rbf format stores (steps of about " << step
      << " there, at least 8 needed): subtract an offset (e.g. the minimum) before fitting";
    return m.str();
  }
  return std::string();
}

/// Threads, octree size and memory mode of the fit; false when the input is too large.
bool makeSetup(const FitInput& input, const FitParameters& params, const FitControl& control,
  Setup& S)
{
  S.in = input;
  S.params = params;
  S.control = &control;
#ifdef _OPENMP
  S.threads = control.threads > 0 ? control.threads : omp_get_max_threads();
#else
  S.threads = 1;
#endif
  S.dist = input.wholeDims[0] != 0;
  for (int a = 0; a < 3; ++a)
  {
    S.dims[a] = S.dist ? input.wholeDims[a] : input.dims[a];
    S.dataLo[a] = S.dist ? input.offset[a] : 0;
    S.dataHi[a] = S.dataLo[a] + input.dims[a];
    S.ownLo[a] = S.dist ? input.ownedLo[a] : 0;
    S.ownHi[a] = S.dist ? input.ownedHi[a] : input.dims[a];
  }
  S.L = static_cast<int>(cubeLog2ForDims(S.dims));
  if (S.L > MaxLevels)
    return false;
  S.N = 1 << S.L;
  S.count = static_cast<size_t>(S.dims[0]) * S.dims[1] * S.dims[2];
  if (S.dist)
  {
    // Depths of cells of 4 and 2 samples come from the piece's own samples; the pyramid
    // levels above them are stored, reduced whole (Docs/Fitting.md "Pieces and streaming").
    S.firstLocal = S.L - 2;
    for (int a = 0; a < 3; ++a)
      if (S.ownLo[a] >= S.ownHi[a])
        for (int b = 0; b < 3; ++b)
          S.dataLo[b] = S.dataHi[b] = S.ownLo[b] = S.ownHi[b] = 0; // no samples here
  }
  S.dataCount = static_cast<size_t>(S.dataHi[0] - S.dataLo[0]) * (S.dataHi[1] - S.dataLo[1]) *
    static_cast<size_t>(S.dataHi[2] - S.dataLo[2]);
  // Auto: without the running reconstruction where it would be larger than the input
  // (samples of fewer than 4 bytes) and at least AutoLowSamples floats; smaller or wider
  // inputs keep the faster running reconstruction (Docs/Fitting.md "Memory").
  S.lowMemory = control.memory == FitControl::Memory::Low ||
    (control.memory == FitControl::Memory::Auto && scalarKindSize(input.kind) < 4 &&
      S.dataCount >= FitControl::AutoLowSamples);
  S.subsetProofs = control.subsetProofs;
  return true;
}

/// A constant volume: one node reproduces it exactly; no fitting can improve on it.
void fitConstant(const Setup& S, PassResult& best)
{
  PackedNode n{};
  n.w0 = static_cast<float>(S.vmin);
  for (int a = 0; a < 3; ++a)
  {
    n.mu[a] = 128;
    n.sigma[a] = 0.5f; // on the compact lattice (half the root cell)
  }
  best.tree.nodes.push_back(n);
  if (S.params.encoding == NodeEncoding::Compact)
    compact::quantizeLevelWeights(best.tree.nodes.data(), 1);
  const double e = static_cast<double>(best.tree.nodes[0].w0) - S.vmin;
  best.sse = e * e * static_cast<double>(S.count);
  best.maxAbs = std::fabs(e);
  best.nodes = 1;
  best.ok = true;
}

/// Max absolute error: blending with finer neighbours can push a finished cell's samples
/// over the bound, and full-resolution nodes cannot be refined: tighten the per-node bound
/// and refit.
bool fitMaxAbsolute(const Setup& S, double range, std::vector<float>& recon, PassResult& best,
  FitReport& rep, std::string* err)
{
  const double tau = S.params.threshold * range;
  double t = tau;
  bool met = false;
  for (int pass = 0; pass < 8 && !met; ++pass)
  {
    Rule rule{ Rule::Kind::MaxAbs, t };
    PassResult pr;
    double lo = 0.05 + (FitPassesEnd - 0.05) * pass / 8.0,
           hi = 0.05 + (FitPassesEnd - 0.05) * (pass + 1) / 8.0;
    if (!fitPass(S, rule, pr, recon, lo, hi, 0, err, nullptr, nullptr, Bracket()))
      return false;
    // The bound is checked on the evaluator's error, not the refit's float64 estimate.
    if (S.params.refitIterations > 0 && !exactError(S, pr))
      return false;
    rep.passes = pass + 1;
    rep.nodeThreshold = t / range;
    best = std::move(pr);
    met = best.maxAbs <= tau;
    if (!met)
      t *= std::max(0.3, std::min(0.8, 0.9 * tau / best.maxAbs));
  }
  if (!met)
  {
    std::ostringstream m;
    m << "the max-error bound " << 100.0 * S.params.threshold
      << "% of the range is not reachable: best max error " << 100.0 * best.maxAbs / range
      << "% after " << rep.passes << " fits (even full-resolution nodes miss it)";
    if (err)
      *err = m.str();
    return false;
  }
  return true;
}

/**
 * The global-RMS search's lambda: subdivide when a node's squared-error sum exceeds lambda,
 * bisecting lambda (log scale) over complete fits. Leaves end with squared errors below
 * lambda, on average a fraction of it; the first guess is about one leaf per 32 samples.
 * The total SSE is close to a power of lambda, so the next lambda comes from a secant in
 * log-log space through the last fits (clamped to the bracket), bisection where that is not
 * available.
 */
struct LambdaSearch
{
  double target = 0;
  double lam = 0;
  double lo = std::numeric_limits<double>::quiet_NaN(); // feasible (or no better) side
  double hi = std::numeric_limits<double>::quiet_NaN(); // infeasible side
  double sseLo = -1, sseHi = -1;
  double prevLam = -1, prevSse = -1;
  bool bracketed() const { return !std::isnan(lo) && !std::isnan(hi); }
  /// The next lambda after a fit of squared-error sum sse (-1: abandoned); false when the
  /// search is over (bestNodes: nodes of the best feasible fit, 0 if none).
  bool next(double sse, uint64_t bestNodes, bool fallbackSaturated)
  {
    // log-log slope of SSE against lambda from the last two fits (0.5 if unknown)
    double slope = 0.5;
    if (sse > 0 && prevSse > 0 && prevLam > 0 && prevLam != lam && prevSse != sse)
      slope = std::min(2.0, std::max(0.1, std::log(sse / prevSse) / std::log(lam / prevLam)));
    if (sse > 0)
    {
      prevLam = lam;
      prevSse = sse;
    }
    if (std::isnan(lo))
    {
      if (lam < 1e-30 * target || fallbackSaturated)
        return false; // even full refinement misses the target
      double f = sse > 0 ? std::pow(0.97 * target / sse, 1.0 / slope) : 0.25;
      lam *= std::min(0.5, std::max(1.0 / 64, f));
    }
    else if (std::isnan(hi))
    {
      if (bestNodes <= 1)
        return false; // the root alone meets the target
      double f = sse > 0 ? std::pow(0.97 * target / sse, 1.0 / slope) : 4.0;
      lam *= std::max(2.0, std::min(64.0, f));
    }
    else
    {
      if (hi / lo < 1.08)
        return false;
      double l = std::log(lo), h = std::log(hi), m = 0.5 * (l + h);
      if (sseLo > 0 && sseHi > 0 && sseHi > sseLo)
      {
        double t = std::log(0.985 * target);
        m = l + (t - std::log(sseLo)) * (h - l) / (std::log(sseHi) - std::log(sseLo));
        m = std::min(h - 0.1 * (h - l), std::max(l + 0.1 * (h - l), m));
      }
      lam = std::exp(m);
    }
    return true;
  }
};

/// Global RMS: keep the feasible fit with the fewest nodes found by the lambda search.
bool fitGlobalRMS(const Setup& S, double range, std::vector<float>& recon, PassResult& best,
  FitReport& rep, std::string* err)
{
  const double tau = S.params.threshold * range;
  LambdaSearch ls;
  ls.target = tau * tau * static_cast<double>(S.count);
  ls.lam = std::max(ls.target * 100.0 / static_cast<double>(S.count), 1e-300);
  uint64_t bestNodes = 0;
  PassResult fallback; // the most refined infeasible fit, if nothing meets the target
  Snapshot snap;
  bool fallbackSaturated = false;
  double fallbackLam = std::numeric_limits<double>::infinity();
  const int maxPasses = 12;
  int pass = 0;
  for (; pass < maxPasses; ++pass)
  {
    const double lam = ls.lam;
    Rule rule{ Rule::Kind::SumSquare, lam };
    PassResult pr;
    double plo = 0.05 + (FitPassesEnd - 0.05) * pass / maxPasses,
           phi = 0.05 + (FitPassesEnd - 0.05) * (pass + 1) / maxPasses;
    // Once lambda is bracketed, every later lambda lies inside the bracket: decisions of
    // nodes whose SSE is outside it are the same in all later fits, so a fit can resume
    // from the deepest level above which no decision depended on lambda.
    const bool bracketed = S.control->resumeSearch && ls.bracketed();
    Bracket br;
    if (bracketed)
      br = Bracket{ ls.lo, ls.hi };
    if (!fitPass(S, rule, pr, recon, plo, phi, bestNodes, err,
          bracketed && snap.valid ? &snap : nullptr, bracketed ? &snap : nullptr, br))
      return false;
    double sse = pr.ok ? pr.sse : -1;
    bool closeEnough = false;
    if (!pr.ok)
    {
      ls.lo = std::isnan(ls.lo) ? lam : std::max(ls.lo, lam); // more nodes than a feasible fit
      ls.sseLo = -1;
    }
    else if (pr.sse <= ls.target)
    {
      if (!bestNodes || pr.nodes <= bestNodes)
      {
        best = std::move(pr);
        bestNodes = best.nodes;
        rep.nodeThreshold = lam / (range * range);
      }
      if (std::isnan(ls.lo) || lam >= ls.lo)
      {
        ls.lo = lam;
        ls.sseLo = sse;
      }
      closeEnough = sse >= 0.97 * ls.target;
    }
    else
    {
      if (std::isnan(ls.hi) || lam <= ls.hi)
      {
        ls.hi = lam;
        ls.sseHi = sse;
      }
      if (lam < fallbackLam)
      {
        fallbackSaturated = pr.saturated;
        fallback = std::move(pr);
        fallbackLam = lam;
      }
    }
    if (closeEnough || !ls.next(sse, bestNodes, fallbackSaturated))
      break;
  }
  rep.passes = std::min(pass + 1, maxPasses);
  if (!bestNodes)
  {
    // Unreachable target: return the most refined fit; its RMS says by how much.
    best = std::move(fallback);
    rep.nodeThreshold = fallbackLam / (range * range);
    if (best.tree.nodes.empty())
    {
      if (err)
        *err = "global RMS fit produced no tree";
      return false;
    }
  }
  return true;
}

} // namespace

bool fitOctree(const FitInput& input, const FitParameters& params, Octree& out,
  std::string* err, const FitControl& control, FitReport* report)
{
  auto t0 = std::chrono::steady_clock::now();
  out = Octree();
  auto fail = [&](const std::string& m) {
    if (err)
      *err = m;
    out = Octree();
    return false;
  };
  const bool dist = input.wholeDims[0] != 0;
  if (dist && !control.reduce)
    return fail("a piece of a distributed fit needs FitControl::reduce");
  std::string bad = checkInput(input, params);
  Setup S;
  if (bad.empty() && !makeSetup(input, params, control, S))
    bad = "the input is too large for the octree's depth limit";
  if (dist)
  {
    // Every piece gets here: a piece's bad input fails every piece's fit.
    if (bad.empty() && S.L < 3)
      bad = "a distributed fit needs more than 4 samples along the longest axis";
    S.control = &control;
    S.dist = true;
    if (anyPiece(S, !bad.empty()))
      return fail(bad.empty() ? "another piece of the distributed fit cannot be fitted" : bad);
  }
  else if (!bad.empty())
    return fail(bad);
  if (control.progress)
    control.progress(0.0, "scan");
  if (!scanInput(S, err))
  {
    out = Octree();
    return false;
  }
  if (anyPiece(S, aborted(S)))
    return fail("aborted");
  const std::string unfit = unrepresentable(S);
  if (!unfit.empty())
    return fail(unfit);
  const double range = S.vmax - S.vmin;

  OctreeInfo info;
  for (int a = 0; a < 3; ++a)
  {
    info.dims[a] = S.dims[a];
    info.origin[a] = input.origin[a] - (dist ? input.offset[a] * input.spacing[a] : 0.0);
    info.spacing[a] = input.spacing[a];
  }
  info.log2N = static_cast<uint32_t>(S.L);
  info.valueMin = S.vmin;
  info.valueMax = S.vmax;
  info.fit = params;
  info.encoding = params.encoding;

  FitReport rep;
  rep.valueRange = range;
  PassResult best;
  if (range == 0)
  {
    fitConstant(S, best);
    rep.nodeThreshold = params.threshold;
  }
  else
  {
    if (control.progress)
      control.progress(0.02, "pyramid");
    if (!buildPyramid(S) || anyPiece(S, aborted(S)))
      return fail("aborted");
    std::vector<float> recon(S.lowMemory ? 0 : S.dataCount);
    std::string perr;
    bool ok;
    if (params.thresholdMode == ThresholdMode::NodeRMS)
    {
      Rule rule{ Rule::Kind::NodeRMS, params.threshold * range };
      ok = fitPass(S, rule, best, recon, 0.05, FitPassesEnd, 0, &perr, nullptr, nullptr, Bracket());
      rep.nodeThreshold = params.threshold;
    }
    else if (params.thresholdMode == ThresholdMode::MaxAbsolute)
      ok = fitMaxAbsolute(S, range, recon, best, rep, &perr);
    else
      ok = fitGlobalRMS(S, range, recon, best, rep, &perr);
    if (!ok)
      return fail(perr.empty() ? "aborted" : perr);
    // The refit's passes measured in float64 (the search's decisions); the reported error
    // is the evaluator's on the stored function.
    if (params.refitIterations > 0 && params.thresholdMode != ThresholdMode::MaxAbsolute &&
      !exactError(S, best))
      return fail("aborted");
  }

  out.nodes = std::move(best.tree.nodes);
  if (dist)
    pruneToData(S, out);
  out.info = info;
  const double rms = std::sqrt(best.sse / static_cast<double>(S.count));
  out.info.results.rmsPercent = range > 0 ? 100.0 * rms / range : 0.0;
  out.info.results.maxPercent = range > 0 ? 100.0 * best.maxAbs / range : 0.0;
  // The bounds pass takes seconds on large fits: it reports as "bounds" and can be aborted.
  BoundsControl bounds;
  bounds.progress = [&control](double f) {
    if (control.progress)
      control.progress(FitPassesEnd + (1.0 - FitPassesEnd) * f, "bounds");
    return control.abort && control.abort->load(std::memory_order_relaxed);
  };
  if (!computeConservativeBounds(out, bounds))
    return fail("aborted");
  if (params.encoding == NodeEncoding::Compact)
    compact::coarsenBounds(out);
  const std::string v = out.validate();
  if (!v.empty())
    return fail("internal error, the fitted octree is invalid: " + v);
  auto t1 = std::chrono::steady_clock::now();
  rep.seconds = std::chrono::duration<double>(t1 - t0).count();
  // results.seconds stays 0: the octree (and its file) must be identical for any thread
  // count and run; the time is in the report.
  out.info.results.seconds = 0.0;
  rep.rbfs = out.nodes.size();
  rep.wholeRbfs = dist ? best.nodes : out.nodes.size();
  rep.levels = out.levels();
  rep.rmsAbsolute = rms;
  rep.lowMemory = S.lowMemory;
  rep.maxAbsolute = best.maxAbs;
  rep.refitIterations = best.refit.iterations;
  rep.refitKept = best.refitKept;
  rep.refitBytes = best.refit.bytes;
  if (control.progress)
    control.progress(1.0, "done");
  if (report)
    *report = rep;
  return true;
}

} // namespace rbf
