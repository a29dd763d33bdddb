// SPDX-License-Identifier: BSD-3-Clause
// exp(x), x <= 0, of the Gaussians: the one exponential of the evaluator.
#pragma once

#include "rbf/HostDevice.h"

#include <cstring>

namespace rbf
{
namespace detail
{

RBF_HOSTDEV RBF_INLINE float bitsAsFloat(int32_t i)
{
#if defined(__CUDA_ARCH__)
  return __int_as_float(i);
#else
  float f;
  std::memcpy(&f, &i, sizeof f);
  return f;
#endif
}

RBF_HOSTDEV RBF_INLINE int32_t floatAsBits(float f)
{
#if defined(__CUDA_ARCH__)
  return __float_as_int(f);
#else
  int32_t i;
  std::memcpy(&i, &f, sizeof i);
  return i;
#endif
}

/// c ? a : b by bit masks: a select that loop vectorisers take without if-conversion (GCC
/// if-converts at most one float select per loop body, and none under -ftrapping-math).
RBF_HOSTDEV RBF_INLINE float selectBits(bool c, float a, float b)
{
#if defined(__CUDA_ARCH__)
  return c ? a : b;
#else
  const int32_t m = -static_cast<int32_t>(c);
  return bitsAsFloat((floatAsBits(a) & m) | (floatAsBits(b) & ~m));
#endif
}

/**
 * exp(x) for x <= 0 in plain float arithmetic: no table, no branch, no library call, so a
 * loop over a depth's blend slots vectorises (SSE2 in the default x86-64 build: four slots
 * in one pass). The classic Cody-Waite reduction x = n ln2 + r with ln2 split in two
 * (0.693359375 has 9 bits, so n * it is exact for |n| < 2^15), rint by the 1.5 * 2^23
 * trick, and a degree-7 polynomial for e^r on |r| <= ln2 / 2 (Cephes' expf coefficients);
 * 2^n is put into the exponent bits. Error within 2 ulp of exp over [-87, 0]
 * (core.TestGaussExp checks every float of that range against double precision).
 * Below -87 it returns 0 (exp there is < 1.7e-38: nothing a float sum of O(1) terms can
 * show, and no subnormal arithmetic). NaN in gives NaN out.
 */
RBF_HOSTDEV RBF_INLINE float expNonPositive(float x)
{
  const float magic = 12582912.0f; // 1.5 * 2^23: x + magic rounds x to an integer
  const float xc = selectBits(x < -87.0f, -87.0f, x);
  const float k = xc * 1.44269504088896341f + magic;
  const float n = k - magic; // rint(x / ln2), |n| <= 126
  const int32_t ni = floatAsBits(k) - floatAsBits(magic);
  float r = xc - n * 0.693359375f;
  r = r - n * -2.12194440e-4f;
  float p = 1.9875691500e-4f;
  p = p * r + 1.3981999507e-3f;
  p = p * r + 8.3334519073e-3f;
  p = p * r + 4.1665795894e-2f;
  p = p * r + 1.6666665459e-1f;
  p = p * r + 5.0000001201e-1f;
  const float y = p * (r * r) + r + 1.0f;
  // The exponent field by an unsigned shift: for a NaN argument ni is garbage (the result
  // is NaN through y either way) and a signed shift would overflow.
  const float e = y * bitsAsFloat(static_cast<int32_t>(static_cast<uint32_t>(ni + 127) << 23));
  return selectBits(x < -87.0f, 0.0f, e);
}

/// Below this exponent the fast exponential is 0: the truncated support of the Gaussians in
/// the renderer's fast evaluation (exp(-24) = 3.8e-11 of a node's weight w1).
constexpr float FastExpCutoff = 24.0f;

/**
 * exp(x) for x <= 0, the renderer's fast evaluation (RenderParams::exactEvaluation off):
 * 2^(x log2 e) split into 2^n 2^f, |f| <= 1/2, with a degree-4 polynomial for 2^f fitted
 * for relative error (2.7e-6 at most over [-1/2, 1/2]) and no Cody-Waite split (the product
 * x log2 e rounds by at most 24 x 2^-24 in the exponent, a relative 1e-6 where the result is
 * below exp(-18)). 0 below -FastExpCutoff (truncated support). Docs/Rendering.md, "Error
 * budget", adds these up.
 */
RBF_HOSTDEV RBF_INLINE float fastExpNonPositive(float x)
{
  const float magic = 12582912.0f; // 1.5 * 2^23: y + magic rounds y to an integer
  const float y = selectBits(x < -FastExpCutoff, -FastExpCutoff, x) * 1.44269504088896341f;
  const float k = y + magic;
  const float n = k - magic; // rint(y), |n| <= 35
  const int32_t ni = floatAsBits(k) - floatAsBits(magic);
  const float f = y - n;
  float p = 9.570101276040077e-3f;
  p = p * f + 5.591786280274391e-2f;
  p = p * f + 2.40247443318367e-1f;
  p = p * f + 6.931217908859253e-1f;
  p = p * f + 9.999992847442627e-1f;
  const float e = p * bitsAsFloat(static_cast<int32_t>(static_cast<uint32_t>(ni + 127) << 23));
  return selectBits(x < -FastExpCutoff, 0.0f, e);
}

} // namespace detail

/// exp(x) of the Gaussian (x <= 0) in the renderer's fast evaluation: detail::
/// fastExpNonPositive on the host; on the device the hardware exp2 (__expf), whose error
/// (2 ulp + 2^-21.4 |x| relative) is within the same budget, with the same cutoff.
RBF_HOSTDEV RBF_INLINE float gaussExpFast(float x)
{
#if defined(__CUDA_ARCH__)
  return x < -detail::FastExpCutoff ? 0.0f : __expf(x);
#else
  return detail::fastExpNonPositive(x);
#endif
}

/**
 * exp(x) of the Gaussian (x <= 0). Host: expNonPositive (vectorisable; libm's expf is a
 * call per slot, which kept the CPU evaluator's sums in memory across calls). Device:
 * CUDA's expf, or with the CMake option RBF_CUDA_FAST_EXP the hardware exp2 (__expf:
 * ex2.approx, two instructions instead of about ten; a few 1e-7 relative where the
 * Gaussian matters). The backends differ by the ulps by which their exponentials differ;
 * the outward 16-bit quantisation of node bounds is far wider.
 */
RBF_HOSTDEV RBF_INLINE float gaussExp(float x)
{
#if defined(__CUDA_ARCH__) && defined(RBF_CUDA_FAST_EXP)
  return __expf(x);
#elif defined(__CUDA_ARCH__)
  return expf(x);
#else
  return detail::expNonPositive(x);
#endif
}

} // namespace rbf
