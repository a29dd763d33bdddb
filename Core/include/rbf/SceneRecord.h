// SPDX-License-Identifier: BSD-3-Clause
// A recorded frame: everything rbf::render was given (parameters, node buffer, depth limit)
// and what it produced. vtkRBFVolumeMapper records its frames when its SceneRecordDirectory
// (vtkRBFVolumeMapper::SetSceneRecordDirectory) names a folder, so scenes set up through VTK (camera, transfer function, cropping, clipping,
// opaque geometry) can be replayed on a machine without VTK, e.g. by the CUDA backend on a
// GPU machine (Testing/GPU/TestCudaReplay.cxx).
#pragma once

#include "rbf/RayCast.h"

#include <cstdint>
#include <string>
#include <vector>

namespace rbf
{

struct SceneRecord
{
  RenderParams params; // pointers re-attached to the vectors below by readSceneRecord
  std::vector<PackedNode> nodes;
  std::vector<uint32_t> tails;   // the view's tail bounds (empty: recorded without)
  std::vector<uint16_t> skipGrid; // the view's skip-grid pyramid (empty: recorded without)
  std::vector<float> depthLimit; // empty: none
  std::vector<float> rgba;       // recorded outputs (empty when the frame had none)
  std::vector<uint8_t> rgba8;
  std::vector<float> depth;
};

/// Write the frame p describes (inputs and the outputs it points to) to path, atomically.
bool writeSceneRecord(const std::string& path, const RenderParams& p, std::string* err);

/// Read a record; the returned params point into rec's own buffers (outputs null). Rejects
/// records of another RenderParams layout, truncated or inconsistent files.
bool readSceneRecord(const std::string& path, SceneRecord& rec, std::string* err);

} // namespace rbf
