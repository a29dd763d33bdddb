// SPDX-License-Identifier: BSD-3-Clause
// `rbf render file.rbf -o out.png`: ray cast an octree file to a PNG with vtkRBFVolumeMapper's
// render-to-image path (no OpenGL, no display needed). A parallel octree (.prbf) renders
// every piece cropped to its box and composites them front to back ("over").
#include "Command.h"

#ifdef RBF_TOOL_HAVE_RENDERING

#include "RBFParallelIndex.h"
#include "vtkRBFOctreeConverter.h"
#include "vtkRBFVolumeMapper.h"

#include "rbf/Blend.h"
#include "rbf/FileFormat.h"
#include "rbf/Render.h"
#include "rbf/TransferFunction.h"

#include <vtkCallbackCommand.h>
#include <vtkCamera.h>
#include <vtkColorTransferFunction.h>
#include <vtkContourValues.h>
#include <vtkHyperTreeGrid.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPNGWriter.h>
#include <vtkPiecewiseFunction.h>
#include <vtkPointData.h>
#include <vtkRenderer.h>
#include <vtkUnsignedCharArray.h>
#include <vtkVolume.h>
#include <vtkVolumeProperty.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <utility>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

namespace
{

void usage()
{
  std::fprintf(stderr,
    "usage: rbf render FILE.rbf|FILE.prbf -o OUT.png [options]\n"
    "  (.prbf: every piece cropped to its box, composited front to back)\n"
    "  --size W H            image size (default 512 512)\n"
    "  --azimuth A           camera azimuth in degrees about the view-up (default 0)\n"
    "  --elevation E         camera elevation in degrees (default 0); the start view\n"
    "                        looks down -z at the volume centre with +y up\n"
    "  --zoom Z              camera zoom factor (default 1)\n"
    "  --preset NAME         transfer function: %s (default ct-skin)\n"
    "  --colormap FILE.json  ParaView colour map (File > Export of the colour map editor):\n"
    "                        RGBPoints and, if present, Points (opacity), rescaled to the data "
    "range\n"
    "  --iso VALUE           iso value for --preset iso (default: middle of the range)\n"
    "  --gradient-opacity M:A[,M:A...]  opacity factor A (0..1) by gradient magnitude M\n"
    "                        (scalar units per average voxel spacing, VTK's unit), piecewise\n"
    "                        linear; composite presets only (default: none)\n"
    "  --blend 1|4|8         samples blended per level (default 8, the fitter's)\n"
    "  --normals central|analytic  shading gradient: central differences over one voxel\n"
    "                        (default) or the analytic gradient of the RBF sum (faster)\n"
    "  --sample-distance S   world units between samples (default: half the smallest spacing)\n"
    "  --lod                 view-dependent level of detail\n"
    "  --parallel            parallel projection\n"
    "  --exact               evaluate the RBF sum exactly (default: the fast evaluation,\n"
    "                        within the error budget of Docs/Rendering.md)\n"
    "  --backend auto|cpu|cuda (default auto)\n",
    rbf::transferPresetNames());
}

bool parseNumber(const char* s, double* v)
{
  char* end = nullptr;
  errno = 0;
  double d = std::strtod(s, &end);
  if (!s[0] || *end || errno || !std::isfinite(d))
    return false;
  *v = d;
  return true;
}

/// "M:A,M:A,..." (gradient magnitude >= 0, opacity in [0, 1]) into points, or false with a
/// message.
bool parseGradientOpacity(const std::string& text, std::vector<std::pair<double, double>>* pts,
  std::string* err)
{
  pts->clear();
  std::size_t pos = 0;
  while (pos <= text.size())
  {
    const std::size_t comma = std::min(text.find(',', pos), text.size());
    const std::string item = text.substr(pos, comma - pos);
    const std::size_t colon = item.find(':');
    double m, a;
    if (colon == std::string::npos || !parseNumber(item.substr(0, colon).c_str(), &m) ||
      !parseNumber(item.substr(colon + 1).c_str(), &a))
    {
      *err = "--gradient-opacity: '" + item + "' is not MAGNITUDE:OPACITY";
      return false;
    }
    if (m < 0 || a < 0 || a > 1)
    {
      *err = "--gradient-opacity: '" + item + "': magnitude must be >= 0, opacity in 0..1";
      return false;
    }
    pts->emplace_back(m, a);
    pos = comma + 1;
  }
  return !pts->empty();
}

/// Numbers of the JSON array following "key": in text, or false when the key is absent or
/// the array is malformed. Only what ParaView's colour-map export needs (flat arrays).
bool jsonNumberArray(const std::string& text, const char* key, std::vector<double>* out, std::string* err)
{
  std::string quoted = std::string("\"") + key + "\"";
  size_t k = text.find(quoted);
  if (k == std::string::npos)
    return false;
  size_t i = k + quoted.size();
  while (i < text.size() && std::isspace(static_cast<unsigned char>(text[i])))
    ++i;
  if (i >= text.size() || text[i] != ':')
  {
    *err = std::string("expected ':' after ") + quoted;
    return false;
  }
  ++i;
  while (i < text.size() && std::isspace(static_cast<unsigned char>(text[i])))
    ++i;
  if (i >= text.size() || text[i] != '[')
  {
    *err = std::string("expected an array after ") + quoted;
    return false;
  }
  ++i;
  out->clear();
  while (true)
  {
    while (i < text.size() && (std::isspace(static_cast<unsigned char>(text[i])) || text[i] == ','))
      ++i;
    if (i >= text.size())
    {
      *err = std::string("unterminated array ") + quoted;
      return false;
    }
    if (text[i] == ']')
      break;
    const char* start = text.c_str() + i;
    char* end = nullptr;
    double v = std::strtod(start, &end);
    if (end == start || !std::isfinite(v))
    {
      *err = std::string("non-numeric value in ") + quoted;
      return false;
    }
    if (out->size() > 4000000)
    {
      *err = std::string("array too long: ") + quoted;
      return false;
    }
    out->push_back(v);
    i += static_cast<size_t>(end - start);
  }
  return true;
}

bool readColormap(const std::string& path, double lo, double hi, vtkColorTransferFunction* ctf,
  vtkPiecewiseFunction* otf, bool* haveOpacity, std::string* err)
{
  std::ifstream f(path, std::ios::binary);
  if (!f)
  {
    *err = "cannot open " + path;
    return false;
  }
  f.seekg(0, std::ios::end);
  std::streamoff size = f.tellg();
  if (size <= 0 || size > (64 << 20))
  {
    *err = path + ": empty or larger than 64 MB";
    return false;
  }
  f.seekg(0);
  std::string text(static_cast<size_t>(size), '\0');
  f.read(&text[0], size);
  std::vector<double> rgb, op;
  std::string e;
  if (!jsonNumberArray(text, "RGBPoints", &rgb, &e))
  {
    *err = path + ": " + (e.empty() ? std::string("no \"RGBPoints\" array") : e);
    return false;
  }
  if (rgb.size() < 8 || rgb.size() % 4)
  {
    *err = path + ": RGBPoints needs at least 2 points of (x, r, g, b)";
    return false;
  }
  e.clear();
  *haveOpacity = jsonNumberArray(text, "Points", &op, &e);
  if (!e.empty())
  {
    *err = path + ": " + e;
    return false;
  }
  if (*haveOpacity && (op.size() < 8 || op.size() % 4))
  {
    *err = path + ": Points needs at least 2 points of (x, opacity, midpoint, sharpness)";
    return false;
  }
  // ParaView applies a preset by rescaling it to the data range; do the same.
  double x0 = rgb[0], x1 = rgb[0];
  for (size_t i = 0; i < rgb.size(); i += 4)
  {
    x0 = std::min(x0, rgb[i]);
    x1 = std::max(x1, rgb[i]);
  }
  auto map = [&](double x) { return x1 > x0 ? lo + (x - x0) / (x1 - x0) * (hi - lo) : lo; };
  ctf->RemoveAllPoints();
  for (size_t i = 0; i < rgb.size(); i += 4)
    ctf->AddRGBPoint(map(rgb[i]), std::min(1.0, std::max(0.0, rgb[i + 1])),
      std::min(1.0, std::max(0.0, rgb[i + 2])), std::min(1.0, std::max(0.0, rgb[i + 3])));
  if (*haveOpacity)
  {
    otf->RemoveAllPoints();
    for (size_t i = 0; i < op.size(); i += 4)
      otf->AddPoint(map(op[i]), std::min(1.0, std::max(0.0, op[i + 1])),
        std::min(1.0, std::max(0.0, op[i + 2])), std::min(1.0, std::max(0.0, op[i + 3])));
  }
  return true;
}

void onProgress(vtkObject* caller, unsigned long, void*, void*)
{
  auto* m = static_cast<vtkRBFVolumeMapper*>(caller);
  rbf::tool::progressLine("render", m->GetProgress());
}

struct RenderOptions
{
  std::string in, out, preset = "ct-skin", colormap, backend = "auto", normals = "central";
  std::vector<std::pair<double, double>> gradientOpacity;
  int width = 512, height = 512, blend = rbf::blendToInt(rbf::kDefaultBlend);
  double azimuth = 0, elevation = 0, zoom = 1, sampleDistance = -1, iso = NAN;
  bool lod = false, parallel = false, exact = false;
};

/// An option with one number; 0, or the exit code after a message.
int numberOption(const std::string& a, double v, RenderOptions& o)
{
  if (a == "--azimuth")
    o.azimuth = v;
  else if (a == "--elevation")
    o.elevation = v;
  else if (a == "--iso")
    o.iso = v;
  else if (a == "--zoom")
  {
    if (!(v > 0))
    {
      std::fprintf(stderr, "rbf render: --zoom must be positive\n");
      return 2;
    }
    o.zoom = v;
  }
  else if (a == "--sample-distance")
  {
    if (!(v > 0))
    {
      std::fprintf(stderr, "rbf render: --sample-distance must be positive\n");
      return 2;
    }
    o.sampleDistance = v;
  }
  else // --blend
  {
    if (!(v >= 1 && v <= 8) || v != std::floor(v) ||
      !rbf::blendFromInt(static_cast<int>(v), nullptr))
    {
      std::fprintf(stderr, "rbf render: --blend must be 1, 4 or 8\n");
      return 2;
    }
    o.blend = static_cast<int>(v);
  }
  return 0;
}

/// An option with one string value (the value already taken); 0 or the exit code.
int stringOption(const std::string& a, const char* value, RenderOptions& o)
{
  if (a == "-o" || a == "--output")
    o.out = value;
  else if (a == "--preset")
    o.preset = value;
  else if (a == "--colormap")
    o.colormap = value;
  else if (a == "--gradient-opacity")
  {
    std::string perr;
    if (!parseGradientOpacity(value, &o.gradientOpacity, &perr))
    {
      std::fprintf(stderr, "rbf render: %s\n", perr.c_str());
      return 2;
    }
  }
  else if (a == "--normals")
  {
    o.normals = value;
    if (o.normals != "central" && o.normals != "analytic")
    {
      std::fprintf(stderr, "rbf render: --normals must be central or analytic\n");
      return 2;
    }
  }
  else // --backend
  {
    o.backend = value;
    if (o.backend != "auto" && o.backend != "cpu" && o.backend != "cuda")
    {
      std::fprintf(stderr, "rbf render: --backend must be auto, cpu or cuda\n");
      return 2;
    }
  }
  return 0;
}

/// The command line into o: -1 to go on, else the exit code (help, or a bad option).
int parseOptions(int argc, char** argv, RenderOptions& o)
{
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    auto need = [&](int n) {
      if (i + n >= argc)
      {
        std::fprintf(stderr, "rbf render: %s needs %d value(s)\n", a.c_str(), n);
        return false;
      }
      return true;
    };
    auto num = [&](const char* s, double* v) {
      if (!parseNumber(s, v))
      {
        std::fprintf(stderr, "rbf render: %s: '%s' is not a number\n", a.c_str(), s);
        return false;
      }
      return true;
    };
    double v, v2;
    if (a == "-h" || a == "--help")
    {
      usage();
      return 0;
    }
    else if (a == "--size")
    {
      if (!need(2) || !num(argv[i + 1], &v) || !num(argv[i + 2], &v2))
        return 2;
      i += 2;
      if (v < 1 || v2 < 1 || v > 16384 || v2 > 16384 || v != std::floor(v) || v2 != std::floor(v2))
      {
        std::fprintf(stderr, "rbf render: --size needs two integers in 1..16384\n");
        return 2;
      }
      o.width = static_cast<int>(v);
      o.height = static_cast<int>(v2);
    }
    else if (a == "--azimuth" || a == "--elevation" || a == "--zoom" || a == "--iso" ||
      a == "--sample-distance" || a == "--blend")
    {
      if (!need(1) || !num(argv[++i], &v))
        return 2;
      if (int rc = numberOption(a, v, o))
        return rc;
    }
    else if (a == "-o" || a == "--output" || a == "--preset" || a == "--colormap" ||
      a == "--gradient-opacity" || a == "--backend" || a == "--normals")
    {
      if (!need(1))
        return 2;
      if (int rc = stringOption(a, argv[++i], o))
        return rc;
    }
    else if (a == "--lod")
      o.lod = true;
    else if (a == "--exact")
      o.exact = true;
    else if (a == "--parallel")
      o.parallel = true;
    else if (!a.empty() && a[0] == '-')
    {
      std::fprintf(stderr, "rbf render: unknown option %s\n", a.c_str());
      usage();
      return 2;
    }
    else if (o.in.empty())
      o.in = a;
    else
    {
      std::fprintf(stderr, "rbf render: more than one input file\n");
      return 2;
    }
  }
  if (o.in.empty() || o.out.empty())
  {
    usage();
    return 2;
  }
  return -1;
}

/// The volume property of the preset (and colour map, gradient opacity); 0 or the exit code.
int makeProperty(const RenderOptions& o, const rbf::Octree& tree, rbf::TransferPreset& tp,
  vtkVolumeProperty* prop)
{
  const double lo = tree.info.valueMin, hi = tree.info.valueMax;
  if (!rbf::transferPreset(o.preset, lo, hi, &tp))
  {
    std::fprintf(stderr, "rbf render: unknown preset '%s' (known: %s)\n", o.preset.c_str(),
      rbf::transferPresetNames());
    return 2;
  }
  vtkNew<vtkColorTransferFunction> ctf;
  vtkNew<vtkPiecewiseFunction> otf;
  for (const auto& c : tp.color)
    ctf->AddRGBPoint(c.x, c.r, c.g, c.b);
  for (const auto& op : tp.opacity)
    otf->AddPoint(op.x, op.a);
  if (!o.colormap.empty())
  {
    bool haveOpacity = false;
    std::string err;
    if (!readColormap(o.colormap, lo, hi, ctf, otf, &haveOpacity, &err))
    {
      std::fprintf(stderr, "rbf render: %s\n", err.c_str());
      return 1;
    }
  }
  prop->SetColor(ctf);
  prop->SetScalarOpacity(otf);
  prop->SetShade(tp.shade ? 1 : 0);
  prop->SetAmbient(0.2);
  prop->SetDiffuse(0.7);
  prop->SetSpecular(0.3);
  prop->SetSpecularPower(20);
  double minSpacing = std::min(std::fabs(tree.info.spacing[0]),
    std::min(std::fabs(tree.info.spacing[1]), std::fabs(tree.info.spacing[2])));
  prop->SetScalarOpacityUnitDistance(minSpacing > 0 ? minSpacing : 1.0);
  if (!o.gradientOpacity.empty())
  {
    vtkNew<vtkPiecewiseFunction> gtf;
    for (const auto& g : o.gradientOpacity)
      gtf->AddPoint(g.first, g.second);
    prop->SetGradientOpacity(gtf);
  }
  if (tp.isosurface)
    prop->GetIsoSurfaceValues()->SetValue(0, std::isfinite(o.iso) ? o.iso : tp.isoValue);
  return 0;
}

/// The whole volume in view, looking down -z, then the user's orbit.
void setupCamera(const RenderOptions& o, const rbf::Octree& tree, vtkCamera* cam)
{
  double b[6];
  tree.worldBounds(b);
  double c[3] = { 0.5 * (b[0] + b[1]), 0.5 * (b[2] + b[3]), 0.5 * (b[4] + b[5]) };
  double r = 0.5 * std::sqrt((b[1] - b[0]) * (b[1] - b[0]) + (b[3] - b[2]) * (b[3] - b[2]) +
    (b[5] - b[4]) * (b[5] - b[4]));
  if (!(r > 0))
    r = 1;
  const double angle = 30.0;
  double dist = r / std::sin(0.5 * angle * M_PI / 180.0);
  cam->SetFocalPoint(c);
  cam->SetPosition(c[0], c[1], c[2] + dist);
  cam->SetViewUp(0, 1, 0);
  cam->SetViewAngle(angle);
  cam->SetParallelProjection(o.parallel ? 1 : 0);
  cam->SetParallelScale(r);
  cam->Azimuth(o.azimuth);
  cam->Elevation(o.elevation);
  cam->OrthogonalizeViewUp();
  cam->Zoom(o.zoom);
  cam->SetClippingRange(std::max(1e-3 * dist, dist - 1.01 * r), dist + 1.01 * r);
}

/// The premultiplied RGBA image (the volume over black) as an RGB PNG, written next to the
/// target and renamed over it.
bool writePNG(vtkImageData* img, int width, int height, const std::string& out)
{
  vtkNew<vtkImageData> rgb;
  rgb->SetDimensions(width, height, 1);
  vtkNew<vtkUnsignedCharArray> px;
  px->SetNumberOfComponents(3);
  px->SetNumberOfTuples(static_cast<vtkIdType>(width) * height);
  auto* src = vtkUnsignedCharArray::SafeDownCast(img->GetPointData()->GetScalars());
  for (vtkIdType i = 0; i < px->GetNumberOfTuples(); ++i)
    for (int k = 0; k < 3; ++k)
      px->SetValue(3 * i + k, src->GetValue(4 * i + k));
  rgb->GetPointData()->SetScalars(px);
  std::string tmp = out + ".tmp" + std::to_string(static_cast<long>(getpid()));
  vtkNew<vtkPNGWriter> w;
  w->SetFileName(tmp.c_str());
  w->SetInputData(rgb);
  w->Write();
  if (w->GetErrorCode() != 0 || std::rename(tmp.c_str(), out.c_str()) != 0)
  {
    std::remove(tmp.c_str());
    return false;
  }
  return true;
}

/// What to render: one .rbf, or every piece of a parallel octree (.prbf) with its box;
/// frame spans the whole volume (camera, value range).
struct Scene
{
  rbf::Octree frame;
  std::vector<rbf::Octree> trees;
  std::vector<std::array<double, 6>> boxes;
  bool pieces = false;
};

bool loadScene(const std::string& in, Scene& s, std::string* err)
{
  if (!rbfvtk::ParallelIndex::IsIndexFile(in))
  {
    s.trees.resize(1);
    if (!rbf::readOctree(in, s.trees[0], 0, err))
      return false;
    s.frame.info = s.trees[0].info;
    return true;
  }
  rbfvtk::ParallelIndex index;
  if (!index.Read(in, err))
    return false;
  s.pieces = true;
  s.trees.resize(index.Pieces.size());
  for (size_t i = 0; i < index.Pieces.size(); ++i)
  {
    if (!rbf::readOctree(index.PiecePath(in, i), s.trees[i], 0, err))
      return false;
    std::array<double, 6> b;
    std::copy(index.Pieces[i].bounds, index.Pieces[i].bounds + 6, b.begin());
    s.boxes.push_back(b);
  }
  rbf::OctreeInfo& f = s.frame.info;
  f = s.trees[0].info;
  for (int a = 0; a < 3; ++a)
  {
    f.dims[a] = index.WholeExtent[2 * a + 1] - index.WholeExtent[2 * a] + 1;
    f.spacing[a] = index.Spacing[a];
    f.origin[a] = index.Origin[a] + index.Spacing[a] * index.WholeExtent[2 * a];
  }
  f.valueMin = index.ReferenceRange[0];
  f.valueMax = index.ReferenceRange[1];
  return true;
}

/**
 * Front-to-back order of disjoint axis-aligned boxes (the pieces' kd split) seen from the
 * camera: of two boxes separated along an axis, the one on the camera's side of the
 * separating plane (perspective) or towards which the view points (parallel) comes first;
 * a topological sort of that relation (acyclic for a kd split).
 */
std::vector<size_t> frontToBack(const std::vector<std::array<double, 6>>& boxes, vtkCamera* cam)
{
  const size_t n = boxes.size();
  double eye[3], dop[3];
  cam->GetPosition(eye);
  cam->GetDirectionOfProjection(dop);
  const bool parallel = cam->GetParallelProjection() != 0;
  std::vector<std::vector<size_t>> after(n);
  std::vector<int> before(n, 0);
  for (size_t i = 0; i < n; ++i)
    for (size_t j = 0; j < n; ++j)
    {
      if (i == j)
        continue;
      for (int a = 0; a < 3; ++a)
        if (boxes[i][2 * a + 1] <= boxes[j][2 * a]) // i below j along a
        {
          const double plane = boxes[i][2 * a + 1];
          const bool iFirst = parallel ? dop[a] > 0 : eye[a] < plane;
          if (iFirst)
          {
            after[i].push_back(j);
            ++before[j];
          }
          break;
        }
    }
  std::vector<size_t> order, ready;
  for (size_t i = 0; i < n; ++i)
    if (!before[i])
      ready.push_back(i);
  while (!ready.empty())
  {
    const size_t i = ready.back();
    ready.pop_back();
    order.push_back(i);
    for (size_t j : after[i])
      if (--before[j] == 0)
        ready.push_back(j);
  }
  for (size_t i = 0; i < n && order.size() < n; ++i) // a cycle (not from a kd split)
    if (std::find(order.begin(), order.end(), i) == order.end())
      order.push_back(i);
  return order;
}

int renderMain(int argc, char** argv)
{
  RenderOptions o;
  const int parsed = parseOptions(argc, argv, o);
  if (parsed >= 0)
    return parsed;

  Scene scene;
  std::string err;
  if (!loadScene(o.in, scene, &err))
  {
    std::fprintf(stderr, "rbf render: %s: %s\n", o.in.c_str(), err.c_str());
    return 1;
  }
  rbf::TransferPreset tp;
  vtkNew<vtkVolumeProperty> prop;
  if (int rc = makeProperty(o, scene.frame, tp, prop))
    return rc;
  vtkNew<vtkRenderer> ren;
  setupCamera(o, scene.frame, ren->GetActiveCamera());
  std::vector<size_t> order(scene.trees.size(), 0);
  if (scene.pieces)
    order = frontToBack(scene.boxes, ren->GetActiveCamera());

  // Each piece cropped to its box, composited front to back with "over" (premultiplied).
  const size_t pixels = static_cast<size_t>(o.width) * o.height;
  std::vector<float> acc(4 * pixels, 0.0f);
  double ms = 0;
  bool cuda = false;
  for (size_t k = 0; k < order.size(); ++k)
  {
    const size_t i = order[k];
    vtkNew<vtkHyperTreeGrid> htg;
    if (!vtkRBFOctreeConverter::ToHyperTreeGrid(scene.trees[i], htg, &err))
    {
      std::fprintf(stderr, "rbf render: %s\n", err.c_str());
      return 1;
    }
    vtkNew<vtkRBFVolumeMapper> mapper;
    mapper->SetInputDataObject(htg);
    mapper->SetBlend(o.blend);
    mapper->SetSampleDistance(o.sampleDistance);
    mapper->SetLOD(o.lod ? 1 : 0);
    mapper->SetExactEvaluation(o.exact ? 1 : 0);
    mapper->SetShadingNormal(o.normals == "analytic" ? vtkRBFVolumeMapper::NORMAL_ANALYTIC
                                                     : vtkRBFVolumeMapper::NORMAL_CENTRAL_DIFFERENCE);
    mapper->SetBackend(o.backend == "cpu" ? vtkRBFVolumeMapper::BACKEND_CPU
        : o.backend == "cuda"              ? vtkRBFVolumeMapper::BACKEND_CUDA
                                           : vtkRBFVolumeMapper::BACKEND_AUTO);
    if (tp.isosurface)
      mapper->SetBlendModeToIsoSurface();
    if (scene.pieces)
    {
      mapper->SetCropping(1);
      mapper->SetCroppingRegionPlanes(scene.boxes[i].data());
      mapper->SetCroppingRegionFlagsToSubVolume();
    }
    vtkNew<vtkCallbackCommand> progress;
    progress->SetCallback(onProgress);
    mapper->AddObserver(vtkCommand::ProgressEvent, progress);
    vtkNew<vtkVolume> vol;
    vol->SetMapper(mapper);
    vol->SetProperty(prop);
    vtkNew<vtkImageData> img;
    const bool ok = mapper->RenderToImage(ren, vol, o.width, o.height, img);
    rbf::tool::progressDone();
    auto* px = ok ? vtkUnsignedCharArray::SafeDownCast(img->GetPointData()->GetScalars()) : nullptr;
    if (!px || static_cast<size_t>(px->GetNumberOfValues()) != 4 * pixels)
    {
      std::fprintf(stderr, "rbf render: rendering failed\n");
      return 1;
    }
    for (size_t p = 0; p < pixels; ++p)
    {
      const float keep = 1.0f - acc[4 * p + 3];
      for (int c = 0; c < 4; ++c)
        acc[4 * p + c] += keep * (px->GetValue(4 * p + c) / 255.0f);
    }
    ms += 1000.0 * mapper->GetLastRenderTime();
    cuda = cuda || mapper->GetLastUsedBackend() == vtkRBFVolumeMapper::BACKEND_CUDA;
  }
  vtkNew<vtkImageData> out;
  out->SetDimensions(o.width, o.height, 1);
  vtkNew<vtkUnsignedCharArray> rgba;
  rgba->SetNumberOfComponents(4);
  rgba->SetNumberOfTuples(static_cast<vtkIdType>(pixels));
  for (size_t v = 0; v < 4 * pixels; ++v)
    rgba->SetValue(static_cast<vtkIdType>(v),
      static_cast<unsigned char>(std::lround(255.0f * std::min(1.0f, std::max(0.0f, acc[v])))));
  out->GetPointData()->SetScalars(rgba);
  if (!writePNG(out, o.width, o.height, o.out))
  {
    std::fprintf(stderr, "rbf render: cannot write %s\n", o.out.c_str());
    return 1;
  }
  std::fprintf(stderr, "rbf render: %s, %dx%d, blend %d, %s backend, %zu octree(s), %.1f ms\n",
    o.out.c_str(), o.width, o.height, o.blend, cuda ? "CUDA" : "CPU", scene.trees.size(), ms);
  return 0;
}

rbf::tool::Registration reg(
  "render", "ray cast an .rbf octree (or a .prbf parallel one) to a PNG image", &renderMain);

} // namespace

#endif // RBF_TOOL_HAVE_RENDERING
