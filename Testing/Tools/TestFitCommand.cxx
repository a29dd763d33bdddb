// SPDX-License-Identifier: BSD-3-Clause
// `rbf fit` end to end: 1 and 2 threads and both --memory modes write byte-identical .rbf
// files (also for the global-RMS search and raw input), the written octree reads back with
// the reported RMS,
// and bad input / bad options fail with a non-zero status and leave no output file.
// argv[1]: scratch folder, argv[2]: the rbf executable.
#include "Check.h"
#include "RBFExpatWorkaround.h"

#include "rbf/CompactNode.h"
#include "rbf/Bounds.h"
#include "rbf/FileFormat.h"

#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkUnsignedShortArray.h>
#include <vtkXMLImageDataWriter.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

namespace
{
std::string rbfTool;

int run(const std::string& args)
{
  std::string cmd = "'" + rbfTool + "' fit " + args + " > /dev/null 2>&1";
  int s = std::system(cmd.c_str());
  return WIFEXITED(s) ? WEXITSTATUS(s) : -1;
}

std::vector<char> slurp(const std::string& path)
{
  std::ifstream f(path, std::ios::binary);
  return std::vector<char>((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

bool exists(const std::string& p) { return access(p.c_str(), F_OK) == 0; }

/// stdout and stderr of `rbf SUBCOMMAND ARGS`.
std::string capture(const std::string& subcommand, const std::string& args)
{
  std::string cmd = "'" + rbfTool + "' " + subcommand + " " + args + " 2>&1";
  std::string out;
  if (FILE* f = popen(cmd.c_str(), "r"))
  {
    char buf[512];
    size_t n;
    while ((n = std::fread(buf, 1, sizeof(buf), f)) > 0)
      out.append(buf, n);
    pclose(f);
  }
  return out;
}
} // namespace

int main(int argc, char** argv)
{
  if (argc < 3)
  {
    std::printf("skipped: needs a scratch folder and the rbf tool\n");
    return 0;
  }
  const std::string dir = argv[1];
  rbfTool = argv[2];

  // A 40x36x30 uint16 volume: blobs plus noise, written as .vti and as raw.
  const int nx = 40, ny = 36, nz = 30;
  vtkNew<vtkUnsignedShortArray> a;
  a->SetName("density");
  a->SetNumberOfTuples(nx * ny * nz);
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 15);
  std::vector<uint16_t> raw;
  for (int z = 0, i = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x, ++i)
      {
        double r1 = ((x - 12) * (x - 12) + (y - 20) * (y - 20) + (z - 10) * (z - 10)) / 40.0;
        double r2 = ((x - 28) * (x - 28) + (y - 12) * (y - 12) + (z - 20) * (z - 20)) / 20.0;
        double v = 500 + 2000 * std::exp(-r1) + 1200 * std::exp(-r2) + noise(rng);
        uint16_t q = static_cast<uint16_t>(std::max(0.0, std::min(65535.0, std::round(v))));
        a->SetValue(i, q);
        raw.push_back(q);
      }
  vtkNew<vtkImageData> img;
  img->SetDimensions(nx, ny, nz);
  img->SetSpacing(0.8, 0.8, 1.25);
  img->GetPointData()->SetScalars(a);
  const std::string vti = dir + "/fitcmd.vti", rawPath = dir + "/fitcmd.raw";
  vtkNew<vtkXMLImageDataWriter> w;
  w->SetFileName(vti.c_str());
  w->SetInputData(img);
  RBF_CHECK(w->Write() == 1);
  {
    std::ofstream f(rawPath, std::ios::binary);
    f.write(reinterpret_cast<const char*>(raw.data()), 2 * raw.size());
  }

  // Determinism across thread counts and memory modes (--memory changes only time and
  // peak memory), for each threshold mode.
  const char* modes[] = { "--node-rms 2", "--rms 3%", "--max-error 40" };
  for (const char* m : modes)
  {
    const std::string o1 = dir + "/fit1.rbf";
    std::remove(o1.c_str());
    RBF_CHECK(run("'" + vti + "' -o '" + o1 + "' " + m + " --threads 1") == 0);
    const std::vector<char> b1 = slurp(o1);
    RBF_CHECK(!b1.empty());
    for (const char* variant : { "--threads 2", "--memory low", "--memory recon" })
    {
      const std::string o2 = dir + "/fit2.rbf";
      std::remove(o2.c_str());
      RBF_CHECK(run("'" + vti + "' -o '" + o2 + "' " + m + " " + variant) == 0);
      const std::vector<char> b2 = slurp(o2);
      std::printf("%s, --threads 1 vs %s: %zu bytes, identical %d\n", m, variant, b1.size(),
        b1 == b2 ? 1 : 0);
      RBF_CHECK(b1 == b2);
    }
    rbf::Octree t;
    std::string err;
    RBF_CHECK(rbf::readOctree(o1, t, 0, &err));
    RBF_CHECK(t.info.dims[0] == nx && t.info.dims[2] == nz);
    RBF_CHECK_NEAR(t.info.spacing[2], 1.25, 1e-12);
  }
  // Raw input with --dims/--type gives the same file as the .vti (spacing given too).
  {
    const std::string o1 = dir + "/fitv.rbf", o2 = dir + "/fitr.rbf";
    RBF_CHECK(run("'" + vti + "' -o '" + o1 + "' --node-rms 2") == 0);
    RBF_CHECK(run("'" + rawPath + "' -o '" + o2 +
                "' --node-rms 2 --dims 40 36 30 --type uint16 --spacing 0.8 0.8 1.25") == 0);
    RBF_CHECK(slurp(o1) == slurp(o2));
  }
  // --encoding: compact (default, format version 2) and paper32 (version 1). The compact
  // file is the compact fit's octree, on the lattice; rbf info says which it is and its
  // bytes per node.
  {
    const std::string oc = dir + "/enc-compact.rbf", op = dir + "/enc-paper.rbf",
                      od = dir + "/enc-default.rbf";
    RBF_CHECK(run("'" + vti + "' -o '" + oc + "' --node-rms 2 --encoding compact") == 0);
    RBF_CHECK(run("'" + vti + "' -o '" + op + "' --node-rms 2 --encoding paper32") == 0);
    RBF_CHECK(run("'" + vti + "' -o '" + od + "' --node-rms 2") == 0);
    RBF_CHECK(slurp(oc) == slurp(od));
    rbf::Octree c, p;
    std::string err;
    RBF_CHECK(rbf::readOctree(oc, c, 0, &err) && rbf::readOctree(op, p, 0, &err));
    RBF_CHECK(c.info.encoding == rbf::NodeEncoding::Compact);
    RBF_CHECK(rbf::compact::latticeProblem(c).empty());
    RBF_CHECK(p.info.encoding == rbf::NodeEncoding::Paper32);
    // The file ends with the skip grid the fit made (the renderers' default depth).
    RBF_CHECK(rbf::hasSkipGrid(p) && p.skipGridDepth == rbf::defaultSkipGridDepth(p));
    RBF_CHECK(slurp(op).size() == 512 + 32 * p.nodes.size() + p.skipGridSection.size());
    std::printf("--encoding: compact %zu nodes, %zu bytes, RMS %.4f %%; paper32 %zu nodes, %zu "
                "bytes, RMS %.4f %%\n",
      c.nodes.size(), slurp(oc).size(), c.info.results.rmsPercent, p.nodes.size(),
      slurp(op).size(), p.info.results.rmsPercent);
    RBF_CHECK(rbf::hasSkipGrid(c));
    RBF_CHECK(slurp(oc).size() < 576 + 13 * c.nodes.size() + c.skipGridSection.size());
    const std::string info = capture("info", "'" + oc + "'");
    RBF_CHECK(info.find("version 2, compact nodes") != std::string::npos);
    RBF_CHECK(info.find("bits per input voxel") != std::string::npos);
    RBF_CHECK(info.find("skip grid: stored, depth") != std::string::npos);
    const std::string infoPaper = capture("info", "'" + op + "'");
    RBF_CHECK(infoPaper.find("version 1, 32-byte nodes") != std::string::npos);
    // --skip-grid-depth 0: the nodes alone, and rbf info says so.
    const std::string on = dir + "/enc-nogrid.rbf";
    RBF_CHECK(run("'" + vti + "' -o '" + on +
                "' --node-rms 2 --encoding paper32 --skip-grid-depth 0") == 0);
    RBF_CHECK(slurp(on).size() == 512 + 32 * p.nodes.size());
    RBF_CHECK(capture("info", "'" + on + "'").find("skip grid: none in the file") !=
      std::string::npos);
    RBF_CHECK(run("'" + vti + "' -o '" + on + "' --skip-grid-depth 9") == 2);
    RBF_CHECK(run("'" + vti + "' -o '" + dir + "/enc-bad.rbf' --encoding zfp") == 2);
    RBF_CHECK(!exists(dir + "/enc-bad.rbf"));
  }
  // Bad input: status != 0, no file.
  {
    const std::string o = dir + "/bad.rbf";
    std::remove(o.c_str());
    RBF_CHECK(run("'" + dir + "/missing.vti' -o '" + o + "'") != 0);
    RBF_CHECK(run("'" + vti + "' -o '" + o + "' --blend 3") == 2);
    RBF_CHECK(run("'" + vti + "' -o '" + o + "' --rms abc") == 2);
    RBF_CHECK(run("'" + vti + "' -o '" + o + "' --frobnicate") == 2);
    RBF_CHECK(run("'" + vti + "' -o '" + o + "' --memory some") == 2);
    RBF_CHECK(run("'" + vti + "'") == 2);
    RBF_CHECK(run("'" + rawPath + "' -o '" + o + "' --dims 400 36 30 --type uint16") != 0);
    RBF_CHECK(run("'" + vti + "' -o '" + o + "' --max-error 0.001") != 0); // unreachable
    RBF_CHECK(!exists(o));
  }
  // `rbf info` reports the fit's errors, and no fit time the file does not record (the
  // fitter leaves it unset so that the file is the same for every run and thread count).
  {
    const std::string o = dir + "/info.rbf";
    RBF_CHECK(run("'" + vti + "' -o '" + o + "'") == 0);
    const std::string info = capture("info", "'" + o + "'");
    std::printf("%s", info.c_str());
    const size_t r = info.find("results: RMS error");
    RBF_CHECK(r != std::string::npos);
    RBF_CHECK(info.find(" 0 s", r) == std::string::npos);
  }
  // float64 values beyond float32's range: refused with that reason, nothing written.
  {
    const std::string big = dir + "/big.raw", o = dir + "/big.rbf";
    std::remove(o.c_str());
    std::vector<double> v(8 * 8 * 8);
    for (size_t i = 0; i < v.size(); ++i)
      v[i] = 1e300 * static_cast<double>(i % 7);
    std::ofstream(big, std::ios::binary)
      .write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * 8));
    const std::string msg =
      capture("fit", "'" + big + "' -o '" + o + "' --dims 8 8 8 --type float64");
    std::printf("%s", msg.c_str());
    RBF_CHECK(msg.find("exceed what the .rbf format stores") != std::string::npos);
    RBF_CHECK(msg.find("float32") != std::string::npos);
    RBF_CHECK(!exists(o));
  }
  return RBF_TEST_RESULT();
}
