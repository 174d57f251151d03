#pragma once
// Each subcommand of the amrvr binary registers itself here; its implementation lives in the
// engine, the files beside this one only translate options.
#include <CLI/CLI.hpp>

namespace amrvr::app {

// One declaration per subcommand: void add_<name>_command(CLI::App& app);
void add_bench_command(CLI::App& app);
void add_info_command(CLI::App& app);
void add_devices_command(CLI::App& app);
void add_gen_command(CLI::App& app);
void add_render_command(CLI::App& app);
void add_patches_command(CLI::App& app);
void add_decompose_command(CLI::App& app);

} // namespace amrvr::app
