// SPDX-License-Identifier: BSD-3-Clause
#include "rbf/TransferFunction.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace rbf
{

namespace
{
template <typename P, typename F>
void samplePiecewise(std::vector<P> pts, double lo, double hi, int stride, float* out, F channel,
  int channels)
{
  std::sort(pts.begin(), pts.end(), [](const P& a, const P& b) { return a.x < b.x; });
  for (int i = 0; i < TransferTableSize; ++i)
  {
    double x = lo + (hi - lo) * i / double(TransferTableSize - 1);
    for (int c = 0; c < channels; ++c)
    {
      double v;
      if (x <= pts.front().x)
        v = channel(pts.front(), c);
      else if (x >= pts.back().x)
        v = channel(pts.back(), c);
      else
      {
        auto it = std::upper_bound(
          pts.begin(), pts.end(), x, [](double xv, const P& p) { return xv < p.x; });
        const P& b = *it;
        const P& a = *(it - 1);
        double f = b.x > a.x ? (x - a.x) / (b.x - a.x) : 1.0;
        v = channel(a, c) + f * (channel(b, c) - channel(a, c));
      }
      if (!std::isfinite(v))
        v = 0.0;
      out[i * stride + c] = static_cast<float>(std::min(1.0, std::max(0.0, v)));
    }
  }
}
} // namespace

void fillTransferTable(TransferTable& t, double lo, double hi, const std::vector<ColorPoint>& color,
  const std::vector<OpacityPoint>& opacity)
{
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi))
  {
    double m = std::isfinite(lo) ? lo : 0.0;
    lo = m - 0.5;
    hi = m + 0.5;
  }
  t.rangeLo = static_cast<float>(lo);
  t.rangeHi = static_cast<float>(hi);
  if (color.empty())
    std::fill(t.rgb, t.rgb + 3 * TransferTableSize, 1.0f);
  else
    samplePiecewise(color, lo, hi, 3, t.rgb,
      [](const ColorPoint& p, int c) { return c == 0 ? p.r : (c == 1 ? p.g : p.b); }, 3);
  if (opacity.empty())
    std::fill(t.opacity, t.opacity + TransferTableSize, 0.0f);
  else
    samplePiecewise(opacity, lo, hi, 1, t.opacity, [](const OpacityPoint& p, int) { return p.a; }, 1);
}

void correctOpacity(TransferTable& t, double sampleDistance, double unitDistance)
{
  if (!(sampleDistance > 0.0) || !(unitDistance > 0.0))
    return;
  double e = sampleDistance / unitDistance;
  for (int i = 0; i < TransferTableSize; ++i)
  {
    double a = std::min(1.0, std::max(0.0, double(t.opacity[i])));
    t.opacity[i] = static_cast<float>(a >= 1.0 ? 1.0 : 1.0 - std::pow(1.0 - a, e));
  }
}

bool visibleInterval(const TransferTable& t, float* lo, float* hi)
{
  int first = -1, last = -1;
  for (int i = 0; i < TransferTableSize; ++i)
    if (t.opacity[i] > 0.0f)
    {
      if (first < 0)
        first = i;
      last = i;
    }
  if (first < 0)
  {
    // An empty interval that rejects every finite value.
    *lo = std::numeric_limits<float>::max();
    *hi = -std::numeric_limits<float>::max();
    return false;
  }
  const double w = double(t.rangeHi) - double(t.rangeLo);
  auto at = [&](int i) { return double(t.rangeLo) + w * i / double(TransferTableSize - 1); };
  // Interpolation makes the opacity non-zero strictly between a zero entry and its non-zero
  // neighbour, so the interval reaches out to the zero entries; float rounding of the
  // lookup gets one more entry of slack.
  *lo = first == 0 ? -std::numeric_limits<float>::max()
                   : static_cast<float>(at(std::max(0, first - 2)));
  *hi = last == TransferTableSize - 1 ? std::numeric_limits<float>::max()
                                      : static_cast<float>(at(std::min(TransferTableSize - 1, last + 2)));
  return true;
}

const char* transferPresetNames() { return "ct-skin, ct-bone, mri, iso"; }

bool transferPreset(const std::string& name, double lo, double hi, TransferPreset* out)
{
  const double w = hi - lo;
  auto at = [&](double f) { return lo + f * w; };
  TransferPreset p;
  if (name == "ct-skin")
  {
    p.color = { { at(0.0), 0.35, 0.1, 0.05 }, { at(0.15), 0.75, 0.45, 0.3 }, { at(0.3), 0.95, 0.75, 0.6 },
      { at(1.0), 1.0, 1.0, 0.95 } };
    p.opacity = { { at(0.0), 0.0 }, { at(0.12), 0.0 }, { at(0.22), 0.6 }, { at(1.0), 0.9 } };
    p.shade = true;
  }
  else if (name == "ct-bone")
  {
    p.color = { { at(0.0), 0.5, 0.3, 0.2 }, { at(0.45), 0.85, 0.75, 0.6 }, { at(1.0), 1.0, 1.0, 0.95 } };
    p.opacity = { { at(0.0), 0.0 }, { at(0.45), 0.0 }, { at(0.6), 0.8 }, { at(1.0), 0.95 } };
    p.shade = true;
  }
  else if (name == "mri")
  {
    p.color = { { at(0.0), 0.0, 0.0, 0.0 }, { at(1.0), 1.0, 1.0, 1.0 } };
    p.opacity = { { at(0.0), 0.0 }, { at(0.1), 0.0 }, { at(1.0), 0.15 } };
    p.shade = false;
  }
  else if (name == "iso")
  {
    p.color = { { at(0.0), 0.7, 0.8, 1.0 }, { at(1.0), 0.7, 0.8, 1.0 } };
    p.opacity = { { at(0.0), 1.0 }, { at(1.0), 1.0 } };
    p.shade = true;
    p.isosurface = true;
    p.isoValue = at(0.5);
  }
  else
    return false;
  *out = p;
  return true;
}

} // namespace rbf
