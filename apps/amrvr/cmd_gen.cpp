// amrvr gen --preset NAME --out PATH [--seed N] [--real float32|float64] [--format
// plotfile|chombo]: generates a built-in data set by the regridding pipeline (engine/gen) and
// writes it as an AMReX plotfile directory or a Chombo HDF5 file.
#include "commands.hpp"

#include "gen/presets.hpp"
#include "io/chombo/chombo_writer.hpp"
#include "io/plotfile.hpp"

#include <chrono>
#include <cstdint>
#include <cstdio>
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
  cmd->callback([opt] {
    const auto t0 = std::chrono::steady_clock::now();
    const amr::Hierarchy h = gen::make_preset(opt->preset, opt->seed);
    const auto t1 = std::chrono::steady_clock::now();
    if (opt->format == "chombo") {
      io::write_chombo(h, opt->out, opt->real == "float32");
    } else {
      io::PlotfileWriteOptions w;
      w.real_type = opt->real == "float32" ? io::RealType::Float32 : io::RealType::Float64;
      io::write_plotfile(h, opt->out, w);
    }
    const auto t2 = std::chrono::steady_clock::now();
    const auto secs = [](auto a, auto b) { return std::chrono::duration<double>(b - a).count(); };
    std::printf("%s seed %llu: %d levels, %lld grids, %lld cells; generated in %.2f s, written to "
                "%s in %.2f s\n",
                h.name.c_str(), static_cast<unsigned long long>(opt->seed), h.num_levels(),
                static_cast<long long>(h.num_grids()), static_cast<long long>(h.num_cells()),
                secs(t0, t1), opt->out.c_str(), secs(t1, t2));
  });
}

} // namespace amrvr::app
