// SPDX-License-Identifier: BSD-3-Clause
// rbf info FILE.rbf: what a .rbf file holds, after verifying all of it (header, every
// level's checksum, the tree structure). rbf info FILE.prbf: a parallel octree's index and
// every piece file, each verified the same way.
#include "Command.h"

#include "RBFParallelIndex.h"
#include "rbf/FileFormat.h"
#include "rbf/Bounds.h"
#include "rbf/Octree.h"
#include "rbf/RenderMemory.h"

#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>

namespace
{

int indexInfo(const char* path)
{
  rbfvtk::ParallelIndex index;
  std::string err;
  if (!index.Read(path, &err))
  {
    std::fprintf(stderr, "rbf info: %s\n", err.c_str());
    return 1;
  }
  const int* w = index.WholeExtent;
  std::printf("parallel octree index: %s\n", path);
  std::printf("whole extent: %d %d %d %d %d %d (%d x %d x %d samples), origin %g %g %g, "
              "spacing %g %g %g\n",
    w[0], w[1], w[2], w[3], w[4], w[5], w[1] - w[0] + 1, w[3] - w[2] + 1, w[5] - w[4] + 1,
    index.Origin[0], index.Origin[1], index.Origin[2], index.Spacing[0], index.Spacing[1],
    index.Spacing[2]);
  std::printf("array: %s, reference range %.9g %.9g\n",
    index.ArrayName.empty() ? "(unnamed)" : index.ArrayName.c_str(), index.ReferenceRange[0],
    index.ReferenceRange[1]);
  std::printf("pieces: %zu\n", index.Pieces.size());
  unsigned long long nodes = 0, bytes = 0;
  for (size_t i = 0; i < index.Pieces.size(); ++i)
  {
    const rbfvtk::ParallelPiece& p = index.Pieces[i];
    rbf::Octree tree;
    if (!rbf::readOctree(index.PiecePath(path, i), tree, 0, &err))
    {
      std::fprintf(stderr, "rbf info: piece %zu: %s\n", i, err.c_str());
      return 1;
    }
    nodes += tree.nodes.size();
    bytes += rbf::fileSizeFor(tree) + tree.skipGridSection.size();
    std::printf("  piece %zu: %s, extent %d %d %d %d %d %d, fitted %d x %d x %d (with ghosts), "
                "%zu nodes, %d levels, RMS %.4g %% of its range\n",
      i, p.source.c_str(), p.extent[0], p.extent[1], p.extent[2], p.extent[3], p.extent[4],
      p.extent[5], tree.info.dims[0], tree.info.dims[1], tree.info.dims[2], tree.nodes.size(),
      tree.levels(), tree.info.results.rmsPercent);
  }
  std::printf("total: %llu nodes, %llu bytes in %zu piece files (all verified)\n", nodes, bytes,
    index.Pieces.size());
  return 0;
}

const char* widthName(rbf::WidthMethod m)
{
  return m == rbf::WidthMethod::MLE ? "MLE" : m == rbf::WidthMethod::Iterative ? "iterative" : "isotropic";
}
const char* thresholdName(rbf::ThresholdMode m)
{
  return m == rbf::ThresholdMode::NodeRMS ? "node RMS"
    : m == rbf::ThresholdMode::GlobalRMS  ? "global RMS"
                                          : "max absolute";
}
const char* constantName(rbf::ConstantMode m)
{
  return m == rbf::ConstantMode::Zero ? "zero" : m == rbf::ConstantMode::Minimum ? "minimum" : "mean";
}

void usage()
{
  std::fprintf(stderr, "usage: rbf info FILE.rbf|FILE.prbf\n"
                       "  Verify a .rbf octree file and print its levels, nodes per level, sizes,\n"
                       "  source geometry, value range and fit parameters/results; for a parallel\n"
                       "  octree index (.prbf), verify every piece file and print one line each.\n");
}

int infoMain(int argc, char** argv)
{
  const char* path = nullptr;
  for (int i = 1; i < argc; ++i)
  {
    if (!std::strcmp(argv[i], "-h") || !std::strcmp(argv[i], "--help"))
    {
      usage();
      return 0;
    }
    if (argv[i][0] == '-' || path)
    {
      std::fprintf(stderr, "rbf info: unexpected argument '%s'\n", argv[i]);
      usage();
      return 2;
    }
    path = argv[i];
  }
  if (!path)
  {
    usage();
    return 2;
  }
  if (rbfvtk::ParallelIndex::IsIndexFile(path))
    return indexInfo(path);
  rbf::Octree tree;
  std::string err;
  if (!rbf::readOctree(path, tree, 0, &err))
  {
    std::fprintf(stderr, "rbf info: %s\n", err.c_str());
    return 1;
  }
  // The header's own fields (version, checksums) for display; readOctree verified them.
  unsigned char header[rbf::MaxFileHeaderSize];
  rbf::FileSummary s;
  {
    std::ifstream f(path, std::ios::binary);
    f.read(reinterpret_cast<char*>(header), sizeof(header));
    if (!rbf::readFileHeader(header, static_cast<size_t>(f.gcount()), s, &err))
    {
      std::fprintf(stderr, "rbf info: %s: %s\n", path, err.c_str());
      return 1;
    }
  }
  const rbf::OctreeInfo& in = tree.info;
  const std::vector<uint64_t> perLevel = tree.nodesPerLevel();
  std::printf("file: %s\n", path);
  const bool compactFile = s.encoding == rbf::NodeEncoding::Compact;
  const uint64_t samples = uint64_t(in.dims[0]) * uint64_t(in.dims[1]) * uint64_t(in.dims[2]);
  const uint64_t nodeBytes = s.fileBytes - s.headerSize;
  if (compactFile)
    std::printf("format: version %u, compact nodes, %llu bytes (header %u + %llu nodes x %u "
                "+ 1 child bit each)\n",
      s.version, static_cast<unsigned long long>(s.fileBytes), s.headerSize,
      static_cast<unsigned long long>(tree.nodes.size()), s.nodeSize);
  else
    std::printf("format: version %u, 32-byte nodes, %llu bytes (header %u + %llu nodes x %u)\n",
      s.version, static_cast<unsigned long long>(s.fileBytes), s.headerSize,
      static_cast<unsigned long long>(tree.nodes.size()), s.nodeSize);
  std::printf("file nodes: %.3f bytes per node, %.4g bits per input voxel\n",
    tree.nodes.empty() ? 0.0 : double(nodeBytes) / double(tree.nodes.size()),
    samples ? 8.0 * double(nodeBytes) / double(samples) : 0.0);
  std::printf("checksums: header 0x%08x, %zu levels verified\n", s.headerCrc, perLevel.size());
  if (rbf::hasSkipGrid(tree))
    std::printf("skip grid: stored, depth %d, %llu bytes after the nodes (%.1f %% of the node "
                "bytes; %zu bytes decoded), checksums and node key verified\n",
      tree.skipGridDepth, static_cast<unsigned long long>(tree.skipGridSection.size()),
      nodeBytes ? 100.0 * double(tree.skipGridSection.size()) / double(nodeBytes) : 0.0,
      2 * tree.skipGrid.size());
  else
    std::printf("skip grid: none in the file (renderers make one at load, depth %d)\n",
      rbf::defaultSkipGridDepth(tree));
  std::printf("volume: %d x %d x %d samples, origin %g %g %g, spacing %g %g %g\n", in.dims[0],
    in.dims[1], in.dims[2], in.origin[0], in.origin[1], in.origin[2], in.spacing[0], in.spacing[1],
    in.spacing[2]);
  std::printf("octree cube: %u^3 (log2N %u)\n", tree.cubeSide(), in.log2N);
  std::printf("value range: %.9g %.9g\n", in.valueMin, in.valueMax);
  std::printf("bound range: %.9g %.9g\n", in.boundLo, in.boundHi);
  std::printf("levels: %zu\n", perLevel.size());
  uint64_t leaves = 0;
  for (const rbf::PackedNode& n : tree.nodes)
    leaves += n.firstChild == 0;
  for (size_t d = 0; d < perLevel.size(); ++d)
  {
    std::printf("  level %zu: %llu nodes, %llu bytes", d,
      static_cast<unsigned long long>(perLevel[d]),
      static_cast<unsigned long long>(s.levelBytes[d]));
    if (compactFile)
      std::printf(", weight scales 2^%d (w0) 2^%d (w1)", s.w0Exp[d], s.w1Exp[d]);
    std::printf("\n");
  }
  std::printf("nodes: %llu (%llu leaves), %llu bytes of nodes in the file, %llu in memory "
              "(%zu bytes each)\n",
    static_cast<unsigned long long>(tree.nodes.size()), static_cast<unsigned long long>(leaves),
    static_cast<unsigned long long>(nodeBytes),
    static_cast<unsigned long long>(tree.nodes.size() * sizeof(rbf::PackedNode)),
    sizeof(rbf::PackedNode));
  // What vtkRBFVolumeMapper holds on the host to render it (its GetVolumeMemorySize at the
  // default skip grid depth), without the per-frame image buffers.
  {
    const double mib = 1.0 / (1024.0 * 1024.0);
    const int levels = static_cast<int>(perLevel.size());
    const rbf::RenderMemory cpu = rbf::plannedRenderMemory(
      tree, rbf::preferredSkipGridDepth, rbf::tailBoundsWanted(false, levels));
    const rbf::RenderMemory gpu = rbf::plannedRenderMemory(tree, rbf::preferredSkipGridDepth, true);
    // Octrees on the compact lattice render from 12-byte nodes (rbf::renderNodesCompact) on
    // the CPU; CUDA frames keep the 32-byte nodes and a tail bound per node on the host for
    // the upload unless the mapper's CompactDeviceNodes is on (then `gpu`).
    const bool compact = rbf::renderNodesCompact(tree);
    const uint64_t packed =
      (sizeof(rbf::PackedNode) + sizeof(uint32_t)) * tree.nodes.size() + gpu.skipGrid;
    const bool sparse = cpu.skipGrid < rbf::skipGridOffset(rbf::defaultSkipGridDepth(tree) + 1) * 2;
    std::printf("render memory: %.2f MiB host (nodes %.2f %s, skip %.2f at depth %d%s, tails %.2f; "
                "%llu bytes); with the CUDA backend %.2f MiB host (%llu bytes)",
      cpu.octree() * mib, cpu.nodes * mib, compact ? "compact" : "32-byte", cpu.skipGrid * mib,
      rbf::defaultSkipGridDepth(tree), sparse ? " sparse" : "", cpu.tails * mib,
      static_cast<unsigned long long>(cpu.octree()), (compact ? packed : gpu.octree()) * mib,
      static_cast<unsigned long long>(compact ? packed : gpu.octree()));
    if (compact)
      std::printf(", %.2f MiB with compact device nodes (%llu bytes)", gpu.octree() * mib,
        static_cast<unsigned long long>(gpu.octree()));
    std::printf("\n");
    if (compact && !tree.nodes.empty())
    {
      // Skipping and traversal against the 12-byte nodes: the grid, the child-rank index
      // (16 bytes per 64 nodes) and, for CUDA frames of compact nodes, the tail bounds.
      const double n = static_cast<double>(tree.nodes.size()), node = 12.0 * n;
      const double rank = 16.0 * static_cast<double>((tree.nodes.size() + 63) / 64);
      std::printf("acceleration: %.1f %% of the compact node bytes (skip grid %.1f, child-rank "
                  "index %.1f), %.1f %% with the tail bounds of compact CUDA frames\n",
        100.0 * (static_cast<double>(cpu.skipGrid) + rank) / node,
        100.0 * static_cast<double>(cpu.skipGrid) / node, 100.0 * rank / node,
        100.0 * (static_cast<double>(gpu.skipGrid + gpu.tails) + rank) / node);
    }
  }
  std::printf("RBFs per input sample: %.4g\n", samples ? double(tree.nodes.size()) / samples : 0.0);
  std::printf("fit: widths %s, threshold %g %% (%s), constant %s, blend %u, max levels %s\n",
    widthName(in.fit.widthMethod), 100.0 * in.fit.threshold, thresholdName(in.fit.thresholdMode),
    constantName(in.fit.constantMode), in.fit.blend,
    in.fit.maxLevels ? std::to_string(in.fit.maxLevels).c_str() : "all");
  // `rbf fit` leaves the fit time out of the file (0) so that a fit gives the same file for
  // every run and thread count; print it only where a writer recorded one.
  if (in.results.rmsPercent >= 0 && in.results.seconds > 0)
    std::printf("results: RMS error %.4g %%, max error %.4g %% of the value range, "
                "fitted in %.3g s\n",
      in.results.rmsPercent, in.results.maxPercent, in.results.seconds);
  else if (in.results.rmsPercent >= 0)
    std::printf("results: RMS error %.4g %%, max error %.4g %% of the value range\n",
      in.results.rmsPercent, in.results.maxPercent);
  else
    std::printf("results: unknown (not fitted, or changed after the fit: rbf::quantizeOctree)\n");
  return 0;
}

rbf::tool::Registration reg("info", "verify a .rbf file and print its levels, sizes and fit", &infoMain);

} // namespace
