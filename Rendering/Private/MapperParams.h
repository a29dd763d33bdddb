// SPDX-License-Identifier: BSD-3-Clause
// vtkRBFVolumeMapper's translation of a VTK scene (volume property, camera, lights, the
// mapper's settings) into one frame's rbf::RenderParams, one small function per aspect.
// Internal to the Rendering module.
#pragma once

#include "rbf/Render.h"

#include <string>

class vtkCamera;
class vtkFieldData;
class vtkMatrix4x4;
class vtkRBFVolumeMapper;
class vtkRenderer;
class vtkVolumeProperty;

namespace rbfmapper
{

/// One frame's view: the image size and the camera, as the mapper asks for it.
struct FrameView
{
  vtkRenderer* Renderer = nullptr;
  vtkCamera* Camera = nullptr;
  int Width = 0;
  int Height = 0;
  /// Interactive coarsening of the step and the depth (1 = full quality).
  double Scale = 1.0;
  /// The inverse composite projection of the camera.
  vtkMatrix4x4* NdcToWorld = nullptr;
  /// World to the volume's data coordinates (the inverse of the prop matrix).
  vtkMatrix4x4* WorldToData = nullptr;
};

/// The box one piece of a split volume renders (RBFPieceBounds of the octree's field data)
/// and which of its faces lie inside the whole volume (RBFWholeBounds): only those clip.
struct PieceClip
{
  double Box[6] = { 0, -1, 0, -1, 0, -1 };
  unsigned Faces = 0; // bit 2a: min face of axis a inside the whole, 2a + 1: max face
};

/// The piece clip of an octree's field data; Faces = 0 (no clipping) without both bounds,
/// with malformed ones or where the piece is the whole.
PieceClip pieceClipFromFieldData(vtkFieldData* fd);

/// in through the homogeneous matrix m (divided by w).
void transformPoint(vtkMatrix4x4* m, const double in[3], double out[3]);

/// The camera matrices of a frame: NDC to world for the aspect, world to the prop's data.
void cameraMatrices(vtkCamera* cam, vtkMatrix4x4* propMatrix, double aspect,
  vtkMatrix4x4* ndcToWorld, vtkMatrix4x4* worldToData);

/// Rays through the frustum corners, mapped to data coordinates.
void setRays(const rbf::Octree& tree, const FrameView& v, rbf::RenderParams& p);

/// Colour and scalar opacity tables over the octree's value range (a little beyond), or with
/// sharedRange over the transfer functions' own range: the same on every piece of a split
/// volume, whose octrees each know their own values only.
void setTransferFunctions(
  vtkVolumeProperty* prop, const rbf::Octree& tree, bool sharedRange, rbf::RenderParams& p);

/// The piece box and the frame's rays in data coordinates (RenderParams::pieceFaces).
void setPieceClip(const PieceClip& piece, const FrameView& v, rbf::RenderParams& p);

/// The world step along a ray: the mapper's SampleDistance, or half the smallest spacing.
double sampleDistance(vtkRBFVolumeMapper* self, const rbf::Octree& tree, double scale);

/// The vtkVolumeMapper blend mode and its iso values; false for modes the caster lacks.
bool setBlendMode(vtkRBFVolumeMapper* self, vtkVolumeProperty* prop, rbf::RenderParams& p,
  std::string* err);

/// Shading flag, gradient opacity table and the property's lighting coefficients.
void setShading(vtkVolumeProperty* prop, const rbf::Octree& tree, rbf::RenderParams& p);

/// The renderer's lights that are on (up to rbf::MaxLights; a headlight without one), as
/// directions in data coordinates with their colours times their intensities.
void setLights(vtkRBFVolumeMapper* self, const FrameView& v, rbf::RenderParams& p);

/// Blend count, depth limits, view-dependent LOD, early termination, skipping, jitter.
void setLevels(
  vtkRBFVolumeMapper* self, const rbf::Octree& tree, double scale, rbf::RenderParams& p);

/// vtkVolumeMapper's cropping regions in octree coordinates.
void setCropping(vtkRBFVolumeMapper* self, const rbf::Octree& tree, rbf::RenderParams& p);

/// vtkAbstractMapper's clipping planes in octree coordinates.
void setClipping(vtkRBFVolumeMapper* self, const rbf::Octree& tree, vtkMatrix4x4* worldToData,
  rbf::RenderParams& p);

/// Everything of a frame but its outputs and depth limit.
bool buildParams(vtkRBFVolumeMapper* self, vtkVolumeProperty* prop, const rbf::Octree& tree,
  const PieceClip& piece, const FrameView& v, rbf::RenderParams& p, std::string* err);

} // namespace rbfmapper
