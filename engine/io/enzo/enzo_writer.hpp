#pragma once
// Writes a hierarchy as an Enzo 2.x output (for the benches and round-trip tests): the parameter
// file `dir/name`, `dir/name.hierarchy` in the order and form Enzo's WriteDataHierarchy writes
// (depth first, a level's next grid before a grid's first child), and the fields at
// `/Grid%08i/<field>` over the active cells (no ghost zones), float64 or float32, spread over
// `cpu_files` files `dir/name.cpuNNNN`. Each fine grid is written under the coarser grid it
// overlaps most (Enzo's tree has one parent a grid). Refuses, with a DataError naming the file,
// what an Enzo output cannot hold: ratios that differ between levels, a level-0 domain that does
// not start at index 0.
#include "amr/hierarchy.hpp"

#include <filesystem>
#include <string>

namespace amrvr::io {

void write_enzo(const amr::Hierarchy& h, const std::filesystem::path& dir, const std::string& name,
                bool float32 = false, int cpu_files = 1);

} // namespace amrvr::io
