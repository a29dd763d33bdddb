// SPDX-License-Identifier: BSD-3-Clause
// Timing helpers shared by the VTK-free benchmarks.
#pragma once

#include <algorithm>
#include <ctime>
#include <vector>

namespace rbfbench
{
// Process CPU time (all threads): on a VM shared with other work the wall time of a build
// swings with the load, the CPU time it takes much less.
inline double cpuSeconds()
{
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/// The upper median (0 for no values).
inline double median(std::vector<double> v)
{
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}
} // namespace rbfbench
