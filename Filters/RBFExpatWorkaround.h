// SPDX-License-Identifier: BSD-3-Clause
/**
 * The workaround for Debian 12's expat in programs that read VTK XML files with VTK < 9.3.
 *
 * Debian's expat (2.5.0+deb12u*) carries the backported "reparse deferral" of expat 2.6,
 * which breaks VTK < 9.3's XML readers on files with raw appended data (VTK issue 19258:
 * every .vti written by VTK fails with "not well-formed (invalid token)"). VTK 9.3 disables
 * the deferral on its parsers. For older VTKs this header interposes XML_ParserCreate and
 * XML_ParserCreateNS in the executable that includes it and does the same; it is harmless
 * where expat has no deferral (the switch is looked up at run time).
 *
 * Include it in exactly one .cxx of an executable built with ENABLE_EXPORTS (the
 * definitions must be in its dynamic symbol table to take precedence over libexpat's) and
 * linked with ${CMAKE_DL_LIBS}. The `rbf` tool and the benchmarks do. Python and ParaView
 * cannot interpose from a module: see Python/ExpatFix (librbf_expat_reparse_fix.so).
 */
#pragma once

#ifndef _GNU_SOURCE
#define _GNU_SOURCE // RTLD_NEXT
#endif
#include <dlfcn.h>
#include <expat.h>

namespace rbfvtk
{
namespace expat
{
inline void disableReparseDeferral(XML_Parser p)
{
  using SetDeferral = XML_Bool (*)(XML_Parser, XML_Bool);
  static SetDeferral off =
    reinterpret_cast<SetDeferral>(dlsym(RTLD_NEXT, "XML_SetReparseDeferralEnabled"));
  if (p && off)
  {
    off(p, XML_FALSE);
  }
}
}
}

extern "C" XML_Parser XML_ParserCreate(const XML_Char* encoding)
{
  using Create = XML_Parser (*)(const XML_Char*);
  static Create real = reinterpret_cast<Create>(dlsym(RTLD_NEXT, "XML_ParserCreate"));
  if (!real)
  {
    return nullptr;
  }
  XML_Parser p = real(encoding);
  rbfvtk::expat::disableReparseDeferral(p);
  return p;
}

extern "C" XML_Parser XML_ParserCreateNS(const XML_Char* encoding, XML_Char separator)
{
  using CreateNS = XML_Parser (*)(const XML_Char*, XML_Char);
  static CreateNS real = reinterpret_cast<CreateNS>(dlsym(RTLD_NEXT, "XML_ParserCreateNS"));
  if (!real)
  {
    return nullptr;
  }
  XML_Parser p = real(encoding, separator);
  rbfvtk::expat::disableReparseDeferral(p);
  return p;
}
