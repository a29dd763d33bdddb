// SPDX-License-Identifier: BSD-3-Clause
// Peak memory and time of `rbf fit --pieces K` (streaming: the reader gives one piece at a
// time to the fitter, the parallel writer writes each) against K = 1, on a synthetic raw
// volume this program writes slice by slice (it never holds the volume). Each run is a
// child process; its peak resident set is the kernel's (wait4's ru_maxrss), so the table
// shows what the whole tool needed: VTK, the reader's piece, the fit, the octree.
//
//   StreamingBenchmark [--size N] [--type uint8|uint16] [--pieces "1 8"] [--node-rms X]
//                      [--memory low|auto|recon] [--max-levels L] [--threads T]
//                      [--dir SCRATCH] [--rbf TOOL]
//
// Prints one row per K: wall time, CPU seconds (user + system), the range pass, the fit time
// per piece (median and slowest), RBFs, peak RSS and its ratio to K = 1 (the first K given).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

#ifndef RBF_TOOL_PATH
#define RBF_TOOL_PATH "rbf"
#endif

namespace
{

struct Options
{
  int size = 512;
  std::string type = "uint8";
  std::vector<int> pieces{ 1, 8 };
  std::string nodeRms = "2.5";
  std::string memory = "low";
  int threads = 0;
  int maxLevels = 0; // 0: down to full resolution
  std::string dir = "/tmp";
  std::string tool = RBF_TOOL_PATH;
};

/// The synthetic field (smooth blobs, a shell and a ramp; values in [0, 1]).
double field(double x, double y, double z)
{
  double v = 0.15 * z;
  const double blobs[4][4] = { { 0.3, 0.3, 0.4, 0.08 }, { 0.7, 0.6, 0.5, 0.12 },
    { 0.5, 0.8, 0.2, 0.05 }, { 0.2, 0.7, 0.8, 0.1 } };
  for (const auto& b : blobs)
  {
    const double dx = x - b[0], dy = y - b[1], dz = z - b[2];
    v += 0.5 * std::exp(-(dx * dx + dy * dy + dz * dz) / (2 * b[3] * b[3]));
  }
  const double r = std::sqrt((x - 0.5) * (x - 0.5) + (y - 0.5) * (y - 0.5) + (z - 0.5) * (z - 0.5));
  v += 0.3 * std::exp(-(r - 0.35) * (r - 0.35) / (2 * 0.01 * 0.01));
  return std::min(1.0, std::max(0.0, v));
}

bool writeVolume(const Options& o, const std::string& path)
{
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  const int n = o.size;
  const bool wide = o.type == "uint16";
  std::vector<unsigned char> slice(static_cast<size_t>(n) * n * (wide ? 2 : 1));
  for (int z = 0; z < n && f; ++z)
  {
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x)
      {
        const double v = field((x + 0.5) / n, (y + 0.5) / n, (z + 0.5) / n);
        const size_t i = static_cast<size_t>(y) * n + x;
        if (wide)
        {
          const unsigned q = static_cast<unsigned>(std::lround(v * 65535));
          slice[2 * i] = static_cast<unsigned char>(q & 255);
          slice[2 * i + 1] = static_cast<unsigned char>(q >> 8);
        }
        else
          slice[i] = static_cast<unsigned char>(std::lround(v * 255));
      }
    f.write(
      reinterpret_cast<const char*>(slice.data()), static_cast<std::streamsize>(slice.size()));
  }
  return static_cast<bool>(f);
}

struct Run
{
  int pieces = 0;
  double wall = 0, cpu = 0, rangePass = 0, peakMB = 0, medianFit = 0, maxFit = 0;
  long long rbfs = 0;
  bool ok = false;
};

Run runOnce(const Options& o, const std::string& raw, int k)
{
  Run r;
  r.pieces = k;
  const std::string out = o.dir + "/streaming_k" + std::to_string(k) + ".prbf";
  const std::string log = o.dir + "/streaming_k" + std::to_string(k) + ".log";
  const std::string n = std::to_string(o.size);
  std::vector<std::string> args = { o.tool, "fit", raw, "--dims", n, n, n, "--type", o.type, "-o",
    out, "--pieces", std::to_string(k), "--node-rms", o.nodeRms, "--memory", o.memory };
  if (o.maxLevels > 0)
  {
    args.push_back("--max-levels");
    args.push_back(std::to_string(o.maxLevels));
  }
  if (o.threads > 0)
  {
    args.push_back("--threads");
    args.push_back(std::to_string(o.threads));
  }
  const auto t0 = std::chrono::steady_clock::now();
  std::fflush(stdout); // the child must not repeat what is buffered
  const pid_t pid = fork();
  if (pid == 0)
  {
    FILE* l = std::freopen(log.c_str(), "w", stdout);
    (void)l;
    std::vector<char*> argv;
    for (std::string& a : args)
      argv.push_back(&a[0]);
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  int status = 0;
  struct rusage ru;
  std::memset(&ru, 0, sizeof(ru));
  if (pid < 0 || wait4(pid, &status, 0, &ru) != pid)
    return r;
  r.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.peakMB = ru.ru_maxrss / 1024.0;
  // User + system seconds of the child: its work, whatever else loads the machine.
  r.cpu = static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
    1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
  r.ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
  std::ifstream f(log);
  std::string line;
  std::vector<double> fits;
  while (std::getline(f, line))
  {
    int p;
    double s;
    long long rbfs;
    if (std::sscanf(line.c_str(), "piece %d: fit %lf s, %lld RBFs", &p, &s, &rbfs) == 3)
    {
      fits.push_back(s);
      r.rbfs += rbfs;
    }
    const size_t at = line.find("range pass ");
    if (at != std::string::npos)
      r.rangePass = std::atof(line.c_str() + at + 11);
  }
  if (!fits.empty())
  {
    std::sort(fits.begin(), fits.end());
    r.medianFit = fits[fits.size() / 2];
    r.maxFit = fits.back();
  }
  r.ok = r.ok && static_cast<int>(fits.size()) == k;
  return r;
}

} // namespace

int main(int argc, char** argv)
{
  Options o;
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    const bool has = i + 1 < argc;
    if (a == "--size" && has)
      o.size = std::atoi(argv[++i]);
    else if (a == "--type" && has)
      o.type = argv[++i];
    else if (a == "--pieces" && has)
    {
      o.pieces.clear();
      std::istringstream s(argv[++i]);
      for (int k; s >> k;)
        o.pieces.push_back(k);
    }
    else if (a == "--node-rms" && has)
      o.nodeRms = argv[++i];
    else if (a == "--memory" && has)
      o.memory = argv[++i];
    else if (a == "--max-levels" && has)
      o.maxLevels = std::atoi(argv[++i]);
    else if (a == "--threads" && has)
      o.threads = std::atoi(argv[++i]);
    else if (a == "--dir" && has)
      o.dir = argv[++i];
    else if (a == "--rbf" && has)
      o.tool = argv[++i];
    else
    {
      std::fprintf(stderr, "StreamingBenchmark: unknown or incomplete option '%s'\n", a.c_str());
      return 2;
    }
  }
  if (o.size < 8 || o.pieces.empty() || (o.type != "uint8" && o.type != "uint16"))
  {
    std::fprintf(stderr, "StreamingBenchmark: need --size >= 8, --pieces K..., uint8|uint16\n");
    return 2;
  }
  struct stat st;
  if (stat(o.tool.c_str(), &st) != 0)
  {
    std::printf("StreamingBenchmark: skipped (no rbf tool at %s)\n", o.tool.c_str());
    return 0;
  }
  const std::string raw = o.dir + "/streaming_" + std::to_string(o.size) + "_" + o.type + ".raw";
  const double volumeMB = std::pow(double(o.size), 3) * (o.type == "uint16" ? 2 : 1) / 1048576.0;
  std::printf("volume: %d^3 %s (%.0f MiB), node RMS %s %%, memory %s, max levels %s, threads %s\n",
    o.size, o.type.c_str(), volumeMB, o.nodeRms.c_str(), o.memory.c_str(),
    o.maxLevels > 0 ? std::to_string(o.maxLevels).c_str() : "all",
    o.threads > 0 ? std::to_string(o.threads).c_str() : "all");
  if (!writeVolume(o, raw))
  {
    std::fprintf(stderr, "StreamingBenchmark: cannot write %s\n", raw.c_str());
    return 1;
  }
  std::vector<Run> runs;
  for (int k : o.pieces)
  {
    runs.push_back(runOnce(o, raw, k));
    std::fflush(stdout);
  }
  std::remove(raw.c_str());
  std::printf(
    "\n| K | wall s | CPU s | range pass s | fit per piece s (median / max) | RBFs | peak RSS MiB | "
    "peak / volume | peak / K=%d |\n|---|---|---|---|---|---|---|---|---|\n",
    runs[0].pieces);
  for (const Run& r : runs)
  {
    if (!r.ok)
    {
      std::printf(
        "| %d | failed (see %s/streaming_k%d.log) |\n", r.pieces, o.dir.c_str(), r.pieces);
      continue;
    }
    std::printf("| %d | %.1f | %.1f | %.1f | %.1f / %.1f | %lld | %.0f | %.2f | %.2f |\n",
      r.pieces, r.wall, r.cpu, r.rangePass, r.medianFit, r.maxFit, r.rbfs, r.peakMB, r.peakMB / volumeMB,
      r.peakMB / runs[0].peakMB);
  }
  return 0;
}
