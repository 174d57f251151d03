// amrvr gen --preset NAME --out PATH [--seed N] [--real float32|float64] [--format
// plotfile|chombo]: generates a built-in data set by the regridding pipeline (engine/gen) and
// writes it as an AMReX plotfile directory or a Chombo HDF5 file. `--preset bubble --steps N --out
// DIR` writes a time series instead (DIR/plt00000, ... or DIR/bubble_0000.hdf5, ...), which
// `render`, `info` and `view` open as DIR.
#include "commands.hpp"

#include "core/error.hpp"
#include "gen/presets.hpp"
#include "io/chombo/chombo_writer.hpp"
#include "io/plotfile.hpp"

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

namespace amrvr::app {

void add_gen_command(CLI::App& app) {
  struct Options {
    std::string preset;
    std::string out;
    std::uint64_t seed = 1;
    std::string real = "float64";
    std::string format = "plotfile";
    int steps = 0;
    int coarsen = 1;
  };
  auto opt = std::make_shared<Options>();
  std::string names;
  for (const auto& n : gen::preset_names())
    names += (names.empty() ? "" : ", ") + n;
  auto* cmd = app.add_subcommand(
      "gen", "Generate a sample AMR data set (tag, Berger–Rigoutsos, nest, chop) as a plotfile");
  cmd->add_option("--preset", opt->preset, "data set to generate: " + names)->required();
  cmd->add_option("--out", opt->out, "plotfile directory (or Chombo file) to write")->required();
  cmd->add_option("--format", opt->format, "plotfile (AMReX) or chombo (HDF5)")
      ->check(CLI::IsMember({"plotfile", "chombo"}))
      ->capture_default_str();
  cmd->add_option("--seed", opt->seed, "random seed; the same seed gives the same data")
      ->capture_default_str();
  cmd->add_option("--real,--format-real", opt->real,
                  "real type of the FABs written: float32 or float64")
      ->check(CLI::IsMember({"float32", "float64"}))
      ->capture_default_str();
  cmd->add_option("--steps", opt->steps,
                  "bubble only: write a time series of this many steps into the --out folder, "
                  "the bubble moving and its refinement following it")
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--coarsen", opt->coarsen,
                  "bubble only: divide the grid by 1, 2 or 4 per side (small series for tests)")
      ->check(CLI::IsMember({1, 2, 4}))
      ->capture_default_str();
  cmd->callback([opt] {
    if ((opt->steps > 0 || opt->coarsen != 1) && opt->preset != "bubble")
      throw DataError("--preset " + opt->preset +
                      ": --steps and --coarsen are for the bubble preset only");
    const auto write = [&](const amr::Hierarchy& h, const std::string& out) {
      if (opt->format == "chombo") {
        io::write_chombo(h, out, opt->real == "float32");
      } else {
        io::PlotfileWriteOptions w;
        w.real_type = opt->real == "float32" ? io::RealType::Float32 : io::RealType::Float64;
        io::write_plotfile(h, out, w);
      }
    };
    const auto secs = [](auto a, auto b) { return std::chrono::duration<double>(b - a).count(); };
    if (opt->steps > 0) {
      std::filesystem::create_directories(opt->out);
      for (int i = 0; i < opt->steps; ++i) {
        const amr::Hierarchy h = gen::make_bubble_step(opt->seed, i, opt->steps, opt->coarsen);
        char name[32];
        std::snprintf(name, sizeof name, opt->format == "chombo" ? "bubble_%04d.hdf5" : "plt%05d",
                      i);
        write(h, (std::filesystem::path(opt->out) / name).string());
        std::printf("step %d/%d: time %g, %d levels, %lld grids, %lld cells -> %s/%s\n", i + 1,
                    opt->steps, h.time, h.num_levels(), static_cast<long long>(h.num_grids()),
                    static_cast<long long>(h.num_cells()), opt->out.c_str(), name);
        std::fflush(stdout);
      }
      return;
    }
    const auto t0 = std::chrono::steady_clock::now();
    const amr::Hierarchy h = opt->coarsen != 1
                                 ? gen::make_bubble_step(opt->seed, 0, 1, opt->coarsen)
                                 : gen::make_preset(opt->preset, opt->seed);
    const auto t1 = std::chrono::steady_clock::now();
    write(h, opt->out);
    const auto t2 = std::chrono::steady_clock::now();
    std::printf("%s seed %llu: %d levels, %lld grids, %lld cells; generated in %.2f s, written to "
                "%s in %.2f s\n",
                h.name.c_str(), static_cast<unsigned long long>(opt->seed), h.num_levels(),
                static_cast<long long>(h.num_grids()), static_cast<long long>(h.num_cells()),
                secs(t0, t1), opt->out.c_str(), secs(t1, t2));
  });
}

} // namespace amrvr::app
