// SPDX-License-Identifier: BSD-3-Clause
// ParaView 5.11's VTK (< 9.3) cannot read .vti files with raw appended data on Debian 12,
// whose expat carries a backported "reparse deferral" (VTK issue 19258). When the plugin
// loads, ParaView's XML parser library is loaded already; librbf_expat_reparse_fix.so (built
// beside this library where the workaround is needed, Python/ExpatFix) redirects its parser
// creation to one with the deferral off, so opening a .vti after loading the plugin works
// without an LD_PRELOAD. Where the library is absent (a VTK that needs no workaround) this
// does nothing.
#include <dlfcn.h>

#include <string>

namespace
{
void anchor() {}

struct ExpatFixOnLoad
{
  ExpatFixOnLoad()
  {
    Dl_info info;
    if (!dladdr(reinterpret_cast<void*>(&anchor), &info) || !info.dli_fname)
    {
      return;
    }
    std::string dir = info.dli_fname;
    const std::string::size_type slash = dir.find_last_of('/');
    dir = slash == std::string::npos ? std::string(".") : dir.substr(0, slash);
    void* lib = dlopen((dir + "/librbf_expat_reparse_fix.so").c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!lib)
    {
      return;
    }
    using Apply = int (*)();
    if (auto apply = reinterpret_cast<Apply>(dlsym(lib, "rbf_expat_fix_apply")))
    {
      apply();
    }
  }
};

const ExpatFixOnLoad onLoad;
}
