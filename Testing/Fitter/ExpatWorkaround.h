// SPDX-License-Identifier: BSD-3-Clause
// Debian 12's expat (2.5.0+deb12u*) carries the backported "reparse deferral" of expat
// 2.6, which breaks VTK < 9.3's reading of XML files with raw appended data (VTK issue
// 19258: every .vti in Data/ and shared/data fails with "not well-formed"). VTK 9.3 fixed
// it by disabling deferral on its parser; for VTK 9.1/9.2 this interposes XML_ParserCreate
// in the executable that includes it (which must export its symbols: ENABLE_EXPORTS) and
// does the same. Harmless where expat has no deferral. Include it in exactly one .cxx.
#pragma once

#include <dlfcn.h>
#include <expat.h>

extern "C" XML_Parser XML_ParserCreate(const XML_Char* encoding)
{
  using Create = XML_Parser (*)(const XML_Char*);
  static Create real = reinterpret_cast<Create>(dlsym(RTLD_NEXT, "XML_ParserCreate"));
  if (!real)
    return nullptr;
  XML_Parser p = real(encoding);
#if defined(XML_MAJOR_VERSION) && (XML_MAJOR_VERSION > 2 || (XML_MAJOR_VERSION == 2 && XML_MINOR_VERSION >= 5))
  using SetDeferral = XML_Bool (*)(XML_Parser, XML_Bool);
  static SetDeferral off = reinterpret_cast<SetDeferral>(dlsym(RTLD_NEXT, "XML_SetReparseDeferralEnabled"));
  if (p && off)
    off(p, XML_FALSE);
#endif
  return p;
}
