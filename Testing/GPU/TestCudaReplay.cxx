// SPDX-License-Identifier: BSD-3-Clause
// The VTK-level image-regression scenes, rendered by CUDA: vtkRBFVolumeMapper records each
// frame it renders when its SceneRecordDirectory is set (rbf::SceneRecord); this test
// replays every record found in RBF_SCENE_DIR (or argv[1]) with the CPU backend (which must
// reproduce the recorded image: the replay is faithful) and with CUDA, whose image must match
// the recorded CPU image to 2/255 per channel and 0.5/255 RMSE, with the same depth.
// Skips (77) without records, and without a usable GPU after the CPU replays.
// See Docs/SceneReplay.md.
#include "Check.h"
#include "GpuTest.h"

#include "rbf/Render.h"
#include "rbf/SceneRecord.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <dirent.h>
#include <string>
#include <vector>

namespace
{

struct Diff
{
  double max = 0, rmse = 0, depthMismatch = 0;
};

Diff compare(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b,
  const std::vector<float>& da, const std::vector<float>& db)
{
  Diff d;
  double sum2 = 0;
  for (size_t i = 0; i < a.size(); ++i)
  {
    const double e = std::fabs(double(a[i]) - double(b[i]));
    d.max = std::max(d.max, e);
    sum2 += e * e;
  }
  d.rmse = a.empty() ? 0.0 : std::sqrt(sum2 / a.size());
  if (!da.empty() && da.size() == db.size())
  {
    size_t bad = 0;
    for (size_t i = 0; i < da.size(); ++i)
    {
      const bool ha = da[i] >= 0, hb = db[i] >= 0;
      if (ha != hb || (ha && std::fabs(da[i] - db[i]) > 1e-3f * std::max(1.0f, std::fabs(da[i]))))
        ++bad;
    }
    d.depthMismatch = double(bad) / da.size();
  }
  return d;
}

} // namespace

int main(int argc, char** argv)
{
  const char* env = std::getenv("RBF_SCENE_DIR");
  const std::string dir = argc > 1 ? argv[1] : (env ? env : "");
  std::vector<std::string> files;
  if (DIR* d = dir.empty() ? nullptr : opendir(dir.c_str()))
  {
    while (dirent* e = readdir(d))
    {
      const std::string n = e->d_name;
      if (n.size() > 9 && n.compare(n.size() - 9, 9, ".rbfscene") == 0)
        files.push_back(dir + "/" + n);
    }
    closedir(d);
  }
  std::sort(files.begin(), files.end());
  if (files.empty())
  {
    std::printf("SKIP: no scene records in '%s' (record them with the mapper's "
                "SceneRecordDirectory, see Docs/SceneReplay.md)\n",
      dir.c_str());
    return rbftest::SkipCode;
  }
  // Without a GPU the records are still replayed on the CPU (a check of the records and of
  // the replay), then the test skips.
  const bool haveGpu = rbftest::requireGpu();

  double worstMax = 0, worstRmse = 0, worstReplay = 0;
  int scenes = 0, gridded = 0; // gridded: recorded with the skip grid the frame used
  for (const std::string& path : files)
  {
    rbf::SceneRecord rec;
    std::string err;
    if (!rbf::readSceneRecord(path, rec, &err))
    {
      std::printf("%s\n", err.c_str());
      RBF_CHECK(false);
      continue;
    }
    if (rec.rgba8.empty())
      continue; // only 8-bit frames are recorded by the mapper
    rbf::RenderParams p = rec.params;
    const size_t px = static_cast<size_t>(p.width) * p.height;
    std::vector<uint8_t> cpu(4 * px), gpu(4 * px);
    std::vector<float> dcpu(rec.depth.empty() ? 0 : px), dgpu(rec.depth.empty() ? 0 : px);
    p.rgba8Out = cpu.data();
    p.depthOut = dcpu.empty() ? nullptr : dcpu.data();
    rbf::Backend used;
    RBF_CHECK(rbf::render(p, rbf::Backend::CPU, &used, &err));
    const Diff replay = compare(cpu, rec.rgba8, dcpu, rec.depth);
    const std::string name = path.substr(path.find_last_of('/') + 1);
    // The recording machine's CPU may round its math library differently: 1 unit.
    RBF_CHECK(replay.max <= 1.0);
    worstReplay = std::max(worstReplay, replay.max);
    ++scenes;
    gridded += p.tree.skipGrid != nullptr;
    if (!haveGpu)
    {
      std::printf("%-52s %4dx%-4d grid %2d CPU replay max %g\n", name.c_str(), p.width, p.height,
        p.tree.skipGrid ? p.tree.skipGridDepth : 0, replay.max);
      continue;
    }
    p.rgba8Out = gpu.data();
    p.depthOut = dgpu.empty() ? nullptr : dgpu.data();
    const bool ok = rbf::render(p, rbf::Backend::CUDA, &used, &err);
    if (!ok)
      std::printf("CUDA failed: %s\n", err.c_str());
    RBF_CHECK(ok && used == rbf::Backend::CUDA);
    const Diff d = compare(gpu, rec.rgba8, dgpu, rec.depth);
    std::printf("%-52s %4dx%-4d grid %2d CPU replay max %g | CUDA max %g rmse %.3f depth "
                "mismatch %.2f%%\n",
      name.c_str(), p.width, p.height, p.tree.skipGrid ? p.tree.skipGridDepth : 0, replay.max,
      d.max, d.rmse, 100 * d.depthMismatch);
    RBF_CHECK(d.max <= 2.0);
    RBF_CHECK(d.rmse <= 0.5);
    RBF_CHECK(d.depthMismatch <= 0.01);
    worstMax = std::max(worstMax, d.max);
    worstRmse = std::max(worstRmse, d.rmse);
  }
  RBF_CHECK(scenes > 0);
  if (!haveGpu)
  {
    std::printf("%d recorded scenes (%d with their skip grid) replayed on the CPU, worst max "
                "%g/255\n",
      scenes, gridded, worstReplay);
    return RBF_TEST_RESULT() == 0 ? rbftest::SkipCode : 1;
  }
  std::printf("%d recorded scenes (%d with their skip grid): CUDA vs recorded CPU image worst "
              "max %g/255, worst RMSE %.3f/255; CPU replay worst max %g/255\n",
    scenes, gridded, worstMax, worstRmse, worstReplay);
  return RBF_TEST_RESULT();
}
