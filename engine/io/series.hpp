#pragma once
// A time series: DATASET naming a sequence of data sets instead of one (issue 18). The sequence
// is a list of paths, each opened through io::open_dataset whatever its format, ordered by the
// time each step's file records (amr::Hierarchy::time). A DATASET names a sequence when it is
//   - a glob (it holds `*`, `?` or `[`; quote it so the shell leaves it alone): 'plt*',
//     'DD*/data*', '*.athdf'; a pattern may span folders, each component matched by fnmatch;
//   - a directory that is not itself a data set (no AMReX `Header` in it): its entries that are
//     data sets (directories with a Header, HDF5 files, Enzo parameter files); one holding none
//     is named as one data set (a plotfile missing its Header, whose reader says so);
//   - a text file listing paths, one a line (blank lines and lines starting with `#` skipped;
//     relative paths are to the list file's folder), recognized by its first listed path naming
//     something that exists.
// From a glob or a directory, an Enzo output's companion files (NAME.hierarchy, NAME.cpu0000,
// ... next to the parameter file NAME) are not steps of their own.
//
// Refused with a DataError naming the sequence or the step: a glob or directory with no data set
// in it, a listed path that names nothing, two steps recording the same time (their order would
// be a guess, and --time could not pick one), steps with different fields, a non-finite time.
#include "amr/hierarchy.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace amrvr::io {

struct SeriesStep {
  std::string path;
  double time = 0.0;
  int num_levels = 0;
  std::int64_t num_grids = 0;
  std::int64_t num_cells = 0;
};

struct Series {
  std::string spec;                // as given on the command line or in a scene file
  std::vector<SeriesStep> steps;   // ordered by time, increasing
  std::vector<std::string> fields; // the same in every step

  [[nodiscard]] int size() const { return static_cast<int>(steps.size()); }
  // The step whose time is nearest `t` (the earlier of two equally near).
  [[nodiscard]] int nearest_step(double t) const;
  // Step `step`'s hierarchy (io::open_dataset of its path). DataError for a step out of range.
  [[nodiscard]] amr::Hierarchy open(int step) const;
  // DataError unless 0 <= step < size(), naming the sequence and its step count.
  void check_step(int step, const std::string& what) const;
};

// `amrvr info` of a sequence: one line per step (time, levels, grids, cells, path), and as JSON
// {"format_version": 1, "sequence": spec, "fields": [..], "steps": [{"step", "time", "levels",
// "grids", "cells", "path"}, ..]}.
[[nodiscard]] std::string to_text(const Series& s);
[[nodiscard]] nlohmann::json to_json(const Series& s);

// Whether `spec` names a sequence (by the rules above) rather than one data set.
[[nodiscard]] bool names_series(const std::string& spec);

// The sequence's paths in discovery order (a glob's and a directory's sorted by name, a list's
// as listed). DataError where it is empty or a listed path names nothing.
[[nodiscard]] std::vector<std::string> series_paths(const std::string& spec);

// Sorts steps by time; DataError for equal or non-finite times (naming both steps / the step).
void order_steps(const std::string& spec, std::vector<SeriesStep>& steps);

// Opens every step's structure (no cell data) for its time and fields, then orders them.
[[nodiscard]] Series open_series(const std::string& spec);

// The steps of `render --steps A..B[:STRIDE]` (inclusive, STRIDE >= 1, A <= B), each checked
// against a sequence of `num_steps`; DataError naming `text` otherwise.
[[nodiscard]] std::vector<int> parse_step_range(const std::string& text, int num_steps);

// Which step a command opens: `step` where >= 0, else the step nearest `time` where given, else
// step 0. A single data set (not a sequence) is step 0 of one.
struct StepChoice {
  int step = -1;
  bool has_time = false;
  double time = 0.0;
};
[[nodiscard]] int choose_step(const Series& s, const StepChoice& c);

// One data set or one step of a sequence: `spec` opened as today where it names one data set
// (then only step 0 is valid), else step `step` of its sequence.
[[nodiscard]] amr::Hierarchy open_step(const std::string& spec, int step);

} // namespace amrvr::io
