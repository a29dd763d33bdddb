// SPDX-License-Identifier: BSD-3-Clause
// CRC-32 (ISO-HDLC / zlib / PNG: reflected polynomial 0xEDB88320, initial and final XOR
// 0xFFFFFFFF), so a .rbf file's checksums can be checked with any standard tool.
#pragma once

#include <cstddef>
#include <cstdint>

namespace rbf
{

/// CRC-32 of n bytes, continuing from a previous result (0 to start): crc32(b, crc32(a)) ==
/// crc32(a + b).
uint32_t crc32(const void* data, size_t n, uint32_t previous = 0);

} // namespace rbf
