// SPDX-License-Identifier: BSD-3-Clause
// One node's Gaussian with its per-node constants resolved (centre in octree units, inverse
// widths, weights): what the evaluator computes from a PackedNode before the exponential.
// Kept per ray by the CPU's SlotCache, and precomputed for every node once per upload by the
// CUDA backend (OctreeView::terms), where it saves each evaluated slot the dequantisation
// and three divisions; read there as two 16-byte loads, like a node.
#pragma once

#include "rbf/HostDevice.h"

namespace rbf
{

struct alignas(16) NodeTerm
{
  float mx, my, mz, ix, iy, iz, w0, w1;
};
static_assert(sizeof(NodeTerm) == 32, "NodeTerm is two 16-byte words");

RBF_HOSTDEV RBF_INLINE NodeTerm loadTerm(const NodeTerm* p)
{
#if defined(__CUDA_ARCH__)
  // Written once per upload, read-only during kernels: the read-only path, 2 x 128 bits.
  const float4* q = reinterpret_cast<const float4*>(p);
  const float4 a = __ldg(q), b = __ldg(q + 1);
  NodeTerm t;
  t.mx = a.x;
  t.my = a.y;
  t.mz = a.z;
  t.ix = a.w;
  t.iy = b.x;
  t.iz = b.y;
  t.w0 = b.z;
  t.w1 = b.w;
  return t;
#else
  return *p;
#endif
}

} // namespace rbf
