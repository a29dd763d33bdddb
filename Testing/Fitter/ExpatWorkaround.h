// SPDX-License-Identifier: BSD-3-Clause
// The tests use the product's workaround (Filters/RBFExpatWorkaround.h); include it in
// exactly one .cxx of an executable built with ENABLE_EXPORTS.
#pragma once

#include "RBFExpatWorkaround.h"
