// float <-> binary16 conversion (vk/half.hpp): known answers, exhaustive round trips, and rounding
// checked against the two neighbouring halfs of random floats.
#include "vk/half.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

using amrvr::vk::float_to_half;
using amrvr::vk::half_to_float;

TEST_CASE("vk half: known values") {
  CHECK(float_to_half(0.0F) == 0x0000);
  CHECK(float_to_half(-0.0F) == 0x8000);
  CHECK(float_to_half(1.0F) == 0x3C00);
  CHECK(float_to_half(-2.0F) == 0xC000);
  CHECK(float_to_half(65504.0F) == 0x7BFF);
  CHECK(float_to_half(65519.99F) == 0x7BFF);
  CHECK(float_to_half(65520.0F) == 0x7C00); // the tie rounds to even: infinity
  CHECK(float_to_half(std::numeric_limits<float>::infinity()) == 0x7C00);
  CHECK(std::isnan(half_to_float(float_to_half(std::numeric_limits<float>::quiet_NaN()))));
  CHECK(float_to_half(5.9604644775390625e-8F) == 0x0001);  // smallest subnormal
  CHECK(float_to_half(2.98023223876953125e-8F) == 0x0000); // exactly half of it: tie to even 0
  CHECK(float_to_half(6.103515625e-5F) == 0x0400);         // smallest normal
  CHECK(float_to_half(1.0F + 1.0F / 2048.0F) == 0x3C00);   // tie to even
  CHECK(float_to_half(1.0F + 3.0F / 2048.0F) == 0x3C02);   // tie to even (up)
  CHECK(half_to_float(0x3555) == doctest::Approx(0.333251953125));
}

TEST_CASE("vk half: every half survives half -> float -> half") {
  int wrong = 0;
  for (std::uint32_t h = 0; h < 0x10000U; ++h) {
    const auto h16 = static_cast<std::uint16_t>(h);
    const float f = half_to_float(h16);
    if (std::isnan(f)) {
      wrong += ((h16 & 0x7C00U) != 0x7C00U || (h16 & 0x3FFU) == 0);
      continue;
    }
    wrong += float_to_half(f) != h16;
  }
  CHECK(wrong == 0);
}

TEST_CASE("vk half: random floats round to the nearest half") {
  std::mt19937 rng(99);
  int wrong = 0;
  for (int i = 0; i < 200000; ++i) {
    const float f = std::ldexp(static_cast<float>(rng()) / 4294967296.0F, static_cast<int>(rng() % 44) - 28) *
                    ((rng() & 1U) != 0 ? -1.0F : 1.0F);
    const std::uint16_t h = float_to_half(f);
    const double got = half_to_float(h);
    const double fd = f;
    // No half is closer: compare with the neighbours one ulp either side.
    const double err = std::abs(got - fd);
    for (int step : {-1, 1}) {
      const auto n = static_cast<std::uint16_t>(h + step);
      if ((n & 0x7C00U) == 0x7C00U || ((h ^ n) & 0x8000U) != 0) continue;
      wrong += std::abs(static_cast<double>(half_to_float(n)) - fd) < err;
    }
  }
  CHECK(wrong == 0);
}
