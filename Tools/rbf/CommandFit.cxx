// SPDX-License-Identifier: BSD-3-Clause
// rbf fit INPUT -o OUT.rbf: fit a volume read with VTK's readers and write the octree.
#include "Command.h"

#include "rbf/Blend.h"
#include "rbf/Bounds.h"
#include "rbf/FileFormat.h"
#include "rbf/Fit.h"
#include "RBFImageInput.h"
#include "vtkRBFOctreeFitter.h"
#include "vtkRBFParallelOctreeWriter.h"

#include <vtkAlgorithm.h>
#include <vtkCallbackCommand.h>
#include <vtkCommand.h>
#include <vtkExtentTranslator.h>
#include <vtkInformation.h>
#include <vtkStreamingDemandDrivenPipeline.h>
#include <vtkDICOMImageReader.h>
#include <vtkDataArray.h>
#include <vtkDoubleArray.h>
#include <vtkImageData.h>
#include <vtkImageReader2.h>
#include <vtkMetaImageReader.h>
#include <vtkNew.h>
#include <vtkNrrdReader.h>
#include <vtkPointData.h>
#include <vtkSmartPointer.h>
#include <vtkStructuredPointsReader.h>
#include <vtkXMLImageDataReader.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include <atomic>
#include <cctype>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <dirent.h>
#include <string>
#include <sys/stat.h>

namespace
{

std::atomic<bool> interrupted(false);
void onSigint(int) { interrupted = true; }

void usage()
{
  std::fprintf(stderr,
    "usage: rbf fit INPUT -o OUT.rbf [options]\n"
    "       rbf fit INPUT -o OUT.prbf --pieces K [options]\n"
    "  Fit a volume with an octree of anisotropic Gaussian RBFs (Juba & Varshney 2007).\n"
    "  INPUT: .vti, .mha/.mhd, .nrrd/.nhdr, .vtk (structured points), a DICOM directory,\n"
    "         or raw samples with --dims and --type.\n"
    "  Error thresholds are percentages of the input's value range ('2' or '2%%'):\n"
    "  --rms X          RMS of the whole volume at most X (default 2%%): bisects a per-node\n"
    "                   squared-error threshold over complete fits, keeping the fit with the\n"
    "                   fewest RBFs that meets X\n"
    "  --node-rms X     the paper's rule: subdivide nodes whose own RMS is above X\n"
    "  --max-error X    max |error| at every input sample at most X (refits tighter if\n"
    "                   blending breaks it; an error if even full resolution cannot)\n"
    "  --max-levels N   at most N octree levels (default: down to the full resolution)\n"
    "  --width mle|iterative|isotropic   width selection (default mle)\n"
    "  --constant zero|min|mean          initial constant term (default zero)\n"
    "  --blend 1|4|8    reconstruction the error is measured with (default 8)\n"
    "  --encoding compact|paper32   nodes of the file: compact 12-byte nodes (format\n"
    "                   version 2; the fit's values are put on their lattice, so the\n"
    "                   reported errors are the file's) or the paper's 32-byte node\n"
    "                   (version 1) (default compact)\n"
    "  --skip-grid-depth D   store the renderers' skip grid of depth D (0-8) in the file,\n"
    "                   made after the fit, so renderers load it instead of making it\n"
    "                   (default 6, the renderers' default; 0: none)\n"
    "  --refit N        N conjugate-gradient iterations of the joint least-squares refit\n"
    "                   of all weights after each fit's structure is fixed (0: off;\n"
    "                   default 0; blend 1 or 8; with --pieces each piece is refitted)\n"
    "  --threads N      OpenMP threads (default all; the output is the same for any N)\n"
    "  --memory auto|low|recon   error passes without (low) or with (recon) a float copy\n"
    "                   of the volume; same octree, low ~2x the time (default auto: low for\n"
    "                   8/16-bit volumes of 2^26 samples or more)\n"
    "  --pieces K       fit K pieces one after the other (peak memory about 1/K of the\n"
    "                   volume plus the octree; .vti and raw input read only each piece)\n"
    "                   and write OUT as a parallel octree: an index (use .prbf) plus one\n"
    "                   .rbf per piece\n"
    "  --array NAME     point array to fit (default: the active scalars, else the first)\n"
    "  --component K    component of the array (default 0)\n"
    "  raw input: --dims X Y Z --type int8|uint8|int16|uint16|int32|uint32|float32|float64\n"
    "             [--spacing X Y Z] [--origin X Y Z] [--header BYTES] [--big-endian]\n");
}

bool parsePercent(const char* s, double& fraction)
{
  char* end = nullptr;
  double v = std::strtod(s, &end);
  if (end == s || !(v >= 0) || !std::isfinite(v))
    return false;
  if (*end == '%')
    ++end;
  if (*end)
    return false;
  fraction = v / 100.0;
  return true;
}

bool endsWith(const std::string& s, const char* suffix)
{
  size_t n = std::strlen(suffix);
  if (s.size() < n)
    return false;
  for (size_t i = 0; i < n; ++i)
    if (std::tolower(static_cast<unsigned char>(s[s.size() - n + i])) != suffix[i])
      return false;
  return true;
}

uint64_t pathBytes(const std::string& path)
{
  struct stat st;
  if (stat(path.c_str(), &st) != 0)
    return 0;
  if (!S_ISDIR(st.st_mode))
    return static_cast<uint64_t>(st.st_size);
  uint64_t total = 0;
  if (DIR* d = opendir(path.c_str()))
  {
    while (dirent* e = readdir(d))
    {
      std::string p = path + "/" + e->d_name;
      struct stat s2;
      if (e->d_name[0] != '.' && stat(p.c_str(), &s2) == 0 && S_ISREG(s2.st_mode))
        total += static_cast<uint64_t>(s2.st_size);
    }
    closedir(d);
  }
  return total;
}

std::string human(double bytes)
{
  char b[32];
  if (bytes >= 1024.0 * 1024 * 1024)
    std::snprintf(b, sizeof(b), "%.2f GB", bytes / (1024.0 * 1024 * 1024));
  else if (bytes >= 1024.0 * 1024)
    std::snprintf(b, sizeof(b), "%.1f MB", bytes / (1024.0 * 1024));
  else
    std::snprintf(b, sizeof(b), "%.1f KB", bytes / 1024.0);
  return b;
}

/// Everything the command line sets.
struct FitOptions
{
  std::string input, output, arrayName, rawType;
  rbf::FitParameters p;
  int threads = 0, component = 0, header = 0;
  rbf::FitControl::Memory memory = rbf::FitControl::Memory::Auto;
  int rawDims[3] = { 0, 0, 0 };
  double rawSpacing[3] = { 1, 1, 1 }, rawOrigin[3] = { 0, 0, 0 };
  bool bigEndian = false;
  int modes = 0;
  int pieces = 0; // --pieces K: stream K pieces into a parallel octree (0: one .rbf)
  int skipGridDepth = rbf::preferredSkipGridDepth; // --skip-grid-depth D (0: none)
  FitOptions()
  {
    p.thresholdMode = rbf::ThresholdMode::GlobalRMS;
    p.threshold = 0.02;
  }
};

/// Outcome of parsing one option: not this group's, parsed, or exit with rc.
constexpr int NotMine = -2, Parsed = -1;

/// Options of the fit itself (argv[i] is the option; i moves past its values).
int parseFitOption(FitOptions& o, int argc, char** argv, int& i)
{
  const std::string a = argv[i];
  auto need = [&](int n) {
    if (i + n >= argc)
    {
      std::fprintf(stderr, "rbf fit: %s needs %d value(s)\n", a.c_str(), n);
      return false;
    }
    return true;
  };
  auto bad = [&](const char* what) {
    std::fprintf(stderr, "rbf fit: bad value '%s' for %s\n", what, a.c_str());
    return 2;
  };
  rbf::FitParameters& p = o.p;
  if (a == "--rms" || a == "--node-rms" || a == "--max-error")
  {
    if (!need(1))
      return 2;
    if (!parsePercent(argv[++i], p.threshold) || p.threshold > 1.0)
      return bad(argv[i]);
    p.thresholdMode = a == "--rms" ? rbf::ThresholdMode::GlobalRMS
      : a == "--node-rms"          ? rbf::ThresholdMode::NodeRMS
                                   : rbf::ThresholdMode::MaxAbsolute;
    ++o.modes;
  }
  else if (a == "--refit")
  {
    if (!need(1))
      return 2;
    char* end = nullptr;
    const long n = std::strtol(argv[++i], &end, 10);
    if (!end || *end || n < 0 || n > 10000)
      return bad(argv[i]);
    p.refitIterations = static_cast<uint32_t>(n);
  }
  else if (a == "--max-levels")
  {
    if (!need(1))
      return 2;
    int n = std::atoi(argv[++i]);
    if (n < 1 || n > rbf::MaxLevels)
      return bad(argv[i]);
    p.maxLevels = static_cast<uint32_t>(n);
  }
  else if (a == "--width")
  {
    if (!need(1))
      return 2;
    std::string w = argv[++i];
    if (w == "mle")
      p.widthMethod = rbf::WidthMethod::MLE;
    else if (w == "iterative")
      p.widthMethod = rbf::WidthMethod::Iterative;
    else if (w == "isotropic")
      p.widthMethod = rbf::WidthMethod::Isotropic;
    else
      return bad(argv[i]);
  }
  else if (a == "--skip-grid-depth")
  {
    if (!need(1))
      return 2;
    char* end = nullptr;
    const long d = std::strtol(argv[++i], &end, 10);
    if (!end || *end || d < 0 || d > 8)
      return bad(argv[i]);
    o.skipGridDepth = static_cast<int>(d);
  }
  else if (a == "--encoding")
  {
    if (!need(1))
      return 2;
    std::string w = argv[++i];
    if (w == "compact")
      p.encoding = rbf::NodeEncoding::Compact;
    else if (w == "paper32")
      p.encoding = rbf::NodeEncoding::Paper32;
    else
      return bad(argv[i]);
  }
  else if (a == "--constant")
  {
    if (!need(1))
      return 2;
    std::string w = argv[++i];
    if (w == "zero")
      p.constantMode = rbf::ConstantMode::Zero;
    else if (w == "min")
      p.constantMode = rbf::ConstantMode::Minimum;
    else if (w == "mean")
      p.constantMode = rbf::ConstantMode::Mean;
    else
      return bad(argv[i]);
  }
  else if (a == "--blend")
  {
    if (!need(1))
      return 2;
    rbf::Blend b;
    if (!rbf::blendFromInt(std::atoi(argv[++i]), &b))
    {
      std::fprintf(stderr, "rbf fit: --blend must be 1, 4 or 8 (got '%s')\n", argv[i]);
      return 2;
    }
    p.blend = static_cast<uint32_t>(b);
  }
  else if (a == "--memory")
  {
    if (!need(1))
      return 2;
    std::string m = argv[++i];
    if (m == "auto")
      o.memory = rbf::FitControl::Memory::Auto;
    else if (m == "low")
      o.memory = rbf::FitControl::Memory::Low;
    else if (m == "recon")
      o.memory = rbf::FitControl::Memory::Reconstruction;
    else
      return bad(argv[i]);
  }
  else if (a == "--pieces")
  {
    if (!need(1))
      return 2;
    o.pieces = std::atoi(argv[++i]);
    if (o.pieces < 1 || o.pieces > 65536)
      return bad(argv[i]);
  }
  else if (a == "--threads")
  {
    if (!need(1))
      return 2;
    o.threads = std::atoi(argv[++i]);
    if (o.threads < 1)
      return bad(argv[i]);
  }
  else
    return NotMine;
  return Parsed;
}

/// Options of the input (argv[i] is the option; i moves past its values).
int parseInputOption(FitOptions& o, int argc, char** argv, int& i)
{
  const std::string a = argv[i];
  auto need = [&](int n) {
    if (i + n >= argc)
    {
      std::fprintf(stderr, "rbf fit: %s needs %d value(s)\n", a.c_str(), n);
      return false;
    }
    return true;
  };
  auto bad = [&](const char* what) {
    std::fprintf(stderr, "rbf fit: bad value '%s' for %s\n", what, a.c_str());
    return 2;
  };
  if (a == "-o" || a == "--output")
  {
    if (!need(1))
      return 2;
    o.output = argv[++i];
  }
  else if (a == "--array")
  {
    if (!need(1))
      return 2;
    o.arrayName = argv[++i];
  }
  else if (a == "--component")
  {
    if (!need(1))
      return 2;
    o.component = std::atoi(argv[++i]);
    if (o.component < 0)
      return bad(argv[i]);
  }
  else if (a == "--dims" || a == "--spacing" || a == "--origin")
  {
    if (!need(3))
      return 2;
    for (int k = 0; k < 3; ++k)
    {
      const char* s = argv[++i];
      char* end = nullptr;
      double v = std::strtod(s, &end);
      if (end == s || *end || !std::isfinite(v))
        return bad(s);
      if (a == "--dims")
      {
        if (v < 1 || v > (1 << 24) || v != std::floor(v))
          return bad(s);
        o.rawDims[k] = static_cast<int>(v);
      }
      else if (a == "--spacing")
      {
        if (v == 0)
          return bad(s);
        o.rawSpacing[k] = v;
      }
      else
        o.rawOrigin[k] = v;
    }
  }
  else if (a == "--type")
  {
    if (!need(1))
      return 2;
    o.rawType = argv[++i];
  }
  else if (a == "--header")
  {
    if (!need(1))
      return 2;
    o.header = std::atoi(argv[++i]);
    if (o.header < 0)
      return bad(argv[i]);
  }
  else if (a == "--big-endian")
    o.bigEndian = true;
  else
    return NotMine;
  return Parsed;
}

/// The command line into o; Parsed to go on, else the exit code.
int parseOptions(int argc, char** argv, FitOptions& o)
{
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    if (a == "-h" || a == "--help")
    {
      usage();
      return 0;
    }
    int rc = parseInputOption(o, argc, argv, i);
    if (rc == NotMine)
      rc = parseFitOption(o, argc, argv, i);
    if (rc >= 0)
      return rc;
    if (rc == Parsed)
      continue;
    if (!a.empty() && a[0] == '-')
    {
      std::fprintf(stderr, "rbf fit: unknown option '%s'\n", a.c_str());
      usage();
      return 2;
    }
    else if (o.input.empty())
      o.input = a;
    else
    {
      std::fprintf(stderr, "rbf fit: unexpected argument '%s'\n", a.c_str());
      return 2;
    }
  }
  if (o.input.empty() || o.output.empty())
  {
    usage();
    return 2;
  }
  if (o.modes > 1)
  {
    std::fprintf(stderr, "rbf fit: give one of --rms, --node-rms, --max-error\n");
    return 2;
  }
  return Parsed;
}

/// The raw-samples reader (--dims, --type); null with rc set on bad options or a short file.
vtkSmartPointer<vtkAlgorithm> rawReader(const FitOptions& o, const struct stat& st, int& rc)
{
  if (o.rawDims[0] < 1 || o.rawType.empty())
  {
    std::fprintf(stderr, "rbf fit: raw input needs --dims X Y Z and --type\n");
    rc = 2;
    return nullptr;
  }
  vtkNew<vtkImageReader2> r;
  const std::string& rawType = o.rawType;
  int t = rawType == "int8" ? VTK_SIGNED_CHAR : rawType == "uint8" ? VTK_UNSIGNED_CHAR
    : rawType == "int16" ? VTK_SHORT : rawType == "uint16" ? VTK_UNSIGNED_SHORT
    : rawType == "int32" ? VTK_INT : rawType == "uint32" ? VTK_UNSIGNED_INT
    : rawType == "float32" ? VTK_FLOAT : rawType == "float64" ? VTK_DOUBLE : -1;
  if (t < 0)
  {
    std::fprintf(stderr, "rbf fit: unknown --type '%s'\n", rawType.c_str());
    rc = 2;
    return nullptr;
  }
  const uint64_t expect = static_cast<uint64_t>(o.rawDims[0]) * o.rawDims[1] * o.rawDims[2] *
      static_cast<uint64_t>(t == VTK_DOUBLE ? 8 : (t == VTK_FLOAT || t == VTK_INT || t == VTK_UNSIGNED_INT) ? 4
        : (t == VTK_SHORT || t == VTK_UNSIGNED_SHORT) ? 2 : 1) + static_cast<uint64_t>(o.header);
  if (static_cast<uint64_t>(st.st_size) < expect)
  {
    std::fprintf(stderr, "rbf fit: '%s' has %llu bytes, the raw dims/type need %llu\n",
      o.input.c_str(), static_cast<unsigned long long>(st.st_size), static_cast<unsigned long long>(expect));
    rc = 1;
    return nullptr;
  }
  r->SetFileName(o.input.c_str());
  r->SetFileDimensionality(3);
  r->SetDataScalarType(t);
  r->SetDataExtent(0, o.rawDims[0] - 1, 0, o.rawDims[1] - 1, 0, o.rawDims[2] - 1);
  r->SetDataSpacing(o.rawSpacing);
  r->SetDataOrigin(o.rawOrigin);
  r->SetHeaderSize(static_cast<unsigned long>(o.header));
  r->FileLowerLeftOn(); // x fastest, then y, then z, no row flip
  if (o.bigEndian)
    r->SetDataByteOrderToBigEndian();
  else
    r->SetDataByteOrderToLittleEndian();
  return r;
}

/// VTK's reader for the input; null with rc set when there is none.
vtkSmartPointer<vtkAlgorithm> makeReader(const FitOptions& o, int& rc)
{
  const std::string& input = o.input;
  struct stat st;
  if (stat(input.c_str(), &st) != 0)
  {
    std::fprintf(stderr, "rbf fit: cannot read '%s'\n", input.c_str());
    rc = 1;
    return nullptr;
  }
  if (o.rawDims[0] > 0 || !o.rawType.empty())
    return rawReader(o, st, rc);
  if (S_ISDIR(st.st_mode))
  {
    vtkNew<vtkDICOMImageReader> r;
    r->SetDirectoryName(input.c_str());
    return r;
  }
  if (endsWith(input, ".vti"))
  {
    vtkNew<vtkXMLImageDataReader> r;
    r->SetFileName(input.c_str());
    return r;
  }
  if (endsWith(input, ".mha") || endsWith(input, ".mhd"))
  {
    vtkNew<vtkMetaImageReader> r;
    r->SetFileName(input.c_str());
    return r;
  }
  if (endsWith(input, ".nrrd") || endsWith(input, ".nhdr"))
  {
    vtkNew<vtkNrrdReader> r;
    r->SetFileName(input.c_str());
    return r;
  }
  if (endsWith(input, ".vtk"))
  {
    vtkNew<vtkStructuredPointsReader> r;
    r->SetFileName(input.c_str());
    return r;
  }
  std::fprintf(stderr,
    "rbf fit: unknown input type '%s' (use .vti, .mha, .mhd, .nrrd, .nhdr, .vtk, a DICOM directory, or --dims/--type for raw)\n",
    input.c_str());
  rc = 2;
  return nullptr;
}

/// The point array to fit; null (after the message) when there is none.
vtkDataArray* selectArray(vtkImageData* img, const FitOptions& o)
{
  vtkDataArray* array = nullptr;
  if (!o.arrayName.empty())
  {
    array = img->GetPointData()->GetArray(o.arrayName.c_str());
    if (!array)
    {
      std::fprintf(stderr, "rbf fit: '%s' has no point array '%s'\n", o.input.c_str(), o.arrayName.c_str());
      return nullptr;
    }
  }
  else
  {
    array = img->GetPointData()->GetScalars();
    if (!array && img->GetPointData()->GetNumberOfArrays() > 0)
      array = img->GetPointData()->GetArray(0);
    if (!array)
    {
      std::fprintf(stderr, "rbf fit: '%s' has no point data\n", o.input.c_str());
      return nullptr;
    }
  }
  if (o.component >= array->GetNumberOfComponents())
  {
    std::fprintf(stderr, "rbf fit: component %d requested, the array has %d\n", o.component,
      array->GetNumberOfComponents());
    return nullptr;
  }
  return array;
}

/// The one-line summary of a written fit.
void printReport(const FitOptions& o, const rbf::FitInput& in, double dataBytes,
  const rbf::Octree& tree, const rbf::FitReport& rep)
{
  const char* widths[] = { "MLE", "iterative", "isotropic" };
  std::printf("%s | %dx%dx%d | data %s | file %s | %s widths, blend %u | fit %.2f s (%d fit%s) | "
              "%llu RBFs, %d levels | .rbf %s | RMS %.3f%% | max %.3f%%\n",
    o.input.c_str(), in.dims[0], in.dims[1], in.dims[2], human(dataBytes).c_str(),
    human(static_cast<double>(pathBytes(o.input))).c_str(), widths[static_cast<int>(o.p.widthMethod)],
    o.p.blend, rep.seconds, rep.passes, rep.passes == 1 ? "" : "s",
    static_cast<unsigned long long>(rep.rbfs), rep.levels,
    human(static_cast<double>(rbf::fileSizeFor(tree) + tree.skipGridSection.size())).c_str(),
    tree.info.results.rmsPercent,
    tree.info.results.maxPercent);
  if (o.p.refitIterations > 0)
    std::printf("refit: %d iterations, %s, %s\n", rep.refitIterations,
      rep.refitKept ? "kept" : "not kept (no lower error)",
      human(static_cast<double>(rep.refitBytes)).c_str());
}

/// The skip grid for the file (--skip-grid-depth), with progress; false when interrupted.
bool makeSkipGrid(const FitOptions& o, rbf::Octree& tree, double& seconds)
{
  const int depth = rbf::skipGridDepthFor(tree, o.skipGridDepth);
  if (o.skipGridDepth < 1 || depth < 1)
    return true;
  const auto t0 = std::chrono::steady_clock::now();
  rbf::BoundsControl control;
  control.progress = [](double f) {
    rbf::tool::progressLine("skip grid", f);
    return interrupted != 0;
  };
  std::signal(SIGINT, onSigint);
#ifdef _OPENMP
  if (o.threads > 0)
    omp_set_num_threads(o.threads);
#endif
  const bool made = rbf::computeSkipGrid(tree, depth, control);
  rbf::tool::progressDone();
  std::signal(SIGINT, SIG_DFL);
  if (!made)
  {
    std::fprintf(stderr, "rbf fit: interrupted, nothing written\n");
    return false;
  }
  std::string err;
  if (!rbf::packSkipGrid(tree, &err))
  {
    std::fprintf(stderr, "rbf fit: note: skip grid not stored (%s)\n", err.c_str());
    tree.skipGrid.clear();
    tree.skipGridDepth = -1;
  }
  seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return true;
}

/**
 * --pieces K: the reader streams piece after piece into vtkRBFOctreeFitter, whose output
 * vtkRBFParallelOctreeWriter writes (index + K .rbf files). A first pass over the pieces
 * takes the value range of the whole volume, so every piece fits to the same absolute
 * target (the fitter's ReferenceRange), as one fit of the whole volume would.
 */
int fitPieces(const FitOptions& o, vtkAlgorithm* reader)
{
  reader->UpdateInformation();
  vtkInformation* info = reader->GetOutputInformation(0);
  int whole[6];
  info->Get(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), whole);
  double range[2] = { VTK_DOUBLE_MAX, -VTK_DOUBLE_MAX };
  std::string arrayName;
  const auto t0 = std::chrono::steady_clock::now();
  for (int p = 0; p < o.pieces; ++p)
  {
    int ext[6];
    if (!vtkRBFOctreeFitter::PieceExtent(whole, p, o.pieces, vtkExtentTranslator::BLOCK_MODE, ext))
      continue;
    reader->UpdateExtent(ext);
    vtkImageData* img = vtkImageData::SafeDownCast(reader->GetOutputDataObject(0));
    vtkDataArray* array = img && img->GetNumberOfPoints() > 0 ? selectArray(img, o) : nullptr;
    if (!array)
    {
      std::fprintf(stderr, "rbf fit: could not read piece %d of '%s'\n", p, o.input.c_str());
      return 1;
    }
    double r[2];
    array->GetRange(r, o.component);
    range[0] = std::min(range[0], r[0]);
    range[1] = std::max(range[1], r[1]);
    if (arrayName.empty() && array->GetName())
      arrayName = array->GetName();
  }
  const double rangeSeconds =
    std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  vtkNew<vtkRBFOctreeFitter> fitter;
  fitter->SetInputConnection(reader->GetOutputPort());
  if (!arrayName.empty())
    fitter->SetInputArrayToProcess(
      0, 0, 0, vtkDataObject::FIELD_ASSOCIATION_POINTS, arrayName.c_str());
  fitter->SetThresholdMode(static_cast<int>(o.p.thresholdMode));
  fitter->SetThreshold(o.p.threshold);
  fitter->SetWidthMethod(static_cast<int>(o.p.widthMethod));
  fitter->SetConstantMode(static_cast<int>(o.p.constantMode));
  fitter->SetNodeEncoding(o.p.encoding == rbf::NodeEncoding::Compact
      ? vtkRBFOctreeFitter::ENCODING_COMPACT
      : vtkRBFOctreeFitter::ENCODING_PAPER32);
  fitter->SetBlend(static_cast<int>(o.p.blend));
  fitter->SetMaximumLevels(static_cast<int>(o.p.maxLevels));
  fitter->SetComponent(o.component);
  fitter->SetNumberOfThreads(o.threads);
  fitter->SetSkipGridDepth(o.skipGridDepth);
  fitter->SetRefitIterations(static_cast<int>(o.p.refitIterations));
  fitter->SetMemoryMode(o.memory == rbf::FitControl::Memory::Low ? vtkRBFOctreeFitter::MEMORY_LOW
      : o.memory == rbf::FitControl::Memory::Reconstruction
      ? vtkRBFOctreeFitter::MEMORY_RECONSTRUCTION
      : vtkRBFOctreeFitter::MEMORY_AUTO);
  fitter->SetReferenceRange(range[0], range[1]);
  // One line per piece (fit time, size, error), and Ctrl-C aborts the piece being fitted.
  vtkNew<vtkCallbackCommand> progress;
  progress->SetCallback([](vtkObject* caller, unsigned long, void*, void* data) {
    auto* f = static_cast<vtkRBFOctreeFitter*>(caller);
    rbf::tool::progressLine("fit piece", *static_cast<double*>(data));
    if (interrupted)
      f->SetAbortExecute(1);
  });
  fitter->AddObserver(vtkCommand::ProgressEvent, progress);
  vtkNew<vtkCallbackCommand> done;
  int piece = 0;
  done->SetClientData(&piece);
  done->SetCallback([](vtkObject* caller, unsigned long, void* client, void*) {
    auto* f = static_cast<vtkRBFOctreeFitter*>(caller);
    rbf::tool::progressDone();
    std::printf("piece %d: fit %.2f s, %lld RBFs, %d levels, RMS %.3f%% of its range\n",
      (*static_cast<int*>(client))++, f->GetFitSeconds(),
      static_cast<long long>(f->GetNumberOfRBFs()), f->GetNumberOfLevels(),
      f->GetRMSErrorPercent());
    std::fflush(stdout);
  });
  fitter->AddObserver(vtkCommand::EndEvent, done);
  vtkNew<vtkRBFParallelOctreeWriter> writer;
  writer->SetInputConnection(fitter->GetOutputPort());
  writer->SetFileName(o.output.c_str());
  writer->SetNumberOfStreamingPieces(o.pieces);
  std::signal(SIGINT, onSigint);
  const int ok = writer->Write();
  std::signal(SIGINT, SIG_DFL);
  if (!ok || interrupted)
  {
    std::fprintf(stderr, "rbf fit: %s\n",
      interrupted ? "interrupted, no index written" : "the parallel octree was not written");
    return interrupted ? 130 : 1;
  }
  const double seconds =
    std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%s | %d x %d x %d | %d pieces (%d written) | range pass %.2f s | total %.2f s | "
              "index %s\n",
    o.input.c_str(), whole[1] - whole[0] + 1, whole[3] - whole[2] + 1, whole[5] - whole[4] + 1,
    o.pieces, writer->GetNumberOfPiecesWritten(), rangeSeconds, seconds, o.output.c_str());
  return 0;
}

int fitMain(int argc, char** argv)
{
  FitOptions o;
  int rc = parseOptions(argc, argv, o);
  if (rc != Parsed)
    return rc;
  // Read with VTK's readers.
  vtkSmartPointer<vtkAlgorithm> reader = makeReader(o, rc);
  if (!reader)
    return rc;
  if (o.pieces > 0)
    return fitPieces(o, reader);
  reader->Update();
  vtkImageData* img = vtkImageData::SafeDownCast(reader->GetOutputDataObject(0));
  if (reader->GetErrorCode() != 0 || !img || img->GetNumberOfPoints() < 1)
  {
    std::fprintf(stderr, "rbf fit: could not read a volume from '%s'\n", o.input.c_str());
    return 1;
  }
  vtkDataArray* array = selectArray(img, o);
  if (!array)
    return 1;
  rbfvtk::ImageInput imageInput;
  std::string inputErr;
  if (!imageInput.Set(img, array, o.component, &inputErr))
  {
    std::fprintf(stderr, "rbf fit: '%s': %s\n", o.input.c_str(), inputErr.c_str());
    return 1;
  }
  const rbf::FitInput& in = imageInput.Get();
  const double dataBytes =
    static_cast<double>(in.dims[0]) * in.dims[1] * in.dims[2] * array->GetDataTypeSize();

  std::signal(SIGINT, onSigint);
  rbf::FitControl control;
  control.threads = o.threads;
  control.memory = o.memory;
  control.abort = &interrupted;
  control.progress = [](double f, const char* phase) { rbf::tool::progressLine(phase, f); };
  rbf::Octree tree;
  rbf::FitReport rep;
  std::string err;
  const bool ok = rbf::fitOctree(in, o.p, tree, &err, control, &rep);
  rbf::tool::progressDone();
  std::signal(SIGINT, SIG_DFL);
  if (!ok)
  {
    std::fprintf(stderr, "rbf fit: %s\n", interrupted ? "interrupted, nothing written" : err.c_str());
    return interrupted ? 130 : 1;
  }
  if (o.p.thresholdMode == rbf::ThresholdMode::GlobalRMS &&
    tree.info.results.rmsPercent > 100.0 * o.p.threshold)
    std::fprintf(stderr, "rbf fit: note: the RMS target %.3g%% is not reachable; wrote the most refined fit\n",
      100.0 * o.p.threshold);
  double gridSeconds = 0.0;
  if (!makeSkipGrid(o, tree, gridSeconds))
    return 130;
  if (!rbf::writeOctree(tree, o.output, &err))
  {
    std::fprintf(stderr, "rbf fit: cannot write '%s': %s\n", o.output.c_str(), err.c_str());
    return 1;
  }
  printReport(o, in, dataBytes, tree, rep);
  if (rbf::hasSkipGrid(tree))
    std::printf("skip grid: depth %d, made in %.2f s, stored in %s (%.1f%% of the node bytes)\n",
      tree.skipGridDepth, gridSeconds,
      human(static_cast<double>(tree.skipGridSection.size())).c_str(),
      100.0 * static_cast<double>(tree.skipGridSection.size()) /
        static_cast<double>(rbf::fileSizeFor(tree)));
  return 0;
}

rbf::tool::Registration reg("fit", "fit a volume with an RBF octree and write .rbf", &fitMain);

} // namespace
