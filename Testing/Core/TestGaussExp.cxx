// SPDX-License-Identifier: BSD-3-Clause
// The evaluator's exponential (rbf::detail::expNonPositive, what gaussExp is on the host)
// against double-precision exp: every 64th float of [-87, 0] (17.5M arguments) within
// 1.5 ulp of the exact value (measured: 0.97 ulp over every float of the range), exact at 0,
// 0 below -87 and for -inf, NaN kept; and a loop that vectorises it gives the scalar bits.
#include "Check.h"

#include "rbf/GaussExp.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

namespace
{
float fromBits(uint32_t b)
{
  float f;
  std::memcpy(&f, &b, sizeof f);
  return f;
}
uint32_t toBits(float f)
{
  uint32_t b;
  std::memcpy(&b, &f, sizeof b);
  return b;
}
} // namespace

int main()
{
  using rbf::detail::expNonPositive;
  double worst = 0.0;
  float worstX = 0.0f;
  long count = 0;
  const uint32_t last = toBits(-87.0f); // negative floats: bits grow with the magnitude
  for (uint32_t b = 0x80000000u; b <= last; b += 64)
  {
    const float x = fromBits(b);
    const double exact = std::exp(static_cast<double>(x));
    const double ulp = std::ldexp(1.0, std::ilogb(static_cast<float>(exact)) - 23);
    const double err = std::fabs(static_cast<double>(expNonPositive(x)) - exact) / ulp;
    if (err > worst)
    {
      worst = err;
      worstX = x;
    }
    ++count;
  }
  std::printf("expNonPositive: %ld arguments in [-87, 0], worst error %.3f ulp at x = %.9g\n",
    count, worst, worstX);
  RBF_CHECK(count > 17000000L);
  RBF_CHECK(worst <= 1.5);

  RBF_CHECK(expNonPositive(0.0f) == 1.0f);
  RBF_CHECK(expNonPositive(-0.0f) == 1.0f);
  RBF_CHECK(expNonPositive(-87.0f) > 0.0f);
  RBF_CHECK(std::fabs(expNonPositive(-87.0f) / std::exp(-87.0) - 1.0) < 1e-6);
  RBF_CHECK(expNonPositive(-87.001f) == 0.0f);
  RBF_CHECK(expNonPositive(-1e30f) == 0.0f);
  RBF_CHECK(expNonPositive(-std::numeric_limits<float>::infinity()) == 0.0f);
  RBF_CHECK(std::isnan(expNonPositive(std::numeric_limits<float>::quiet_NaN())));
  RBF_CHECK(rbf::gaussExp(-0.5f) == expNonPositive(-0.5f));

  // A loop the compiler vectorises (as the evaluator's slot loop) gives the scalar bits.
  {
    float in[64], out[64];
    for (int i = 0; i < 64; ++i)
      in[i] = -0.013f * static_cast<float>(i * i) - 1e-7f * static_cast<float>(i);
    RBF_SIMD_LOOP
    for (int i = 0; i < 64; ++i)
      out[i] = expNonPositive(in[i]);
    for (int i = 0; i < 64; ++i)
      RBF_CHECK(toBits(out[i]) == toBits(expNonPositive(in[i])));
  }
  return RBF_TEST_RESULT();
}
