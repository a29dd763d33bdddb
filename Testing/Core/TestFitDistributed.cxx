// SPDX-License-Identifier: BSD-3-Clause
// The distributed fit (FitInput::wholeDims + FitControl::reduce) against one fit of the
// whole volume: K = 2, 3, 4 pieces fitted in K threads that reduce through a barrier, in
// every threshold mode and both memory modes. Each piece's octree, evaluated with the exact
// evaluator on the samples it owns, must give the whole fit's values; the shallow depths'
// node counts, the whole octree's node count and the whole-volume RMS must be the whole
// fit's. Also: an empty piece takes part, and a piece with a NaN sample or an abort fails
// every piece's fit.
#include "Check.h"

#include "rbf/Evaluate.h"
#include "rbf/Fit.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace
{

/// An in-process MPI_Allreduce for K threads: each call waits for all K, every thread
/// combines the K contributions in rank order (the same result on every thread).
class Reducer
{
public:
  explicit Reducer(int k)
    : K(k)
    , Slots(k, nullptr)
  {
  }
  bool Reduce(int rank, double* v, size_t n, rbf::FitControl::ReduceOp op)
  {
    Slots[rank] = v;
    Wait();
    std::vector<double> r(v, v + n);
    for (int p = 0; p < K; ++p)
      for (size_t i = 0; i < n; ++i)
      {
        const double x = p == 0 ? Slots[0][i] : Slots[p][i];
        if (p == 0)
          r[i] = x;
        else if (op == rbf::FitControl::ReduceOp::Sum)
          r[i] += x;
        else if (op == rbf::FitControl::ReduceOp::Max)
          r[i] = std::max(r[i], x);
        else
          r[i] = std::min(r[i], x);
      }
    Wait(); // every thread has read every slot
    std::copy(r.begin(), r.end(), v);
    return true;
  }

private:
  void Wait()
  {
    std::unique_lock<std::mutex> lock(M);
    const long gen = Generation;
    if (++Arrived == K)
    {
      Arrived = 0;
      ++Generation;
      CV.notify_all();
    }
    else
      CV.wait(lock, [&] { return Generation != gen; });
  }
  int K;
  std::vector<double*> Slots;
  std::mutex M;
  std::condition_variable CV;
  int Arrived = 0;
  long Generation = 0;
};

// Long in z, so that the pieces of the z splits hold much less than the volume (their
// ghosts end inside it) and the fine depths really come from each piece's own samples.
const int Dims[3] = { 22, 19, 84 };

/// A smooth field with a sharp ridge and blobs (float64 truth), x fastest.
std::vector<float> makeVolume()
{
  std::vector<float> v(static_cast<size_t>(Dims[0]) * Dims[1] * Dims[2]);
  size_t i = 0;
  for (int z = 0; z < Dims[2]; ++z)
    for (int y = 0; y < Dims[1]; ++y)
      for (int x = 0; x < Dims[0]; ++x, ++i)
      {
        auto g = [&](double cx, double cy, double cz, double s) {
          const double dx = x - cx, dy = y - cy, dz = z - cz;
          return std::exp(-(dx * dx + dy * dy + dz * dz) / (2 * s * s));
        };
        const double ridge = std::exp(-std::pow((x + 0.6 * y - 0.3 * z + 5.0) / 2.0, 2));
        v[i] = static_cast<float>(80 * g(10, 9, 40, 4) + 50 * g(14, 10, 62, 2.5) + 40 * ridge +
          10 * std::sin(0.3 * x) * std::cos(0.2 * z));
      }
  return v;
}

struct Split
{
  int lo[3], hi[3]; // owned box
};

/// K pieces: along z (K = 2, 3), 2 x 2 in y and z (4); withEmpty leaves piece 1 empty.
std::vector<Split> makeSplits(int k, bool withEmpty)
{
  std::vector<Split> s;
  auto cut = [](int n, int parts, int p) { return n * p / parts; };
  for (int p = 0; p < k; ++p)
  {
    Split b;
    for (int a = 0; a < 3; ++a)
    {
      b.lo[a] = 0;
      b.hi[a] = Dims[a];
    }
    if (k < 4)
    {
      b.lo[2] = cut(Dims[2], k, p);
      b.hi[2] = cut(Dims[2], k, p + 1);
    }
    else
    {
      b.lo[1] = cut(Dims[1], 2, p & 1);
      b.hi[1] = cut(Dims[1], 2, (p & 1) + 1);
      b.lo[2] = cut(Dims[2], 2, p >> 1);
      b.hi[2] = cut(Dims[2], 2, (p >> 1) + 1);
    }
    s.push_back(b);
  }
  if (withEmpty) // piece 1 gives its samples to piece 0
  {
    s[0].hi[2] = s[1].hi[2];
    s[1].lo[2] = s[1].hi[2] = 0;
  }
  return s;
}

struct PieceResult
{
  bool ok = false;
  std::string err;
  rbf::Octree tree;
  rbf::FitReport report;
};

/// Fits the pieces in K threads; poison: a NaN in piece 0's owned box; abortAt > 0: piece 0
/// alone is aborted once its progress passes that fraction.
std::vector<PieceResult> fitPieces(const std::vector<float>& vol, const std::vector<Split>& splits,
  const rbf::FitParameters& par, bool poison,
  rbf::FitControl::Memory memory = rbf::FitControl::Memory::Auto, double abortAt = 0)
{
  const int k = static_cast<int>(splits.size());
  Reducer reducer(k);
  std::vector<PieceResult> res(k);
  std::vector<std::vector<float>> data(k);
  std::vector<std::thread> threads;
  for (int p = 0; p < k; ++p)
    threads.emplace_back([&, p] {
      const Split& s = splits[p];
      rbf::FitInput in;
      in.kind = rbf::ScalarKind::Float32;
      bool empty = false;
      int lo[3], hi[3];
      for (int a = 0; a < 3; ++a)
      {
        in.wholeDims[a] = Dims[a];
        in.ownedLo[a] = s.lo[a];
        in.ownedHi[a] = s.hi[a];
        empty = empty || s.lo[a] >= s.hi[a];
        lo[a] = std::max(0, s.lo[a] - rbf::DistributedGhostWidth);
        hi[a] = std::min(Dims[a], s.hi[a] + rbf::DistributedGhostWidth);
        in.offset[a] = lo[a];
        in.dims[a] = hi[a] - lo[a];
        in.origin[a] = 0.5 * a + lo[a] * 1.5; // whole origin (0, 0.5, 1), spacing 1.5
        in.spacing[a] = 1.5;
      }
      if (!empty)
      {
        std::vector<float>& d = data[p];
        for (int z = lo[2]; z < hi[2]; ++z)
          for (int y = lo[1]; y < hi[1]; ++y)
            for (int x = lo[0]; x < hi[0]; ++x)
              d.push_back(
                vol[x + static_cast<size_t>(Dims[0]) * (y + static_cast<size_t>(Dims[1]) * z)]);
        if (poison && p == 0)
          d[d.size() / 2] = std::nanf("");
        in.data = d.data();
      }
      rbf::FitControl c;
      c.threads = 1;
      c.memory = memory;
      std::atomic<bool> stop(false);
      if (p == 0 && abortAt > 0)
      {
        c.abort = &stop;
        c.progress = [&stop, abortAt](double f, const char*) {
          if (f > abortAt)
            stop = true;
        };
      }
      c.reduce = [&reducer, p](double* v, size_t n, rbf::FitControl::ReduceOp op) {
        return reducer.Reduce(p, v, n, op);
      };
      res[p].ok = rbf::fitOctree(in, par, res[p].tree, &res[p].err, c, &res[p].report);
    });
  for (std::thread& t : threads)
    t.join();
  return res;
}

float valueAt(const rbf::Octree& t, int x, int y, int z)
{
  const double N = t.cubeSide();
  const rbf::Vec3 u = rbf::make_vec3(static_cast<float>((x + 0.5) / N),
    static_cast<float>((y + 0.5) / N), static_cast<float>((z + 0.5) / N));
  return rbf::evaluate(t.view(), u, 99, static_cast<int>(t.info.fit.blend), nullptr);
}

void compare(const char* name, const rbf::Octree& whole, const rbf::FitReport& wholeRep,
  const std::vector<Split>& splits, const std::vector<PieceResult>& res)
{
  const double range = whole.info.valueMax - whole.info.valueMin;
  const std::vector<uint64_t> wl = whole.nodesPerLevel();
  double worst = 0;
  for (size_t p = 0; p < res.size(); ++p)
  {
    RBF_CHECK(res[p].ok);
    if (!res[p].ok)
    {
      std::fprintf(stderr, "%s piece %zu: %s\n", name, p, res[p].err.c_str());
      continue;
    }
    const rbf::Octree& t = res[p].tree;
    for (int a = 0; a < 3; ++a)
    {
      RBF_CHECK(t.info.dims[a] == whole.info.dims[a]);
      RBF_CHECK_NEAR(t.info.origin[a], whole.info.origin[a], 1e-12);
    }
    RBF_CHECK(t.info.log2N == whole.info.log2N);
    RBF_CHECK(t.info.valueMin == whole.info.valueMin && t.info.valueMax == whole.info.valueMax);
    // The whole fit's octree: node count and RMS (reported by every piece).
    RBF_CHECK(res[p].report.wholeRbfs == wholeRep.rbfs);
    if (res[p].report.wholeRbfs != wholeRep.rbfs)
      std::fprintf(stderr, "whole RBFs %llu, one fit %llu\n",
        static_cast<unsigned long long>(res[p].report.wholeRbfs),
        static_cast<unsigned long long>(wholeRep.rbfs));
    RBF_CHECK_NEAR(t.info.results.rmsPercent, whole.info.results.rmsPercent, 1e-3);
    RBF_CHECK_NEAR(t.info.results.maxPercent, whole.info.results.maxPercent, 1e-3);
    // Depths above the two finest are every piece's: the same nodes per level.
    const std::vector<uint64_t> pl = t.nodesPerLevel();
    for (size_t d = 0; d + 2 < wl.size(); ++d)
      RBF_CHECK(d < pl.size() && pl[d] == wl[d]);
    const Split& s = splits[p];
    for (int z = s.lo[2]; z < s.hi[2]; ++z)
      for (int y = s.lo[1]; y < s.hi[1]; ++y)
        for (int x = s.lo[0]; x < s.hi[0]; ++x)
          worst = std::max(worst,
            std::fabs(static_cast<double>(valueAt(t, x, y, z)) - valueAt(whole, x, y, z)));
  }
  std::printf("%-28s pieces %zu: whole %llu RBFs, RMS %.4f %%, max |piece - whole| %.3g "
              "(%.3g of the range)\n",
    name, res.size(), static_cast<unsigned long long>(wholeRep.rbfs),
    whole.info.results.rmsPercent, worst, worst / range);
  // The pieces compute the whole fit's nodes from the same samples with the same float
  // operations; only the shallow depths' error sums are added in another order, which moves
  // a subdivision only when its error lies within rounding (1e-15 relative) of the
  // threshold. So the values agree to float rounding.
  RBF_CHECK(worst <= 1e-6 * range);
}

} // namespace

int main()
{
  const std::vector<float> vol = makeVolume();
  rbf::FitInput in;
  in.data = vol.data();
  in.kind = rbf::ScalarKind::Float32;
  for (int a = 0; a < 3; ++a)
  {
    in.dims[a] = Dims[a];
    in.origin[a] = 0.5 * a;
    in.spacing[a] = 1.5;
  }
  struct Mode
  {
    const char* name;
    rbf::ThresholdMode mode;
    double threshold;
    std::vector<int> pieces;
  };
  // Every split in the paper's mode; one each in the modes that search over whole fits.
  const Mode modes[] = { { "NodeRMS 2 %", rbf::ThresholdMode::NodeRMS, 0.02, { 2, 3, 4 } },
    { "GlobalRMS 1 %", rbf::ThresholdMode::GlobalRMS, 0.01, { 3 } },
    { "MaxAbsolute 12 %", rbf::ThresholdMode::MaxAbsolute, 0.12, { 4 } } };
  for (const Mode& m : modes)
  {
    rbf::FitParameters par;
    par.thresholdMode = m.mode;
    par.threshold = m.threshold;
    rbf::Octree whole;
    rbf::FitReport rep;
    std::string err;
    rbf::FitControl c;
    c.threads = 1;
    RBF_CHECK(rbf::fitOctree(in, par, whole, &err, c, &rep));
    for (int k : m.pieces)
    {
      const std::vector<Split> splits = makeSplits(k, false);
      compare(m.name, whole, rep, splits, fitPieces(vol, splits, par, false));
    }
    if (m.mode == rbf::ThresholdMode::NodeRMS)
    {
      const std::vector<Split> splits = makeSplits(3, true);
      compare("NodeRMS 2 %, one empty", whole, rep, splits, fitPieces(vol, splits, par, false));
      // (The float input's Auto mode is the running reconstruction; the low-memory mode too.)
      compare("NodeRMS 2 %, low memory", whole, rep, makeSplits(4, false),
        fitPieces(vol, makeSplits(4, false), par, false, rbf::FitControl::Memory::Low));
      // A NaN in one piece: every piece's fit fails, none hangs.
      const std::vector<PieceResult> bad = fitPieces(vol, makeSplits(2, false), par, true);
      for (const PieceResult& r : bad)
      {
        RBF_CHECK(!r.ok && !r.err.empty());
        std::printf("NaN in piece 0: %s\n", r.err.c_str());
      }
      // Piece 0 aborted in the middle of a depth: every piece's fit stops, none hangs.
      const std::vector<PieceResult> stopped = fitPieces(
        vol, makeSplits(3, false), par, false, rbf::FitControl::Memory::Auto, 0.4);
      for (const PieceResult& r : stopped)
      {
        RBF_CHECK(!r.ok && !r.err.empty());
        std::printf("piece 0 aborted: %s\n", r.err.c_str());
      }
    }
  }
  return rbftest::failures() ? 1 : 0;
}
