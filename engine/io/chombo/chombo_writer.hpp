#pragma once
// Writes a hierarchy as a Chombo AMR HDF5 file, the layout chombo_reader.hpp describes (no ghost
// cells, offsets stored), reading cell data through h.source(): `gen --format chombo` and the I/O
// benchmark. Chombo has one cell size per level and its origin at 0, so a hierarchy with
// anisotropic cells or prob_lo away from 0 is refused with a DataError.
#include "amr/hierarchy.hpp"

#include <filesystem>

namespace amrvr::io {

void write_chombo(const amr::Hierarchy& h, const std::filesystem::path& path, bool float32 = false);

} // namespace amrvr::io
