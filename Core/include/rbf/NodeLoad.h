// SPDX-License-Identifier: BSD-3-Clause
// Reading a PackedNode as the paper's two 16-byte loads (section 3.6). A struct copy in
// device code is split by the compiler into one load per field that is used (up to seven
// narrow loads per node); reading the node as two uint4 through the read-only path gives
// two LDG.E.128.CONSTANT in the SASS. On the host this is a plain copy.
#pragma once

#include "rbf/Node.h"

namespace rbf
{

RBF_HOSTDEV RBF_INLINE PackedNode loadNode(const PackedNode* p)
{
#if defined(__CUDA_ARCH__)
  // PackedNode is alignas(16) and node buffers are cudaMalloc'ed (256-byte aligned), so
  // both halves are aligned 16-byte words. The buffer is never written while a kernel
  // reads it, which is what __ldg (ld.global.nc) needs.
  union
  {
    uint4 v[2];
    PackedNode n;
  } u;
  const uint4* q = reinterpret_cast<const uint4*>(p);
  u.v[0] = __ldg(q);
  u.v[1] = __ldg(q + 1);
  return u.n;
#else
  return *p;
#endif
}

/// Only the first word (the child index) of a node; traversal steps need nothing else.
RBF_HOSTDEV RBF_INLINE uint32_t loadFirstChild(const PackedNode* p)
{
#if defined(__CUDA_ARCH__)
  return __ldg(&p->firstChild);
#else
  return p->firstChild;
#endif
}

} // namespace rbf
