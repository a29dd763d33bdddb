// SPDX-License-Identifier: BSD-3-Clause
// libFuzzer target over rbf::readOctreeFromMemory (build with clang, -DRBF_ENABLE_FUZZING=ON;
// run: fuzzReadOctree -max_total_time=300 CORPUS_COPY Testing/Fuzz/corpus).
#include "FuzzHarness.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
  rbffuzz::fuzzOne(data, size);
  return 0;
}
