#pragma once
// IEEE 754 binary16 conversion, written out so nothing depends on compiler support for _Float16:
// half-precision volumes (R16_SFLOAT images, converted before staging so uploads move half the
// bytes) and float16 partial images on the cluster wire. Round to nearest even, like the GPU's own
// float->half conversions; NaN stays NaN, overflow becomes infinity, tiny values become subnormals.
#include <bit>
#include <cstdint>

namespace amrvr {

inline std::uint16_t float_to_half(float value) {
  const std::uint32_t f = std::bit_cast<std::uint32_t>(value);
  const std::uint32_t sign = (f >> 16U) & 0x8000U;
  const std::uint32_t abs = f & 0x7FFFFFFFU;
  if (abs > 0x7F800000U) return static_cast<std::uint16_t>(sign | 0x7E00U); // NaN (quiet)
  if (abs >= 0x477FF000U)
    return static_cast<std::uint16_t>(sign | 0x7C00U); // rounds to >= 65520: inf
  if (abs < 0x38800000U) {
    // Subnormal half (or zero): value = m * 2^-24 with m rounded to nearest even.
    if (abs < 0x33000000U)
      return static_cast<std::uint16_t>(sign); // below half the smallest subnormal
    const std::uint32_t exp = abs >> 23U;
    const std::uint32_t mant = (abs & 0x7FFFFFU) | 0x800000U;
    const std::uint32_t shift = 126U - exp; // 14 .. 24 for exp 112 .. 102
    std::uint32_t h = mant >> shift;
    const std::uint32_t rem = mant & ((1U << shift) - 1U);
    const std::uint32_t halfway = 1U << (shift - 1U);
    if (rem > halfway || (rem == halfway && (h & 1U) != 0)) ++h;
    return static_cast<std::uint16_t>(sign | h);
  }
  // Normal: rebias the exponent (127 -> 15) and round the 23-bit mantissa to 10 bits; a carry out
  // of the mantissa correctly bumps the exponent.
  std::uint32_t h = ((abs - 0x38000000U) >> 13U);
  const std::uint32_t rem = abs & 0x1FFFU;
  if (rem > 0x1000U || (rem == 0x1000U && (h & 1U) != 0)) ++h;
  return static_cast<std::uint16_t>(sign | h);
}

inline float half_to_float(std::uint16_t h) {
  const std::uint32_t sign = (std::uint32_t{h} & 0x8000U) << 16U;
  const std::uint32_t exp = (h >> 10U) & 0x1FU;
  const std::uint32_t mant = h & 0x3FFU;
  if (exp == 0x1FU) return std::bit_cast<float>(sign | 0x7F800000U | (mant << 13U));
  if (exp == 0) {
    // Subnormal: mant * 2^-24, exact in float.
    const float v = static_cast<float>(mant) * 5.9604644775390625e-8F;
    return sign != 0 ? -v : v;
  }
  return std::bit_cast<float>(sign | ((exp + 112U) << 23U) | (mant << 13U));
}

} // namespace amrvr
