// SPDX-License-Identifier: BSD-3-Clause
// Reproduces the paper's Tables 1 and 2 (fitting) on this machine. Each case runs in a
// child process. Peak memory: the process's RSS high-water mark during the fit (reset when
// the input is ready; includes the process's libraries), and in brackets
// (input + everything the fit allocates) / input = 1 + (peak - RSS before the fit) / input.
//
//   FitBenchmark [--data DIR] [--threads N] [--cases unc128,unc256,rm,syn512,syn1024,table1]
//                [--node-rms X] [--rms X] [--write DIR] [--memory auto|low|recon]
//                [--encoding compact|paper32]
//
// --encoding: rbf::FitParameters::encoding (default compact); the .rbf column is the file in
// that encoding.
//
// --memory picks rbf::FitControl::Memory (default auto: low for syn512 and syn1024, 8-bit
// and at least 2^26 samples; the running reconstruction for the UNC head and R-M); the last
// column says which one ran. The octrees are the same in every mode.
//
// Datasets:
//   unc256  UNC CT head (ct_head_unc.vti, 256x256x113 uint16) resampled to 256^3 by linear
//           interpolation between slices (the paper's preparation), uint16
//   unc128  the 256^3 head box-averaged to 128^3
//   rm      LLNL Richtmyer-Meshkov entropy, 256x256x240 uint8 (every 8th sample of 2048^3)
//   syn512, syn1024  synthetic uint8 fields made here: smooth separable waves (low
//           frequencies on all axes) plus 64 Gaussian blobs of random centre/width/sign and
//           two hard-edged spheres, quantised to 0..255 (a mix of smooth regions, features
//           at every scale and discontinuities)
//   table1  UNC 256^3 with isotropic iterative, anisotropic iterative and MLE widths
#include "RBFExpatWorkaround.h" // VTK < 9.3 with Debian 12's expat
#include "rbf/FileFormat.h"
#include "rbf/Fit.h"

#ifdef _OPENMP
#include <omp.h>
#endif

#include <vtkDataArray.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkXMLImageDataReader.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <sstream>
#include <string>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

namespace
{

struct Volume
{
  int dims[3] = { 0, 0, 0 };
  rbf::ScalarKind kind = rbf::ScalarKind::UInt8;
  std::vector<uint8_t> u8;
  std::vector<uint16_t> u16;
  const void* data() const { return kind == rbf::ScalarKind::UInt8 ? (const void*)u8.data() : (const void*)u16.data(); }
  size_t bytes() const { return kind == rbf::ScalarKind::UInt8 ? u8.size() : 2 * u16.size(); }
};

bool loadVti(const std::string& path, Volume& v)
{
  if (access(path.c_str(), R_OK) != 0)
    return false;
  vtkNew<vtkXMLImageDataReader> r;
  r->SetFileName(path.c_str());
  r->Update();
  vtkImageData* img = r->GetOutput();
  vtkDataArray* a = img->GetPointData()->GetScalars();
  if (!a && img->GetPointData()->GetNumberOfArrays() > 0)
    a = img->GetPointData()->GetArray(0);
  if (!a)
    return false;
  img->GetDimensions(v.dims);
  size_t n = static_cast<size_t>(v.dims[0]) * v.dims[1] * v.dims[2];
  if (a->GetDataType() == VTK_UNSIGNED_CHAR)
  {
    v.kind = rbf::ScalarKind::UInt8;
    v.u8.resize(n);
    std::memcpy(v.u8.data(), a->GetVoidPointer(0), n);
  }
  else
  {
    v.kind = rbf::ScalarKind::UInt16;
    v.u16.resize(n);
    for (size_t i = 0; i < n; ++i)
      v.u16[i] = static_cast<uint16_t>(std::max(0.0, std::min(65535.0, a->GetComponent(i, 0))));
  }
  return true;
}

/// The paper's preparation of the UNC head: slices linearly interpolated to nz samples.
Volume resampleZ(const Volume& in, int nz)
{
  Volume out;
  out.kind = in.kind;
  out.dims[0] = in.dims[0];
  out.dims[1] = in.dims[1];
  out.dims[2] = nz;
  const size_t slice = static_cast<size_t>(in.dims[0]) * in.dims[1];
  out.u16.resize(slice * nz);
  for (int z = 0; z < nz; ++z)
  {
    double t = z * (in.dims[2] - 1.0) / (nz - 1.0);
    int z0 = std::min(static_cast<int>(t), in.dims[2] - 2);
    double f = t - z0;
    for (size_t i = 0; i < slice; ++i)
      out.u16[slice * z + i] = static_cast<uint16_t>(std::lround(
        (1 - f) * in.u16[slice * z0 + i] + f * in.u16[slice * (z0 + 1) + i]));
  }
  return out;
}

Volume halve(const Volume& in)
{
  Volume out;
  out.kind = in.kind;
  for (int a = 0; a < 3; ++a)
    out.dims[a] = in.dims[a] / 2;
  out.u16.resize(static_cast<size_t>(out.dims[0]) * out.dims[1] * out.dims[2]);
  size_t k = 0;
  for (int z = 0; z < out.dims[2]; ++z)
    for (int y = 0; y < out.dims[1]; ++y)
      for (int x = 0; x < out.dims[0]; ++x, ++k)
      {
        unsigned s = 0;
        for (int c = 0; c < 8; ++c)
          s += in.u16[(2 * x + (c & 1)) + static_cast<size_t>(in.dims[0]) *
              ((2 * y + ((c >> 1) & 1)) + static_cast<size_t>(in.dims[1]) * (2 * z + (c >> 2)))];
        out.u16[k] = static_cast<uint16_t>((s + 4) / 8);
      }
  return out;
}

Volume synthetic(int n)
{
  Volume v;
  v.kind = rbf::ScalarKind::UInt8;
  v.dims[0] = v.dims[1] = v.dims[2] = n;
  v.u8.resize(static_cast<size_t>(n) * n * n);
  std::vector<float> wx(n), wy(n), wz(n), vx(n);
  for (int i = 0; i < n; ++i)
  {
    double u = (i + 0.5) / n;
    wx[i] = static_cast<float>(std::sin(2 * M_PI * 1.5 * u));
    wy[i] = static_cast<float>(std::cos(2 * M_PI * 2.0 * u));
    wz[i] = static_cast<float>(std::sin(2 * M_PI * 1.0 * u + 0.3));
    vx[i] = static_cast<float>(std::cos(2 * M_PI * 3.0 * u));
  }
  struct B
  {
    float c[3], s[3], a;
  };
  std::mt19937 rng(2007);
  std::uniform_real_distribution<float> U(0.1f, 0.9f), S(0.01f, 0.08f), A(-60.f, 60.f);
  std::vector<B> blobs(64);
  for (auto& b : blobs)
  {
    for (int a = 0; a < 3; ++a)
    {
      b.c[a] = U(rng);
      b.s[a] = S(rng);
    }
    b.a = A(rng);
  }
#pragma omp parallel for schedule(dynamic, 1)
  for (int z = 0; z < n; ++z)
  {
    std::vector<float> line(n);
    const float uz = (z + 0.5f) / n;
    for (int y = 0; y < n; ++y)
    {
      const float uy = (y + 0.5f) / n;
      for (int x = 0; x < n; ++x)
        line[x] = 110.f + 40.f * wx[x] * wy[y] + 25.f * wz[z] * vx[x];
      for (const B& b : blobs)
      {
        float dy = (uy - b.c[1]) / b.s[1], dz = (uz - b.c[2]) / b.s[2];
        float r2yz = dy * dy + dz * dz;
        if (r2yz > 25.f)
          continue;
        int x0 = std::max(0, static_cast<int>((b.c[0] - 5 * b.s[0]) * n));
        int x1 = std::min(n, static_cast<int>((b.c[0] + 5 * b.s[0]) * n) + 1);
        for (int x = x0; x < x1; ++x)
        {
          float dx = ((x + 0.5f) / n - b.c[0]) / b.s[0];
          line[x] += b.a * std::exp(-0.5f * (dx * dx + r2yz));
        }
      }
      for (int x = 0; x < n; ++x)
      {
        float ux = (x + 0.5f) / n;
        float r1 = (ux - 0.3f) * (ux - 0.3f) + (uy - 0.6f) * (uy - 0.6f) + (uz - 0.4f) * (uz - 0.4f);
        float r2 = (ux - 0.7f) * (ux - 0.7f) + (uy - 0.3f) * (uy - 0.3f) + (uz - 0.7f) * (uz - 0.7f);
        if (r1 < 0.01f)
          line[x] += 50.f;
        if (r2 < 0.0144f)
          line[x] -= 45.f;
        v.u8[static_cast<size_t>(n) * (y + static_cast<size_t>(n) * z) + x] =
          static_cast<uint8_t>(std::max(0.f, std::min(255.f, std::round(line[x]))));
      }
    }
  }
  return v;
}

struct Row
{
  char name[40];
  char dims[24];
  char method[24];
  double dataMB, seconds, cpuSeconds, rbfs, fileMB, rms, maxe, peakMB, beforeMB, fitPeakMB;
  int threads, levels, passes;
  bool ok, lowMemory;
  char err[160];
};

double statusMB(const char* key)
{
  FILE* f = std::fopen("/proc/self/status", "r");
  if (!f)
    return -1;
  char line[256];
  double kb = -1;
  while (std::fgets(line, sizeof(line), f))
    if (std::strncmp(line, key, std::strlen(key)) == 0)
      kb = std::atof(line + std::strlen(key));
  std::fclose(f);
  return kb / 1024.0;
}

std::string dataDir = RBF_BENCH_DATA_DIR;
int threads = 0;
double nodeRms = -1, globalRms = -1;
std::string writeDir; // --write DIR: each case's octree as DIR/<case>-<widths>.rbf
rbf::FitControl::Memory memoryMode = rbf::FitControl::Memory::Auto;
rbf::NodeEncoding encoding = rbf::NodeEncoding::Compact;

Row runCase(const std::string& which, rbf::WidthMethod wm)
{
  Row row{};
  std::snprintf(row.name, sizeof(row.name), "%s", which.c_str());
  Volume v;
  const char* names[] = { "MLE", "Iterative", "Isotropic" };
  std::snprintf(row.method, sizeof(row.method), "%s", names[static_cast<int>(wm)]);
  if (which == "unc256" || which == "unc128")
  {
    Volume raw;
    if (!loadVti(dataDir + "/ct_head_unc.vti", raw))
    {
      std::snprintf(row.err, sizeof(row.err), "skipped: %s/ct_head_unc.vti not found", dataDir.c_str());
      return row;
    }
    v = resampleZ(raw, 256);
    if (which == "unc128")
      v = halve(v);
  }
  else if (which == "rm")
  {
    if (!loadVti(dataDir + "/richtmyer_meshkov_256x256x240.vti", v))
    {
      std::snprintf(row.err, sizeof(row.err), "skipped: Richtmyer-Meshkov volume not found");
      return row;
    }
  }
  else if (which == "syn512")
    v = synthetic(512);
  else if (which == "syn1024")
    v = synthetic(1024);
  std::snprintf(row.dims, sizeof(row.dims), "%dx%dx%d", v.dims[0], v.dims[1], v.dims[2]);
  row.dataMB = v.bytes() / 1048576.0;
  rbf::FitInput in;
  in.data = v.data();
  in.kind = v.kind;
  for (int a = 0; a < 3; ++a)
    in.dims[a] = v.dims[a];
  rbf::FitParameters p;
  p.widthMethod = wm;
  p.encoding = encoding;
  if (globalRms > 0)
  {
    p.thresholdMode = rbf::ThresholdMode::GlobalRMS;
    p.threshold = globalRms;
  }
  else
    p.threshold = nodeRms > 0 ? nodeRms : 0.02;
  // Peak memory of the fit itself: the kernel's high-water mark is reset once the input is
  // ready (its preparation buffers freed), then read after the fit.
  {
    FILE* f = std::fopen("/proc/self/clear_refs", "w");
    if (f)
    {
      std::fputs("5", f);
      std::fclose(f);
    }
    row.beforeMB = statusMB("VmRSS:");
  }
  rbf::FitControl c;
  c.threads = threads;
  c.memory = memoryMode;
  rbf::Octree t;
  rbf::FitReport rep;
  std::string err;
  auto cpu = [] {
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    return ru.ru_utime.tv_sec + ru.ru_stime.tv_sec + 1e-6 * (ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
  };
  const double cpu0 = cpu();
  row.ok = rbf::fitOctree(in, p, t, &err, c, &rep);
  row.cpuSeconds = cpu() - cpu0;
  row.fitPeakMB = statusMB("VmHWM:");
  if (!row.ok)
  {
    std::snprintf(row.err, sizeof(row.err), "%s", err.c_str());
    return row;
  }
  row.seconds = rep.seconds;
  if (!writeDir.empty())
  {
    std::string werr;
    const std::string path = writeDir + "/" + which + "-" + row.method + ".rbf";
    if (!rbf::writeOctree(t, path, &werr))
      std::fprintf(stderr, "cannot write %s: %s\n", path.c_str(), werr.c_str());
  }
  row.rbfs = static_cast<double>(rep.rbfs);
  row.fileMB = rbf::fileSizeFor(t) / 1048576.0;
  row.rms = t.info.results.rmsPercent;
  row.maxe = t.info.results.maxPercent;
  row.levels = rep.levels;
  row.passes = rep.passes;
  row.lowMemory = rep.lowMemory;
#ifdef _OPENMP
  row.threads = threads > 0 ? threads : omp_get_max_threads();
#else
  row.threads = 1;
#endif
  return row;
}

/// Run a case in a child: its own peak memory.
Row runIsolated(const std::string& which, rbf::WidthMethod wm)
{
  int fd[2];
  if (pipe(fd) != 0)
    return runCase(which, wm);
  pid_t pid = fork();
  if (pid == 0)
  {
    close(fd[0]);
    Row r = runCase(which, wm);
    ssize_t w = write(fd[1], &r, sizeof(r));
    (void)w;
    _exit(0);
  }
  close(fd[1]);
  Row r{};
  ssize_t got = read(fd[0], &r, sizeof(r));
  close(fd[0]);
  int status = 0;
  struct rusage ru;
  wait4(pid, &status, 0, &ru);
  if (got != static_cast<ssize_t>(sizeof(r)))
  {
    std::snprintf(r.name, sizeof(r.name), "%s", which.c_str());
    std::snprintf(r.err, sizeof(r.err), "child failed (status %d)", status);
  }
  r.peakMB = ru.ru_maxrss / 1024.0;
  return r;
}

void printRow(const Row& r)
{
  if (!r.ok)
  {
    std::printf("| %-8s | %-11s | %-9s | %s |\n", r.name, r.dims, r.method, r.err);
    return;
  }
  std::printf("| %-8s | %-11s | %-9s | %8.1f MB | %7.2f s (CPU %.1f s) | %8.1fK | %7.2f MB | %6.3f%% | %6.2f%% | %7.0f MB (%.2fx; fit +%.0f MB) | %d | %d | %d | %s |\n",
    r.name, r.dims, r.method, r.dataMB, r.seconds, r.cpuSeconds, r.rbfs / 1000.0, r.fileMB, r.rms, r.maxe,
    r.fitPeakMB, 1.0 + (r.fitPeakMB - r.beforeMB) / std::max(r.dataMB, 1e-9), r.fitPeakMB - r.beforeMB, r.threads, r.levels, r.passes,
    r.lowMemory ? "low" : "recon");
  std::fflush(stdout);
}

} // namespace

int main(int argc, char** argv)
{
  std::string cases = "unc128,unc256,rm,syn512,table1";
  for (int i = 1; i < argc; ++i)
  {
    std::string a = argv[i];
    auto next = [&]() { return i + 1 < argc ? std::string(argv[++i]) : std::string(); };
    if (a == "--data")
      dataDir = next();
    else if (a == "--threads")
      threads = std::atoi(next().c_str());
    else if (a == "--cases")
      cases = next();
    else if (a == "--node-rms")
      nodeRms = std::atof(next().c_str()) / 100.0;
    else if (a == "--rms")
      globalRms = std::atof(next().c_str()) / 100.0;
    else if (a == "--write")
      writeDir = next();
    else if (a == "--encoding")
    {
      const std::string m = next();
      if (m != "compact" && m != "paper32")
      {
        std::fprintf(stderr, "--encoding must be compact or paper32\n");
        return 2;
      }
      encoding = m == "paper32" ? rbf::NodeEncoding::Paper32 : rbf::NodeEncoding::Compact;
    }
    else if (a == "--memory")
    {
      const std::string m = next();
      memoryMode = m == "low" ? rbf::FitControl::Memory::Low
                              : (m == "recon" ? rbf::FitControl::Memory::Reconstruction : rbf::FitControl::Memory::Auto);
    }
    else
    {
      std::fprintf(stderr,
        "usage: FitBenchmark [--data DIR] [--threads N] [--cases LIST] [--node-rms PCT | --rms PCT]\n"
        "                    [--write DIR]  (each case's octree as DIR/<case>-<widths>.rbf)\n"
        "                    [--memory auto|low|recon]  (rbf::FitControl::Memory)\n"
        "                    [--encoding compact|paper32]  (rbf::FitParameters::encoding)\n"
        "  cases: unc128,unc256,rm,syn512,syn1024,table1 (default: all but syn1024)\n");
      return 2;
    }
  }
  std::printf("Fit threshold: %s %.3g%%; blend 8; RMS and max as %% of each input's value range\n",
    globalRms > 0 ? "global RMS target" : "per-node RMS", 100 * (globalRms > 0 ? globalRms : (nodeRms > 0 ? nodeRms : 0.02)));
  std::printf("\nTable 2 (anisotropic MLE widths)\n");
  std::printf("| data     | dims        | widths    | data size   | fit time (CPU time, all threads) | RBFs      | .rbf size  | RMS     | max     | peak RSS (x input)     | threads | levels | fits | memory |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  std::stringstream ss(cases);
  std::string c;
  bool table1 = false;
  while (std::getline(ss, c, ','))
  {
    if (c == "table1")
    {
      table1 = true;
      continue;
    }
    printRow(runIsolated(c, rbf::WidthMethod::MLE));
  }
  if (table1)
  {
    std::printf("\nTable 1 (UNC head 256^3: width selection)\n");
    std::printf("| data     | dims        | widths    | data size   | fit time (CPU time, all threads) | RBFs      | .rbf size  | RMS     | max     | peak RSS (x input)     | threads | levels | fits | memory |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (rbf::WidthMethod wm : { rbf::WidthMethod::Isotropic, rbf::WidthMethod::Iterative, rbf::WidthMethod::MLE })
      printRow(runIsolated("unc256", wm));
  }
  return 0;
}
