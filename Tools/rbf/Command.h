// SPDX-License-Identifier: BSD-3-Clause
// Subcommand registry of the `rbf` tool: each Command*.cxx defines
//   static rbf::tool::Registration reg("name", "one-line help", &main);
#pragma once

#include <string>
#include <vector>

namespace rbf
{
namespace tool
{

using CommandMain = int (*)(int argc, char** argv); // argv[0] is the subcommand name

struct Command
{
  std::string name;
  std::string help;
  CommandMain main;
};

std::vector<Command>& commands();

struct Registration
{
  Registration(const char* name, const char* help, CommandMain main)
  {
    commands().push_back(Command{ name, help, main });
  }
};

/// Progress line on a terminal (stderr is a tty), nothing otherwise.
void progressLine(const char* what, double fraction);
void progressDone();

} // namespace tool
} // namespace rbf
