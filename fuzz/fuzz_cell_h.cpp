// Bytes -> parse_cell_header. Only DataError may escape the parser.
#include "core/error.hpp"
#include "io/plotfile_cell_h.hpp"

#include <cstddef>
#include <cstdint>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const auto h = amrvr::io::parse_cell_header(text, "Cell_H");
    const auto again = amrvr::io::parse_cell_header(amrvr::io::format_cell_header(h), "Cell_H");
    AMRVR_ASSERT(again.boxes == h.boxes && again.fabs.size() == h.fabs.size() &&
                 again.ngrow == h.ngrow && again.min.size() == h.min.size());
  } catch (const amrvr::DataError&) {
  }
  return 0;
}
