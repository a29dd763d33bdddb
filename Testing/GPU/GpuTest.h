// SPDX-License-Identifier: BSD-3-Clause
// Shared bits of the GPU tests: the skip protocol. A test that finds no usable CUDA device
// prints why and exits with SkipCode, which ctest reports as "Skipped" (SKIP_RETURN_CODE),
// so machines without a GPU (CI) stay green while a GPU machine runs everything.
#pragma once

#include "rbf/CudaDevice.h"

#include <cstdio>
#include <string>

namespace rbftest
{
constexpr int SkipCode = 77;

/// Returns true when a device is usable; otherwise prints "SKIP: ..." and the caller
/// returns SkipCode.
inline bool requireGpu(std::size_t bytes = 0)
{
  rbf::CudaDeviceInfo info;
  std::string why;
  if (!rbf::cudaProbe(bytes, &info, &why))
  {
    std::printf("SKIP: no usable CUDA device: %s\n", why.c_str());
    return false;
  }
  std::printf("device: %s\n", rbf::cudaDescribe(info).c_str());
  return true;
}
} // namespace rbftest
