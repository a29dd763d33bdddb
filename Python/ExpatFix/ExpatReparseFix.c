// SPDX-License-Identifier: BSD-3-Clause
// LD_PRELOAD shim for ParaView 5.11 / VTK 9.1-9.2 on Debian 12: Debian's expat
// (2.5.0+deb12u*) carries the backported "reparse deferral" of expat 2.6, which breaks
// VTK < 9.3's XML readers on files with appended raw data (VTK issue 19258: every .vti,
// .vtu, ... written by VTK fails with "not well-formed (invalid token)"). VTK 9.3 turns the
// deferral off on its parsers; this library does the same for older VTKs by interposing
// XML_ParserCreate / XML_ParserCreateNS. A plugin cannot do it (the readers are bound to
// expat before any plugin loads), hence a preload:
//   LD_PRELOAD=<prefix>/lib/librbf_expat_reparse_fix.so paraview
// Harmless with an expat that has no deferral (the switch is looked up at run time).
#define _GNU_SOURCE
#include <dlfcn.h>
#include <expat.h>

typedef XML_Bool (*rbf_set_deferral_fn)(XML_Parser, XML_Bool);

static void rbf_disable_deferral(XML_Parser p)
{
  static rbf_set_deferral_fn off = 0;
  static int looked = 0;
  if (!looked)
  {
    off = (rbf_set_deferral_fn)dlsym(RTLD_NEXT, "XML_SetReparseDeferralEnabled");
    looked = 1;
  }
  if (p && off)
  {
    off(p, XML_FALSE);
  }
}

XML_Parser XML_ParserCreate(const XML_Char* encoding)
{
  typedef XML_Parser (*create_fn)(const XML_Char*);
  static create_fn real = 0;
  if (!real)
  {
    real = (create_fn)dlsym(RTLD_NEXT, "XML_ParserCreate");
  }
  if (!real)
  {
    return 0;
  }
  XML_Parser p = real(encoding);
  rbf_disable_deferral(p);
  return p;
}

XML_Parser XML_ParserCreateNS(const XML_Char* encoding, XML_Char sep)
{
  typedef XML_Parser (*create_ns_fn)(const XML_Char*, XML_Char);
  static create_ns_fn real = 0;
  if (!real)
  {
    real = (create_ns_fn)dlsym(RTLD_NEXT, "XML_ParserCreateNS");
  }
  if (!real)
  {
    return 0;
  }
  XML_Parser p = real(encoding, sep);
  rbf_disable_deferral(p);
  return p;
}
