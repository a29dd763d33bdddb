// SPDX-License-Identifier: BSD-3-Clause
// Regression test over the fuzz corpus (Testing/Fuzz/corpus, built with any compiler): every
// file goes through the same harness as the libFuzzer target, which aborts on a reader that
// misbehaves. Also requires that the hand-made malformed files are all rejected and the
// hand-made valid ones accepted, so the corpus keeps meaning what its names say.
#include "FuzzHarness.h"

#include <dirent.h>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

int main(int argc, char* argv[])
{
  if (argc < 2)
  {
    std::fprintf(stderr, "usage: %s CORPUS_DIR\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1];
  DIR* d = opendir(dir.c_str());
  if (!d)
  {
    std::fprintf(stderr, "cannot open %s\n", dir.c_str());
    return 1;
  }
  std::vector<std::string> names;
  while (dirent* e = readdir(d))
    if (e->d_name[0] != '.')
      names.push_back(e->d_name);
  closedir(d);
  int files = 0, accepted = 0, failures = 0, bad = 0, good = 0;
  for (const std::string& n : names)
  {
    std::ifstream f(dir + "/" + n, std::ios::binary);
    std::vector<unsigned char> b((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    rbffuzz::fuzzOne(b.data(), b.size());
    ++files;
    rbf::Octree t;
    std::string err;
    const bool ok = rbf::readOctreeFromMemory(b.data(), b.size(), t, 0, &err);
    accepted += ok;
    if (n.rfind("bad-", 0) == 0)
    {
      ++bad;
      if (ok)
      {
        std::fprintf(stderr, "%s: a hand-made malformed file was accepted\n", n.c_str());
        ++failures;
      }
      else
        std::printf("  %-32s %s\n", n.c_str(), err.c_str());
    }
    if (n.rfind("good-", 0) == 0)
    {
      ++good;
      if (!ok)
      {
        std::fprintf(stderr, "%s: a hand-made valid file was rejected: %s\n", n.c_str(), err.c_str());
        ++failures;
      }
    }
  }
  std::printf("%d corpus files (%d hand-made malformed, %d hand-made valid), %d accepted as a whole\n",
    files, bad, good, accepted);
  if (files == 0 || bad == 0 || good == 0)
  {
    std::fprintf(stderr, "the corpus is missing\n");
    return 1;
  }
  return failures ? 1 : 0;
}
