// SPDX-License-Identifier: BSD-3-Clause
#include "ImageDisplay.h"

#include "vtkOpenGLHelper.h"
#include "vtkOpenGLRenderUtilities.h"
#include "vtkOpenGLRenderWindow.h"
#include "vtkOpenGLShaderCache.h"
#include "vtkOpenGLState.h"
#include "vtkOpenGLVertexArrayObject.h"
#include "vtkRenderer.h"
#include "vtkShaderProgram.h"
#include "vtkTextureObject.h"
#include "vtk_glew.h"

namespace rbfmapper
{
namespace
{
const char* const QuadVS = "//VTK::System::Dec\n"
                           "in vec4 vertexMC;\n"
                           "in vec2 tcoordMC;\n"
                           "out vec2 tcoordVC;\n"
                           "void main()\n"
                           "{\n"
                           "  tcoordVC = tcoordMC;\n"
                           "  gl_Position = vertexMC;\n"
                           "}\n";
const char* const QuadFS = "//VTK::System::Dec\n"
                           "//VTK::Output::Dec\n"
                           "in vec2 tcoordVC;\n"
                           "uniform sampler2D source;\n"
                           "void main()\n"
                           "{\n"
                           "  gl_FragData[0] = texture2D(source, tcoordVC);\n"
                           "}\n";
}

ImageDisplay::ImageDisplay() = default;
ImageDisplay::~ImageDisplay() = default;

bool ImageDisplay::draw(vtkRenderer* ren, int width, int height, const unsigned char* rgba)
{
  auto* ctx = vtkOpenGLRenderWindow::SafeDownCast(ren->GetRenderWindow());
  if (!ctx)
  {
    return false;
  }
  int vpW, vpH, vpX, vpY;
  ren->GetTiledSizeAndOrigin(&vpW, &vpH, &vpX, &vpY);
  this->Texture->SetContext(ctx);
  const bool onePerPixel = width == vpW && height == vpH;
  const int filter = onePerPixel ? vtkTextureObject::Nearest : vtkTextureObject::Linear;
  this->Texture->SetMinificationFilter(filter);
  this->Texture->SetMagnificationFilter(filter);
  this->Texture->SetWrapS(vtkTextureObject::ClampToEdge);
  this->Texture->SetWrapT(vtkTextureObject::ClampToEdge);
  if (!this->Texture->Create2DFromRaw(static_cast<unsigned int>(width),
        static_cast<unsigned int>(height), 4, VTK_UNSIGNED_CHAR, const_cast<unsigned char*>(rgba)))
  {
    return false;
  }
  if (!this->Quad)
  {
    this->Quad.reset(new vtkOpenGLHelper);
  }
  vtkShaderProgram* prog = ctx->GetShaderCache()->ReadyShaderProgram(QuadVS, QuadFS, "");
  if (!prog)
  {
    return false;
  }
  if (prog != this->Quad->Program)
  {
    this->Quad->Program = prog;
    this->Quad->VAO->ShaderProgramChanged();
  }
  vtkOpenGLState* ostate = ctx->GetState();
  // The rays already stopped at the opaque geometry: the image lies on the near plane and
  // leaves the depth buffer as it is.
  vtkOpenGLState::ScopedglDepthMask depthMask(ostate);
  vtkOpenGLState::ScopedglBlendFuncSeparate blendFunc(ostate);
  ostate->vtkglDepthMask(GL_FALSE);
  ostate->vtkglEnable(GL_BLEND);
  ostate->vtkglBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA); // premultiplied colours
  const float z = 2.0f * 1e-6f - 1.0f;
  float verts[12] = { -1.f, -1.f, z, 1.f, -1.f, z, 1.f, 1.f, z, -1.f, 1.f, z };
  float tcoords[8] = { 0.f, 0.f, 1.f, 0.f, 1.f, 1.f, 0.f, 1.f };
  this->Texture->Activate();
  prog->SetUniformi("source", this->Texture->GetTextureUnit());
  vtkOpenGLRenderUtilities::RenderQuad(verts, tcoords, prog, this->Quad->VAO);
  this->Texture->Deactivate();
  return true;
}

void ImageDisplay::release(vtkWindow* w)
{
  this->Texture->ReleaseGraphicsResources(w);
  if (this->Quad)
  {
    this->Quad->ReleaseGraphicsResources(w);
    this->Quad.reset();
  }
}
}
