// SPDX-License-Identifier: BSD-3-Clause
// LD_PRELOAD shim for ParaView 5.11 / VTK 9.1-9.2 on Debian 12: Debian's expat
// (2.5.0+deb12u*) carries the backported "reparse deferral" of expat 2.6, which breaks
// VTK < 9.3's XML readers on files with appended raw data (VTK issue 19258: every .vti,
// .vtu, ... written by VTK fails with "not well-formed (invalid token)"). VTK 9.3 turns the
// deferral off on its parsers; this library does the same for older VTKs by interposing
// XML_ParserCreate / XML_ParserCreateNS. A plugin cannot do it (the readers are bound to
// expat before any plugin loads), hence a preload:
//   LD_PRELOAD=<prefix>/lib/librbf_expat_reparse_fix.so paraview
//
// Without the preload, rbf_expat_fix_apply() does the same in a running process: it points
// the loaded VTK XML parser library's references to XML_ParserCreate / XML_ParserCreateNS
// (their GOT entries) at this library's versions. The rbfvolume Python package and the
// examples call it through ctypes; then RTLD_NEXT does not reach expat (this library is not
// linked to it, so that the preload binds whatever expat the program loads) and the real
// functions are looked up in libexpat.so.1 by name.
// Harmless with an expat that has no deferral (the switch is looked up at run time).
#define _GNU_SOURCE
#include <dlfcn.h>
#include <elf.h>
#include <expat.h>
#include <link.h>
#include <stdint.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

typedef XML_Bool (*rbf_set_deferral_fn)(XML_Parser, XML_Bool);

// The real expat function: the next definition after this library (preloaded), else
// libexpat's own (loaded with dlopen, where the next definition may be out of reach).
static void* rbf_real(const char* name)
{
  void* f = dlsym(RTLD_NEXT, name);
  if (!f)
  {
    void* lib = dlopen("libexpat.so.1", RTLD_LAZY);
    if (lib)
    {
      f = dlsym(lib, name);
    }
  }
  return f;
}

static void rbf_disable_deferral(XML_Parser p)
{
  static rbf_set_deferral_fn off = 0;
  static int looked = 0;
  if (!looked)
  {
    off = (rbf_set_deferral_fn)rbf_real("XML_SetReparseDeferralEnabled");
    looked = 1;
  }
  if (p && off)
  {
    off(p, XML_FALSE);
  }
}

// The implementations, static so that the GOT patch below gets their own addresses (an
// exported name's address may resolve to libexpat's definition).
static XML_Parser rbf_parser_create(const XML_Char* encoding)
{
  typedef XML_Parser (*create_fn)(const XML_Char*);
  static create_fn real = 0;
  if (!real)
  {
    real = (create_fn)rbf_real("XML_ParserCreate");
  }
  if (!real)
  {
    return 0;
  }
  XML_Parser p = real(encoding);
  rbf_disable_deferral(p);
  return p;
}

static XML_Parser rbf_parser_create_ns(const XML_Char* encoding, XML_Char sep)
{
  typedef XML_Parser (*create_ns_fn)(const XML_Char*, XML_Char);
  static create_ns_fn real = 0;
  if (!real)
  {
    real = (create_ns_fn)rbf_real("XML_ParserCreateNS");
  }
  if (!real)
  {
    return 0;
  }
  XML_Parser p = real(encoding, sep);
  rbf_disable_deferral(p);
  return p;
}

XML_Parser XML_ParserCreate(const XML_Char* encoding)
{
  return rbf_parser_create(encoding);
}

XML_Parser XML_ParserCreateNS(const XML_Char* encoding, XML_Char sep)
{
  return rbf_parser_create_ns(encoding, sep);
}

#if defined(__x86_64__) || defined(__aarch64__)
#if defined(__x86_64__)
#define RBF_R_JUMP_SLOT R_X86_64_JUMP_SLOT
#define RBF_R_GLOB_DAT R_X86_64_GLOB_DAT
#else
#define RBF_R_JUMP_SLOT R_AARCH64_JUMP_SLOT
#define RBF_R_GLOB_DAT R_AARCH64_GLOB_DAT
#endif

// Point one GOT entry at f, making its page writable for the write if RELRO protected it.
static int rbf_patch_slot(void** slot, void* f)
{
  if (*slot == f)
  {
    return 0;
  }
  const uintptr_t page = (uintptr_t)sysconf(_SC_PAGESIZE);
  void* start = (void*)((uintptr_t)slot & ~(page - 1));
  if (mprotect(start, page, PROT_READ | PROT_WRITE) != 0)
  {
    return 0;
  }
  *slot = f;
  return 1;
}

// In the relocations [rela, rela + size) of one object, the entries that bind
// XML_ParserCreate / XML_ParserCreateNS.
static int rbf_patch_relocations(ElfW(Addr) base, const ElfW(Rela) * rela, size_t size,
  const ElfW(Sym) * symtab, const char* strtab)
{
  int patched = 0;
  for (size_t i = 0; i < size / sizeof(ElfW(Rela)); ++i)
  {
    const unsigned type = (unsigned)ELF64_R_TYPE(rela[i].r_info);
    if (type != RBF_R_JUMP_SLOT && type != RBF_R_GLOB_DAT)
    {
      continue;
    }
    const char* name = strtab + symtab[ELF64_R_SYM(rela[i].r_info)].st_name;
    void* f = 0;
    if (strcmp(name, "XML_ParserCreate") == 0)
    {
      f = (void*)&rbf_parser_create;
    }
    else if (strcmp(name, "XML_ParserCreateNS") == 0)
    {
      f = (void*)&rbf_parser_create_ns;
    }
    if (f)
    {
      patched += rbf_patch_slot((void**)(base + rela[i].r_offset), f);
    }
  }
  return patched;
}

static int rbf_patch_object(struct dl_phdr_info* info, size_t size, void* data)
{
  (void)size;
  int* patched = (int*)data;
  if (!info->dlpi_name || !strstr(info->dlpi_name, "vtkIOXMLParser"))
  {
    return 0;
  }
  for (int h = 0; h < info->dlpi_phnum; ++h)
  {
    if (info->dlpi_phdr[h].p_type != PT_DYNAMIC)
    {
      continue;
    }
    const ElfW(Dyn)* dyn = (const ElfW(Dyn)*)(info->dlpi_addr + info->dlpi_phdr[h].p_vaddr);
    const ElfW(Rela)* jmprel = 0;
    const ElfW(Rela)* rela = 0;
    size_t jmprelSize = 0, relaSize = 0;
    const ElfW(Sym)* symtab = 0;
    const char* strtab = 0;
    for (; dyn->d_tag != DT_NULL; ++dyn)
    {
      // glibc has turned these into addresses already (x86_64, aarch64).
      switch (dyn->d_tag)
      {
        case DT_JMPREL:
          jmprel = (const ElfW(Rela)*)dyn->d_un.d_ptr;
          break;
        case DT_PLTRELSZ:
          jmprelSize = dyn->d_un.d_val;
          break;
        case DT_RELA:
          rela = (const ElfW(Rela)*)dyn->d_un.d_ptr;
          break;
        case DT_RELASZ:
          relaSize = dyn->d_un.d_val;
          break;
        case DT_SYMTAB:
          symtab = (const ElfW(Sym)*)dyn->d_un.d_ptr;
          break;
        case DT_STRTAB:
          strtab = (const char*)dyn->d_un.d_ptr;
          break;
        default:
          break;
      }
    }
    if (!symtab || !strtab)
    {
      continue;
    }
    if (jmprel)
    {
      *patched += rbf_patch_relocations(info->dlpi_addr, jmprel, jmprelSize, symtab, strtab);
    }
    if (rela)
    {
      *patched += rbf_patch_relocations(info->dlpi_addr, rela, relaSize, symtab, strtab);
    }
  }
  return 0;
}

/**
 * Make the VTK XML parser library already loaded in this process (libvtkIOXMLParser*) call
 * this library's XML_ParserCreate / XML_ParserCreateNS. Returns the number of references
 * redirected now (0 when there is nothing to do, e.g. the library is not loaded yet, or
 * already redirected or preloaded), or -1 where this platform is not supported.
 */
int rbf_expat_fix_apply(void)
{
  int patched = 0;
  dl_iterate_phdr(rbf_patch_object, &patched);
  return patched;
}

#else
int rbf_expat_fix_apply(void)
{
  return -1;
}
#endif
