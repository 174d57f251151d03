#pragma once
// Parsing of option values shared by several subcommands. Bad values throw DataError naming the
// option and the text given.
#include "amr/hierarchy.hpp"

#include <string>
#include <vector>

namespace amrvr::app {

// Exactly n comma-separated finite numbers ("1,2.5,-3").
[[nodiscard]] std::vector<double> parse_numbers(const std::string& text, std::size_t n,
                                                const std::string& option);
// X,Y,Z.
[[nodiscard]] amr::Vec3d parse_vec3(const std::string& text, const std::string& option);

} // namespace amrvr::app
