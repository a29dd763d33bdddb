// SPDX-License-Identifier: BSD-3-Clause
// The `rbf info` and `rbf sample` subcommands on a hand-built octree file: info's figures
// against the octree this test built, sample's .vti (read back with VTK's own XML reader)
// against the float64 reference, and non-zero exits with a message on bad input.
// Usage: vtkTestTool TMPDIR PATH_TO_RBF
#include "Check.h"
#include "HandBuilt.h"

#include "vtkDataArray.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkPointData.h"
#include "vtkXMLImageDataReader.h"

#include "rbf/Bounds.h"
#include "rbf/CompactNode.h"
#include "rbf/FileFormat.h"

#include <cstdio>
#include <fstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

namespace
{

struct Result
{
  int code = -1;
  std::string out; // stdout and stderr together
};

Result run(const std::string& cmd)
{
  Result r;
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (!p)
    return r;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof(buf), p)) > 0)
    r.out.append(buf, n);
  int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

bool has(const std::string& text, const std::string& what)
{
  if (text.find(what) != std::string::npos)
    return true;
  std::fprintf(stderr, "output lacks \"%s\":\n%s\n", what.c_str(), text.c_str());
  return false;
}

/// The skip-grid bytes `rbf info` reports for t, whose file holds no grid: the most the
/// renderer's grid at its default depth and budget can take (at least the grid it makes);
/// *depth: that grid's depth.
unsigned long long reportedGridBytes(const rbf::Octree& t, int* depth)
{
  rbf::Octree g = t;
  RBF_CHECK(
    rbf::ensureRenderSkipGrid(g, rbf::defaultSkipGridDepth(g), rbf::preferredSkipGridBudget) &&
    !g.skipGrid.empty());
  const unsigned long long bytes = rbf::sparseSkipGridMostBytes(
    g.skipGridDepth, rbf::skipGridBudgetBytes(t, rbf::preferredSkipGridBudget));
  RBF_CHECK(bytes >= 2ull * g.skipGrid.size());
  *depth = g.skipGridDepth;
  return bytes;
}

} // namespace

int main(int argc, char* argv[])
{
  if (argc < 3)
  {
    std::fprintf(stderr, "usage: %s TMPDIR PATH_TO_RBF\n", argv[0]);
    return 2;
  }
  const std::string tmp = argv[1];
  const std::string rbfExe = std::string("'") + argv[2] + "'";
  const std::string file = tmp + "/tool-hand.rbf";

  rbf::Octree t = rbftest::randomTree(/*levels*/ 5, /*seed*/ 77, /*p*/ 0.5);
  t.info.dims[0] = 30;
  t.info.dims[1] = 25;
  t.info.dims[2] = 20;
  t.info.origin[0] = 1.0;
  t.info.spacing[2] = 2.0;
  t.info.valueMin = -0.5;
  t.info.valueMax = 1.75;
  t.info.fit.threshold = 0.025;
  t.info.results.rmsPercent = 0.625;
  t.info.results.maxPercent = 7.5;
  rbf::computeConservativeBounds(t);
  std::string err;
  RBF_CHECK(rbf::writeOctree(t, file, &err));
  const std::vector<uint64_t> perLevel = t.nodesPerLevel();

  // 1. rbf info
  {
    Result r = run(rbfExe + " info '" + file + "'");
    std::printf("%s", r.out.c_str());
    RBF_CHECK(r.code == 0);
    RBF_CHECK(has(r.out, "levels: " + std::to_string(perLevel.size())));
    for (size_t d = 0; d < perLevel.size(); ++d)
      RBF_CHECK(has(r.out,
        "level " + std::to_string(d) + ": " + std::to_string(perLevel[d]) + " nodes, " +
          std::to_string(32 * perLevel[d]) + " bytes"));
    RBF_CHECK(has(r.out, "nodes: " + std::to_string(t.nodes.size()) + " "));
    RBF_CHECK(has(r.out, std::to_string(512 + 32 * t.nodes.size()) + " bytes"));
    RBF_CHECK(has(r.out, "volume: 30 x 25 x 20 samples"));
    RBF_CHECK(has(r.out, "value range: -0.5 1.75"));
    RBF_CHECK(has(r.out, "threshold 2.5 %"));
    RBF_CHECK(has(r.out, "RMS error 0.625 %, max error 7.5 %"));
    // Render memory: the nodes (32 bytes each) and the skip grid the mapper makes at its
    // default depth (made here, 2 bytes a cell), plus 4 bytes a node of tail bounds with CUDA.
    // The file holds no grid: the line gives the sparse grid's most bytes, an upper bound
    // of what the renderer's sparse grid takes.
    int gridDepth = 0;
    const unsigned long long gridBytes = reportedGridBytes(t, &gridDepth);
    const unsigned long long cpuBytes = 32ull * t.nodes.size() + gridBytes;
    const unsigned long long gpuBytes = cpuBytes + 4ull * t.nodes.size();
    RBF_CHECK(has(r.out, "render memory: "));
    const bool sparse = gridBytes < 2 * rbf::skipGridOffset(gridDepth + 1);
    RBF_CHECK(has(r.out,
      "at depth " + std::to_string(gridDepth) + (sparse ? " sparse" : "") + ", tails 0.00; " +
        std::to_string(cpuBytes) + " bytes); with the CUDA backend"));
    RBF_CHECK(has(r.out, "(" + std::to_string(gpuBytes) + " bytes)"));
  }
  // 1b. rbf info of the same octree in compact nodes: version 2, each level's bytes (child
  //     mask + 12 a node) and weight scales, the file's bytes per node; render memory of the
  //     compact nodes the renderers hold for it (12 bytes a node, 16 per 64 nodes of child
  //     ranks, the decode table; tail bounds for the subdivided nodes only).
  {
    rbf::Octree c = t;
    RBF_CHECK(rbf::quantizeOctree(c, &err));
    const std::string cfile = tmp + "/tool-compact.rbf";
    RBF_CHECK(rbf::writeOctree(c, cfile, &err));
    Result r = run(rbfExe + " info '" + cfile + "'");
    std::printf("%s", r.out.c_str());
    RBF_CHECK(r.code == 0);
    uint64_t bytes = 576;
    for (size_t d = 0; d < perLevel.size(); ++d)
    {
      const uint64_t lb = (perLevel[d] + 7) / 8 + 12 * perLevel[d];
      bytes += lb;
      RBF_CHECK(has(r.out,
        "level " + std::to_string(d) + ": " + std::to_string(perLevel[d]) + " nodes, " +
          std::to_string(lb) + " bytes, weight scales 2^"));
    }
    RBF_CHECK(has(r.out, "format: version 2, compact nodes, " + std::to_string(bytes) + " bytes"));
    char line[128];
    std::snprintf(line, sizeof(line), "file nodes: %.3f bytes per node",
      double(bytes - 576) / double(c.nodes.size()));
    RBF_CHECK(has(r.out, line));
    RBF_CHECK(has(r.out, "results: unknown")); // quantised: the function changed
    RBF_CHECK(has(r.out, std::to_string(32 * c.nodes.size()) + " in memory (32 bytes each)"));
    int gridDepth = 0;
    const unsigned long long gridBytes = reportedGridBytes(c, &gridDepth);
    const unsigned long long n = c.nodes.size();
    const unsigned long long cpuBytes =
      12 * n + 16 * ((n + 63) / 64) + 4 * (64 + 2 * perLevel.size()) + gridBytes;
    const unsigned long long gpuBytes = cpuBytes + 4 * ((n - 1) / 8);
    // CUDA frames: the 32-byte nodes and a tail bound each, or compact device nodes.
    const unsigned long long packedBytes = 36 * n + gridBytes;
    RBF_CHECK(has(r.out, "compact, skip "));
    RBF_CHECK(has(r.out, "tails 0.00; " + std::to_string(cpuBytes) + " bytes); with the CUDA"));
    RBF_CHECK(has(r.out, "(" + std::to_string(packedBytes) + " bytes), "));
    RBF_CHECK(has(r.out, "with compact device nodes (" + std::to_string(gpuBytes) + " bytes)"));
  }

  // 2. rbf sample with every option, read back with VTK's reader, against the reference.
  const std::string vti = tmp + "/tool-sample.vti";
  std::remove(vti.c_str());
  for (int variant = 0; variant < 2; ++variant)
  {
    const int blend = variant ? 4 : 8;
    const int maxLevel = variant ? 2 : 99;
    std::string cmd =
      rbfExe + " sample '" + file + "' -o '" + vti + "' --blend " + std::to_string(blend);
    if (variant)
      cmd += " --dims 11 7 5 --max-level 2";
    Result r = run(cmd);
    std::printf("%s", r.out.c_str());
    RBF_CHECK(r.code == 0);
    vtkNew<vtkXMLImageDataReader> reader;
    reader->SetFileName(vti.c_str());
    reader->Update();
    vtkImageData* img = reader->GetOutput();
    int d[3];
    img->GetDimensions(d);
    if (variant)
      RBF_CHECK(d[0] == 11 && d[1] == 7 && d[2] == 5);
    else
      RBF_CHECK(d[0] == 30 && d[1] == 25 && d[2] == 20);
    vtkDataArray* s = img->GetPointData()->GetArray("scalars");
    RBF_CHECK(s && s->GetNumberOfTuples() == vtkIdType(d[0]) * d[1] * d[2]);
    if (!s)
      continue;
    double worst = 0;
    for (vtkIdType id = 0; id < s->GetNumberOfTuples(); ++id)
    {
      double w[3], u[3];
      img->GetPoint(id, w);
      for (int a = 0; a < 3; ++a)
        u[a] =
          static_cast<float>(((w[a] - t.info.origin[a]) / t.info.spacing[a] + 0.5) / t.cubeSide());
      double truth = rbftest::referenceValue(t, u, maxLevel, blend);
      worst =
        std::max(worst, std::fabs(s->GetTuple1(id) - truth) / std::max(1.0, std::fabs(truth)));
    }
    std::printf(
      "rbf sample (blend %d, max level %d) vs float64 reference: %.3g\n", blend, maxLevel, worst);
    RBF_CHECK(worst <= 1e-6);
  }

  // 3. Bad input: a message and a non-zero exit, and no output file left behind.
  const std::string bad = tmp + "/tool-bad.rbf";
  {
    std::vector<unsigned char> b = rbf::serializeOctree(t);
    b[512 + 32 * 2 + 8] ^= 0x01;
    std::ofstream(bad, std::ios::binary).write(reinterpret_cast<const char*>(b.data()), b.size());
  }
  const std::string none = tmp + "/tool-none.vti";
  std::remove(none.c_str());
  struct Case
  {
    std::string args;
    int code;
    const char* message;
  } cases[] = {
    { "info", 2, "usage" },
    { "info '" + tmp + "/missing.rbf'", 1, "cannot open" },
    { "info '" + bad + "'", 1, "checksum mismatch" },
    { "sample '" + bad + "' -o '" + none + "'", 1, "checksum mismatch" },
    { "sample '" + file + "'", 2, "no output file" },
    { "sample '" + file + "' -o '" + none + "' --blend 3", 2, "--blend must be 1, 4 or 8" },
    { "sample '" + file + "' -o '" + none + "' --dims 4 0 4", 2, "--dims" },
    { "sample '" + file + "' -o '" + none + "' --dims 4 4", 2, "--dims" },
    { "sample '" + file + "' -o '" + none + "' --max-level x", 2, "--max-level" },
    { "sample '" + file + "' -o '" + tmp + "/out.png'", 2, ".vti" },
    { "sample '" + file + "' -o '" + tmp + "/no/such/dir/x.vti'", 1, "cannot" },
    { "sample '" + file + "' -o '" + none + "' --frobnicate", 2, "unknown option" },
    { "sample '" + file + "' -o '" + none + "' --dims 60000 60000 60000", 1, "Refusing an output" },
    { "frobnicate", 2, "unknown command" },
  };
  for (const Case& c : cases)
  {
    Result r = run(rbfExe + " " + c.args);
    std::string first = r.out.substr(0, r.out.find('\n'));
    std::string shown = c.args;
    for (size_t p; (p = shown.find(tmp)) != std::string::npos;)
      shown.replace(p, tmp.size(), "$TMP");
    std::printf("  rbf %-52s -> exit %d: %s\n", shown.c_str(), r.code, first.c_str());
    RBF_CHECK(r.code == c.code);
    RBF_CHECK(has(r.out, c.message));
  }
  RBF_CHECK(access(none.c_str(), F_OK) != 0);
  if (!getenv("RBF_KEEP"))
    std::remove(file.c_str());
  std::remove(bad.c_str());
  if (!getenv("RBF_KEEP"))
    std::remove(vti.c_str());
  return RBF_TEST_RESULT();
}
