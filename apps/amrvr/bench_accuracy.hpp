#pragma once
// amrvr bench accuracy (issue 7): the accuracy/time trade-off of the Vulkan slicer's settings,
// measured against the exact CPU renderer. See bench_accuracy.cpp.
#include <CLI/CLI.hpp>

#include <filesystem>
#include <string>

namespace amrvr::app {

struct BenchAccuracyOptions {
  std::string dataset = "preset:bubble";
  std::filesystem::path out_dir = "build/bench-accuracy";
  bool quick = false;         // smaller images, fewer points, one repeat (a smoke run)
  bool emission_only = false; // only the raw-emission table (axis and oblique, each segments)
  int repeats = 3;            // timed frames per point after one warm-up (median reported)
  int threads = 0;            // CPU renderer threads (0: all cores)
  std::string device;         // Vulkan device index or name substring
};

void bench_accuracy(const BenchAccuracyOptions& options);

// Registers `accuracy` under the `bench` subcommand.
void add_bench_accuracy_command(CLI::App& bench);

} // namespace amrvr::app
