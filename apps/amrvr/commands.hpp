#pragma once
// Each subcommand of the amrvr binary registers itself here; its implementation lives in the
// engine, the files beside this one only translate options.
#include <CLI/CLI.hpp>

namespace amrvr::app {

// One declaration per subcommand: void add_<name>_command(CLI::App& app);

} // namespace amrvr::app
