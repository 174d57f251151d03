// Bytes -> parse_enzo_hierarchy and parse_enzo_parameters, then every parsed grid's index box.
// Only DataError may escape; anything else (another exception, a sanitizer report, a hang) is a
// bug.
#include "core/error.hpp"
#include "io/enzo/enzo_hierarchy.hpp"

#include <cstddef>
#include <cstdint>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  amrvr::io::EnzoParameters p;
  p.top_grid_dimensions = {16, 16, 16};
  try {
    p = amrvr::io::parse_enzo_parameters(text, "data0000");
  } catch (const amrvr::DataError&) {
  }
  try {
    const auto grids = amrvr::io::parse_enzo_hierarchy(text, "data0000.hierarchy");
    AMRVR_ASSERT(!grids.empty() && grids[0].level == 0);
    for (std::size_t i = 0; i < grids.size(); ++i) {
      AMRVR_ASSERT(grids[i].id == static_cast<int>(i) + 1);
      if (grids[i].parent != 0)
        AMRVR_ASSERT(grids[static_cast<std::size_t>(grids[i].parent - 1)].level + 1 ==
                     grids[i].level);
      try {
        const amrvr::amr::Box b = amrvr::io::enzo_grid_box(p, grids[i], "data0000.hierarchy");
        AMRVR_ASSERT(amrvr::io::enzo_level_domain(p, grids[i].level).contains(b) && !b.empty());
      } catch (const amrvr::DataError&) {
      }
    }
  } catch (const amrvr::DataError&) {
  }
  return 0;
}
