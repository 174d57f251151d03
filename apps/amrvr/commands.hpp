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
void add_node_command(CLI::App& app);
void add_coordinator_command(CLI::App& app);
void add_cluster_command(CLI::App& app);
void add_keygen_command(CLI::App& app);
void add_view_command(CLI::App& app);
void add_serve_command(CLI::App& app);

// `bench` subcommands, one file each: bench_render.cpp, bench_accuracy.cpp, bench_cluster.cpp
// (its failure-detection tables in bench_cluster_failure.cpp).
void add_bench_render_command(CLI::App& bench);
void add_bench_accuracy_command(CLI::App& bench);
void add_bench_cluster_command(CLI::App& bench);

} // namespace amrvr::app
