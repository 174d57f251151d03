// amrvr bench <what>: benchmarks that print tables. Speed targets live here, never in timed tests.
//   bench io   structure load of a large plotfile, Chombo file and Enzo output (the `cluster`
//              preset), of an Athena++ file of a leaf-only block tree, of a FLASH file of 25,280
//              blocks and the rate of reading its data against `cat`, and `bubble` generation
#include "commands.hpp"

#include "gen/block_tree.hpp"
#include "gen/presets.hpp"
#include "io/athena/athena_reader.hpp"
#include "io/athena/athena_writer.hpp"
#include "io/chombo/chombo_reader.hpp"
#include "io/chombo/chombo_writer.hpp"
#include "io/enzo/enzo_reader.hpp"
#include "io/enzo/enzo_writer.hpp"
#include "io/flash/flash_reader.hpp"
#include "io/flash/flash_writer.hpp"
#include "io/plotfile.hpp"

#include <glm/geometric.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace amrvr::app {
namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Median wall time of `repeats` runs of f.
double median_seconds(int repeats, const std::function<void()>& f) {
  std::vector<double> t;
  for (int i = 0; i < repeats; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    t.push_back(seconds_since(t0));
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

// A plotfile of `preset` under data_dir, generated once and reused by later runs.
std::filesystem::path ensure_plotfile(const std::filesystem::path& data_dir,
                                      const std::string& preset) {
  const auto dir = data_dir / preset;
  if (!std::filesystem::exists(dir / "Header")) {
    std::printf("generating %s into %s (once) ...\n", preset.c_str(), dir.c_str());
    std::fflush(stdout);
    const auto tmp = data_dir / (preset + ".partial");
    std::filesystem::remove_all(tmp);
    io::write_plotfile(gen::make_preset(preset), tmp);
    std::filesystem::remove_all(dir);
    std::filesystem::rename(tmp, dir);
  }
  return dir;
}

// 4³ root blocks of 8³ cells refined four times around a sphere's surface: 25,280 blocks, the
// size of the structure target, one float32 variable (52 MB of cells).
io::FlashOctree bench_flash_octree() {
  io::FlashOctree t;
  t.root_blocks = {4, 4, 4};
  t.block_cells = {8, 8, 8};
  t.max_level = 4;
  const amr::Vec3d c{0.5, 0.5, 0.5};
  constexpr double r = 0.35;
  t.refine = [c](int, const amr::Vec3d& lo, const amr::Vec3d& hi) {
    double near = 0.0, far = 0.0;
    for (int d = 0; d < 3; ++d) {
      const double n = std::clamp(c[d], lo[d], hi[d]) - c[d];
      const double f = std::max(std::abs(lo[d] - c[d]), std::abs(hi[d] - c[d]));
      near += n * n;
      far += f * f;
    }
    return near <= r * r && r * r <= far;
  };
  t.value = [c](int, const amr::Vec3d& x) { return glm::length(x - c); };
  return t;
}

// The FLASH rows: structure, then every block's data through the GridSource against `cat` of
// the same file (both warm in the page cache after the first run).
void bench_flash(const std::filesystem::path& data_dir, int repeats) {
  const auto file = data_dir / "octree_hdf5_plt_cnt_0000";
  if (!std::filesystem::exists(file)) {
    std::printf("writing a FLASH file into %s (once) ...\n", file.c_str());
    std::fflush(stdout);
    const auto tmp = data_dir / "octree_hdf5_plt_cnt_0000.partial";
    io::write_flash(bench_flash_octree(), tmp, true);
    std::filesystem::rename(tmp, file);
  }
  amr::Hierarchy h;
  const double t = median_seconds(repeats, [&] { h = io::read_flash(file); });
  std::printf(
      "| structure load of a FLASH file (tables + tree + validation) | %lld | %lld | %.3f | "
      "< 0.3 |\n",
      static_cast<long long>(h.num_grids()), static_cast<long long>(h.num_cells()), t);
  const double read = median_seconds(repeats, [&] {
    for (int l = 0; l < h.num_levels(); ++l)
      for (int g = 0; g < static_cast<int>(h.levels[static_cast<std::size_t>(l)].grids.size()); ++g)
        (void)h.source()->read({l, g}, 0);
  });
  const std::string cat = "cat '" + file.string() + "' > /dev/null";
  const double cat_s = median_seconds(repeats, [&] {
    if (std::system(cat.c_str()) != 0) throw std::runtime_error(cat + ": failed");
  });
  const double bytes = static_cast<double>(h.num_cells()) * sizeof(float);
  const double file_bytes = static_cast<double>(std::filesystem::file_size(file));
  std::printf("| reading every block's data of that FLASH file (float32) | %lld | %lld | %.3f | "
              "≥ 50 %% of cat's rate: %.0f MB/s = %.1f %% of cat's %.0f MB/s (cat %.3f s) |\n",
              static_cast<long long>(h.num_grids()), static_cast<long long>(h.num_cells()), read,
              bytes / read / 1e6, 100.0 * (bytes / read) / (file_bytes / cat_s),
              file_bytes / cat_s / 1e6, cat_s);
}

void bench_io(const std::filesystem::path& data_dir, int repeats) {
  std::filesystem::create_directories(data_dir);
  std::printf("| what | grids | cells | median of %d (s) | target (s) |\n|---|---|---|---|---|\n",
              repeats);
  for (const std::string preset : {"bubble", "cluster"}) {
    const auto dir = ensure_plotfile(data_dir, preset);
    amr::Hierarchy h;
    const double t = median_seconds(repeats, [&] { h = io::read_plotfile(dir); });
    std::printf("| structure load of `%s` plotfile (Header + Cell_H + validation) | %lld | %lld | "
                "%.3f | %s |\n",
                preset.c_str(), static_cast<long long>(h.num_grids()),
                static_cast<long long>(h.num_cells()), t, preset == "cluster" ? "< 0.3" : "-");
  }
  {
    // The same data set as a Chombo file: its structure is the root's attributes and one boxes
    // dataset a level.
    const auto file = data_dir / "cluster.hdf5";
    if (!std::filesystem::exists(file)) {
      std::printf("writing cluster as a Chombo file into %s (once) ...\n", file.c_str());
      std::fflush(stdout);
      const auto tmp = data_dir / "cluster.hdf5.partial";
      io::write_chombo(io::read_plotfile(ensure_plotfile(data_dir, "cluster")), tmp);
      std::filesystem::rename(tmp, file);
    }
    amr::Hierarchy h;
    const double t = median_seconds(repeats, [&] { h = io::read_chombo(file); });
    std::printf("| structure load of `cluster` Chombo file (attributes + boxes + validation) | "
                "%lld | %lld | %.3f | < 0.3 |\n",
                static_cast<long long>(h.num_grids()), static_cast<long long>(h.num_cells()), t);
  }
  {
    // The same data set as an Enzo output in four .cpu files: its structure is the parameter file
    // and the text hierarchy; no HDF5 file is opened until a grid's data is read.
    const auto dir = data_dir / "cluster-enzo";
    if (!std::filesystem::exists(dir / "data0000")) {
      std::printf("writing cluster as an Enzo output into %s (once) ...\n", dir.c_str());
      std::fflush(stdout);
      const auto tmp = data_dir / "cluster-enzo.partial";
      std::filesystem::remove_all(tmp);
      io::write_enzo(io::read_plotfile(ensure_plotfile(data_dir, "cluster")), tmp, "data0000",
                     false, 4);
      std::filesystem::remove_all(dir);
      std::filesystem::rename(tmp, dir);
    }
    amr::Hierarchy h;
    const double t = median_seconds(repeats, [&] { h = io::read_enzo(dir / "data0000"); });
    std::printf("| structure load of `cluster` Enzo output (parameter file + text hierarchy + "
                "validation) | %lld | %lld | %.3f | < 0.3 |\n",
                static_cast<long long>(h.num_grids()), static_cast<long long>(h.num_cells()), t);
  }
  {
    // A leaf-only block tree (about 25,000 blocks of 8^3 cells on three levels) as an Athena++
    // file: its structure is the root's attributes, Levels, LogicalLocations and every block's
    // faces, checked against its location, then the overlap and coverage checks.
    const auto file = data_dir / "blocks.athdf";
    if (!std::filesystem::exists(file)) {
      std::printf("writing a block tree as an Athena++ file into %s (once) ...\n", file.c_str());
      std::fflush(stdout);
      const auto tmp = data_dir / "blocks.athdf.partial";
      io::write_athena(gen::make_block_tree(), tmp);
      std::filesystem::rename(tmp, file);
    }
    amr::Hierarchy h;
    const double t = median_seconds(repeats, [&] { h = io::read_athena(file); });
    std::printf("| structure load of a block-tree Athena++ file (attributes, Levels, "
                "LogicalLocations, faces + overlap and coverage checks) | %lld | %lld | %.3f | "
                "< 0.3 |\n",
                static_cast<long long>(h.num_grids()), static_cast<long long>(h.num_cells()), t);
  }
  bench_flash(data_dir, repeats);
  for (const std::string preset : {"small", "bubble"}) {
    amr::Hierarchy h;
    const double t = median_seconds(std::min(repeats, 3), [&] { h = gen::make_preset(preset); });
    std::printf("| generate `%s` in memory | %lld | %lld | %.3f | %s |\n", preset.c_str(),
                static_cast<long long>(h.num_grids()), static_cast<long long>(h.num_cells()), t,
                preset == "bubble" ? "< 10" : "-");
  }
}

} // namespace

void add_bench_command(CLI::App& app) {
  auto* bench = app.add_subcommand("bench", "Benchmarks (tables of measured times)");
  bench->require_subcommand(1);
  struct IoOptions {
    std::string data_dir = "build/bench-data";
    int repeats = 5;
  };
  auto io_opt = std::make_shared<IoOptions>();
  auto* io_cmd = bench->add_subcommand("io", "Plotfile structure load and sample generation times");
  io_cmd->add_option("--data-dir", io_opt->data_dir, "where generated plotfiles are kept")
      ->capture_default_str();
  io_cmd->add_option("--repeats", io_opt->repeats, "timed repetitions (median reported)")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  io_cmd->callback([io_opt] { bench_io(io_opt->data_dir, io_opt->repeats); });
  add_bench_render_command(*bench);
  add_bench_accuracy_command(*bench);
  add_bench_cluster_command(*bench);
}

} // namespace amrvr::app
