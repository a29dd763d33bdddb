// SPDX-License-Identifier: BSD-3-Clause
// rbf sample FILE.rbf -o OUT.vti [--dims X Y Z] [--blend 1|4|8] [--max-level L]:
// evaluate the octree on a grid (vtkRBFOctreeSampler) and write VTK XML image data.
#include "Command.h"

#include "rbf/Blend.h"
#include "vtkCommand.h"
#include "vtkDataArray.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkPointData.h"
#include "vtkRBFOctreeReader.h"
#include "vtkRBFOctreeSampler.h"
#include "vtkXMLImageDataWriter.h"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <sys/stat.h>
#include <unistd.h>
#include <vector>

namespace
{

void usage()
{
  std::fprintf(stderr,
    "usage: rbf sample FILE.rbf -o OUT.vti [--dims X Y Z] [--blend 1|4|8] [--max-level L]\n"
    "  Evaluate the RBF octree on a grid and write VTK XML image data (array \"scalars\").\n"
    "  --dims X Y Z   output samples per axis over the source's bounds (default: the source's)\n"
    "  --blend B      1-, 4- or 8-sample blending across cells (default 8)\n"
    "  --max-level L  deepest level used, 0 = root only (default: all); only the first L+1\n"
    "                 levels are read from the file\n");
}

// Collects the pipeline's error messages so the tool prints them once, as its own.
class Errors : public vtkCommand
{
public:
  static Errors* New() { return new Errors; }
  void Execute(vtkObject*, unsigned long, void* data) override
  {
    std::string m = data ? static_cast<const char*>(data) : "";
    size_t p = m.find("): ");
    m = p == std::string::npos ? m : m.substr(p + 3);
    while (!m.empty() && (m.back() == '\n' || m.back() == ' '))
      m.pop_back();
    if (!this->Text.empty())
      this->Text += "\n";
    this->Text += m;
  }
  std::string Text;
};

class Progress : public vtkCommand
{
public:
  static Progress* New() { return new Progress; }
  void Execute(vtkObject*, unsigned long, void* data) override
  {
    rbf::tool::progressLine("sampling", *static_cast<double*>(data));
  }
};

bool parseInt(const char* s, long lo, long hi, int& out)
{
  if (!s || !*s)
    return false;
  char* end = nullptr;
  errno = 0;
  long v = std::strtol(s, &end, 10);
  if (errno || *end || v < lo || v > hi)
    return false;
  out = static_cast<int>(v);
  return true;
}

struct SampleOptions
{
  const char* input = nullptr;
  const char* output = nullptr;
  int dims[3] = { 0, 0, 0 };
  int blend = rbf::blendToInt(rbf::kDefaultBlend);
  int maxLevel = -1;
};

/// The command line into o: -1 to go on, else the exit code (help, or a bad option).
int parseOptions(int argc, char** argv, SampleOptions& o)
{
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    if (a == "-h" || a == "--help")
    {
      usage();
      return 0;
    }
    else if (a == "-o" || a == "--output")
    {
      if (i + 1 >= argc)
      {
        std::fprintf(stderr, "rbf sample: %s needs a file name\n", a.c_str());
        return 2;
      }
      o.output = argv[++i];
    }
    else if (a == "--dims")
    {
      for (int k = 0; k < 3; ++k)
        if (i + 1 >= argc || !parseInt(argv[++i], 1, 1 << 16, o.dims[k]))
        {
          std::fprintf(stderr, "rbf sample: --dims needs three integers in [1, 65536]\n");
          return 2;
        }
    }
    else if (a == "--blend")
    {
      if (i + 1 >= argc || !parseInt(argv[++i], 1, 8, o.blend) ||
        !rbf::blendFromInt(o.blend, nullptr))
      {
        std::fprintf(stderr, "rbf sample: --blend must be 1, 4 or 8\n");
        return 2;
      }
    }
    else if (a == "--max-level")
    {
      if (i + 1 >= argc || !parseInt(argv[++i], 0, 23, o.maxLevel))
      {
        std::fprintf(stderr, "rbf sample: --max-level must be an integer in [0, 23]\n");
        return 2;
      }
    }
    else if (!a.empty() && a[0] == '-')
    {
      std::fprintf(stderr, "rbf sample: unknown option '%s'\n", a.c_str());
      usage();
      return 2;
    }
    else if (!o.input)
      o.input = argv[i];
    else
    {
      std::fprintf(stderr, "rbf sample: unexpected argument '%s'\n", argv[i]);
      return 2;
    }
  }
  if (!o.input || !o.output)
  {
    std::fprintf(
      stderr, "rbf sample: %s\n", !o.input ? "no input file" : "no output file (-o OUT.vti)");
    usage();
    return 2;
  }
  const std::string out(o.output);
  if (out.size() < 4 || out.compare(out.size() - 4, 4, ".vti") != 0)
  {
    std::fprintf(stderr, "rbf sample: the output must be a .vti file (VTK XML image data)\n");
    return 2;
  }
  return -1;
}

/// Atomic output: VTK writes a temporary file in the target's folder, renamed on success.
bool writeImage(vtkImageData* img, const char* output, Errors* errors)
{
  std::string tmpl = std::string(output) + ".XXXXXX";
  std::vector<char> name(tmpl.begin(), tmpl.end());
  name.push_back('\0');
  int fd = mkstemp(name.data());
  if (fd < 0)
  {
    std::fprintf(stderr, "rbf sample: cannot create a file next to %s: %s\n", output, std::strerror(errno));
    return false;
  }
  (void)fchmod(fd, 0644); // mkstemp's 0600 would otherwise stay on the renamed result
  close(fd);
  const std::string tmp(name.data());
  vtkNew<vtkXMLImageDataWriter> writer;
  writer->AddObserver(vtkCommand::ErrorEvent, errors);
  writer->SetInputData(img);
  writer->SetFileName(tmp.c_str());
  // Inline binary, not appended: Debian 12's expat (2.5.0+deb12u*, with the backported
  // reparse deferral) breaks VTK < 9.3's XML readers on appended data, so appended files
  // do not read back on this platform (in ParaView 5.11 either); inline ones do.
  writer->SetDataModeToBinary();
  writer->SetCompressorTypeToZLib();
  if (writer->Write() != 1 || !errors->Text.empty())
  {
    unlink(tmp.c_str());
    std::fprintf(stderr, "rbf sample: cannot write %s: %s\n", output, errors->Text.c_str());
    return false;
  }
  if (rename(tmp.c_str(), output) != 0)
  {
    const int e = errno;
    unlink(tmp.c_str());
    std::fprintf(stderr, "rbf sample: cannot write %s: %s\n", output, std::strerror(e));
    return false;
  }
  return true;
}

int sampleMain(int argc, char** argv)
{
  SampleOptions o;
  const int parsed = parseOptions(argc, argv, o);
  if (parsed >= 0)
    return parsed;

  vtkNew<Errors> errors;
  vtkNew<vtkRBFOctreeReader> reader;
  reader->AddObserver(vtkCommand::ErrorEvent, errors);
  reader->SetFileName(o.input);
  if (o.maxLevel >= 0)
    reader->SetMaximumLevel(o.maxLevel + 1); // levels 0..L: the rest of the file is not read
  vtkNew<vtkRBFOctreeSampler> sampler;
  sampler->AddObserver(vtkCommand::ErrorEvent, errors);
  vtkNew<Progress> progress;
  sampler->AddObserver(vtkCommand::ProgressEvent, progress);
  sampler->SetInputConnection(reader->GetOutputPort());
  if (o.dims[0] > 0)
    sampler->SetDimensions(o.dims);
  sampler->SetBlend(o.blend);
  sampler->SetMaximumLevel(o.maxLevel);
  sampler->Update();
  rbf::tool::progressDone();
  vtkImageData* img = sampler->GetOutput();
  if (!errors->Text.empty() || !img || !img->GetPointData()->GetScalars())
  {
    std::fprintf(stderr, "rbf sample: %s\n",
      errors->Text.empty() ? "sampling produced no output" : errors->Text.c_str());
    return 1;
  }
  if (!writeImage(img, o.output, errors))
    return 1;
  int d[3];
  img->GetDimensions(d);
  double r[2];
  img->GetPointData()->GetScalars()->GetRange(r);
  std::printf("wrote %s: %d x %d x %d samples, blend %d, max level %s, range %.6g %.6g\n",
    o.output, d[0], d[1], d[2], o.blend,
    o.maxLevel < 0 ? "all" : std::to_string(o.maxLevel).c_str(), r[0], r[1]);
  return 0;
}

rbf::tool::Registration reg("sample", "evaluate a .rbf octree on a grid and write a .vti", &sampleMain);

} // namespace
