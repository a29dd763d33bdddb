// SPDX-License-Identifier: BSD-3-Clause
// The skip grid: per depth 1..g a bound of F over every cell, finer than the node bounds
// inside leaves shallower than g. Inside such a leaf every box of the finest bounded depth
// (one finer than the grid keeps, where the cube allows) is bounded on its own by the node
// bounds' forms (BoundsWalk.h) and the coarser cells take the hull of their eight halves:
// the halves' bounds are tighter than a cell's own, and storing them would cost 8x the
// memory. The boxes of one depth form a lattice and the Gaussians are separable, so each
// node's per-axis factors over the lattice's columns are computed once (NodeColumns) and
// every box combines three of them per slot: no exponential per box.
#include "BoundsWalk.h"

namespace rbf
{

using namespace bounds;

namespace
{

/// One axis of a node's Gaussian over one column of boxes: its AxisFactor over the column's
/// interval and its factor exp(-t^2 / 2) at the column's centre.
struct Column
{
  AxisFactor f;
  float centre;
};

/// The factor of node n at coordinate x on axis a (cell origin cellLo, size cellSize).
float centreFactor(const PackedNode& n, int a, double cellLo, double cellSize, double x)
{
  const double mu = cellLo + static_cast<double>(dequantizeCentre(n.mu[a])) * cellSize;
  const double t = (x - mu) / static_cast<double>(n.sigma[a]);
  return static_cast<float>(std::exp(-0.5 * t * t));
}

/**
 * The columns of every node of depth j < g over the boxes of depth g that can take it as a
 * blend slot: those within half a cell of its cell (a box's slots at depth j are its own
 * depth-j cell and the neighbours on its side of that cell's centre), 2 x 2^(g - j) per
 * axis. Made once for all leaves (a coarse node is a slot of many).
 */
class NodeColumns
{
public:
  NodeColumns(const Octree& tree, int g)
    : G(g)
  {
    const size_t count = tree.nodes.size();
    Depth.assign(count, -1);
    Cell.assign(3 * count, 0);
    Base.assign(count, 0);
    Depth[0] = 0;
    // Children follow their parents in the buffer (the reader checks it): one pass.
    for (size_t i = 0; i < count; ++i)
    {
      const uint32_t first = tree.nodes[i].firstChild;
      if (first == 0 || first > count || count - first < 8 || Depth[i] < 0)
        continue;
      for (uint32_t c = 0; c < 8; ++c)
      {
        Depth[first + c] = Depth[i] + 1;
        for (int a = 0; a < 3; ++a)
          Cell[3 * (first + c) + a] = 2 * Cell[3 * i + a] + static_cast<int>((c >> a) & 1u);
      }
    }
    size_t total = 0;
    for (size_t i = 0; i < count; ++i)
    {
      Base[i] = total;
      if (Depth[i] >= 0 && Depth[i] < g)
        total += 3 * span(Depth[i]);
    }
    Columns.resize(total);
    const double size = 1.0 / static_cast<double>(size_t(1) << g);
    const long long boxes = static_cast<long long>(size_t(1) << g);
#pragma omp parallel for schedule(dynamic, 512)
    for (long long ii = 0; ii < static_cast<long long>(count); ++ii)
    {
      const size_t i = static_cast<size_t>(ii);
      const int j = Depth[i];
      if (j < 0 || j >= g)
        continue;
      const PackedNode& n = tree.nodes[i];
      const double cellSize = 1.0 / static_cast<double>(size_t(1) << j);
      const long long s = static_cast<long long>(span(j));
      for (int a = 0; a < 3; ++a)
      {
        const double cellLo = Cell[3 * i + a] * cellSize;
        const long long first = start(i, a);
        for (long long k = 0; k < s; ++k)
        {
          const long long b = first + k;
          if (b < 0 || b >= boxes)
            continue; // beyond the domain: no box there
          const double lo = static_cast<double>(b) * size, hi = lo + size;
          Column& c = Columns[Base[i] + static_cast<size_t>(a * s + k)];
          c.f = axisFactor(n, a, cellLo, cellSize, lo, hi);
          c.centre = centreFactor(n, a, cellLo, cellSize, lo + 0.5 * size);
        }
      }
    }
  }

  /// data()[offset(i, a) + b]: node i's column at box index b (depth g) on axis a, for b
  /// within its reach.
  long long offset(uint32_t i, int a) const
  {
    return static_cast<long long>(Base[i]) + a * static_cast<long long>(span(Depth[i])) -
      start(i, a);
  }
  const Column* data() const { return Columns.data(); }

private:
  size_t span(int j) const { return size_t(2) << (G - j); }
  long long start(size_t i, int a) const
  {
    const long long s = static_cast<long long>(size_t(1) << (G - Depth[i]));
    return static_cast<long long>(Cell[3 * i + a]) * s - s / 2;
  }
  int G;
  std::vector<int> Depth, Cell;
  std::vector<size_t> Base;
  std::vector<Column> Columns;
};

/// A leaking node's factors over one column of the leaf's boxes, its support clipped to the
/// column (as Bounder::leakDepths clips it); meets false where the two do not overlap.
struct LeakColumn
{
  AxisFactor f;
  bool meets;
};

/// One blend slot of depth j for the boxes of one octant of the depth-j cell: the node (or
/// none: missing, g = 0) and where its columns start, per axis (index by box index).
struct Slot
{
  const PackedNode* node;
  long long column[3];
  int axes; // neighbour axes, bits x, y, z (0: the own cell)
};

/// The slots of one depth for the boxes of one octant of the depth-j cell.
struct SlotSet
{
  Slot slot[8];
  int count = 0;
  int octant = -1;
};

/// What one leaf's boxes share: per depth j <= the leaf's, the slots (one set for the
/// depths above it, whose cells hold the whole leaf in one octant; one per octant at its
/// own depth) and the per-axis weights and distances, and the leaking nodes' columns.
struct LeafBoxes
{
  const Octree& tree;
  const NodeColumns& columns;
  int d, g, levels;
  long long n;         // boxes per axis in the leaf
  long long origin[3]; // the leaf's first box index per axis
  std::vector<SlotSet> sets;     // depth j < d: sets[j]; depth d: sets[d + octant]
  std::vector<float> weight;     // (3j + a) * n + x: the neighbour's blend weight at the centre
  std::vector<double> tMax;      // (3j + a) * n + x: DepthGeometry::tMax
  std::vector<LeakNode> leaks;
  std::vector<LeakColumn> leakColumns; // (3k + a) * n + x: leak k's column x on axis a

  LeafBoxes(const Octree& t, const NodeColumns& c, const Bounder& bounder, const Frame* path,
    int depth, int grid, int treeLevels);

  /// Every truncation L >= d of F over the leaf's box (local indices), all blend modes:
  /// Bounder::boxBound's sum of depth terms and leaks, from the columns.
  Interval bound(const long long local[3], double* magnitude) const;
};

LeafBoxes::LeafBoxes(const Octree& t, const NodeColumns& c, const Bounder& bounder,
  const Frame* path, int depth, int grid, int treeLevels)
  : tree(t)
  , columns(c)
  , d(depth)
  , g(grid)
  , levels(treeLevels)
{
  n = static_cast<long long>(size_t(1) << (g - d));
  for (int a = 0; a < 3; ++a)
    origin[a] = static_cast<long long>(path[d].cell[a]) * n;
  const double size = 1.0 / static_cast<double>(size_t(1) << g);
  const size_t un = static_cast<size_t>(n);
  sets.resize(static_cast<size_t>(d) + 8);
  weight.resize(3 * un * static_cast<size_t>(d + 1));
  tMax.resize(weight.size());
  for (int j = 0; j <= d; ++j)
  {
    const Frame& at = path[j];
    const double res = static_cast<double>(1 << j), cellSize = 1.0 / res;
    for (int a = 0; a < 3; ++a)
      for (long long x = 0; x < n; ++x)
      {
        const long long b = origin[a] + x;
        const double lo = static_cast<double>(b) * size, hi = lo + size;
        const double c0 = (at.cell[a] + 0.5) * cellSize;
        const size_t k = (3 * static_cast<size_t>(j) + static_cast<size_t>(a)) * un +
          static_cast<size_t>(x);
        tMax[k] = std::min(0.5, std::max(std::fabs(lo - c0), std::fabs(hi - c0)) * res);
        // The evaluator's weight (Evaluate.h, neighbourWeight): 2 t^2 at distance t from
        // the cell centre, 0 where the neighbour is beyond the domain.
        const bool upper = ((b >> (g - j - 1)) & 1) != 0;
        const int nb = at.cell[a] + (upper ? 1 : -1);
        const double tc = std::fabs((lo + 0.5 * size) * res - at.cell[a] - 0.5);
        weight[k] = nb >= 0 && nb < (1 << j) ? static_cast<float>(2.0 * tc * tc) : 0.0f;
      }
    for (int o = 0; o < (j < d ? 1 : 8); ++o)
    {
      SlotSet& set = sets[static_cast<size_t>(j + o)];
      int from[3];
      for (int a = 0; a < 3; ++a)
      {
        // The octant: of the depth-j cell, which holds the leaf (j < d), or of the leaf.
        const long long b = origin[a] + (j < d ? 0 : ((o >> a) & 1) * (n / 2));
        from[a] = ((b >> (g - j - 1)) & 1) != 0 ? 0 : -1;
      }
      set.octant = o;
      for (int dz = from[2]; dz <= from[2] + 1; ++dz)
        for (int dy = from[1]; dy <= from[1] + 1; ++dy)
          for (int dx = from[0]; dx <= from[0] + 1; ++dx)
          {
            const uint32_t m = at.nbr[(dx + 1) + 3 * (dy + 1) + 9 * (dz + 1)];
            if (m == Outside)
              continue;
            Slot& sl = set.slot[set.count++];
            sl.axes = (dx != 0 ? 1 : 0) | (dy != 0 ? 2 : 0) | (dz != 0 ? 4 : 0);
            sl.node = m == NoNode ? nullptr : &tree.nodes[m];
            for (int a = 0; a < 3; ++a)
              sl.column[a] = m == NoNode ? 0 : columns.offset(m, a);
          }
    }
  }
  bounder.leafLeaks(path, d, &leaks);
  leakColumns.resize(leaks.size() * 3 * un);
  for (size_t k = 0; k < leaks.size(); ++k)
  {
    const LeakNode& m = leaks[k];
    const double cs = 1.0 / static_cast<double>(1 << m.depth);
    for (int a = 0; a < 3; ++a)
    {
      const double cl = m.cell[a] * cs;
      for (long long x = 0; x < n; ++x)
      {
        const double lo = static_cast<double>(origin[a] + x) * size, hi = lo + size;
        const double slo = std::max(lo, cl - 0.5 * cs), shi = std::min(hi, cl + 1.5 * cs);
        LeakColumn& lc =
          leakColumns[(3 * k + static_cast<size_t>(a)) * un + static_cast<size_t>(x)];
        lc.meets = slo < shi;
        if (lc.meets)
          lc.f = axisFactor(tree.nodes[m.node], a, cl, cs, slo, shi);
      }
    }
  }
}

Interval LeafBoxes::bound(const long long local[3], double* magnitude) const
{
  const double half = 0.5 / static_cast<double>(size_t(1) << g);
  const size_t un = static_cast<size_t>(n);
  const Column* col = columns.data();
  long long box[3];
  for (int a = 0; a < 3; ++a)
    box[a] = origin[a] + local[a];
  const int octant = static_cast<int>((local[0] >= n / 2 ? 1 : 0) | (local[1] >= n / 2 ? 2 : 0) |
    (local[2] >= n / 2 ? 4 : 0));
  Interval sum[3] = { { 0, 0 }, { 0, 0 }, { 0, 0 } };
  double mag = 0.0;
  for (int j = 0; j <= d; ++j)
  {
    const SlotSet& set = sets[static_cast<size_t>(j < d ? j : d + octant)];
    DepthGeometry geo;
    geo.res = static_cast<double>(1 << j);
    geo.finer = true;
    float s[3];
    for (int a = 0; a < 3; ++a)
    {
      const size_t k = (3 * static_cast<size_t>(j) + static_cast<size_t>(a)) * un +
        static_cast<size_t>(local[a]);
      geo.half[a] = half;
      geo.tMax[a] = tMax[k];
      s[a] = weight[k];
    }
    SlotScan sc;
    double gc[8] = { 0, 0, 0, 0, 0, 0, 0, 0 }; // each slot's g at the box centre, by axes
    for (int i = 0; i < set.count; ++i)
    {
      const Slot& sl = set.slot[i];
      if (!sl.node)
      {
        sc.hull.include(0.0);
        if (sl.axes != 0)
        {
          sc.slotValue[sc.slots] = Interval{ 0.0, 0.0 };
          sc.slotAxes[sc.slots++] = sl.axes;
        }
        continue;
      }
      const Column& cx = col[sl.column[0] + box[0]];
      const Column& cy = col[sl.column[1] + box[1]];
      const Column& cz = col[sl.column[2] + box[2]];
      const AxisFactor f[3] = { cx.f, cy.f, cz.f };
      gc[sl.axes] = static_cast<double>(sl.node->w0) +
        static_cast<double>(sl.node->w1) * (cx.centre * cy.centre * cz.centre);
      const NodeOverBox v = combineAxes(*sl.node, f);
      sc.hull.include(v.value);
      sc.mag = std::max(sc.mag, std::max(std::fabs(v.value.lo), std::fabs(v.value.hi)));
      for (int a = 0; a < 3; ++a)
        sc.slope[a] = std::max(sc.slope[a], v.d1[a]);
      if (sl.axes != 0)
      {
        sc.slotValue[sc.slots] = v.value;
        sc.slotAxes[sc.slots++] = sl.axes;
      }
      else
      {
        sc.own = v.value;
        for (int a = 0; a < 3; ++a)
          sc.ownSlope[a] = v.d1[a];
      }
    }
    mag += sc.mag;
    // T_j at the box centre per blend mode with the evaluator's weights, in double (the
    // margin covers the evaluator's float rounding, not this).
    auto centreValue = [&](int b) {
      if (b == 0)
        return gc[0];
      const double o[3] = { 1.0 - s[0], 1.0 - s[1], 1.0 - s[2] };
      if (b == 1)
      {
        const double w0 = o[0] * o[1] * o[2], wx = s[0] * o[1] * o[2], wy = o[0] * s[1] * o[2],
                     wz = o[0] * o[1] * s[2];
        return (w0 * gc[0] + wx * gc[1] + wy * gc[2] + wz * gc[4]) / (w0 + wx + wy + wz);
      }
      double v = 0.0;
      for (int bits = 0; bits < 8; ++bits)
        v += ((bits & 1) ? s[0] : o[0]) * ((bits & 2) ? s[1] : o[1]) *
          ((bits & 4) ? s[2] : o[2]) * gc[bits];
      return v;
    };
    Interval t[3];
    finishDepthTerm(sc, geo, centreValue, t);
    for (int b = 0; b < 3; ++b)
    {
      sum[b].lo += t[b].lo;
      sum[b].hi += t[b].hi;
    }
  }
  Interval all = Empty;
  for (int b = 0; b < 3; ++b)
    all.include(sum[b]);
  if (!leaks.empty())
  {
    // Deeper depths: the box's own slot is missing there, so each deeper T_j lies in the
    // hull of 0 and the leaking nodes' g over the box.
    Interval deeper[MaxLevels];
    for (int j = d + 1; j < levels; ++j)
      deeper[j] = Empty;
    for (size_t k = 0; k < leaks.size(); ++k)
    {
      const LeakColumn* lc = &leakColumns[3 * k * un];
      const LeakColumn& lx = lc[local[0]];
      const LeakColumn& ly = lc[un + static_cast<size_t>(local[1])];
      const LeakColumn& lz = lc[2 * un + static_cast<size_t>(local[2])];
      if (!lx.meets || !ly.meets || !lz.meets)
        continue;
      const AxisFactor f[3] = { lx.f, ly.f, lz.f };
      const NodeOverBox v = combineAxes(tree.nodes[leaks[k].node], f);
      deeper[leaks[k].depth].include(v.value);
      deeper[leaks[k].depth].include(0.0);
    }
    for (int b = 1; b < 3; ++b)
    {
      Interval s = sum[b];
      for (int j = d + 1; j < levels; ++j)
      {
        if (deeper[j].empty())
          continue;
        s.lo += deeper[j].lo;
        s.hi += deeper[j].hi;
        mag += std::max(std::fabs(deeper[j].lo), std::fabs(deeper[j].hi));
        all.include(s);
      }
    }
  }
  *magnitude = std::max(*magnitude, mag);
  return all;
}

} // namespace

uint32_t skipGridWindowFor(const Octree& tree)
{
  const double lo = tree.info.boundLo, hi = tree.info.boundHi;
  const double vmin = tree.info.valueMin, vmax = tree.info.valueMax;
  if (!(vmax > vmin) || !std::isfinite(vmin) || !std::isfinite(vmax) || !(hi > lo))
    return 257u << 16; // the whole code range, 257 codes a step
  const uint32_t base = quantizeLower(vmin, lo, hi), top = quantizeUpper(vmax, lo, hi);
  uint32_t step = std::max<uint32_t>(1u, (top - std::min(top, base) + 253u) / 254u);
  step = std::min(step, 257u);
  const uint32_t b = std::min(base, 65535u - 255u * step);
  return b | (step << 16);
}

uint16_t encodeSkipGridCell(uint32_t window, uint32_t lo, uint32_t hi)
{
  const uint32_t base = window & 0xFFFFu, step = window >> 16;
  // lo: the largest code whose node code is <= lo (0 is node code 0, always below);
  // hi: the smallest code whose node code is >= hi (255 is 65535, always above).
  const uint32_t l = lo >= base ? std::min(255u, (lo - base) / step) : 0u;
  const uint32_t h = hi <= base ? 0u : std::min(255u, (hi - base + step - 1u) / step);
  return static_cast<uint16_t>(l | (h << 8));
}

bool computeSkipGrid(Octree& tree, int depth, const BoundsControl& control)
{
  tree.skipGrid.clear();
  tree.skipGridDepth = -1;
  tree.skipGridSparse = 0;
  const size_t count = tree.nodes.size();
  const int maxDepth = std::min(8, static_cast<int>(tree.info.log2N) - 1);
  if (count == 0 || depth < 1 || depth > maxDepth || !(tree.info.boundHi > tree.info.boundLo))
    return true; // no grid: skipping by node bounds only
  // Boxes are bounded at depth + 1 where the cube allows (a leaf's virtual sub-boxes stop
  // at log2N - 1, as the node bounds' do; the work grid at 8 at most); grids 1..depth are
  // kept.
  const int g = std::min(depth + 1, maxDepth);
  // Cells of grid d under a node of depth d take its stored codes; cells of grid g inside a
  // shallower leaf get an interval here, quantised once the rounding margin (from every
  // box's magnitude) is known; the cells between take the leaf's codes, narrowed below.
  std::vector<uint32_t> grid(skipGridOffset(g + 1), 0u);
  const size_t finest = skipGridOffset(g);
  std::vector<float> boxLo(grid.size() - finest, 0.0f), boxHi(grid.size() - finest, 0.0f);
  std::vector<uint32_t> owner(grid.size(), NoNode); // the leaf of a cell bounded here
  std::vector<double> magnitude(count, 0.0);
  const double qLo = tree.info.boundLo, qHi = tree.info.boundHi;
  const double qScale = (qHi - qLo) / 65535.0;
  const Bounder bounder(tree, 1e300); // only its leaks
  auto gridCell = [&](int d, size_t x, size_t y, size_t z) {
    const size_t r = size_t(1) << d;
    return skipGridOffset(d) + (z * r + y) * r + x;
  };
  const NodeColumns columns(tree, g);
  const int levels = tree.levels();
  if (!visitPostOrder(tree, [&](const Frame* path, int d) {
    const uint32_t node = path[d].node;
    const PackedNode& n = tree.nodes[node];
    const uint32_t code = static_cast<uint32_t>(n.vmin) | (static_cast<uint32_t>(n.vmax) << 16);
    if (d >= 1 && d <= g)
      grid[gridCell(d, path[d].cell[0], path[d].cell[1], path[d].cell[2])] = code;
    if (d >= g || n.firstChild != 0)
      return;
    // A leaf shallower than the grid: its cells of the depths between take its codes (and
    // the hull of their halves, below); its boxes of depth g are bounded one by one and
    // intersected with its own (stored, outward-rounded) bound, which holds for the same
    // truncations.
    for (int gd = d + 1; gd < g; ++gd)
    {
      const size_t span = size_t(1) << (gd - d);
      for (size_t z = 0; z < span; ++z)
        for (size_t y = 0; y < span; ++y)
          for (size_t x = 0; x < span; ++x)
          {
            const size_t i = gridCell(gd, path[d].cell[0] * span + x,
              path[d].cell[1] * span + y, path[d].cell[2] * span + z);
            grid[i] = code;
            owner[i] = node;
          }
    }
    const LeafBoxes boxes(tree, columns, bounder, path, d, g, levels);
    const Interval own{ qLo + n.vmin * qScale, qLo + n.vmax * qScale };
    double mag = 0.0;
    long long local[3];
    for (local[2] = 0; local[2] < boxes.n; ++local[2])
      for (local[1] = 0; local[1] < boxes.n; ++local[1])
        for (local[0] = 0; local[0] < boxes.n; ++local[0])
        {
          Interval b = boxes.bound(local, &mag);
          b.intersect(own);
          if (b.empty())
            b = own; // rounding of two rigorous bounds that barely meet
          const size_t i = gridCell(g, static_cast<size_t>(boxes.origin[0] + local[0]),
            static_cast<size_t>(boxes.origin[1] + local[1]),
            static_cast<size_t>(boxes.origin[2] + local[2]));
          boxLo[i - finest] = static_cast<float>(b.lo);
          boxHi[i - finest] = static_cast<float>(b.hi);
          owner[i] = node;
        }
    magnitude[node] = mag;
  }, control))
    return false;
  double magAll = 0.0;
  for (size_t i = 0; i < count; ++i)
    magAll = std::max(magAll, magnitude[i]);
  // The node bounds' float-rounding margin, plus the float storage of the box intervals.
  const double margin = 1e-4 * std::max({ magAll, std::fabs(qLo), std::fabs(qHi), 1e-30 });
  for (size_t i = finest; i < grid.size(); ++i)
  {
    if (owner[i] == NoNode)
      continue;
    const double lo = static_cast<double>(boxLo[i - finest]);
    const double hi = static_cast<double>(boxHi[i - finest]);
    const double slack = margin + 1e-6 * std::max(std::fabs(lo), std::fabs(hi));
    // Never wider than the leaf's own codes (both bounds hold: so does their intersection).
    const PackedNode& n = tree.nodes[owner[i]];
    const uint16_t cl = std::max(quantizeLower(lo - slack, qLo, qHi), n.vmin);
    const uint16_t ch = std::min(quantizeUpper(hi + slack, qLo, qHi), n.vmax);
    grid[i] = cl <= ch ? static_cast<uint32_t>(cl) | (static_cast<uint32_t>(ch) << 16)
                       : static_cast<uint32_t>(n.vmin) | (static_cast<uint32_t>(n.vmax) << 16);
  }
  // A cell inside a leaf shallower than its depth: its eight halves (grid d + 1) are boxes
  // of the same leaf, bounded for every truncation at the leaf's depth or deeper, so their
  // hull bounds the cell for those truncations too. Cells whose halves are octree nodes are
  // left alone: a node's codes hold only from its own depth on, one deeper than the cell.
  for (int d = std::min(depth, g - 1); d >= 1; --d)
  {
    const size_t r = size_t(1) << d;
    for (size_t z = 0; z < r; ++z)
      for (size_t y = 0; y < r; ++y)
        for (size_t x = 0; x < r; ++x)
        {
          if (owner[gridCell(d + 1, 2 * x, 2 * y, 2 * z)] == NoNode)
            continue;
          uint32_t lo = 0xFFFFu, hi = 0u;
          for (int c = 0; c < 8; ++c)
          {
            const uint32_t q =
              grid[gridCell(d + 1, 2 * x + (c & 1), 2 * y + ((c >> 1) & 1), 2 * z + (c >> 2))];
            lo = std::min(lo, q & 0xFFFFu);
            hi = std::max(hi, q >> 16);
          }
          uint32_t& cell = grid[gridCell(d, x, y, z)];
          lo = std::max(lo, cell & 0xFFFFu);
          hi = std::min(hi, cell >> 16);
          if (lo <= hi)
            cell = lo | (hi << 16);
        }
  }
  // Stored as 8-bit codes, rounded outward: half the memory of 16-bit ones. Their 254 steps
  // span the data's value range, which is what transfer functions, iso values and extrema
  // are compared against (the bound range of the nodes is 3-5x wider on fits; bounds beyond
  // the window go to its sentinels, the bound range's ends).
  const uint32_t window = skipGridWindowFor(tree);
  std::vector<uint16_t> codes(skipGridOffset(depth + 1));
  for (size_t i = 0; i < codes.size(); ++i)
    codes[i] = encodeSkipGridCell(window, grid[i] & 0xFFFFu, grid[i] >> 16);
  tree.skipGrid.swap(codes);
  tree.skipGridWindow = window;
  tree.skipGridDepth = depth;
  if (control.progress)
    control.progress(1.0);
  return true;
}

} // namespace rbf
