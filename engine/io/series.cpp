#include "io/series.hpp"

#include "core/error.hpp"
#include "io/dataset.hpp"
#include "io/hdf5/hdf5_file.hpp"

#include <fnmatch.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>

namespace amrvr::io {
namespace {

namespace fs = std::filesystem;

bool has_glob_chars(std::string_view s) {
  return s.find_first_of("*?[") != std::string_view::npos;
}

bool is_plotfile_dir(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec) && fs::is_regular_file(p / "Header", ec);
}

// Enzo: the parameter file NAME sits next to NAME.hierarchy.
bool is_enzo_parameter_file(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec) && fs::is_regular_file(fs::path(p.string() + ".hierarchy"), ec);
}

// NAME.hierarchy, NAME.cpu0000, NAME.boundary, ... of an Enzo output NAME in the same folder.
bool is_enzo_companion(const fs::path& p) {
  const std::string name = p.filename().string();
  for (auto dot = name.find('.'); dot != std::string::npos; dot = name.find('.', dot + 1))
    if (is_enzo_parameter_file(p.parent_path() / name.substr(0, dot))) return true;
  return false;
}

// An entry of a directory or a glob that is a data set of its own.
bool is_dataset_entry(const fs::path& p) {
  if (is_plotfile_dir(p)) return true;
  std::error_code ec;
  if (!fs::is_regular_file(p, ec) || is_enzo_companion(p)) return false;
  return is_enzo_parameter_file(p) || hdf5::has_hdf5_signature(p);
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

// The listed entries of a list file with their line numbers.
std::vector<std::pair<int, std::string>> list_lines(const fs::path& list) {
  std::ifstream in(list);
  std::vector<std::pair<int, std::string>> out;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    const std::string t = trim(line);
    if (!t.empty() && t[0] != '#') out.emplace_back(n, t);
  }
  return out;
}

fs::path listed_path(const fs::path& list, const std::string& entry) {
  const fs::path p(entry);
  return p.is_absolute() ? p : list.parent_path() / p;
}

// A text file (no NUL in its first 4 KiB, not HDF5, not an Enzo parameter file) whose first
// listed line names something that exists.
bool is_list_file(const fs::path& p) {
  std::error_code ec;
  if (!fs::is_regular_file(p, ec) || hdf5::has_hdf5_signature(p) || is_enzo_parameter_file(p))
    return false;
  std::ifstream in(p, std::ios::binary);
  std::string head(4096, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  if (head.find('\0') != std::string::npos) return false;
  const auto lines = list_lines(p);
  return !lines.empty() && fs::exists(listed_path(p, lines.front().second), ec);
}

// Every path matching `pattern`, component by component (fnmatch; a leading `.` only matches
// an explicit one, as in the shell).
std::vector<std::string> expand_glob(const std::string& pattern) {
  const fs::path pat(pattern);
  std::vector<fs::path> current{pat.is_absolute() ? pat.root_path() : fs::path()};
  for (const fs::path& part : pat.relative_path()) {
    const std::string comp = part.string();
    std::vector<fs::path> next;
    for (const fs::path& base : current) {
      if (!has_glob_chars(comp)) {
        std::error_code ec;
        if (fs::exists(base / part, ec)) next.push_back(base / part);
        continue;
      }
      std::error_code ec;
      const fs::path dir = base.empty() ? fs::path(".") : base;
      if (!fs::is_directory(dir, ec)) continue;
      for (const auto& e : fs::directory_iterator(dir, ec)) {
        const std::string name = e.path().filename().string();
        if (fnmatch(comp.c_str(), name.c_str(), FNM_PERIOD) == 0) next.push_back(base / name);
      }
    }
    current = std::move(next);
  }
  std::vector<std::string> out;
  for (const fs::path& p : current)
    if (!p.empty() && is_dataset_entry(p)) out.push_back(p.string());
  std::sort(out.begin(), out.end());
  return out;
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v)
    s += (s.empty() ? "" : ", ") + x;
  return s;
}

std::string time_text(double t) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", t);
  return buf;
}

} // namespace

bool names_series(const std::string& spec) {
  if (spec.rfind("preset:", 0) == 0) return false;
  const fs::path p(spec);
  std::error_code ec;
  if (fs::exists(p, ec)) {
    if (fs::is_directory(p, ec)) {
      // A directory that holds no data set is most likely a plotfile missing its Header: the
      // plotfile reader names what it lacks.
      if (is_plotfile_dir(p)) return false;
      for (const auto& e : fs::directory_iterator(p, ec))
        if (is_dataset_entry(e.path())) return true;
      return false;
    }
    return is_list_file(p);
  }
  return has_glob_chars(spec);
}

std::vector<std::string> series_paths(const std::string& spec) {
  const fs::path p(spec);
  std::error_code ec;
  if (fs::is_directory(p, ec)) {
    std::vector<std::string> out;
    for (const auto& e : fs::directory_iterator(p, ec))
      if (is_dataset_entry(e.path())) out.push_back(e.path().string());
    std::sort(out.begin(), out.end());
    if (out.empty())
      throw DataError(spec +
                      ": expected a data set (an AMReX plotfile directory with a Header) or a "
                      "directory of data sets (plotfile directories, HDF5 files, Enzo "
                      "parameter files), got a directory with neither");
    return out;
  }
  if (fs::is_regular_file(p, ec)) {
    std::vector<std::string> out;
    for (const auto& [line, entry] : list_lines(p)) {
      const fs::path q = listed_path(p, entry);
      if (!fs::exists(q, ec))
        throw DataError(spec + ": line " + std::to_string(line) +
                        ": expected a data set's path, got '" + entry + "', which names nothing" +
                        (q.string() == entry ? "" : " (looked for " + q.string() + ")"));
      out.push_back(q.string());
    }
    if (out.empty()) throw DataError(spec + ": expected a list of data set paths, got none");
    return out;
  }
  std::vector<std::string> out = expand_glob(spec);
  if (out.empty())
    throw DataError(spec + ": expected the glob to match data sets (plotfile directories, HDF5 "
                           "files, Enzo parameter files), got none");
  return out;
}

void order_steps(const std::string& spec, std::vector<SeriesStep>& steps) {
  for (const SeriesStep& s : steps)
    if (!std::isfinite(s.time))
      throw DataError(s.path + ": time: expected a finite number, got " + time_text(s.time) +
                      " (steps of the sequence " + spec + " are ordered by time)");
  std::stable_sort(steps.begin(), steps.end(),
                   [](const SeriesStep& a, const SeriesStep& b) { return a.time < b.time; });
  for (std::size_t i = 1; i < steps.size(); ++i)
    if (steps[i].time == steps[i - 1].time)
      throw DataError(spec + ": expected each step to record its own time, got " +
                      steps[i - 1].path + " and " + steps[i].path + " both at time " +
                      time_text(steps[i].time) +
                      " (steps are ordered by time; leave one of them out of the sequence)");
}

Series open_series(const std::string& spec) {
  Series s;
  s.spec = spec;
  for (const std::string& path : series_paths(spec)) {
    const amr::Hierarchy h = open_dataset(path);
    if (s.steps.empty())
      s.fields = h.fields;
    else if (h.fields != s.fields)
      throw DataError(path + ": fields: expected the sequence's fields (" + join(s.fields) +
                      ", as in " + s.steps.front().path + "), got (" + join(h.fields) + ")");
    s.steps.push_back({path, h.time, h.num_levels(), h.num_grids(), h.num_cells()});
  }
  order_steps(spec, s.steps);
  return s;
}

int Series::nearest_step(double t) const {
  AMRVR_ASSERT(!steps.empty());
  int best = 0;
  for (int i = 1; i < size(); ++i)
    if (std::abs(steps[static_cast<std::size_t>(i)].time - t) <
        std::abs(steps[static_cast<std::size_t>(best)].time - t))
      best = i;
  return best;
}

void Series::check_step(int step, const std::string& what) const {
  if (step < 0 || step >= size())
    throw DataError(what + ": expected a step of " + spec + " (0.." + std::to_string(size() - 1) +
                    ", " + std::to_string(size()) + " steps), got " + std::to_string(step));
}

amr::Hierarchy Series::open(int step) const {
  check_step(step, "step");
  return open_dataset(steps[static_cast<std::size_t>(step)].path);
}

std::vector<int> parse_step_range(const std::string& text, int num_steps) {
  const auto fail = [&](const std::string& why) {
    throw DataError("--steps " + text + ": expected A..B or A..B:STRIDE (steps A to B inclusive, " +
                    "STRIDE >= 1, of 0.." + std::to_string(num_steps - 1) + "), " + why);
  };
  const auto number = [&](std::string_view s) {
    int v = 0;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (s.empty() || ec != std::errc{} || end != s.data() + s.size())
      fail("got '" + std::string(s) + "', which is not a non-negative integer");
    return v;
  };
  const auto dots = text.find("..");
  if (dots == std::string::npos) fail("got no '..'");
  const std::string_view rest = std::string_view(text).substr(dots + 2);
  const auto colon = rest.find(':');
  const int a = number(std::string_view(text).substr(0, dots));
  const int b = number(rest.substr(0, colon));
  const int stride = colon == std::string_view::npos ? 1 : number(rest.substr(colon + 1));
  if (a < 0 || b < a) fail("got A > B");
  if (stride < 1) fail("got stride " + std::to_string(stride));
  if (b >= num_steps)
    fail("got B = " + std::to_string(b) + " beyond the last step " + std::to_string(num_steps - 1));
  std::vector<int> out;
  for (int i = a; i <= b; i += stride)
    out.push_back(i);
  return out;
}

int choose_step(const Series& s, const StepChoice& c) {
  if (c.step >= 0) {
    s.check_step(c.step, "--step");
    return c.step;
  }
  return c.has_time ? s.nearest_step(c.time) : 0;
}

amr::Hierarchy open_step(const std::string& spec, int step) {
  if (!names_series(spec)) {
    if (step != 0)
      throw DataError("step " + std::to_string(step) + ": expected step 0, as " + spec +
                      " is one data set, not a sequence");
    return open_dataset(spec);
  }
  return open_series(spec).open(step);
}

std::string to_text(const Series& s) {
  std::string out = "sequence " + s.spec + ": " + std::to_string(s.size()) + " steps, fields " +
                    join(s.fields) + "\n";
  char line[512];
  std::snprintf(line, sizeof line, "%5s %14s %6s %8s %12s  %s\n", "step", "time", "levels", "grids",
                "cells", "path");
  out += line;
  for (int i = 0; i < s.size(); ++i) {
    const SeriesStep& st = s.steps[static_cast<std::size_t>(i)];
    std::snprintf(line, sizeof line, "%5d %14.8g %6d %8lld %12lld  %s\n", i, st.time, st.num_levels,
                  static_cast<long long>(st.num_grids), static_cast<long long>(st.num_cells),
                  st.path.c_str());
    out += line;
  }
  return out;
}

nlohmann::json to_json(const Series& s) {
  nlohmann::json steps = nlohmann::json::array();
  for (int i = 0; i < s.size(); ++i) {
    const SeriesStep& st = s.steps[static_cast<std::size_t>(i)];
    steps.push_back({{"step", i},
                     {"time", st.time},
                     {"levels", st.num_levels},
                     {"grids", st.num_grids},
                     {"cells", st.num_cells},
                     {"path", st.path}});
  }
  return {{"format_version", 1}, {"sequence", s.spec}, {"fields", s.fields}, {"steps", steps}};
}

} // namespace amrvr::io
