#include "io/dataset.hpp"

#include "core/error.hpp"
#include "gen/presets.hpp"
#include "io/plotfile.hpp"

#include <charconv>

namespace amrvr::io {

amr::Hierarchy open_dataset(const std::string& spec) {
  constexpr std::string_view prefix = "preset:";
  if (spec.rfind(prefix, 0) != 0) return read_plotfile(spec);
  // preset:NAME or preset:NAME:SEED
  std::string rest = spec.substr(prefix.size());
  std::uint64_t seed = 1;
  if (const auto colon = rest.find(':'); colon != std::string::npos) {
    const std::string s = rest.substr(colon + 1);
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), seed);
    if (ec != std::errc{} || end != s.data() + s.size() || s.empty())
      throw DataError("data set '" + spec + "': seed '" + s + "' is not a non-negative integer");
    rest.resize(colon);
  }
  return gen::make_preset(rest, seed);
}

} // namespace amrvr::io
