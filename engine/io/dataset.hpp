#pragma once
// One way for every command to name a data set: an AMReX plotfile directory, a Chombo HDF5 file
// (detected by its Chombo_global group), or `preset:NAME[:SEED]` for a built-in generated one
// (generated in memory, nothing written).
#include "amr/hierarchy.hpp"

#include <string>

namespace amrvr::io {

[[nodiscard]] amr::Hierarchy open_dataset(const std::string& spec);

} // namespace amrvr::io
