// float <-> half against known bit patterns, round-to-nearest-even ties, and brute force.
#include "core/half.hpp"

#include <doctest/doctest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

using amrvr::float_to_half;
using amrvr::half_to_float;

TEST_CASE("float16: known bit patterns") {
  CHECK(float_to_half(0.0f) == 0x0000);
  CHECK(float_to_half(-0.0f) == 0x8000);
  CHECK(float_to_half(1.0f) == 0x3c00);
  CHECK(float_to_half(-2.0f) == 0xc000);
  CHECK(float_to_half(0.5f) == 0x3800);
  CHECK(float_to_half(0.1f) == 0x2e66);
  CHECK(float_to_half(65504.0f) == 0x7bff);              // largest finite half
  CHECK(float_to_half(std::ldexp(1.0f, -14)) == 0x0400); // smallest normal
  CHECK(float_to_half(std::ldexp(1.0f, -24)) == 0x0001); // smallest subnormal
  CHECK(float_to_half(std::numeric_limits<float>::infinity()) == 0x7c00);
  CHECK(float_to_half(-std::numeric_limits<float>::infinity()) == 0xfc00);
  const std::uint16_t nan = float_to_half(std::numeric_limits<float>::quiet_NaN());
  CHECK((nan & 0x7c00) == 0x7c00);
  CHECK((nan & 0x03ff) != 0);
  CHECK(half_to_float(0x3c00) == 1.0f);
  CHECK(half_to_float(0x7bff) == 65504.0f);
  CHECK(half_to_float(0x0001) == std::ldexp(1.0f, -24));
  CHECK(half_to_float(0x03ff) == std::ldexp(1023.0f, -24));
  CHECK(half_to_float(0xfc00) == -std::numeric_limits<float>::infinity());
  CHECK(std::isnan(half_to_float(0x7e00)));
  CHECK(std::signbit(half_to_float(0x8000)));
}

TEST_CASE("float16: ties round to even, overflow to infinity, underflow to zero") {
  CHECK(float_to_half(1.0f + std::ldexp(1.0f, -11)) == 0x3c00);     // tie -> even 0x3c00
  CHECK(float_to_half(1.0f + 3 * std::ldexp(1.0f, -11)) == 0x3c02); // tie -> even 0x3c02
  CHECK(float_to_half(1.0f + std::ldexp(1.0f, -11) + std::ldexp(1.0f, -20)) == 0x3c01);
  CHECK(float_to_half(65519.0f) == 0x7bff);
  CHECK(float_to_half(65520.0f) == 0x7c00); // tie between 65504 and 65536 -> even (infinity)
  CHECK(float_to_half(1e10f) == 0x7c00);
  CHECK(float_to_half(std::ldexp(1.0f, -25)) == 0x0000);     // tie -> even 0
  CHECK(float_to_half(3 * std::ldexp(1.0f, -25)) == 0x0002); // tie -> even 2
  CHECK(float_to_half(std::ldexp(1.0f, -25) * 1.001f) == 0x0001);
  CHECK(float_to_half(std::ldexp(1.0f, -26)) == 0x0000);
  CHECK(float_to_half(-std::ldexp(1.0f, -30)) == 0x8000);
  // The largest subnormal plus half an ulp rounds up into the normals.
  CHECK(float_to_half(std::ldexp(1.0f, -14) - std::ldexp(1.0f, -25)) == 0x0400);
}

TEST_CASE("float16: every half survives a round trip and random floats go to the nearest half") {
  for (std::uint32_t h = 0; h < 0x10000u; ++h) {
    const auto hh = static_cast<std::uint16_t>(h);
    if ((hh & 0x7c00) == 0x7c00 && (hh & 0x03ff) != 0) continue; // NaN payloads
    REQUIRE(float_to_half(half_to_float(hh)) == hh);
  }
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> mant(-1.0f, 1.0f);
  std::uniform_int_distribution<int> expo(-27, 16);
  for (int i = 0; i < 20000; ++i) {
    const float f = std::ldexp(mant(rng), expo(rng));
    const std::uint16_t h = float_to_half(f);
    const double err = std::fabs(static_cast<double>(half_to_float(h)) - static_cast<double>(f));
    // No neighbouring half is closer (neighbours by bit pattern, same sign).
    for (const int d : {-1, 1}) {
      const int n = static_cast<int>(h & 0x7fff) + d;
      if (n < 0 || n >= 0x7c00) continue;
      const auto nb = static_cast<std::uint16_t>((h & 0x8000) | n);
      const double nerr =
          std::fabs(static_cast<double>(half_to_float(nb)) - static_cast<double>(f));
      CAPTURE(f);
      REQUIRE(err <= nerr);
    }
  }
}
