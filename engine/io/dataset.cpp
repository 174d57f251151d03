#include "io/dataset.hpp"

#include "core/error.hpp"
#include "gen/presets.hpp"
#include "io/athena/athena_reader.hpp"
#include "io/chombo/chombo_reader.hpp"
#include "io/enzo/enzo_reader.hpp"
#include "io/hdf5/hdf5_file.hpp"
#include "io/plotfile.hpp"

#include <charconv>
#include <filesystem>

namespace amrvr::io {

amr::Hierarchy open_dataset(const std::string& spec) {
  constexpr std::string_view prefix = "preset:";
  if (spec.rfind(prefix, 0) != 0) {
    const std::filesystem::path p(spec);
    if (std::filesystem::is_regular_file(p)) {
      if (is_athena_path(p)) return read_athena(p);
      if (is_enzo_output(p)) return read_enzo(p); // a parameter file beside its .hierarchy
      // Chombo is the one HDF5 layout read today: its reader names what a file lacks (or that
      // libhdf5 cannot open it at all).
      if (hdf5::has_hdf5_signature(p)) return read_chombo(p);
      throw DataError(spec +
                      ": expected a data set amrvr reads (an AMReX plotfile directory with a "
                      "Header, or a Chombo HDF5 file), got a file that is not HDF5");
    }
    return read_plotfile(spec); // a directory, or a path that names nothing: its errors
  }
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
