// SPDX-License-Identifier: BSD-3-Clause
// vtkRBFVolumeMapper::SetSceneRecordDirectory: a frame written as an rbf::SceneRecord, so
// it can be replayed without VTK (Testing/GPU/TestCudaReplay.cxx renders the records with
// CUDA on a GPU machine). Internal to the Rendering module.
#pragma once

#include "rbf/Render.h"

#include <string>

namespace rbfmapper
{
/**
 * Write p into directory dir as <program>[-<first argument>]-<pid>-<counter>.rbfscene: the
 * program and a plain first argument (a test's scene name) tell the records of a test run
 * apart. False with *err when the file cannot be written.
 */
bool recordScene(const char* dir, const rbf::RenderParams& p, std::string* err);
}
