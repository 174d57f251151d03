#pragma once
// Parsing of option values shared by several subcommands. Bad values throw DataError naming the
// option and the text given.
#include "amr/hierarchy.hpp"
#include "render/camera.hpp"
#include "spatial/kd_tree.hpp"

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

namespace amrvr::app {

// Exactly n comma-separated finite numbers ("1,2.5,-3").
[[nodiscard]] std::vector<double> parse_numbers(const std::string& text, std::size_t n,
                                                const std::string& option);
// What DATASET may be, for help texts.
inline constexpr const char* kDatasetHelp =
    "data set: an AMReX plotfile directory, a Chombo, FLASH or Athena++ HDF5 file, an Enzo "
    "parameter file (format detected), FORMAT:PATH, or preset:NAME[:SEED]; or a time series of "
    "them (a directory of data sets, a quoted glob, a text file listing paths)";
// --format FORMAT (amrex, chombo, flash, enzo, athena) on a command that reads a data set; the
// text lands in `format` and means something only through dataset_spec.
void add_format_option(CLI::App& cmd, std::string& format);
// The data set as io::open_dataset reads it: `dataset` with --format's format forced (io::
// with_format), or as given without --format. DataError for an unknown format.
[[nodiscard]] std::string dataset_spec(const std::string& dataset, const std::string& format);

// N (square) or WxH, each in 1..65536.
void parse_size(const std::string& text, const std::string& option, int& w, int& h);
// X,Y,Z.
[[nodiscard]] amr::Vec3d parse_vec3(const std::string& text, const std::string& option);
// --eye X,Y,Z (perspective) or --dir X,Y,Z (orthographic, non-zero); neither: the default
// oblique direction render::kDefaultViewDir.
// --max-level L: -1 (all levels) or a level of h; throws DataError otherwise.
void check_max_level(const amr::Hierarchy& h, int max_level);
[[nodiscard]] spatial::Viewpoint parse_viewpoint(const std::string& eye, const std::string& dir);
// render::kDefaultViewDir as the --dir option writes it ("-1,-0.8,-0.6"), for help texts.
[[nodiscard]] std::string default_view_dir_text();

} // namespace amrvr::app
