#include "option_parsing.hpp"

#include "core/error.hpp"
#include "io/dataset.hpp"

#include <cmath>
#include <sstream>

namespace amrvr::app {

void add_format_option(CLI::App& cmd, std::string& format) {
  cmd.add_option("--format", format,
                 "read DATASET as amrex, chombo, flash, enzo or athena instead of detecting its "
                 "format (the same as DATASET written FORMAT:PATH)");
}

std::string dataset_spec(const std::string& dataset, const std::string& format) {
  if (format.empty()) return dataset;
  return io::with_format(dataset, io::parse_format(format, "--format"));
}

void parse_size(const std::string& text, const std::string& option, int& w, int& h) {
  const auto x = text.find('x');
  auto parse_int = [&](const std::string& t) {
    std::size_t used = 0;
    long v = 0;
    try {
      v = std::stol(t, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != t.size() || v < 1 || v > 65536)
      throw DataError(option + ": expected WxH with sizes in 1..65536, got '" + text + "'");
    return static_cast<int>(v);
  };
  if (x == std::string::npos) {
    w = h = parse_int(text);
  } else {
    w = parse_int(text.substr(0, x));
    h = parse_int(text.substr(x + 1));
  }
}

std::vector<double> parse_numbers(const std::string& text, std::size_t n,
                                  const std::string& option) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string tok;
  while (std::getline(ss, tok, ',')) {
    std::size_t used = 0;
    double x = 0.0;
    try {
      x = std::stod(tok, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || tok.find_first_not_of(" \t", used) != std::string::npos || !std::isfinite(x))
      throw DataError(option + ": '" + tok + "' is not a finite number (in '" + text + "')");
    v.push_back(x);
  }
  if (v.size() != n)
    throw DataError(option + ": expected " + std::to_string(n) + " comma-separated numbers, got '" +
                    text + "'");
  return v;
}

amr::Vec3d parse_vec3(const std::string& text, const std::string& option) {
  const auto v = parse_numbers(text, 3, option);
  return {v[0], v[1], v[2]};
}

void check_max_level(const amr::Hierarchy& h, int max_level) {
  if (max_level < -1 || max_level > h.finest_level())
    throw DataError("--max-level: " + std::to_string(max_level) + " is not a level of " + h.name +
                    " (levels 0.." + std::to_string(h.finest_level()) + ", or -1 for all)");
}

std::string default_view_dir_text() {
  std::ostringstream s;
  s << render::kDefaultViewDir[0] << ',' << render::kDefaultViewDir[1] << ','
    << render::kDefaultViewDir[2];
  return s.str();
}

spatial::Viewpoint parse_viewpoint(const std::string& eye, const std::string& dir) {
  if (!eye.empty()) return spatial::Viewpoint::eye(parse_vec3(eye, "--eye"));
  if (dir.empty()) return spatial::Viewpoint::direction(render::kDefaultViewDir);
  const amr::Vec3d v = parse_vec3(dir, "--dir");
  if (v[0] == 0.0 && v[1] == 0.0 && v[2] == 0.0)
    throw DataError("--dir: the view direction must not be zero");
  return spatial::Viewpoint::direction(v);
}

} // namespace amrvr::app
