// SPDX-License-Identifier: BSD-3-Clause
// Host/device qualification for code shared by the CPU (OpenMP) and CUDA paths.
// Under a plain C++ compiler the macros vanish, so the same function body is
// compiled for both (the NanoVDB __hostdev__ / pbrt-v4 PBRT_CPU_GPU idiom).
#pragma once

#if defined(__CUDACC__)
#define RBF_HOSTDEV __host__ __device__
#define RBF_DEVICE __device__
#define RBF_INLINE __forceinline__
#else
#define RBF_HOSTDEV
#define RBF_DEVICE
// Forced as on the device: GCC left axisState and the slot helpers as calls in the ray
// casters' inner loops (~6 % of a frame in call overhead alone).
#if defined(__GNUC__)
#define RBF_INLINE inline __attribute__((always_inline))
#else
#define RBF_INLINE inline
#endif
#endif

// Before a host/device function template that calls its argument's member (withFrameKind):
// instantiated with a host-only member (the CPU tile table, the CUDA wavefront's host loop) it
// is host code, and nvcc's check of host calls from __host__ __device__ code does not apply.
#if defined(__CUDACC__)
#define RBF_HOSTDEV_TEMPLATE_CALLS_ANY _Pragma("nv_exec_check_disable")
#else
#define RBF_HOSTDEV_TEMPLATE_CALLS_ANY
#endif

// A short fixed-count loop whose iterations are independent (a depth's blend slots):
// vectorised on the host (OpenMP SIMD; selects in it by bit masks, detail::selectBits),
// unrolled on the device.
#if defined(__CUDACC__)
#define RBF_SIMD_LOOP _Pragma("unroll")
#elif defined(_OPENMP)
#define RBF_SIMD_LOOP _Pragma("omp simd")
#else
#define RBF_SIMD_LOOP
#endif

#include <cstdint>
#include <cmath>

namespace rbf
{

/// Minimal POD 3-vector usable in device code (GLM is used on the host side only).
struct Vec3
{
  float x, y, z;
};

RBF_HOSTDEV RBF_INLINE Vec3 make_vec3(float x, float y, float z)
{
  Vec3 v;
  v.x = x;
  v.y = y;
  v.z = z;
  return v;
}
/// Rounded float product and sum that the CUDA compiler may not fuse into one FMA. The
/// ray geometry (pixel rays, sample positions, clipping planes) goes through Vec3 and so
/// gets the same bits on the CPU (no FMA in the default x86-64 build) and the GPU: a
/// one-ulp difference in a ray's entry can add or drop a whole sample of the lattice, which
/// is a visible pixel difference, not a rounding one.
RBF_HOSTDEV RBF_INLINE float mulRn(float a, float b)
{
#if defined(__CUDA_ARCH__)
  return __fmul_rn(a, b);
#else
  return a * b;
#endif
}
RBF_HOSTDEV RBF_INLINE float addRn(float a, float b)
{
#if defined(__CUDA_ARCH__)
  return __fadd_rn(a, b);
#else
  return a + b;
#endif
}
/// Division and square root of the ray geometry and the lattice decisions, IEEE
/// round-to-nearest on the GPU even when CudaRender.cu is compiled with -use_fast_math
/// (RBF_CUDA_FAST_MATH), which otherwise makes `/` and sqrtf approximate: an ulp there moves
/// a ray's entry, a cell exit or a LOD boundary, i.e. adds or drops a sample.
RBF_HOSTDEV RBF_INLINE float divRn(float a, float b)
{
#if defined(__CUDA_ARCH__)
  return __fdiv_rn(a, b);
#else
  return a / b;
#endif
}
RBF_HOSTDEV RBF_INLINE float sqrtRn(float a)
{
#if defined(__CUDA_ARCH__)
  return __fsqrt_rn(a);
#else
  return sqrtf(a);
#endif
}

RBF_HOSTDEV RBF_INLINE Vec3 operator+(Vec3 a, Vec3 b) { return make_vec3(addRn(a.x, b.x), addRn(a.y, b.y), addRn(a.z, b.z)); }
RBF_HOSTDEV RBF_INLINE Vec3 operator-(Vec3 a, Vec3 b) { return make_vec3(addRn(a.x, -b.x), addRn(a.y, -b.y), addRn(a.z, -b.z)); }
RBF_HOSTDEV RBF_INLINE Vec3 operator*(Vec3 a, float s) { return make_vec3(mulRn(a.x, s), mulRn(a.y, s), mulRn(a.z, s)); }
RBF_HOSTDEV RBF_INLINE Vec3 operator*(float s, Vec3 a) { return make_vec3(mulRn(a.x, s), mulRn(a.y, s), mulRn(a.z, s)); }
RBF_HOSTDEV RBF_INLINE float dot(Vec3 a, Vec3 b)
{
  return addRn(addRn(mulRn(a.x, b.x), mulRn(a.y, b.y)), mulRn(a.z, b.z));
}
RBF_HOSTDEV RBF_INLINE float get(const Vec3& v, int a) { return a == 0 ? v.x : (a == 1 ? v.y : v.z); }
RBF_HOSTDEV RBF_INLINE void set(Vec3& v, int a, float s)
{
  if (a == 0)
    v.x = s;
  else if (a == 1)
    v.y = s;
  else
    v.z = s;
}

} // namespace rbf
