#pragma once
// IEEE 754 binary16 <-> binary32, written out so the wire format does not depend on compiler
// support for _Float16. Rounding is to nearest, ties to even; overflow gives infinity; NaN stays
// NaN (quiet).
#include <cstdint>

namespace amrvr::cluster {

[[nodiscard]] std::uint16_t float_to_half(float f);
[[nodiscard]] float half_to_float(std::uint16_t h);

} // namespace amrvr::cluster
