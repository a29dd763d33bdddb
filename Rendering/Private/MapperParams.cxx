// SPDX-License-Identifier: BSD-3-Clause
#include "Private/MapperParams.h"

#include "vtkRBFVolumeMapper.h"

#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkContourValues.h"
#include "vtkDataArray.h"
#include "vtkFieldData.h"
#include "vtkLight.h"
#include "vtkLightCollection.h"
#include "vtkMath.h"
#include "vtkMatrix4x4.h"
#include "vtkNew.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPlane.h"
#include "vtkPlaneCollection.h"
#include "vtkRenderer.h"
#include "vtkVolumeProperty.h"

#include "rbf/TransferFunction.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace rbfmapper
{

//------------------------------------------------------------------------------
void transformPoint(vtkMatrix4x4* m, const double in[3], double out[3])
{
  double h[4] = { in[0], in[1], in[2], 1.0 }, r[4];
  m->MultiplyPoint(h, r);
  double w = r[3] != 0.0 ? r[3] : 1.0;
  for (int a = 0; a < 3; ++a)
  {
    out[a] = r[a] / w;
  }
}

//------------------------------------------------------------------------------
void cameraMatrices(vtkCamera* cam, vtkMatrix4x4* propMatrix, double aspect,
  vtkMatrix4x4* ndcToWorld, vtkMatrix4x4* worldToData)
{
  vtkMatrix4x4::Invert(cam->GetCompositeProjectionTransformMatrix(aspect, -1, 1), ndcToWorld);
  if (propMatrix)
  {
    vtkMatrix4x4::Invert(propMatrix, worldToData);
  }
  else
  {
    worldToData->Identity();
  }
}

//------------------------------------------------------------------------------
namespace
{
// The frustum's near LL, LR, UL and far LL, LR, UL corners in data coordinates.
void dataCorners(const FrameView& v, double c[6][3])
{
  const double ndc[6][3] = { { -1, -1, -1 }, { 1, -1, -1 }, { -1, 1, -1 }, { -1, -1, 1 },
    { 1, -1, 1 }, { -1, 1, 1 } };
  for (int i = 0; i < 6; ++i)
  {
    double w[3];
    transformPoint(v.NdcToWorld, ndc[i], w);
    transformPoint(v.WorldToData, w, c[i]);
  }
}

bool boundsFromField(vtkFieldData* fd, const char* name, double b[6])
{
  vtkDataArray* a = fd ? fd->GetArray(name) : nullptr;
  if (!a || a->GetNumberOfTuples() * a->GetNumberOfComponents() != 6)
  {
    return false;
  }
  for (int i = 0; i < 6; ++i)
  {
    b[i] = a->GetComponent(i / a->GetNumberOfComponents(), i % a->GetNumberOfComponents());
    if (!std::isfinite(b[i]))
    {
      return false;
    }
  }
  return b[0] <= b[1] && b[2] <= b[3] && b[4] <= b[5];
}
} // namespace

//------------------------------------------------------------------------------
PieceClip pieceClipFromFieldData(vtkFieldData* fd)
{
  PieceClip clip;
  double piece[6], whole[6];
  if (!boundsFromField(fd, "RBFPieceBounds", piece) ||
    !boundsFromField(fd, "RBFWholeBounds", whole))
  {
    return clip;
  }
  std::copy(piece, piece + 6, clip.Box);
  for (int a = 0; a < 3; ++a)
  {
    // A face clips only inside the whole: the whole's own faces are clipped by the octree's
    // data region, as for an unsplit volume, so its outer boundary renders the same.
    const double tol = 1e-9 * std::max(1.0, whole[2 * a + 1] - whole[2 * a]);
    if (piece[2 * a] > whole[2 * a] + tol)
    {
      clip.Faces |= 1u << (2 * a);
    }
    if (piece[2 * a + 1] < whole[2 * a + 1] - tol)
    {
      clip.Faces |= 1u << (2 * a + 1);
    }
  }
  return clip;
}

//------------------------------------------------------------------------------
void setRays(const rbf::Octree& tree, const FrameView& v, rbf::RenderParams& p)
{
  double c[6][3];
  dataCorners(v, c);
  rbf::setFrustumCorners(p, tree, c[0], c[1], c[2], c[3], c[4], c[5], v.Width, v.Height);
}

//------------------------------------------------------------------------------
void setPieceClip(const PieceClip& piece, const FrameView& v, rbf::RenderParams& p)
{
  p.pieceFaces = static_cast<int32_t>(piece.Faces);
  if (!piece.Faces)
  {
    return;
  }
  double c[6][3];
  dataCorners(v, c);
  const double w = v.Width > 0 ? v.Width : 1, h = v.Height > 0 ? v.Height : 1;
  auto f = [](double x, double y, double z) {
    return rbf::make_vec3(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
  };
  // The affine ray of rbf::setFrustumCorners, in data rather than octree coordinates.
  double s0[3], sx[3], sy[3], ox[3], oy[3];
  for (int a = 0; a < 3; ++a)
  {
    p.pieceLo[a] = static_cast<float>(piece.Box[2 * a]);
    p.pieceHi[a] = static_cast<float>(piece.Box[2 * a + 1]);
    ox[a] = (c[1][a] - c[0][a]) / w;
    oy[a] = (c[2][a] - c[0][a]) / h;
    s0[a] = c[3][a] - c[0][a];
    sx[a] = ((c[4][a] - c[1][a]) - s0[a]) / w;
    sy[a] = ((c[5][a] - c[2][a]) - s0[a]) / h;
  }
  p.dataRayOrigin = f(c[0][0], c[0][1], c[0][2]);
  p.dataRayOriginDx = f(ox[0], ox[1], ox[2]);
  p.dataRayOriginDy = f(oy[0], oy[1], oy[2]);
  p.dataRayDir = f(s0[0], s0[1], s0[2]);
  p.dataRayDirDx = f(sx[0], sx[1], sx[2]);
  p.dataRayDirDy = f(sy[0], sy[1], sy[2]);
}

//------------------------------------------------------------------------------
void setTransferFunctions(
  vtkVolumeProperty* prop, const rbf::Octree& tree, bool sharedRange, rbf::RenderParams& p)
{
  // A little beyond the data range: the reconstruction may overshoot, and the functions
  // clamp there anyway.
  double lo = tree.info.valueMin, hi = tree.info.valueMax;
  double pad = 0.02 * (hi - lo);
  lo -= pad;
  hi += pad;
  if (sharedRange)
  {
    // Beyond their own range the functions clamp, as the table does at its ends.
    double r[2] = { VTK_DOUBLE_MAX, -VTK_DOUBLE_MAX }, fr[2];
    vtkColorTransferFunction* rgb =
      prop->GetColorChannels() == 1 ? nullptr : prop->GetRGBTransferFunction();
    vtkPiecewiseFunction* gray =
      prop->GetColorChannels() == 1 ? prop->GetGrayTransferFunction() : nullptr;
    vtkPiecewiseFunction* op = prop->GetScalarOpacity();
    if (rgb && rgb->GetSize() > 0)
    {
      rgb->GetRange(fr);
      r[0] = std::min(r[0], fr[0]);
      r[1] = std::max(r[1], fr[1]);
    }
    for (vtkPiecewiseFunction* pf : { gray, op })
    {
      if (pf && pf->GetSize() > 0)
      {
        pf->GetRange(fr);
        r[0] = std::min(r[0], fr[0]);
        r[1] = std::max(r[1], fr[1]);
      }
    }
    if (r[1] > r[0])
    {
      lo = r[0];
      hi = r[1];
    }
  }
  if (!(hi > lo))
  {
    hi = lo + 1.0;
  }
  p.tf.rangeLo = static_cast<float>(lo);
  p.tf.rangeHi = static_cast<float>(hi);
  const int n = rbf::TransferTableSize;
  if (prop->GetColorChannels() == 1)
  {
    std::vector<float> g(n, 1.0f);
    if (vtkPiecewiseFunction* gray = prop->GetGrayTransferFunction())
    {
      gray->GetTable(lo, hi, n, g.data());
    }
    for (int i = 0; i < n; ++i)
    {
      p.tf.rgb[3 * i] = p.tf.rgb[3 * i + 1] = p.tf.rgb[3 * i + 2] = g[i];
    }
  }
  else if (vtkColorTransferFunction* rgb = prop->GetRGBTransferFunction())
  {
    rgb->GetTable(lo, hi, n, p.tf.rgb);
  }
  if (vtkPiecewiseFunction* op = prop->GetScalarOpacity())
  {
    op->GetTable(lo, hi, n, p.tf.opacity);
  }
  for (int i = 0; i < 3 * n; ++i)
  {
    p.tf.rgb[i] = std::min(1.0f, std::max(0.0f, p.tf.rgb[i]));
  }
  for (int i = 0; i < n; ++i)
  {
    p.tf.opacity[i] = std::min(1.0f, std::max(0.0f, p.tf.opacity[i]));
  }
}

//------------------------------------------------------------------------------
double sampleDistance(vtkRBFVolumeMapper* self, const rbf::Octree& tree, double scale)
{
  double sd = self->GetSampleDistance();
  if (!(sd > 0.0))
  {
    const double* sp = tree.info.spacing;
    sd = 0.5 * std::min(std::fabs(sp[0]), std::min(std::fabs(sp[1]), std::fabs(sp[2])));
  }
  return sd * scale;
}

//------------------------------------------------------------------------------
bool setBlendMode(
  vtkRBFVolumeMapper* self, vtkVolumeProperty* prop, rbf::RenderParams& p, std::string* err)
{
  switch (self->GetBlendMode())
  {
    case vtkVolumeMapper::COMPOSITE_BLEND:
      p.blendMode = rbf::BlendMode::Composite;
      return true;
    case vtkVolumeMapper::MAXIMUM_INTENSITY_BLEND:
      p.blendMode = rbf::BlendMode::MaximumIntensity;
      return true;
    case vtkVolumeMapper::MINIMUM_INTENSITY_BLEND:
      p.blendMode = rbf::BlendMode::MinimumIntensity;
      return true;
    case vtkVolumeMapper::ISOSURFACE_BLEND:
    {
      p.blendMode = rbf::BlendMode::Isosurface;
      vtkContourValues* iso = prop->GetIsoSurfaceValues();
      int count = iso ? iso->GetNumberOfContours() : 0;
      if (count > rbf::MaxIsoValues)
      {
        vtkWarningWithObjectMacro(self, "only the first " << rbf::MaxIsoValues << " of " << count
                                                          << " iso-surface values are rendered");
        count = rbf::MaxIsoValues;
      }
      p.isoCount = count;
      for (int i = 0; i < count; ++i)
      {
        p.isoValues[i] = static_cast<float>(iso->GetValue(i));
      }
      return true;
    }
    default:
      *err = "unsupported blend mode (composite, maximum, minimum and isosurface are)";
      return false;
  }
}

//------------------------------------------------------------------------------
void setShading(vtkVolumeProperty* prop, const rbf::Octree& tree, rbf::RenderParams& p)
{
  const bool composite = p.blendMode == rbf::BlendMode::Composite;
  p.shade = prop->GetShade() && (composite || p.blendMode == rbf::BlendMode::Isosurface) ? 1 : 0;
  // Gradient opacity as VTK's ray casters apply it: composite only, when the property has a
  // function (an empty one counts as none) that is not disabled. Its abscissa is VTK's
  // gradient magnitude, scalar units per average voxel spacing; sampled over [0, its last
  // point] and clamped beyond. A function that is 1 everywhere (VTK's default) costs nothing.
  vtkPiecewiseFunction* go =
    composite && prop->HasGradientOpacity(0) && !prop->GetDisableGradientOpacity(0)
    ? prop->GetGradientOpacity(0)
    : nullptr;
  if (go && go->GetSize() > 0)
  {
    double range[2];
    go->GetRange(range);
    const double gmax = range[1] > 0.0 ? range[1] : 1.0;
    go->GetTable(0.0, gmax, rbf::GradientTableSize, p.gradientOpacityTable);
    bool allOne = true;
    for (float& e : p.gradientOpacityTable)
    {
      e = std::isfinite(e) ? std::min(1.0f, std::max(0.0f, e)) : 0.0f;
      allOne = allOne && e == 1.0f;
    }
    const double* sp = tree.info.spacing;
    const double avgSpacing = (std::fabs(sp[0]) + std::fabs(sp[1]) + std::fabs(sp[2])) / 3.0;
    p.gradientOpacity = allOne ? 0 : 1;
    p.gradientScale = static_cast<float>(avgSpacing * (rbf::GradientTableSize - 1) / gmax);
  }
  p.ambient = static_cast<float>(prop->GetAmbient());
  p.diffuse = static_cast<float>(prop->GetDiffuse());
  p.specular = static_cast<float>(prop->GetSpecular());
  p.specularPower = static_cast<float>(prop->GetSpecularPower());
}

//------------------------------------------------------------------------------
/// A direction in world coordinates as a unit direction in data coordinates.
rbf::Vec3 dataDirection(const FrameView& v, const double world[3])
{
  double o[3] = { 0, 0, 0 }, o2[3], e[3], d[3];
  transformPoint(v.WorldToData, o, o2);
  transformPoint(v.WorldToData, world, e);
  for (int a = 0; a < 3; ++a)
  {
    d[a] = e[a] - o2[a];
  }
  vtkMath::Normalize(d);
  return rbf::make_vec3(
    static_cast<float>(d[0]), static_cast<float>(d[1]), static_cast<float>(d[2]));
}

//------------------------------------------------------------------------------
rbf::Vec3 scaledColor(const double c[3], double s)
{
  return rbf::make_vec3(
    static_cast<float>(c[0] * s), static_cast<float>(c[1] * s), static_cast<float>(c[2] * s));
}

//------------------------------------------------------------------------------
void setLights(vtkRBFVolumeMapper* self, const FrameView& v, rbf::RenderParams& p)
{
  // Every switched-on light counts, as vtkEncodedGradientShader sums them for VTK's CPU ray
  // casters (ParaView's light kit has five), each taken as directional (position to focal
  // point) and its colours weighted by its intensity. Without a usable light: a headlight
  // with vtkLight's default colours (black ambient).
  int count = 0;
  bool dropped = false;
  rbf::Vec3 ambient = rbf::make_vec3(0.0f, 0.0f, 0.0f);
  vtkLightCollection* lights = v.Renderer ? v.Renderer->GetLights() : nullptr;
  vtkCollectionSimpleIterator it;
  if (lights)
  {
    lights->InitTraversal(it);
  }
  for (vtkLight* l = lights ? lights->GetNextLight(it) : nullptr; l; l = lights->GetNextLight(it))
  {
    double lp[3], lf[3], ldir[3], c[3];
    l->GetTransformedPosition(lp);
    l->GetTransformedFocalPoint(lf);
    for (int a = 0; a < 3; ++a)
    {
      ldir[a] = lp[a] - lf[a];
    }
    if (!l->GetSwitch() || !(vtkMath::Norm(ldir) > 0.0))
    {
      continue;
    }
    if (count == rbf::MaxLights)
    {
      dropped = true;
      continue;
    }
    const double s = l->GetIntensity();
    l->GetAmbientColor(c);
    ambient = ambient + scaledColor(c, s);
    rbf::Vec3 dir = dataDirection(v, ldir), diffuse, specular;
    l->GetDiffuseColor(c);
    diffuse = scaledColor(c, s);
    l->GetSpecularColor(c);
    specular = scaledColor(c, s);
    if (count == 0)
    {
      p.lightDirection = dir;
      p.lightDiffuse = diffuse;
      p.lightSpecular = specular;
    }
    else
    {
      p.moreLights[count - 1] = { dir, diffuse, specular };
    }
    ++count;
  }
  if (dropped)
  {
    vtkWarningWithObjectMacro(self,
      "the renderer has more than "
        << rbf::MaxLights << " lights switched on; shading uses the first " << rbf::MaxLights);
  }
  if (count == 0)
  {
    double dop[3], toEye[3];
    v.Camera->GetDirectionOfProjection(dop);
    for (int a = 0; a < 3; ++a)
    {
      toEye[a] = -dop[a];
    }
    const double white[3] = { 1, 1, 1 };
    p.lightDirection = dataDirection(v, toEye);
    p.lightDiffuse = p.lightSpecular = scaledColor(white, 1.0);
    count = 1;
  }
  p.lightAmbient = ambient;
  p.moreLightCount = count - 1;
}

//------------------------------------------------------------------------------
void setLevels(
  vtkRBFVolumeMapper* self, const rbf::Octree& tree, double scale, rbf::RenderParams& p)
{
  p.blend = self->GetBlend();
  int maxLevel = self->GetMaximumLevel() < 0 ? rbf::MaxLevels : self->GetMaximumLevel();
  if (scale > 1.0)
  {
    // Interactive frames also drop a level per doubling of the step.
    int deepest = std::min(maxLevel, tree.levels() - 1);
    maxLevel = std::max(0, deepest - static_cast<int>(std::floor(std::log2(scale))));
  }
  p.maxLevel = maxLevel;
  p.earlyTermination = static_cast<float>(self->GetEarlyTerminationThreshold());
  p.skipEmpty = self->GetEmptySpaceSkipping() ? 1 : 0;
  p.lod = self->GetLOD() ? 1 : 0;
  double b[6];
  tree.worldBounds(b);
  const double diag = std::sqrt((b[1] - b[0]) * (b[1] - b[0]) + (b[3] - b[2]) * (b[3] - b[2]) +
    (b[5] - b[4]) * (b[5] - b[4]));
  const double d = self->GetLODDistance() > 0.0 ? self->GetLODDistance() : 0.25 * diag;
  p.lodDistance = static_cast<float>(d > 0.0 ? d : 1.0);
  p.lodMaxReduction = self->GetLODMaximumReduction();
  p.jitter = self->GetUseJittering() ? 1 : 0;
  p.exactEvaluation = self->GetExactEvaluation() != 0;
  p.jitterSeed = 12345u;
}

//------------------------------------------------------------------------------
void setCropping(vtkRBFVolumeMapper* self, const rbf::Octree& tree, rbf::RenderParams& p)
{
  if (!self->GetCropping())
  {
    return;
  }
  const double N = static_cast<double>(tree.cubeSide());
  auto toU = [&](double w, int a) {
    return ((w - tree.info.origin[a]) / tree.info.spacing[a] + 0.5) / N;
  };
  p.cropping = 1;
  p.croppingFlags = static_cast<uint32_t>(self->GetCroppingRegionFlags());
  const double* cp = self->GetCroppingRegionPlanes();
  for (int a = 0; a < 3; ++a)
  {
    double u0 = toU(cp[2 * a], a), u1 = toU(cp[2 * a + 1], a);
    p.croppingPlanes[2 * a] = static_cast<float>(std::min(u0, u1));
    p.croppingPlanes[2 * a + 1] = static_cast<float>(std::max(u0, u1));
  }
}

//------------------------------------------------------------------------------
void setClipping(vtkRBFVolumeMapper* self, const rbf::Octree& tree, vtkMatrix4x4* worldToData,
  rbf::RenderParams& p)
{
  vtkPlaneCollection* planes = self->GetClippingPlanes();
  if (!planes)
  {
    return;
  }
  int count = planes->GetNumberOfItems();
  if (count > rbf::MaxClipPlanes)
  {
    vtkWarningWithObjectMacro(self, "only the first " << rbf::MaxClipPlanes << " of " << count
                                                      << " clipping planes are used");
    count = rbf::MaxClipPlanes;
  }
  // Normals transform with the transpose of the data-to-world matrix M (worldToData is M^-1).
  vtkNew<vtkMatrix4x4> dataToWorld;
  vtkMatrix4x4::Invert(worldToData, dataToWorld);
  const double N = static_cast<double>(tree.cubeSide());
  p.clipCount = count;
  for (int i = 0; i < count; ++i)
  {
    // Keep the side the normal points to: n . (x - o) >= 0 (world), mapped to octree space
    // through data coordinates, where x_data = origin + spacing * (u N - 0.5).
    vtkPlane* pl = planes->GetItem(i);
    double o[3], nrm[3], od[3], nd[3];
    pl->GetOrigin(o);
    pl->GetNormal(nrm);
    transformPoint(worldToData, o, od);
    for (int a = 0; a < 3; ++a)
    {
      nd[a] = dataToWorld->GetElement(0, a) * nrm[0] + dataToWorld->GetElement(1, a) * nrm[1] +
        dataToWorld->GetElement(2, a) * nrm[2];
    }
    double d = 0.0;
    for (int a = 0; a < 3; ++a)
    {
      p.clipPlanes[i][a] = static_cast<float>(nd[a] * tree.info.spacing[a] * N);
      d += nd[a] * (tree.info.origin[a] - 0.5 * tree.info.spacing[a] - od[a]);
    }
    p.clipPlanes[i][3] = static_cast<float>(d);
  }
}

//------------------------------------------------------------------------------
bool buildParams(vtkRBFVolumeMapper* self, vtkVolumeProperty* prop, const rbf::Octree& tree,
  const PieceClip& piece, const FrameView& v, rbf::RenderParams& p, std::string* err)
{
  rbf::setDefaultParams(p);
  rbf::setOctree(p, tree);
  if (!self->GetUseSkipGrid())
  {
    p.tree.skipGrid = nullptr;
    p.tree.skipGridDepth = -1;
  }
  setRays(tree, v, p);
  if (!prop)
  {
    *err = "the volume has no property";
    return false;
  }
  setTransferFunctions(prop, tree, piece.Faces != 0, p);
  const double sd = sampleDistance(self, tree, v.Scale);
  p.sampleDistance = static_cast<float>(sd);
  if (!setBlendMode(self, prop, p, err))
  {
    return false;
  }
  if (p.blendMode == rbf::BlendMode::Composite)
  {
    rbf::correctOpacity(p.tf, sd, std::max(1e-12, prop->GetScalarOpacityUnitDistance()));
  }
  rbf::updateVisibleInterval(p);
  setShading(prop, tree, p);
  p.normal = static_cast<rbf::NormalMode>(self->GetShadingNormal());
  setLights(self, v, p);
  setLevels(self, tree, v.Scale, p);
  setCropping(self, tree, p);
  setClipping(self, tree, v.WorldToData, p);
  setPieceClip(piece, v, p);
  return true;
}

} // namespace rbfmapper
