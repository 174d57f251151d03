#pragma once
// One way for every command to name a data set: a plotfile directory, or `preset:NAME[:SEED]`
// for a built-in generated one (generated in memory, nothing written).
#include "amr/hierarchy.hpp"

#include <string>

namespace amrvr::io {

[[nodiscard]] amr::Hierarchy open_dataset(const std::string& spec);

} // namespace amrvr::io
