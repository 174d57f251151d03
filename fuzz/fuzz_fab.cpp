// Bytes -> parse_fab_header, then decoding of whatever data follows it (bounded by what is
// there, as the reader bounds it by the file size). Only DataError may escape.
#include "core/error.hpp"
#include "io/fab.hpp"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  try {
    const auto h = amrvr::io::parse_fab_header(bytes, "Cell_D_00000 offset 0");
    AMRVR_ASSERT(h.header_bytes <= size);
    const std::size_t available =
        (size - h.header_bytes) / static_cast<std::size_t>(h.format.bytes());
    const std::size_t count = static_cast<std::size_t>(
        std::min<std::uint64_t>(available, static_cast<std::uint64_t>(h.box.num_cells()) *
                                               static_cast<std::uint64_t>(h.ncomp)));
    std::vector<double> out(count);
    amrvr::io::decode_reals(bytes.data() + h.header_bytes, count, h.format, out.data());
    const auto again = amrvr::io::parse_fab_header(
        amrvr::io::format_fab_header(h.format, h.box, h.ncomp), "again");
    AMRVR_ASSERT(again.box == h.box && again.ncomp == h.ncomp && again.format == h.format);
  } catch (const amrvr::DataError&) {
  }
  return 0;
}
