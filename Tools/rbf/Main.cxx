// SPDX-License-Identifier: BSD-3-Clause
#include "Command.h"

// The readers of `rbf fit` work with VTK < 9.3 and Debian 12's expat (exactly one .cxx of the
// tool includes it; the tool is built with ENABLE_EXPORTS).
#include "RBFExpatWorkaround.h"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <unistd.h>

namespace rbf
{
namespace tool
{

std::vector<Command>& commands()
{
  static std::vector<Command> list;
  return list;
}

void progressLine(const char* what, double fraction)
{
  if (!isatty(2))
    return;
  std::fprintf(stderr, "\r%s %5.1f%%", what, 100.0 * fraction);
  std::fflush(stderr);
}

void progressDone()
{
  if (isatty(2))
    std::fprintf(stderr, "\n");
}

} // namespace tool
} // namespace rbf

static void usage()
{
  auto cmds = rbf::tool::commands();
  std::sort(cmds.begin(), cmds.end(),
    [](const rbf::tool::Command& a, const rbf::tool::Command& b) { return a.name < b.name; });
  std::fprintf(stderr, "usage: rbf <command> [options]   (rbf <command> --help for details)\n\n");
  for (const auto& c : cmds)
    std::fprintf(stderr, "  %-8s %s\n", c.name.c_str(), c.help.c_str());
}

int main(int argc, char** argv)
{
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h"))
  {
    usage();
    return argc < 2 ? 2 : 0;
  }
  for (const auto& c : rbf::tool::commands())
    if (c.name == argv[1])
      return c.main(argc - 1, argv + 1);
  std::fprintf(stderr, "rbf: unknown command '%s'\n", argv[1]);
  usage();
  return 2;
}
