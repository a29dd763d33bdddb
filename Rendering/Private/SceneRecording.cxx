// SPDX-License-Identifier: BSD-3-Clause
#include "Private/SceneRecording.h"

#include "rbf/SceneRecord.h"

#include <atomic>
#include <fstream>
#include <unistd.h>

namespace rbfmapper
{
namespace
{
std::string programName()
{
  std::string name = "frame";
  std::ifstream cmd("/proc/self/cmdline", std::ios::binary);
  std::string arg0, arg1;
  if (cmd && std::getline(cmd, arg0, '\0'))
  {
    std::getline(cmd, arg1, '\0');
    name = arg0.substr(arg0.find_last_of('/') + 1);
    if (!arg1.empty() && arg1[0] != '-' && arg1.find('/') == std::string::npos)
    {
      name += "-" + arg1;
    }
  }
  return name;
}
}

bool recordScene(const char* dir, const rbf::RenderParams& p, std::string* err)
{
  static std::atomic<int> counter(0);
  const std::string path = std::string(dir) + "/" + programName() + "-" +
    std::to_string(static_cast<long>(getpid())) + "-" + std::to_string(counter++) + ".rbfscene";
  return rbf::writeSceneRecord(path, p, err);
}
}
