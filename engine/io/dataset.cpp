#include "io/dataset.hpp"

#include "core/error.hpp"
#include "gen/presets.hpp"
#include "io/athena/athena_reader.hpp"
#include "io/chombo/chombo_reader.hpp"
#include "io/enzo/enzo_reader.hpp"
#include "io/flash/flash_reader.hpp"
#include "io/hdf5/hdf5_file.hpp"
#include "io/plotfile.hpp"

#include <array>
#include <charconv>
#include <utility>

namespace amrvr::io {
namespace {

constexpr std::string_view kPreset = "preset:";

constexpr std::array<std::pair<Format, const char*>, 5> kFormats{{{Format::Amrex, "amrex"},
                                                                  {Format::Chombo, "chombo"},
                                                                  {Format::Flash, "flash"},
                                                                  {Format::Enzo, "enzo"},
                                                                  {Format::Athena, "athena"}}};

const char* kLookedFor = "an AMReX plotfile directory with a Header, a Chombo .hdf5/.h5 file with "
                         "a Chombo_global group, a FLASH HDF5 file with the datasets `unknown "
                         "names` and `refine level`, an Enzo parameter file next to its "
                         ".hierarchy, or an Athena++ .athdf file";

bool is_preset(const std::string& spec) {
  return spec.rfind(kPreset, 0) == 0;
}

// FORMAT:PATH split; Auto and the whole spec when it has no format prefix.
std::pair<Format, std::string> split_format(const std::string& spec) {
  const auto colon = spec.find(':');
  if (colon != std::string::npos)
    for (const auto& [f, name] : kFormats)
      if (spec.compare(0, colon, name) == 0) return {f, spec.substr(colon + 1)};
  return {Format::Auto, spec};
}

[[noreturn]] void undetected(const std::filesystem::path& path, const std::string& found) {
  throw DataError(path.string() + ": expected a data set amrvr reads (" + kLookedFor + "), got " +
                  found);
}

amr::Hierarchy read_as(Format format, const std::filesystem::path& path) {
  switch (format) {
  case Format::Amrex:
    return read_plotfile(path);
  case Format::Chombo:
    return read_chombo(path);
  case Format::Flash:
    return read_flash(path);
  case Format::Enzo:
    return read_enzo(path);
  case Format::Athena:
    return read_athena(path);
  case Format::Auto:
    break;
  }
  throw DataError(path.string() + ": expected a format, got none"); // detect_format decides Auto
}

amr::Hierarchy open_preset(const std::string& spec) {
  std::string rest = spec.substr(kPreset.size());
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

} // namespace

const char* format_name(Format format) {
  for (const auto& [f, name] : kFormats)
    if (f == format) return name;
  return "auto";
}

Format parse_format(const std::string& name, const std::string& where) {
  for (const auto& [f, n] : kFormats)
    if (name == n) return f;
  throw DataError(where + ": expected amrex, chombo, flash, enzo or athena, got '" + name + "'");
}

std::string with_format(const std::string& dataset, Format format) {
  if (format == Format::Auto) return dataset;
  if (is_preset(dataset))
    throw DataError("--format " + std::string(format_name(format)) +
                    ": expected a file to read, "
                    "got " +
                    dataset + " (a preset is generated, not read)");
  const auto [given, path] = split_format(dataset);
  if (given != Format::Auto && given != format)
    throw DataError("--format " + std::string(format_name(format)) + ": expected a data set " +
                    "without another format, got " + dataset);
  return std::string(format_name(format)) + ":" + path;
}

Format detect_format(const std::filesystem::path& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  // A directory, or a path naming nothing, is the plotfile reader's to name what it lacks (a
  // Header, the directory itself).
  if (fs::is_directory(path, ec) || !fs::exists(path, ec)) return Format::Amrex;
  if (!fs::is_regular_file(path, ec)) undetected(path, "something that is not a regular file");
  if (is_enzo_output(path)) return Format::Enzo;
  if (is_athena_path(path)) return Format::Athena;
  const std::string ext = path.extension().string();
  if (!hdf5::has_hdf5_signature(path)) undetected(path, "a file that is not HDF5");
  const hdf5::File f(path); // its own error when libhdf5 cannot open it
  if ((ext == ".hdf5" || ext == ".h5") && f.has("Chombo_global")) return Format::Chombo;
  if (f.has("unknown names") && f.has("refine level")) return Format::Flash;
  undetected(path, f.has("Chombo_global")
                       ? "an HDF5 file with a Chombo_global group but not named .hdf5 or .h5 "
                         "(--format chombo reads it)"
                       : "an HDF5 file with none of these");
}

amr::Hierarchy open_dataset(const std::string& spec) {
  if (is_preset(spec)) return open_preset(spec);
  const auto [format, path] = split_format(spec);
  return read_as(format == Format::Auto ? detect_format(path) : format, path);
}

std::string absolute_dataset(const std::string& spec, const std::filesystem::path& base) {
  if (spec.empty() || is_preset(spec)) return spec;
  const auto [format, path] = split_format(spec);
  std::filesystem::path p(path);
  if (!p.is_absolute()) p = base.empty() ? std::filesystem::absolute(p) : base / p;
  const std::string out = p.lexically_normal().string();
  return format == Format::Auto ? out : std::string(format_name(format)) + ":" + out;
}

} // namespace amrvr::io
