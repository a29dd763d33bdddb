// SPDX-License-Identifier: BSD-3-Clause
// vtkRBFVolumeMapper::Render's display of the ray-cast image. Internal to the Rendering module.
#pragma once

#include "vtkNew.h"

#include <memory>

class vtkOpenGLHelper;
class vtkRenderer;
class vtkTextureObject;
class vtkWindow;

namespace rbfmapper
{
/**
 * Draws a premultiplied RGBA8 image of width x height rays over the renderer's whole
 * viewport, in front of its depth buffer, blended "over" what is there.
 *
 * The image's pixel (x, y) is the ray through the viewport point ((x + 0.5) / width,
 * (y + 0.5) / height), so its texel centres are mapped onto exactly those points (texture
 * coordinates 0..1 over the viewport). vtkRayCastImageDisplayHelper maps the texel centres
 * onto the viewport's corners instead, which resamples the image by a shift that grows from
 * +1/2 pixel at one edge to -1/2 at the other, blending most pixels with a neighbour's ray
 * (up to 63/255 on a silhouette). With one texel per pixel the texture is read with nearest
 * filtering, each pixel bit for bit its ray; a coarser image (ImageSampleDistance > 1,
 * interactive coarsening) is interpolated linearly.
 */
class ImageDisplay
{
public:
  ImageDisplay();
  ~ImageDisplay();
  ImageDisplay(const ImageDisplay&) = delete;
  ImageDisplay& operator=(const ImageDisplay&) = delete;

  /// False (nothing drawn) where the renderer's window is not an OpenGL window.
  bool draw(vtkRenderer* ren, int width, int height, const unsigned char* rgba);
  void release(vtkWindow* w);

private:
  vtkNew<vtkTextureObject> Texture;
  std::unique_ptr<vtkOpenGLHelper> Quad;
};
}
