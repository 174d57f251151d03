#pragma once
// Writes a leaf-only hierarchy of equal blocks as an Athena++ output (.athdf, the layout
// athena_reader.hpp describes: every field in one `prim` array), reading cell data through
// h.source(): the I/O benchmark's Athena++ file. What Athena++ cannot hold is refused with a
// DataError: a nested hierarchy, ratios other than 2, blocks of different sizes or off the block
// lattice, a level-0 domain not starting at 0.
#include "amr/hierarchy.hpp"

#include <filesystem>

namespace amrvr::io {

void write_athena(const amr::Hierarchy& h, const std::filesystem::path& path, bool float32 = true);

} // namespace amrvr::io
