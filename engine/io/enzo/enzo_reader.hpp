#pragma once
// Enzo 2.x outputs (packed HDF5, 3D): a parameter file (`DD0010/data0010`) next to its text
// hierarchy (`data0010.hierarchy`, see enzo_hierarchy.hpp), and the HDF5 files the grids'
// BaryonFileName name (`data0010.cpu0000`, ...; relative to the parameter file's directory, or
// its basename there, as yt finds them). Reading loads the two text files only; a grid's field
// is one hyperslab read of `/Grid%08i/<DataLabel>` on demand, in C order (z, y, x): the active
// cells, or the whole GridDimension when ghost zones were written (the dataset's shape tells).
#include "amr/hierarchy.hpp"

#include <filesystem>

namespace amrvr::io {

// A regular file with `<path>.hierarchy` beside it, or a `.hierarchy` file whose parameter file
// (the same path without `.hierarchy`) exists.
[[nodiscard]] bool is_enzo_output(const std::filesystem::path& path);

// The parameter file or its `.hierarchy`. Throws DataError "<file>: <object>: expected …, got
// …"; validates the hierarchy (amr::validate) before returning.
[[nodiscard]] amr::Hierarchy read_enzo(const std::filesystem::path& path);

} // namespace amrvr::io
