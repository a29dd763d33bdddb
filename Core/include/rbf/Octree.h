// SPDX-License-Identifier: BSD-3-Clause
// The RBF octree: a breadth-first linear buffer of PackedNode plus the metadata that maps
// it to the world. OctreeView is the trivially copyable handle that the evaluator and the
// CPU/CUDA ray casters read (on the GPU the node buffer is uploaded as-is), of the 32-byte
// nodes or of the compact ones (CompactView.h).
#pragma once

#include "rbf/CompactView.h"
#include "rbf/Node.h"
#include "rbf/NodeLoad.h"
#include "rbf/NodeTerm.h"

#include <string>
#include <vector>

namespace rbf
{

/**
 * Geometry conventions (used by every piece of code in the project):
 * - The input has dims (nx, ny, nz) samples, world position origin + spacing * index.
 * - It is embedded in a cube of N = 2^log2N samples per axis (N >= max dim, log2N >= 1),
 *   samples outside the input are padding and carry no weight anywhere.
 * - Octree space is the unit cube; full-resolution sample i sits at u = (i + 0.5) / N.
 * - A node at depth d covers the cell [k, k+1) / 2^d and was fitted to the 2^3 samples of
 *   the level-d pyramid volume (2^(d+1) samples per axis) inside it plus a 1-sample border.
 *   Depth log2N - 1 is the full resolution, so an octree has at most log2N levels.
 */
struct OctreeView
{
  const PackedNode* nodes;
  uint32_t nodeCount;
  int32_t levels;   // number of depths present (root only: 1)
  float boundLo;    // vmin/vmax dequantisation: value = boundLo + q * boundScale
  float boundScale; // (boundHi - boundLo) / 65535
  /// Optional: nodeTerm() of every node, precomputed (computeNodeTerms; the CUDA backend
  /// keeps one on the device). Null: the evaluator computes each term from its node.
  /// Either way the same function, bit for bit on one machine.
  const NodeTerm* terms;
  /// Optional: per node, what its depth and the depths below it can add to F over its
  /// cell (any blending, any truncation; computeTailBounds), as two 16-bit codes
  /// (lo | hi << 16): bound = (code - 32768) * tailScale. With it the composite ray caster
  /// stops evaluating a sample once its partial sum plus the bound misses the visible range
  /// (rbf::TailCull). Null: every sample is evaluated in full. Never changes a value that
  /// is returned.
  const uint32_t* tails;
  float tailScale;
  /// How many of the finest skip-grid depths are sparse (SparseSkipGrid.h,
  /// rbf::sparsifySkipGrid): 0 = every depth dense, as below; else depths
  /// skipGridDepth - skipGridSparse + 1 .. skipGridDepth keep 8-cell blocks only where they
  /// tighten their parent's bound, and a cell without one reads its parent's.
  int32_t skipGridSparse = 0;
  /// Optional: dense grids of conservative bounds of F, one per depth d = 1..skipGridDepth
  /// (a pyramid, depth 1 first: grid d starts at skipGridOffset(d)), one cell per cell of
  /// depth d (x fastest), as two 8-bit codes (lo | hi << 8, 2 bytes a cell) of the node
  /// bounds' 16-bit codes within skipGridWindow (skipGridCodes), dequantised with
  /// boundLo/boundScale exactly as a node's codes are; grid d holds for F truncated at depth d or
  /// deeper, so a sample whose level of detail is L reads grid min(L, skipGridDepth). Finer than
  /// the node bounds where the octree stops early: a leaf's cell straddling air and a surface is
  /// bounded piecewise (computeSkipGrid), so empty-space skipping jumps over the air next to
  /// the surface. Null: skipping by node bounds only. Never changes the image.
  const uint16_t* skipGrid;
  int32_t skipGridDepth;
  /// The node codes the 8-bit codes span: base (low 16 bits) and step (high 16 bits), with
  /// step >= 1 and base + 255 * step <= 65535 (computeSkipGrid puts the data's value range
  /// in it: 254 steps over the values a transfer function sees, not over the bound range).
  uint32_t skipGridWindow;
  /// Optional: the nodes as 12-byte compact nodes (CompactView.h) with their child-rank
  /// index and decode table (compactTableSize(levels) floats), in place of `nodes` (null
  /// then). Every accessor (nodeFirstChild, slotTerm, nodeBounds, tailMisses) decodes the
  /// floats the file reader puts into PackedNode. In compact views `tails` holds one entry
  /// per subdivided node, by child rank (leaves have no tail bound: their sample is one
  /// node's term away from done).
  const CompactNode* compact = nullptr;
  const ChildRankBlock* childRank = nullptr;
  const float* compactTable = nullptr;
};

/**
 * The node form an evaluation is compiled for. Either reads OctreeView::compact at run time
 * (the CPU backend, the fitter, the sampler: there the test costs nothing measurable). The
 * CUDA kernels are compiled once per form and picked per frame, because the compact decoders
 * inlined beside the 32-byte loads cost those kernels 26-44 % of their frame time although
 * the branch is never taken (Docs/CUDA.md, "Node form on the device").
 */
enum class NodeForm : int
{
  Either = 0,
  Paper32 = 1,
  Compact = 2
};

/// Whether a view read under form F holds compact nodes: a constant unless F is Either.
template <NodeForm F>
RBF_HOSTDEV RBF_INLINE bool readsCompact(const OctreeView& tree)
{
  return F == NodeForm::Compact || (F == NodeForm::Either && tree.compact != nullptr);
}

/// A node's firstChild (0 = leaf) in either node form.
template <NodeForm F = NodeForm::Either>
RBF_HOSTDEV RBF_INLINE uint32_t nodeFirstChild(const OctreeView& tree, uint32_t node)
{
  if (readsCompact<F>(tree))
    return compactFirstChild(tree.childRank, node);
  return loadFirstChild(tree.nodes + node);
}

/// The 16-bit node codes of a skip-grid cell q under window w (OctreeView::skipGridWindow):
/// lo code 0 is node code 0 (the bound range's floor: bounds below the window), hi code 255
/// is 65535 (its ceiling); any other code c is base + c * step.
RBF_HOSTDEV RBF_INLINE void skipGridCodes(uint32_t w, uint32_t q, uint32_t* lo, uint32_t* hi)
{
  const uint32_t base = w & 0xFFFFu, step = w >> 16, l = q & 0xFFu, h = (q >> 8) & 0xFFu;
  *lo = l == 0u ? 0u : base + l * step;
  *hi = h == 255u ? 65535u : base + h * step;
}

/// Whether w is a window skipGridCodes can decode within the 16-bit codes.
RBF_HOSTDEV RBF_INLINE bool skipGridWindowValid(uint32_t w)
{
  return (w >> 16) >= 1u && (w & 0xFFFFu) + 255u * (w >> 16) <= 65535u;
}

/// Cells of the skip grids of depths 1..d-1, i.e. where grid d starts (OctreeView::skipGrid):
/// 8 + 64 + ... + 8^(d-1) = (8^d - 8) / 7.
RBF_HOSTDEV RBF_INLINE size_t skipGridOffset(int d)
{
  return ((static_cast<size_t>(1) << (3 * d)) - 8) / 7;
}

/// How the fitter chose widths; stored in the file for provenance.
enum class WidthMethod : uint32_t
{
  MLE = 0,
  Iterative = 1, // anisotropic 'balloon' growth (paper 3.3)
  Isotropic = 2  // iterative, one width for all axes (paper 3.2)
};

enum class ThresholdMode : uint32_t
{
  NodeRMS = 0,    // paper: per-node RMS on full-resolution samples
  GlobalRMS = 1,  // target RMS of the whole volume
  MaxAbsolute = 2 // bound on max |error| everywhere
};

enum class ConstantMode : uint32_t
{
  Zero = 0,
  Minimum = 1,
  Mean = 2
};

/**
 * How node values are stored in a .rbf file (Docs/FileFormat.md):
 *   Paper32: the paper's 32-byte node (format version 1): float32 weights and widths,
 *            16-bit bound codes; any finite values.
 *   Compact: 12 bytes and one child bit a node (format version 2): widths on a log lattice
 *            relative to the node's cell, weights as 16-bit integers times a power of two per
 *            level, 8-bit bound codes. Only octrees whose values lie on that lattice
 *            (rbf/CompactNode.h) can be written so: the fitter's with this encoding, files
 *            of version 2, or rbf::quantizeOctree's result.
 * In memory an octree is PackedNode (32 bytes) either way; renderers convert octrees on
 * the lattice to compact nodes (Octree::compact) and read those.
 */
enum class NodeEncoding : uint32_t
{
  Paper32 = 0,
  Compact = 1
};

/// Largest FitParameters::refitIterations the fitter and the file accept.
constexpr uint32_t MaxRefitIterations = 10000;

struct FitParameters
{
  WidthMethod widthMethod = WidthMethod::MLE;
  ThresholdMode thresholdMode = ThresholdMode::NodeRMS;
  ConstantMode constantMode = ConstantMode::Zero;
  uint32_t blend = 8;      // reconstruction the error was measured with: 1, 4 or 8
  double threshold = 0.02; // fraction of the value range (0.02 = 2 %)
  uint32_t maxLevels = 0;  // 0 = down to full resolution
  /// Compact: widths and centres are put on the compact lattice before each node's weight
  /// solve, each level's weights are rounded onto it after the solve, and the bounds onto
  /// 8-bit codes, so the errors the fit measures are those of the stored function and the
  /// octree writes as format version 2 without loss. Paper32: float32 values (version 1).
  /// The file does not store it: its version gives OctreeInfo::encoding, and readers set
  /// this to the same.
  NodeEncoding encoding = NodeEncoding::Compact;
  /// Conjugate-gradient iterations of the joint least-squares refit of every node's weights
  /// over the input's samples once a fit's structure and widths are fixed (Docs/Fitting.md
  /// "Joint refit"); 0 keeps the level-by-level weights. Blend 1 or 8 only; not in a
  /// distributed fit. Stored in the file header.
  uint32_t refitIterations = 0;
};

struct FitResults
{
  double rmsPercent = -1.0; // over the input samples, % of (valueMax - valueMin); < 0 unknown
  double maxPercent = -1.0;
  double seconds = 0.0;
};

struct OctreeInfo
{
  int32_t dims[3] = { 0, 0, 0 };
  double origin[3] = { 0, 0, 0 };
  double spacing[3] = { 1, 1, 1 };
  uint32_t log2N = 1;
  double valueMin = 0.0, valueMax = 0.0; // range of the input samples
  double boundLo = 0.0, boundHi = 0.0;   // quantisation range of node vmin/vmax
  FitParameters fit;
  FitResults results;
  /// The lattice the node values lie on, and so how writeOctree stores them by default:
  /// Compact after a fit with FitParameters::encoding Compact or a read of a version-2
  /// file; Paper32 (any float values) otherwise, e.g. an octree built by hand.
  NodeEncoding encoding = NodeEncoding::Paper32;
};

/**
 * The compact form of an octree's nodes that the renderers read (OctreeView::compact;
 * compactOctreeNodes in CompactNode.h makes it, expandCompactNodes turns it back into
 * PackedNode): while it holds nodeCount nodes, Octree::view() points at it.
 */
struct CompactNodes
{
  std::vector<CompactNode> nodes;
  std::vector<ChildRankBlock> rank; // ceil(n / 64) blocks
  std::vector<float> table;         // compactTableSize(levels)
  std::vector<uint64_t> perLevel;   // nodes per depth
  std::vector<uint32_t> tails;      // per subdivided node (OctreeView::tails), or empty
  float tailScale = 0.0f;
  /// Host bytes of all of it.
  std::size_t bytes() const;
};

class Octree
{
public:
  OctreeInfo info;
  /// Breadth-first. May be empty while `compact` holds the nodes (a renderer's octree).
  std::vector<PackedNode> nodes;
  CompactNodes compact;
  /// OctreeView::tails (computeTailBounds, which renderers call; empty after a fit or a
  /// read); used by view() only while it has one entry per node.
  std::vector<uint32_t> tails;
  float tailScale = 0.0f;
  /// OctreeView::skipGrid (computeSkipGrid, which renderers call; empty after a fit or a
  /// read, cleared with the node bounds); used by view() only while it has
  /// skipGridOffset(skipGridDepth + 1) cells, or the sparse form's words (skipGridSparse).
  std::vector<uint16_t> skipGrid;
  int32_t skipGridDepth = -1;
  uint32_t skipGridWindow = 0; // OctreeView::skipGridWindow
  /// OctreeView::skipGridSparse: > 0 once sparsifySkipGrid made skipGrid sparse (a render
  /// form: the file's section and hasSkipGrid take the dense pyramid only).
  int32_t skipGridSparse = 0;
  /// The .rbf file's skip-grid section that skipGrid was read from or last packed into
  /// (packSkipGrid, rbf/FileFormat.h); written again byte for byte while it still holds this
  /// grid for these nodes, so a read file re-serialises to the same bytes.
  std::vector<unsigned char> skipGridSection;

  int levels() const;                         // number of depths present
  std::vector<uint64_t> nodesPerLevel() const; // size levels()
  /// Nodes of the octree in either form (nodes.size(), or the compact form's count).
  std::size_t nodeCount() const;
  uint32_t cubeSide() const { return 1u << info.log2N; }

  OctreeView view() const;

  /// World position to octree space (may fall outside [0,1] for points outside the data).
  void worldToOctree(const double world[3], double u[3]) const;
  void octreeToWorld(const double u[3], double world[3]) const;
  /// World-space bounds of the input samples (xmin, xmax, ymin, ...).
  void worldBounds(double bounds[6]) const;

  /// Check structure (strict BFS child numbering, depth <= log2N, finite parameters,
  /// positive widths). Returns an empty string when valid, else the first problem.
  std::string validate() const;

  /// Drop every level deeper than maxLevels (BFS order makes that a prefix).
  void truncateLevels(int maxLevels);
};

/// Smallest log2N with 2^log2N >= max(dims), at least 1.
uint32_t cubeLog2ForDims(const int dims[3]);

} // namespace rbf
