// A plotfile written by amrvr, loaded by yt (python3-yt), shows the same grids, cells and data.
#include "io/plotfile.hpp"
#include "support/temp_dir.hpp"
#include "unit/test_plotfile_support.hpp"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <numeric>

namespace fs = std::filesystem;
using namespace amrvr;

TEST_CASE("yt loads an amrvr plotfile with the same grids, cells and data (mixed ratios 2, 4)") {
  const char* python = "/usr/bin/python3";
  REQUIRE_MESSAGE(fs::exists(python),
                  "/usr/bin/python3 is missing: install python3-yt (./amrvr.sh test does)");
  const amr::Hierarchy h = test::mixed_ratio_hierarchy();
  test::TempDir dir("amrvr-yt");
  const fs::path plt = dir / "plt";
  io::write_plotfile(h, plt, {1, io::RealType::Float64, io::ByteOrder::Little, 3});

  std::string out;
  const std::string script = std::string(AMRVR_SOURCE_DIR) + "/tests/support/yt_check.py";
  // stderr is merged into `out`; yt's own log is silenced by the script.
  const int rc =
      test::run_command(std::string(python) + " " + script + " " + plt.string() + " density", &out);
  REQUIRE_MESSAGE(rc == 0, "yt_check.py failed (exit " << rc << "); is python3-yt installed? "
                                                       << "output:\n"
                                                       << out);
  const auto json_start = out.find('{');
  REQUIRE(json_start != std::string::npos);
  const auto yt = nlohmann::json::parse(out.substr(json_start));
  INFO("yt " << yt.value("yt_version", "?"));

  // Compare in the finest level's index space: yt shows ratio 4 as two levels of 2, so its level
  // numbers differ from ours, but boxes and cells must not.
  const int finest = h.finest_level();
  const amr::Vec3d dxf = h.cell_size(finest);
  struct Seen {
    amr::Box box;
    std::int64_t cells;
    double sum;
  };
  std::vector<Seen> seen;
  for (const auto& g : yt.at("grids")) {
    Seen s{};
    for (int d = 0; d < 3; ++d) {
      const auto i = static_cast<std::size_t>(d);
      s.box.lo[i] = static_cast<int>(
          std::lround((g.at("left_edge")[i].get<double>() - h.prob_lo[i]) / dxf[i]));
      s.box.hi[i] = static_cast<int>(std::lround(
                        (g.at("right_edge")[i].get<double>() - h.prob_lo[i]) / dxf[i])) -
                    1;
    }
    const auto dims = g.at("active_dimensions").get<std::vector<std::int64_t>>();
    REQUIRE(dims.size() == 3);
    s.cells = dims[0] * dims[1] * dims[2];
    s.sum = g.at("sum").get<double>();
    seen.push_back(s);
  }
  CHECK(static_cast<std::int64_t>(seen.size()) == h.num_grids());
  std::int64_t yt_cells = 0;
  for (const auto& s : seen)
    yt_cells += s.cells;
  CHECK(yt_cells == h.num_cells());
  for (int l = 0; l <= finest; ++l)
    for (int g = 0; g < static_cast<int>(h.levels[static_cast<std::size_t>(l)].grids.size()); ++g) {
      const amr::Box& b = h.grid({l, g}).box;
      const amr::Box fine = b.refine(h.ratio_between(l, finest));
      const auto v = h.source()->read({l, g}, 0);
      const double sum = std::accumulate(v.begin(), v.end(), 0.0);
      CAPTURE(l);
      CAPTURE(g);
      const auto it =
          std::find_if(seen.begin(), seen.end(), [&](const Seen& s) { return s.box == fine; });
      REQUIRE_MESSAGE(it != seen.end(), "yt has no grid covering " << fine.str());
      CHECK(it->cells == b.num_cells());
      CHECK(it->sum == doctest::Approx(sum).epsilon(1e-12));
    }
}
