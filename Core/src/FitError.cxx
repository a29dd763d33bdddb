// SPDX-License-Identifier: BSD-3-Clause
// The full-resolution error and the subdivision (paper 3.4): each depth's error pass adds
// the depth's terms onto the running reconstruction and measures every node's error on its
// cell, with subdivisions proved on subsets of a cell's samples; and the whole-volume error
// of the finished octree.
#include "FitInternal.h"

#include <memory>

namespace rbf
{
namespace fit
{

namespace
{

/**
 * The error pass's inner loop over one row of full-resolution samples: adds depth d's
 * terms onto the running reconstruction with the one evaluator (rbf::evaluateBlendRange
 * through a row's SlotCache, called here with its blend mode, depth range and null gradient
 * known at compile time; `flatten` inlines it into this loop so the unused gradient work is
 * dropped. Same function, same float operations in the same order: the values are
 * bit-identical to evaluate(0..d)). recon[j] holds evaluate(0..minLevel-1); minLevel < d
 * when the cell's earlier increments were postponed (see subsetRow). mask(x) says whether
 * sample x gets any term of depth d (ring cells: only octants next to an active cell);
 * vals[x - x0] gets the value of each such sample (for addRowError).
 */
template <int Blend, bool Store, class Mask>
__attribute__((flatten)) void errorRow(const OctreeView& v, int minLevel, int d, float invN,
  float uy, float uz, int x0, int x1, size_t j, float* recon, const Mask& mask, float* vals)
{
  // Consecutive samples of a row share most depths' cells: the ray casters' descent cache
  // (same function, bit for bit) skips re-descending those. Without Store (low-memory
  // mode) there is no running value: F_{0..d} from scratch (minLevel 0, start 0), the same
  // terms in the same order, so the same float.
  SlotCache<Blend, true> cache;
  cache.reset();
  for (int x = x0; x < x1; ++x, ++j)
  {
    if (!mask(x))
      continue;
    const float r = evaluateBlendRangeCached<Blend, true>(v, make_vec3((x + 0.5f) * invN, uy, uz),
      Store ? minLevel : 0, d, nullptr, cache, Store ? recon[j] : 0.0f);
    if (Store)
      recon[j] = r;
    vals[x - x0] = r;
  }
}

/**
 * F_{0..d} at every `step`-th sample of a row, from x0 on, into vals (returns their number),
 * without storing anything: a subset of a cell's samples. The squared-error sum over a
 * subset is a lower bound of the cell's sum (and the max a lower bound of its max), so when
 * it already makes the subdivision rule true the node is subdivided exactly as the full
 * sum would decide, and the cell's own error pass at this depth can be skipped: its samples
 * get this depth's terms together with the next depth's, in one call (same terms, same
 * order, same float result; one location-code descent instead of two).
 */
template <int Blend, bool Stored>
__attribute__((flatten)) int subsetRow(const OctreeView& v, int minLevel, int d, float invN,
  float uy, float uz, int x0, int x1, int step, size_t rowBase, const float* recon, float* vals)
{
  SlotCache<Blend, true> cache;
  cache.reset();
  int n = 0;
  for (int x = x0; x < x1; x += step)
  {
    const size_t j = rowBase + static_cast<size_t>(x);
    vals[n++] = evaluateBlendRangeCached<Blend, true>(v, make_vec3((x + 0.5f) * invN, uy, uz),
      Stored ? minLevel : 0, d, nullptr, cache, Stored ? recon[j] : 0.0f);
  }
  return n;
}

/**
 * Low-memory mode's whole-volume error for one row of input samples: F over all depths
 * from scratch (through the row's descent cache, the same float as the running
 * reconstruction) into vals; addRowError then adds its squared errors in index order: the
 * same sum, in the same order, as the reconstruction mode's per-slice loop over recon.
 */
template <int Blend>
__attribute__((flatten)) void finalRow(const OctreeView& v, float invN, float uy, float uz, int x0,
  int x1, float* vals)
{
  SlotCache<Blend, true> cache;
  cache.reset();
  const int all = v.levels > 0 ? v.levels - 1 : 0;
  for (int x = x0; x < x1; ++x)
    vals[x - x0] = evaluateBlendRangeCached<Blend, true>(
      v, make_vec3((x + 0.5f) * invN, uy, uz), 0, all, nullptr, cache);
}

/**
 * Adds the squared errors of n values against input samples j0, j0 + step, ... onto sse
 * (in that order) and their max |error| onto maxAbs. The evaluation above does not depend
 * on the input's sample type: only this loop is instantiated per type.
 */
void addRowError(const FitInput& in, const float* vals, int n, size_t j0, int step, double& sse,
  double& maxAbs)
{
  withReader(in, [&](auto rd) {
    double a = sse, m = maxAbs;
    size_t j = j0;
    for (int k = 0; k < n; ++k, j += static_cast<size_t>(step))
    {
      const double ev = static_cast<double>(vals[k]) - rd(j);
      a += ev * ev;
      m = std::max(m, std::fabs(ev));
    }
    sse = a;
    maxAbs = m;
  });
}

inline void atomicAdd(std::atomic<double>& a, double v)
{
  double o = a.load(std::memory_order_relaxed);
  while (!a.compare_exchange_weak(o, o + v, std::memory_order_relaxed))
  {
  }
}

inline void atomicMax(std::atomic<double>& a, double v)
{
  double o = a.load(std::memory_order_relaxed);
  while (o < v && !a.compare_exchange_weak(o, v, std::memory_order_relaxed))
  {
  }
}

/// Row-dispatching wrappers: the blend count as a template argument.
template <bool Stored>
int subsetRowAny(int blend, const OctreeView& v, int minLevel, int d, float invN, float uy,
  float uz, int x0, int x1, int step, size_t rowBase, const float* recon, float* vals)
{
  if (blend == 1)
    return subsetRow<1, Stored>(v, minLevel, d, invN, uy, uz, x0, x1, step, rowBase, recon, vals);
  if (blend == 4)
    return subsetRow<4, Stored>(v, minLevel, d, invN, uy, uz, x0, x1, step, rowBase, recon, vals);
  return subsetRow<8, Stored>(v, minLevel, d, invN, uy, uz, x0, x1, step, rowBase, recon, vals);
}

template <bool Store, class Mask>
void errorRowAny(int blend, const OctreeView& v, int minLevel, int d, float invN, float uy,
  float uz, int x0, int x1, size_t j, float* recon, const Mask& mask, float* vals)
{
  if (blend == 1)
    errorRow<1, Store>(v, minLevel, d, invN, uy, uz, x0, x1, j, recon, mask, vals);
  else if (blend == 4)
    errorRow<4, Store>(v, minLevel, d, invN, uy, uz, x0, x1, j, recon, mask, vals);
  else
    errorRow<8, Store>(v, minLevel, d, invN, uy, uz, x0, x1, j, recon, mask, vals);
}

/// Rows [row0, row1) of one cell (row = ly + ry * lz within the cell): an item is an
/// index into the pass's cells (active) or, from `count` on, into the ring list.
struct Piece
{
  uint32_t item;
  uint32_t row0, row1;
};

/// The depth's error pass split into pieces for the threads; the partial sums are combined
/// in a fixed order. Big cells are split into row ranges.
struct Pieces
{
  std::vector<Piece> list;
  size_t active = 0;             // list[0..active) are the active cells' pieces
  std::vector<double> cellCount; // samples of each active node's cell (within the input)
};

/**
 * The samples of cell c at depth d that this piece visits (sums = false) or adds to the
 * node's error sums (true), [box[0], box[1]) x [box[2], box[3]) x [box[4], box[5]): the cell
 * within the volume. In a distributed fit, at the depths decided by every piece the sums
 * are over the owned samples (they are reduced), and the visit too in the low-memory mode
 * (the Reconstruction mode keeps its running reconstruction current over the whole input);
 * at the finer depths both are the cell's samples in the input. False when there are none.
 */
bool measureBox(const Setup& S, int d, int cs, const Cell& c, bool sums, int box[6])
{
  const int p[3] = { static_cast<int>(c.x) * cs, static_cast<int>(c.y) * cs,
    static_cast<int>(c.z) * cs };
  const bool owned = d < S.firstLocal && (sums || S.lowMemory);
  for (int a = 0; a < 3; ++a)
  {
    box[2 * a] = p[a];
    box[2 * a + 1] = std::min(p[a] + cs, S.dims[a]);
    if (S.dist)
    {
      box[2 * a] = std::max(box[2 * a], owned ? S.ownLo[a] : S.dataLo[a]);
      box[2 * a + 1] = std::min(box[2 * a + 1], owned ? S.ownHi[a] : S.dataHi[a]);
    }
    if (box[2 * a] >= box[2 * a + 1])
      return false;
  }
  return true;
}

void makePieces(const Setup& S, const PassState& ps, const LevelCells& lc, Pieces& P)
{
  const std::vector<Cell>& cells = ps.cells;
  const size_t count = cells.size();
  const int cs = lc.cs;
  std::vector<Piece>& pieces = P.list;
  const uint32_t rowLen = static_cast<uint32_t>(std::min(cs, S.dims[0]));
  const uint64_t target = 16384;
  auto addPieces = [&](uint32_t item, const Cell& c) {
    int box[6];
    if (!measureBox(S, lc.d, cs, c, false, box))
      return;
    uint32_t rows = static_cast<uint32_t>((box[3] - box[2]) * (box[5] - box[4]));
    uint32_t per = static_cast<uint32_t>(std::max<uint64_t>(1, target / std::max<uint32_t>(rowLen, 1)));
    for (uint32_t r0 = 0; r0 < rows; r0 += per)
      pieces.push_back(Piece{ item, r0, std::min(rows, r0 + per) });
  };
  for (size_t i = 0; i < count; ++i)
    if (lc.active.inside(cells[i].x, cells[i].y, cells[i].z))
      addPieces(static_cast<uint32_t>(i), cells[i]);
  P.active = pieces.size();
  // Ring cells only keep the running reconstruction current (their samples get the
  // neighbours' terms); without one (low memory) nothing is measured there.
  if (blendOf(S) != 1 && !S.lowMemory)
    for (size_t i = 0; i < lc.ringList.size(); ++i)
      addPieces(static_cast<uint32_t>(count + i), lc.ringList[i]);
  P.cellCount.assign(count, 0.0);
  // The cell's samples in the whole volume (what the subset proofs' rules divide by).
  for (size_t i = 0; i < count; ++i)
  {
    double n = 1;
    const uint32_t q[3] = { cells[i].x, cells[i].y, cells[i].z };
    for (int a = 0; a < 3; ++a)
    {
      const int lo = static_cast<int>(q[a]) * cs;
      n *= std::max(std::min(lo + cs, S.dims[a]) - lo, 0);
    }
    P.cellCount[i] = lc.active.inside(cells[i].x, cells[i].y, cells[i].z) ? n : 0.0;
  }
}

/**
 * A distributed fit's subset sums of one step, reduced over the pieces (sum of squared
 * errors, max of the maximum), with whether any piece failed; false when one did. Without
 * pieces: !failed.
 */
bool reduceSubsets(const Setup& S, std::vector<NodeError>& sub, bool failed)
{
  if (!S.dist)
    return !failed;
  const size_t n = sub.size();
  std::vector<double> sums(n), mx(n + 1);
  for (size_t i = 0; i < n; ++i)
  {
    sums[i] = sub[i].sse;
    mx[i] = sub[i].maxAbs;
  }
  mx[n] = failed ? 1.0 : 0.0;
  if (!reduce(S, sums.data(), n, FitControl::ReduceOp::Sum) ||
    !reduce(S, mx.data(), n + 1, FitControl::ReduceOp::Max) || mx[n] > 0)
    return false;
  for (size_t i = 0; i < n; ++i)
  {
    sub[i].sse = sums[i];
    sub[i].maxAbs = mx[i];
  }
  return true;
}

/**
 * Postpone the increment of nodes whose subdivision a subset of their samples already
 * proves (every 4th sample per axis, then every 2nd where the first subset's sum promises
 * it). Sets ps.postponed[i] and nodeErr[i] (a lower bound: enough for the decision); false
 * when aborted.
 */
bool subsetProofs(const Setup& S, const Rule& rule, const Bracket& bracket, const OctreeView& v2,
  const LevelCells& lc, const Pieces& P, PassState& ps, const std::vector<float>& recon,
  std::vector<NodeError>& nodeErr)
{
  const int d = lc.d, cs = lc.cs, blend = blendOf(S);
  const float invN = 1.0f / static_cast<float>(S.N);
  const std::vector<Cell>& cells = ps.cells;
  const size_t count = cells.size();
  const std::vector<Piece>& pieces = P.list;
  const size_t activePieces = P.active;
  std::vector<uint8_t>& postponed = ps.postponed;
  std::vector<NodeError> sub4(count), stageErr(activePieces);
  for (int step : { 4, 2 })
  {
    std::vector<char> tryNode(count, 0);
    for (size_t i = 0; i < count; ++i)
    {
      if (P.cellCount[i] <= 0 || postponed[i])
        continue;
      NodeError guess = sub4[i];
      guess.sse *= 4.0; // half of what every 2nd sample would give if like every 4th
      guess.count = P.cellCount[i];
      tryNode[i] = step == 4 || rule(guess, d);
    }
    const long na = static_cast<long>(activePieces);
#pragma omp parallel for schedule(dynamic, 4) num_threads(S.threads)
    for (long p = 0; p < na; ++p)
    {
      const Piece pc = pieces[p];
      NodeError e;
      if (!tryNode[pc.item] || aborted(S))
      {
        stageErr[p] = e;
        continue;
      }
      const Cell c = cells[pc.item];
      // The piece's rows are those of the visited box; the subset lies on the cell's own
      // lattice (every step-th sample from off), within the summed box (a distributed
      // piece's owned samples: the pieces' subset sums add up to the cell's).
      int box[6], sb[6];
      measureBox(S, d, cs, c, false, box);
      const bool any = measureBox(S, d, cs, c, true, sb);
      const int cx0 = static_cast<int>(c.x) * cs, cy0 = static_cast<int>(c.y) * cs,
                cz0 = static_cast<int>(c.z) * cs;
      const int ry = box[3] - box[2];
      const int off = step / 2, ml = S.lowMemory ? 0 : ps.pend[pc.item];
      const int xs = cx0 + off + (std::max(sb[0] - cx0 - off, 0) + step - 1) / step * step;
      const int x1 = sb[1];
      std::vector<float> vals(static_cast<size_t>(std::max(cs, 1)));
      for (uint32_t row = pc.row0; row < pc.row1 && any && xs < x1; ++row)
      {
        const int y = box[2] + static_cast<int>(row % ry), z = box[4] + static_cast<int>(row / ry);
        if ((y - cy0) % step != off || (z - cz0) % step != off || y < sb[2] || y >= sb[3] ||
          z < sb[4] || z >= sb[5])
          continue;
        const float uy = (y + 0.5f) * invN, uz = (z + 0.5f) * invN;
        // (Unsigned: base + x is sample x's index even where base alone wraps.)
        const size_t base = sampleIndex(S, xs, y, z) - static_cast<size_t>(xs);
        const float* rc = recon.data();
        float* out = vals.data();
        const int k = S.lowMemory
          ? subsetRowAny<false>(blend, v2, 0, d, invN, uy, uz, xs, x1, step, base, rc, out)
          : subsetRowAny<true>(blend, v2, ml, d, invN, uy, uz, xs, x1, step, base, rc, out);
        addRowError(S.in, out, k, base + static_cast<size_t>(xs), step, e.sse, e.maxAbs);
      }
      stageErr[p] = e;
    }
    std::vector<NodeError> sub(count);
    for (size_t p = 0; p < activePieces; ++p)
    {
      NodeError& ne = sub[pieces[p].item];
      ne.sse += stageErr[p].sse;
      ne.maxAbs = std::max(ne.maxAbs, stageErr[p].maxAbs);
    }
    if (!reduceSubsets(S, sub, aborted(S)))
      return false;
    for (size_t i = 0; i < count; ++i)
    {
      if (!tryNode[i])
        continue;
      sub[i].count = P.cellCount[i];
      if (step == 4)
        sub4[i] = sub[i];
      // In a bracketed global-RMS search the decision must also hold for every
      // lambda of the bracket (a later pass may resume from this level).
      if (rule(sub[i], d) && !bracket.unstable(sub[i]))
      {
        postponed[i] = 1;
        nodeErr[i] = sub[i]; // a lower bound: enough for the decision
      }
    }
  }
  return true;
}

/// A ring cell's sample gets this depth's terms only from the neighbours on the side of its
/// own half-cell: octant[o] says whether half-cell o has an active neighbour there.
void ringOctants(const LevelCells& lc, const Cell& c, bool octant[8])
{
  for (int o = 0; o < 8; ++o)
  {
    const int hx = (o & 1) ? 1 : -1, hy = (o & 2) ? 1 : -1, hz = (o & 4) ? 1 : -1;
    bool any = false;
    for (int m = 1; m < 8 && !any; ++m)
    {
      int qx = c.x + ((m & 1) ? hx : 0), qy = c.y + ((m & 2) ? hy : 0),
          qz = c.z + ((m & 4) ? hz : 0);
      any = lc.active.inside(qx, qy, qz) && lc.active.test(lc.active.index(qx, qy, qz));
    }
    octant[o] = any;
  }
}

/**
 * Low memory: nothing is stored, so a cell's pass can stop as soon as the rows it has
 * measured so far (all its pieces together) prove the subdivision, as a subset does: their
 * squared-error sum and max are lower bounds of the cell's. Which rows that took depends on
 * the threads; the decision does not (every rule is monotone in sse and max, and, in a
 * bracketed global-RMS search, the bound must lie outside the bracket, as for the subsets).
 * Cells that are not proven are measured on all their samples and summed in the fixed order
 * of the pieces.
 */
struct EarlyStop
{
  bool on = false;
  std::unique_ptr<std::atomic<int>[]> stopCell;
  std::unique_ptr<std::atomic<double>[]> doneSse, doneMax;
  std::vector<NodeError> proof;
  void reset(size_t count)
  {
    on = true;
    stopCell.reset(new std::atomic<int>[count]);
    doneSse.reset(new std::atomic<double>[count]);
    doneMax.reset(new std::atomic<double>[count]);
    for (size_t i = 0; i < count; ++i)
    {
      stopCell[i].store(0, std::memory_order_relaxed);
      doneSse[i].store(0.0, std::memory_order_relaxed);
      doneMax[i].store(0.0, std::memory_order_relaxed);
    }
    proof.assign(count, NodeError());
  }
};

/// The error pass over every piece not postponed: pieceErr[p] for the active pieces.
void measurePieces(const Setup& S, const Rule& rule, const Bracket& bracket,
  const OctreeView& v2, const LevelCells& lc, const Pieces& P, const PassState& ps,
  std::vector<float>& recon, EarlyStop& es, std::vector<NodeError>& pieceErr)
{
  const int d = lc.d, cs = lc.cs, blend = blendOf(S);
  const float invN = 1.0f / static_cast<float>(S.N);
  const size_t count = ps.cells.size();
  const std::vector<Piece>& pieces = P.list;
  const long np = static_cast<long>(pieces.size());
#pragma omp parallel for schedule(dynamic, 4) num_threads(S.threads)
  for (long p = 0; p < np; ++p)
  {
    if (aborted(S))
      continue;
    const Piece pc = pieces[p];
    const bool isActive = pc.item < count;
    if (isActive && ps.postponed[pc.item])
      continue;
    const bool canStop = es.on && isActive;
    bool stopped = false;
    // Ring cells belong to leaves of earlier depths: never postponed, so current.
    const int ml = isActive ? ps.pend[pc.item] : d;
    const Cell c = isActive ? ps.cells[pc.item] : lc.ringList[pc.item - count];
    int box[6], sb[6];
    measureBox(S, d, cs, c, false, box);
    if (!measureBox(S, d, cs, c, true, sb))
      sb[0] = sb[1] = sb[2] = sb[3] = sb[4] = sb[5] = 0; // visited, nothing summed
    const int x0 = box[0], y0 = box[2], z0 = box[4], x1 = box[1], ry = box[3] - box[2];
    double sampleCount = 0;
    const int cy0 = static_cast<int>(c.y) * cs, cz0 = static_cast<int>(c.z) * cs;
    NodeError e;
    bool octant[8] = { true, true, true, true, true, true, true, true };
    if (!isActive)
      ringOctants(lc, c, octant);
    const int half = cs / 2;
    std::vector<float> vals(static_cast<size_t>(std::max(x1 - x0, 1)));
    for (uint32_t row = pc.row0; row < pc.row1; ++row)
    {
      if (canStop && es.stopCell[pc.item].load(std::memory_order_relaxed))
      {
        stopped = true; // another piece of the cell proved it
        break;
      }
      const int y = y0 + static_cast<int>(row % ry), z = z0 + static_cast<int>(row / ry);
      const float uy = (y + 0.5f) * invN, uz = (z + 0.5f) * invN;
      const int oyz = (y - cy0 >= half ? 2 : 0) | (z - cz0 >= half ? 4 : 0);
      if (!isActive && !octant[oyz] && !octant[oyz | 1])
        continue;
      const size_t j = sampleIndex(S, x0, y, z);
      // Onto the running value: bit-identical to evaluate(0..d), what the sampler gets.
      auto all = [](int) { return true; };
      auto ring = [&](int x) { return octant[oyz | (x - x0 >= half ? 1 : 0)]; };
      float* rc = recon.data();
      if (S.lowMemory) // active cells only (no ring pieces): F_{0..d} from scratch
      {
        errorRowAny<false>(blend, v2, 0, d, invN, uy, uz, x0, x1, j, rc, all, vals.data());
        addRowError(S.in, vals.data(), x1 - x0, j, 1, e.sse, e.maxAbs);
        if (canStop)
        {
          NodeError g;
          g.sse = es.doneSse[pc.item].load(std::memory_order_relaxed) + e.sse;
          g.maxAbs = std::max(es.doneMax[pc.item].load(std::memory_order_relaxed), e.maxAbs);
          g.count = P.cellCount[pc.item];
          if (rule(g, d) && !bracket.unstable(g))
          {
            if (es.stopCell[pc.item].exchange(1) == 0)
              es.proof[pc.item] = g;
            stopped = true;
            break;
          }
        }
      }
      else if (isActive)
      {
        errorRowAny<true>(blend, v2, ml, d, invN, uy, uz, x0, x1, j, rc, all, vals.data());
        // The summed part of the row (all of it but in a distributed fit's ghosts).
        if (y >= sb[2] && y < sb[3] && z >= sb[4] && z < sb[5])
        {
          addRowError(S.in, vals.data() + (sb[0] - x0), sb[1] - sb[0],
            j + static_cast<size_t>(sb[0] - x0), 1, e.sse, e.maxAbs);
          sampleCount += sb[1] - sb[0];
        }
      }
      else if (blend == 4) // ring cells: only kept current, not measured
        errorRow<4, true>(v2, ml, d, invN, uy, uz, x0, x1, j, rc, ring, vals.data());
      else
        errorRow<8, true>(v2, ml, d, invN, uy, uz, x0, x1, j, rc, ring, vals.data());
    }
    if (canStop && !stopped)
    {
      atomicAdd(es.doneSse[pc.item], e.sse);
      atomicMax(es.doneMax[pc.item], e.maxAbs);
    }
    if (isActive)
    {
      e.count = S.lowMemory ? static_cast<double>(pc.row1 - pc.row0) * (x1 - x0) : sampleCount;
      pieceErr[p] = e;
    }
  }
}

} // namespace

bool levelErrorPass(const Setup& S, const Rule& rule, const Bracket& bracket, const Octree& tree,
  const LevelCells& lc, PassState& ps, std::vector<float>& recon, std::vector<NodeError>& nodeErr,
  int d, bool failed)
{
  const int cs = S.N >> d;
  const int maxDepth = maxDepthOf(S);
  const size_t count = ps.cells.size();
  nodeErr.assign(count, NodeError());
  // Not at depth L-2 and deeper: the full-resolution fit reads recon.
  const bool subsets = S.subsetProofs && d < maxDepth && d < S.L - 2 && cs >= 8;
  if (failed)
  {
    // A distributed piece that failed still takes part in the first subset reduction,
    // which tells every piece to stop.
    std::vector<NodeError> none(count);
    if (subsets)
      reduceSubsets(S, none, true);
    return false;
  }
  const OctreeView v2 = tree.view();
  Pieces P;
  makePieces(S, ps, lc, P);
  ps.postponed.assign(count, 0);
  if (subsets && !subsetProofs(S, rule, bracket, v2, lc, P, ps, recon, nodeErr))
    return false;
  // (Not in a distributed fit: a piece's rows prove nothing about the others'.)
  EarlyStop es;
  if (S.lowMemory && S.subsetProofs && !S.dist && d < maxDepth && cs >= 8)
    es.reset(count);
  std::vector<NodeError> pieceErr(P.active);
  measurePieces(S, rule, bracket, v2, lc, P, ps, recon, es, pieceErr);
  if (aborted(S))
    return false;
  if (es.on)
    for (size_t i = 0; i < count; ++i)
      if (es.stopCell[i].load(std::memory_order_relaxed))
      {
        ps.postponed[i] = 1; // proven: subdivided, its pieces' partial sums are not used
        nodeErr[i] = es.proof[i];
      }
  for (size_t p = 0; p < P.active; ++p)
  {
    if (ps.postponed[P.list[p].item])
      continue;
    NodeError& ne = nodeErr[P.list[p].item];
    ne.sse += pieceErr[p].sse;
    ne.maxAbs = std::max(ne.maxAbs, pieceErr[p].maxAbs);
    ne.count += pieceErr[p].count;
  }
  return true;
}

namespace
{
/// out.sse and out.maxAbs from per-slice partials, summed in slice order (deterministic); a
/// distributed piece then reduces them with the other pieces', and fails with them when any
/// piece was aborted.
bool sumSliceErrors(
  const Setup& S, const std::vector<double>& sse, const std::vector<double>& mx, PassResult& out)
{
  out.sse = 0;
  out.maxAbs = 0;
  for (size_t k = 0; k < sse.size(); ++k)
  {
    out.sse += sse[k];
    out.maxAbs = std::max(out.maxAbs, mx[k]);
  }
  if (!S.dist)
    return true;
  double m[2] = { out.maxAbs, aborted(S) ? 1.0 : 0.0 };
  if (!reduce(S, &out.sse, 1, FitControl::ReduceOp::Sum) ||
    !reduce(S, m, 2, FitControl::ReduceOp::Max) || m[1] > 0)
    return false;
  out.maxAbs = m[0];
  return true;
}
} // namespace

bool wholeVolumeError(const Setup& S, const std::vector<float>& recon, double progressLo,
  double progressHi, PassResult& out)
{
  // Deterministic: per-slice partials summed in order.
  const Octree& tree = out.tree;
  const float invN = 1.0f / static_cast<float>(S.N);
  const int nx = S.dims[0], ny = S.dims[1];
  const int blend = blendOf(S);
  if (S.lowMemory)
  {
    // No reconstruction kept: F on every input sample from scratch, row by row through the
    // descent cache; each slice's squared errors are summed in index order, the slices in
    // order, exactly as the loop over recon below (the same sum, bit for bit).
    if (S.control && S.control->progress)
      S.control->progress(progressHi - 0.02 * (progressHi - progressLo), "error");
    // A distributed piece measures its owned box; the sums are reduced below.
    const int lo[3] = { S.dist ? S.ownLo[0] : 0, S.dist ? S.ownLo[1] : 0, S.dist ? S.ownLo[2] : 0 };
    const int hi[3] = { S.dist ? S.ownHi[0] : nx, S.dist ? S.ownHi[1] : ny,
      S.dist ? S.ownHi[2] : S.dims[2] };
    const int nz = std::max(hi[2] - lo[2], 0);
    std::vector<double> sse(nz), mx(nz);
    const OctreeView v = tree.view();
#pragma omp parallel for schedule(dynamic, 1) num_threads(S.threads)
    for (int k = 0; k < nz; ++k)
    {
      const int z = lo[2] + k;
      double a = 0, m = 0;
      std::vector<float> vals(static_cast<size_t>(std::max(hi[0] - lo[0], 1)));
      if (!aborted(S))
        for (int y = lo[1]; y < hi[1]; ++y)
        {
          const float uy = (y + 0.5f) * invN, uz = (z + 0.5f) * invN;
          const size_t base = sampleIndex(S, lo[0], y, z);
          if (blend == 1)
            finalRow<1>(v, invN, uy, uz, lo[0], hi[0], vals.data());
          else if (blend == 4)
            finalRow<4>(v, invN, uy, uz, lo[0], hi[0], vals.data());
          else
            finalRow<8>(v, invN, uy, uz, lo[0], hi[0], vals.data());
          addRowError(S.in, vals.data(), hi[0] - lo[0], base, 1, a, m);
        }
      sse[k] = a;
      mx[k] = m;
    }
    if (!sumSliceErrors(S, sse, mx, out) || (!S.dist && aborted(S)))
      return false;
  }
  else if (S.dist)
  {
    // The owned box's samples of the reconstruction, reduced over the pieces.
    const int nz = std::max(S.ownHi[2] - S.ownLo[2], 0);
    std::vector<double> sse(nz), mx(nz);
    withReader(S.in, [&](auto rd) {
#pragma omp parallel for schedule(static) num_threads(S.threads)
      for (int k = 0; k < nz; ++k)
      {
        double a = 0, m = 0;
        for (int y = S.ownLo[1]; y < S.ownHi[1]; ++y)
          for (size_t i = sampleIndex(S, S.ownLo[0], y, S.ownLo[2] + k),
                      e = i + static_cast<size_t>(S.ownHi[0] - S.ownLo[0]);
               i < e; ++i)
          {
            double ev = static_cast<double>(recon[i]) - rd(i);
            a += ev * ev;
            m = std::max(m, std::fabs(ev));
          }
        sse[k] = a;
        mx[k] = m;
      }
    });
    if (!sumSliceErrors(S, sse, mx, out))
      return false;
  }
  else
  {
    const int nz = S.dims[2];
    std::vector<double> sse(nz), mx(nz);
    const size_t slice = static_cast<size_t>(S.dims[0]) * S.dims[1];
    withReader(S.in, [&](auto rd) {
#pragma omp parallel for schedule(static) num_threads(S.threads)
      for (int z = 0; z < nz; ++z)
      {
        double a = 0, m = 0;
        for (size_t i = slice * z, e = slice * (z + 1); i < e; ++i)
        {
          double ev = static_cast<double>(recon[i]) - rd(i);
          a += ev * ev;
          m = std::max(m, std::fabs(ev));
        }
        sse[z] = a;
        mx[z] = m;
      }
    });
    sumSliceErrors(S, sse, mx, out); // not distributed: nothing to reduce, cannot fail
  }
  out.ok = true;
  return true;
}

} // namespace fit
} // namespace rbf
