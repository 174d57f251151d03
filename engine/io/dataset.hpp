#pragma once
// One way for every command to name a data set (DATASET, a scene file's "dataset", a cluster
// WORK message):
//   PATH              a file or directory whose format is detected (detect_format);
//   FORMAT:PATH       the format forced (amrex, chombo, flash, enzo, athena): what `--format`
//                     makes of DATASET, so that scene files and cluster nodes read it the same way;
//   preset:NAME[:SEED] a built-in generated one (generated in memory, nothing written).
#include "amr/hierarchy.hpp"

#include <filesystem>
#include <string>

namespace amrvr::io {

enum class Format { Auto, Amrex, Chombo, Flash, Enzo, Athena };

// "amrex", "chombo", "flash", "enzo", "athena" ("auto" for Auto).
[[nodiscard]] const char* format_name(Format format);
// The inverse of format_name; DataError "<where>: expected amrex, chombo, …, got '<name>'".
[[nodiscard]] Format parse_format(const std::string& name, const std::string& where);

// `dataset` with `format` forced (FORMAT:PATH); Auto leaves it as it is. DataError for a preset,
// which is generated rather than read, and for a dataset that already names another format.
[[nodiscard]] std::string with_format(const std::string& dataset, Format format);

// A path's format by the rules below, or DataError naming the path, everything looked for and
// what was found:
//   amrex   a directory with a Header (any directory, or a path naming nothing: the plotfile
//           reader then names what is missing);
//   chombo  an .hdf5 or .h5 file with a Chombo_global group;
//   flash   an HDF5 file with the datasets `unknown names` and `refine level`;
//   enzo    a parameter file next to its .hierarchy (PATH.hierarchy);
//   athena  an .athdf file.
[[nodiscard]] Format detect_format(const std::filesystem::path& path);

// The data set a spec names, its structure read (cell data on demand).
[[nodiscard]] amr::Hierarchy open_dataset(const std::string& spec);

// The spec with a relative path resolved against `base` (the working directory when empty),
// keeping a forced format; presets unchanged. For specs that travel (saved scenes, cluster
// nodes in other directories).
[[nodiscard]] std::string absolute_dataset(const std::string& spec,
                                           const std::filesystem::path& base = {});

} // namespace amrvr::io
