// SPDX-License-Identifier: BSD-3-Clause
// Transfer function tables read by the ray-cast kernel on the host and the device: colour
// (RGB) and opacity sampled on a fixed number of entries over a scalar range, looked up with
// linear interpolation. Fixed-size arrays keep RenderParams a pointer-free POD that a CUDA
// kernel receives by value (it fits the 32 KB kernel-parameter limit of sm_70+ with CUDA 12.1+).
#pragma once

#include "rbf/HostDevice.h"

#include <string>
#include <vector>

namespace rbf
{

/// Entries per table. 1024 keeps the sharp ramps of CT presets (a few tens of scalar units
/// over a 0..4095 range) within one entry of the control points.
constexpr int TransferTableSize = 1024;

/**
 * Piecewise-linear colour and opacity over [rangeLo, rangeHi], sampled at
 * entry i <-> scalar rangeLo + i * (rangeHi - rangeLo) / (TransferTableSize - 1).
 * Scalars outside the range clamp to the end entries (VTK's clamping behaviour).
 * opacity[] is the opacity of one sample step (already corrected for the sample distance
 * against the property's scalar opacity unit distance), except for MIP/MinIP where it is
 * the raw opacity.
 */
struct TransferTable
{
  float rangeLo;
  float rangeHi;
  float rgb[3 * TransferTableSize];
  float opacity[TransferTableSize];
};

/// Continuous table position of a scalar, clamped to [0, TransferTableSize - 1].
RBF_HOSTDEV RBF_INLINE float tablePosition(const TransferTable& t, float v)
{
  float w = t.rangeHi - t.rangeLo;
  float p = w > 0.0f ? (v - t.rangeLo) / w * static_cast<float>(TransferTableSize - 1) : 0.0f;
  if (!(p > 0.0f)) // also catches NaN
    p = 0.0f;
  if (p > static_cast<float>(TransferTableSize - 1))
    p = static_cast<float>(TransferTableSize - 1);
  return p;
}

/// Opacity at a table position (tablePosition of the scalar).
RBF_HOSTDEV RBF_INLINE float opacityAt(const TransferTable& t, float p)
{
  int i = static_cast<int>(p);
  if (i > TransferTableSize - 2)
    i = TransferTableSize - 2;
  float f = p - static_cast<float>(i);
  return t.opacity[i] + f * (t.opacity[i + 1] - t.opacity[i]);
}

/// Colour at a table position (tablePosition of the scalar): a sample that needs opacity
/// and colour computes the position once (one division).
RBF_HOSTDEV RBF_INLINE void colorAt(const TransferTable& t, float p, float* r, float* g, float* b)
{
  int i = static_cast<int>(p);
  if (i > TransferTableSize - 2)
    i = TransferTableSize - 2;
  float f = p - static_cast<float>(i);
  const float* c0 = t.rgb + 3 * i;
  const float* c1 = c0 + 3;
  *r = c0[0] + f * (c1[0] - c0[0]);
  *g = c0[1] + f * (c1[1] - c0[1]);
  *b = c0[2] + f * (c1[2] - c0[2]);
}

// ---- host-side helpers (no VTK; the mapper fills the tables from vtkVolumeProperty) ----

/// A control point of a piecewise-linear function of the scalar.
struct ColorPoint
{
  double x, r, g, b;
};
struct OpacityPoint
{
  double x, a;
};

/// Sample piecewise-linear control points (any order; clamped outside) into the table over
/// [lo, hi]. Empty colour list gives white, empty opacity list gives zero opacity.
void fillTransferTable(TransferTable& t, double lo, double hi, const std::vector<ColorPoint>& color,
  const std::vector<OpacityPoint>& opacity);

/// Turn per-unit-distance opacity into per-step opacity: a' = 1 - (1 - a)^(step / unit).
void correctOpacity(TransferTable& t, double sampleDistance, double unitDistance);

/**
 * The scalar interval outside which the looked-up opacity is exactly zero, conservative
 * for the linear interpolation between entries: [lo, hi], with lo = -inf / hi = +inf when an
 * end entry is non-zero (clamping extends it). Returns false when the table is all zero
 * (then nothing is visible and lo > hi).
 */
bool visibleInterval(const TransferTable& t, float* lo, float* hi);

/**
 * Named transfer-function styles of the tool and the benchmark, in fractions of the data
 * range [lo, hi] (so they fit any CT scaling). See Docs/Rendering.md.
 *   ct-skin  opacity ramps in over 12..22 % (air to soft tissue), skin tones, shaded
 *   ct-bone  opacity ramps in over 45..60 %, ivory, shaded
 *   mri      gray ramp, low linear opacity, unshaded
 *   iso      isosurface at 50 % (isoFraction), pale blue, shaded
 * opacity is per unitDistance of world length; the caller picks unitDistance (the tool and
 * the benchmark use the smallest spacing).
 */
struct TransferPreset
{
  std::vector<ColorPoint> color;
  std::vector<OpacityPoint> opacity;
  bool shade = false;
  bool isosurface = false;
  double isoValue = 0.0;
};

/// Fill out for a preset name over [lo, hi]; false for an unknown name.
bool transferPreset(const std::string& name, double lo, double hi, TransferPreset* out);

/// "ct-skin, ct-bone, mri, iso"
const char* transferPresetNames();

} // namespace rbf
