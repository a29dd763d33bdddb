// SPDX-License-Identifier: BSD-3-Clause
// The parameters of one frame of the ray caster (RayCast.h): POD apart from the node buffer
// and the per-pixel input/output arrays, which each backend points at its own memory (host
// or device).
#pragma once

#include "rbf/Evaluate.h"
#include "rbf/TransferFunction.h"

namespace rbf
{

enum class BlendMode : int32_t
{
  Composite = 0,
  MaximumIntensity = 1,
  MinimumIntensity = 2,
  Isosurface = 3
};

constexpr int MaxClipPlanes = 6;
/// Lights a frame is shaded with: the first in lightDirection/lightDiffuse/lightSpecular, the
/// others in RenderParams::moreLights (a VTK renderer may hold several: ParaView's light kit
/// has five).
constexpr int MaxLights = 8;
constexpr int MaxIsoValues = 8;
/// Entries of the gradient-opacity table (RenderParams::gradientOpacityTable).
constexpr int GradientTableSize = 256;

/**
 * The gradient that shades a sample and scales its gradient opacity (RenderParams::normal,
 * detail::shadingGradient in RayShade.h; Docs/Rendering.md, "Shading normals").
 */
enum class NormalMode : int32_t
{
  /// The analytic gradient of F: exact, but it shows the fit's ripple between the samples
  /// (a cross-hatch on skin and bone).
  Analytic = 0,
  /// Central differences of F over one voxel per axis (normalStep): for a trilinear field
  /// the same operator as VTK's interpolated voxel gradients, and blind to any ripple whose
  /// period divides two voxels (the finest cells'). Six value evaluations.
  CentralDifference = 1
};

/**
 * Everything one frame needs. Layout rule: fields are only ever appended (the CUDA
 * backend copies this struct as-is).
 *
 * Rays. For pixel (x, y) (row 0 at the bottom, VTK's convention) let p = (x + 0.5, y + 0.5):
 *   start(p) = rayOrigin + p.x * rayOriginDx + p.y * rayOriginDy       (octree space)
 *   span(p)  = rayDir    + p.x * rayDirDx    + p.y * rayDirDy          (octree space)
 * The ray runs from start (the near clipping plane) to start + span (the far plane); both are
 * affine in p for perspective and parallel projections alike, so one formula serves both.
 * Distances along the ray (t, sampleDistance, LOD distance, depth limit/output) are WORLD
 * units measured from the start: the kernel divides span by its world length, which needs
 * octreeScale (du/dworld per axis, the diagonal of the world-to-octree map).
 */
struct RenderParams
{
  OctreeView tree;
  int32_t width, height;

  Vec3 rayOrigin, rayOriginDx, rayOriginDy;
  Vec3 rayDir, rayDirDx, rayDirDy;
  Vec3 octreeScale; // du / dworld per axis (> 0)

  /// The data region in octree space: sample centres of the input, [0.5/N, (dims-0.5)/N].
  Vec3 volumeLo, volumeHi;

  float sampleDistance; // world units, > 0
  int32_t blend;        // 1, 4 or 8
  int32_t maxLevel;     // deepest depth evaluated (>= levels: all)

  BlendMode blendMode;
  int32_t isoCount; // Isosurface: number of isoValues used
  float isoValues[MaxIsoValues];

  /// Colour and opacity per sample step (composite/isosurface: opacity corrected for
  /// sampleDistance; MIP/MinIP: raw).
  TransferTable tf;

  int32_t shade;
  float ambient, diffuse, specular, specularPower;
  Vec3 lightDirection; // world, unit, pointing from the surface towards the light

  /// Composite: stop when the accumulated opacity reaches this (> 1 disables).
  float earlyTermination;

  /// Empty-space skipping by node bounds against [visibleLo, visibleHi] (composite), the
  /// running extremum (MIP/MinIP) or the iso values (isosurface). Never changes the image.
  int32_t skipEmpty;
  float visibleLo, visibleHi;

  /// View-dependent level of detail (paper 4.2): every lodDistance (world) travelled inside
  /// the volume the maximum depth drops by one level and the step doubles, at most
  /// lodMaxReduction times and never below depth lodMinLevel.
  int32_t lod;
  float lodDistance;
  int32_t lodMaxReduction;
  int32_t lodMinLevel;

  /// Jitter of the sample grid per pixel (against wood-grain), in [0, 1) steps.
  int32_t jitter;
  uint32_t jitterSeed;

  /// vtkVolumeMapper cropping: planes (xmin, xmax, ymin, ymax, zmin, zmax) in octree space
  /// and the 27-bit region mask (bit of region x + 3y + 9z, 0 = below the min plane).
  int32_t cropping;
  uint32_t croppingFlags;
  float croppingPlanes[6];

  /// Clipping planes in octree space: a point u is kept when dot(n, u) + d >= 0,
  /// clipPlanes[i] = (n.x, n.y, n.z, d).
  int32_t clipCount;
  float clipPlanes[MaxClipPlanes][4];

  /// Optional per-pixel ray end (world distance from the ray start, e.g. opaque geometry
  /// from the z-buffer); null = none.
  const float* depthLimit;

  /// Outputs (any may be null): premultiplied RGBA, 4 per pixel, row-major from the bottom
  /// row; depthOut = world distance of the first sample that contributed (composite,
  /// isosurface) or of the extremum (MIP/MinIP), -1 when nothing did.
  float* rgbaOut;
  uint8_t* rgba8Out;
  float* depthOut;

  /// Gradient opacity (vtkVolumeProperty's; composite only, as in VTK's ray casters): a
  /// sample's opacity is multiplied by gradientOpacityTable, linear between entries and
  /// clamped at its ends, at entry |grad s| * gradientScale, grad s the shading gradient
  /// (`normal`) in data coordinates. The mapper sets gradientScale so that the table's
  /// abscissa is VTK's gradient magnitude (scalar units per average voxel spacing). Entries
  /// in [0, 1]; 0 = off. Scene records made before it load with it off.
  int32_t gradientOpacity;
  float gradientScale;
  float gradientOpacityTable[GradientTableSize];

  /// Piece clipping, for a volume split into disjoint boxes rendered one per process and
  /// composited in visibility order: each ray keeps the lattice samples of its span inside
  /// the box [pieceLo, pieceHi] (data coordinates), half-open at the far face, so that
  /// every sample belongs to exactly one piece. Only the faces whose bit is set are clipped
  /// (bit 2a: the min face of axis a, 2a + 1: the max face); the others lie on the whole
  /// volume's boundary. The faces are crossed with the dataRay* rays (as rayOrigin/rayDir,
  /// in data coordinates): every piece computes them bitwise alike from the shared camera,
  /// whatever its own octree space, and splits the lattice at the same sample. 0 = off.
  /// Last in the struct: scene records made before it load with it off.
  int32_t pieceFaces;
  float pieceLo[3], pieceHi[3];
  Vec3 dataRayOrigin, dataRayOriginDx, dataRayOriginDy;
  Vec3 dataRayDir, dataRayDirDx, dataRayDirDy;

  /// How the CPU backend evaluates F: false (default) = the fast evaluation
  /// (evaluateBlendFast: truncated support and a cheaper exponential, within the error
  /// budget of Docs/Rendering.md, "Error budget"); true = the exact evaluator the fitter and
  /// the sampler use (evaluateBlend). castRay<Mode> evaluates as its Mode says (RayCacheFast).
  /// Scene records made before this field load as exact (what they were rendered with).
  bool exactEvaluation;
  /// The shading gradient (also the one gradient opacity reads); normalStep = one voxel per
  /// axis in octree units (setOctree sets it). Appended: scene records made before it load
  /// as Analytic, what they were rendered with.
  NormalMode normal;
  Vec3 normalStep;

  /// The first light's diffuse and specular colours times its intensity, and the ambient
  /// colours times intensity summed over all lights (vtkLight's; VTK's default light has a
  /// black ambient colour, so `ambient` then adds nothing, as in VTK's own mappers).
  /// Appended: older scene records load them as white.
  Vec3 lightAmbient, lightDiffuse, lightSpecular;

  /// Lights after the first (moreLightCount of them, <= MaxLights - 1), each adding its
  /// diffuse and specular terms as vtkEncodedGradientShader sums a renderer's lights; every
  /// light is directional, as in VTK's CPU ray casters. Appended: older scene records load
  /// with none.
  struct Light
  {
    Vec3 direction; // as lightDirection
    Vec3 diffuse, specular;
  };
  int32_t moreLightCount;
  Light moreLights[MaxLights - 1];
};

} // namespace rbf
