#pragma once
// Comparisons of 8-bit RGBA images (row-major, 4 bytes a pixel) for tests of encoded frames, and of
// the renderers' double images.
#include "render/frame.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <vector>

namespace amrvr::test {

// Largest difference of any channel, in 8-bit steps.
inline int max_channel_diff(const std::vector<std::uint8_t>& a,
                            const std::vector<std::uint8_t>& b) {
  REQUIRE(a.size() == b.size());
  int d = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    d = std::max(d, std::abs(int(a[i]) - int(b[i])));
  return d;
}

// PSNR over the RGB channels, peak 255; 1e9 for identical images.
inline double psnr_rgb(const std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b) {
  REQUIRE(a.size() == b.size());
  double se = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (i % 4 == 3) continue;
    const double d = double(a[i]) - double(b[i]);
    se += d * d;
    ++n;
  }
  return se == 0.0 ? 1e9 : 10.0 * std::log10(255.0 * 255.0 * double(n) / se);
}

// Largest difference of any channel of two renderer images of the same size.
inline double image_max_abs_diff(const render::Image& a, const render::Image& b) {
  REQUIRE(a.rgba.size() == b.rgba.size());
  double d = 0.0;
  for (std::size_t i = 0; i < a.rgba.size(); ++i)
    d = std::max(d, std::abs(a.rgba[i] - b.rgba[i]));
  return d;
}

} // namespace amrvr::test
