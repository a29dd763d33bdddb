// SPDX-License-Identifier: BSD-3-Clause
// A tiny assertion helper for the core tests (no test framework dependency, so the
// sanitizer build needs nothing beyond the compiler).
#pragma once

#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace rbftest
{
inline int& failures()
{
  static int n = 0;
  return n;
}
} // namespace rbftest

#define RBF_CHECK(cond)                                                                            \
  do                                                                                               \
  {                                                                                                \
    if (!(cond))                                                                                   \
    {                                                                                              \
      std::fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond);               \
      ++rbftest::failures();                                                                       \
    }                                                                                              \
  } while (0)

#define RBF_CHECK_NEAR(a, b, tol)                                                                  \
  do                                                                                               \
  {                                                                                                \
    double _a = (a), _b = (b), _t = (tol);                                                         \
    if (!(std::fabs(_a - _b) <= _t))                                                               \
    {                                                                                              \
      std::fprintf(stderr, "%s:%d: CHECK_NEAR failed: %s = %.9g, %s = %.9g, tol %.3g\n", __FILE__, \
        __LINE__, #a, _a, #b, _b, _t);                                                             \
      ++rbftest::failures();                                                                       \
    }                                                                                              \
  } while (0)

#define RBF_TEST_RESULT()                                                                          \
  (rbftest::failures() ? (std::fprintf(stderr, "%d check(s) failed\n", rbftest::failures()), 1)  \
                       : (std::printf("all checks passed\n"), 0))
