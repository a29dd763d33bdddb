// SPDX-License-Identifier: BSD-3-Clause
// `rbf render` end to end: a fitted synthetic volume written as .rbf, rendered with every
// preset, with a ParaView colour-map JSON and with a gradient opacity, checked by reading the
// PNG back (size, not blank, colour map changes the colours); bad input gives a non-zero exit
// with a message and leaves no output file.
#include "RBFImageInput.h"
#include "RenderTestUtil.h"

#include "rbf/FileFormat.h"

#include "vtkPNGReader.h"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sys/stat.h>
#include <unistd.h>

namespace
{
int run(const std::string& cmd)
{
  int rc = std::system((cmd + " 2>>rbf-render-test.log").c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : 128;
}

bool exists(const std::string& p)
{
  struct stat st;
  return stat(p.c_str(), &st) == 0;
}

// Mean of the RGB channels and the image size.
double meanOf(const std::string& png, int* w, int* h, double* red)
{
  vtkNew<vtkPNGReader> r;
  r->SetFileName(png.c_str());
  r->Update();
  int d[3];
  r->GetOutput()->GetDimensions(d);
  *w = d[0];
  *h = d[1];
  auto* a = vtkUnsignedCharArray::SafeDownCast(r->GetOutput()->GetPointData()->GetScalars());
  if (!a)
    return -1;
  double s = 0, sr = 0;
  int nc = a->GetNumberOfComponents();
  for (vtkIdType i = 0; i < a->GetNumberOfTuples(); ++i)
  {
    for (int c = 0; c < 3; ++c)
      s += a->GetValue(i * nc + c);
    sr += a->GetValue(i * nc);
  }
  *red = sr / a->GetNumberOfTuples();
  return s / (3.0 * a->GetNumberOfTuples());
}
} // namespace

int main(int argc, char* argv[])
{
  if (argc < 3)
  {
    std::fprintf(stderr, "usage: %s TMPDIR path/to/rbf\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1], tool = argv[2];
  if (chdir(dir.c_str()) != 0)
    return 2;
  auto raw = rbfrender::syntheticVolume();
  rbfvtk::ImageInput imageInput;
  std::string inputErr;
  if (!imageInput.Set(raw, nullptr, 0, &inputErr))
  {
    std::fprintf(stderr, "%s\n", inputErr.c_str());
    return 1;
  }
  const rbf::FitInput& in = imageInput.Get();
  rbf::Octree tree;
  std::string err;
  if (!rbf::fitOctree(in, rbf::FitParameters(), tree, &err) || !rbf::writeOctree(tree, "synthetic.rbf", &err))
  {
    std::fprintf(stderr, "%s\n", err.c_str());
    return 1;
  }
  int status = 0;
  auto check = [&](bool ok, const char* what) {
    std::printf("%s: %s\n", ok ? "ok  " : "FAIL", what);
    if (!ok)
      status = 1;
  };
  double means[4];
  const char* presets[4] = { "ct-skin", "ct-bone", "mri", "iso" };
  for (int i = 0; i < 4; ++i)
  {
    std::string out = std::string("out-") + presets[i] + ".png";
    std::remove(out.c_str());
    int rc = run(tool + " render synthetic.rbf -o " + out + " --size 96 64 --azimuth 30 --elevation 20 --backend cpu --preset " + presets[i]);
    int w = 0, h = 0;
    double red = 0;
    means[i] = rc == 0 ? meanOf(out, &w, &h, &red) : -1;
    std::printf("preset %s: exit %d, %dx%d, mean %.1f\n", presets[i], rc, w, h, means[i]);
    check(rc == 0 && w == 96 && h == 64 && means[i] > 2.0, presets[i]);
  }
  // A red-to-green colour map with its own opacity, exported by ParaView's editor.
  {
    std::ofstream j("map.json");
    j << "[\n {\n  \"ColorSpace\" : \"RGB\",\n  \"Name\" : \"test\",\n  \"Points\" : [ 0, 0, 0.5, 0, 0.3, 0.8, 0.5, 0, 1, 1, 0.5, 0 ],\n"
         "  \"RGBPoints\" : [ -1, 1, 0, 0, 1, 1, 0, 0 ]\n }\n]\n";
  }
  {
    int rc = run(tool + " render synthetic.rbf -o map.png --size 96 64 --backend cpu --preset mri --colormap map.json"); // mri: unshaded, no white highlights
    int w, h;
    double red = 0, mean = rc == 0 ? meanOf("map.png", &w, &h, &red) : -1;
    // Pure red: the red channel carries all of the mean.
    check(rc == 0 && mean > 1.0 && red > 2.9 * mean, "--colormap (all red)");
  }
  // Gradient opacity: a factor that reaches 1 only far above the volume's gradients (range
  // 0..1000) thins every sample out; a factor of 1 everywhere is the plain image.
  {
    int w, h;
    double red = 0;
    const std::string base = tool + " render synthetic.rbf --size 96 64 --azimuth 30 --elevation "
                                    "20 --backend cpu --preset ct-skin ";
    int rc1 = run(base + "-o go-one.png --gradient-opacity 0:1,10:1");
    int rc2 = run(base + "-o go-low.png --gradient-opacity 0:0,100000:1");
    double one = rc1 == 0 ? meanOf("go-one.png", &w, &h, &red) : -1;
    double low = rc2 == 0 ? meanOf("go-low.png", &w, &h, &red) : -1;
    std::printf("--gradient-opacity: mean %.2f with a factor of 1, %.2f thinned (plain %.2f)\n",
      one, low, means[0]);
    check(rc1 == 0 && std::fabs(one - means[0]) < 1e-9, "--gradient-opacity 0:1,10:1 = plain");
    check(rc2 == 0 && low >= 0 && low < 0.5 * means[0], "--gradient-opacity thins the image");
  }
  // --exact: the exact evaluator; its image is the fast one's within the error budget (at most
  // 8/255 per channel, so the mean moves by less than that).
  {
    int w, h;
    double red = 0;
    int rc = run(tool + " render synthetic.rbf -o exact.png --size 96 64 --azimuth 30 "
                        "--elevation 20 --backend cpu --preset ct-skin --exact");
    double mean = rc == 0 ? meanOf("exact.png", &w, &h, &red) : -1;
    std::printf("--exact: mean %.3f (fast %.3f)\n", mean, means[0]);
    check(rc == 0 && mean > 2.0 && std::fabs(mean - means[0]) < 8.0, "--exact");
  }
  // Bad input: non-zero exit, nothing written.
  const char* bad[] = { "render synthetic.rbf -o bad.png --blend 3", "render synthetic.rbf -o bad.png --size 0 10",
    "render synthetic.rbf -o bad.png --preset nope", "render missing.rbf -o bad.png",
    "render synthetic.rbf -o bad.png --colormap missing.json", "render synthetic.rbf -o bad.png --azimuth x",
    "render synthetic.rbf", "render map.json -o bad.png", "render synthetic.rbf -o bad.png --backend gpu",
    "render synthetic.rbf -o bad.png --gradient-opacity 0:2", "render synthetic.rbf -o bad.png --gradient-opacity x",
    "render synthetic.rbf -o bad.png --gradient-opacity 0:0,", "render synthetic.rbf -o bad.png --gradient-opacity -1:0" };
  for (const char* b : bad)
  {
    std::remove("bad.png");
    int rc = run(tool + " " + b);
    check(rc != 0 && !exists("bad.png"), b);
  }
  {
    std::ofstream j("broken.json");
    j << "[ { \"RGBPoints\" : [ 0, 1, 0, ";
  }
  std::remove("bad.png");
  check(run(tool + " render synthetic.rbf -o bad.png --colormap broken.json") != 0 && !exists("bad.png"),
    "truncated colour map");
  return status;
}
