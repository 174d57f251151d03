// Bytes -> parse_plotfile_header. Only DataError may escape the parser; anything else (another
// exception, a sanitizer report, a hang) is a bug.
#include "core/error.hpp"
#include "io/plotfile_header.hpp"

#include <cstddef>
#include <cstdint>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const auto h = amrvr::io::parse_plotfile_header(text, "Header");
    // What parses must format and parse again to the same structure.
    const auto again =
        amrvr::io::parse_plotfile_header(amrvr::io::format_plotfile_header(h), "Header");
    AMRVR_ASSERT(again.fields == h.fields && again.domains == h.domains &&
                 again.ratios == h.ratios && again.levels.size() == h.levels.size());
  } catch (const amrvr::DataError&) {
  }
  return 0;
}
