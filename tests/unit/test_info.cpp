// amr::summarize and `amrvr info`: counts checked against brute force and known answers.
#include "amr/summary.hpp"
#include "io/plotfile.hpp"
#include "support/temp_dir.hpp"
#include "unit/test_plotfile_support.hpp"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <limits>

using namespace amrvr;

namespace {

// Coarse cells of level l whose refined region lies under some grid of level l + 1, cell by cell.
std::int64_t brute_force_covered(const amr::Hierarchy& h, int l) {
  const auto& coarse = h.levels[static_cast<std::size_t>(l)];
  const auto& fine = h.levels[static_cast<std::size_t>(l) + 1];
  std::int64_t n = 0;
  for (const auto& g : coarse.grids)
    for (int k = g.box.lo[2]; k <= g.box.hi[2]; ++k)
      for (int j = g.box.lo[1]; j <= g.box.hi[1]; ++j)
        for (int i = g.box.lo[0]; i <= g.box.hi[0]; ++i) {
          const amr::IntVect p{i * coarse.ratio_to_next, j * coarse.ratio_to_next,
                               k * coarse.ratio_to_next};
          for (const auto& f : fine.grids)
            if (f.box.contains(p)) {
              ++n;
              break;
            }
        }
  return n;
}

nlohmann::json run_info_json(const std::filesystem::path& p, bool scan) {
  std::string out;
  const int rc = test::run_command(
      std::string(AMRVR_BINARY) + " info --json " + (scan ? "--scan " : "") + p.string(), &out);
  REQUIRE_MESSAGE(rc == 0, out);
  return nlohmann::json::parse(out);
}

} // namespace

TEST_CASE("summary counts grids, cells and covered cells exactly") {
  const amr::Hierarchy h = test::mixed_ratio_hierarchy();
  const amr::Summary s = amr::summarize(h);
  REQUIRE(s.levels.size() == 3);
  CHECK(s.levels[0].num_cells == 512);
  CHECK(s.levels[1].num_cells == 2 * 4 * 8 * 8);
  CHECK(s.levels[2].num_cells == 16 * 16 * 16 + 8 * 8 * 8);
  CHECK(s.levels[0].num_cells_covered == 64);     // level 1 covers coarse cells 1..4 cubed
  CHECK(s.levels[1].num_cells_covered == 64 + 8); // 4096/64 + 512/64
  for (int l = 0; l < 2; ++l)
    CHECK(s.levels[static_cast<std::size_t>(l)].num_cells_covered == brute_force_covered(h, l));
  CHECK(s.levels[2].num_cells_covered == 0);
  CHECK(s.num_cells == h.num_cells());
  CHECK(s.num_grids == 6);
  CHECK(s.data_bytes == h.num_cells() * 2 * 8);
  CHECK(s.levels[1].cell_size == amr::Vec3d{0.125, 0.25, 0.125});
  CHECK(s.levels[0].ratio_to_next == 2);
  CHECK(s.levels[1].ratio_to_next == 4);
  REQUIRE(s.fields.size() == 2);
  REQUIRE(s.fields[1].range.has_value());
  CHECK_FALSE(s.fields[1].scan.has_value());
  CHECK_FALSE(s.scanned);
  // temp = x + 2y + 3z at cell centres; the extremes are level-0 corner cells.
  CHECK(s.fields[1].range->min == doctest::Approx(-0.875 + 2 * 0.25 + 3 * 0.625));
  CHECK(s.fields[1].range->max == doctest::Approx(0.875 + 2 * 3.75 + 3 * 2.375));
}

TEST_CASE("summary of a partial refinement pattern matches brute force") {
  amr::Hierarchy h = test::mixed_ratio_hierarchy();
  // A level-1 grid that only partly lies over level-0 grid 0 and 1, and a ragged level 2.
  h.levels[1].grids = {{amr::Box{{2, 0, 4}, {11, 5, 9}}, {}},
                       {amr::Box{{0, 8, 0}, {3, 15, 15}}, {}}};
  h.levels[2].grids = {{amr::Box{{8, 0, 16}, {23, 7, 23}}, {}},
                       {amr::Box{{0, 32, 0}, {15, 47, 7}}, {}}};
  amr::fill_from_function(h, [](int, const amr::Vec3d&) { return 2.0; });
  const amr::Summary s = amr::summarize(h);
  for (int l = 0; l < 2; ++l)
    CHECK(s.levels[static_cast<std::size_t>(l)].num_cells_covered == brute_force_covered(h, l));
  CHECK(s.num_cells_covered == brute_force_covered(h, 0) + brute_force_covered(h, 1));
}

TEST_CASE("amrvr info --json: stable keys, Cell_H ranges, and --scan counts NaN and Inf") {
  amr::Hierarchy h = test::mixed_ratio_hierarchy();
  amr::fill_from_function(h, [](int c, const amr::Vec3d& p) {
    if (c == 0 && p[0] < -0.8 && p[1] < 0.5) return std::numeric_limits<double>::quiet_NaN();
    if (c == 0 && p[0] > 0.8 && p[1] < 0.5) return std::numeric_limits<double>::infinity();
    return c == 0 ? 3.0 : p[2];
  });
  // Expected NaN and Inf counts, straight from the cell data.
  std::int64_t nan = 0, inf = 0;
  for (int l = 0; l < h.num_levels(); ++l)
    for (int g = 0; g < 2; ++g)
      for (double v : h.source()->read({l, g}, 0)) {
        nan += std::isnan(v);
        inf += std::isinf(v);
      }
  REQUIRE(nan > 0);
  REQUIRE(inf > 0);
  test::TempDir dir("amrvr-info");
  io::write_plotfile(h, dir / "plt");

  const auto j = run_info_json(dir / "plt", false);
  CHECK(j.at("format_version") == 1);
  CHECK(j.at("name") == (dir / "plt").string());
  CHECK(j.at("num_levels") == 3);
  CHECK(j.at("num_grids") == 6);
  CHECK(j.at("num_cells") == h.num_cells());
  CHECK(j.at("num_cells_covered") == 136);
  CHECK(j.at("data_bytes") == h.num_cells() * 16);
  CHECK(j.at("scanned") == false);
  CHECK(j.at("levels").at(1).at("ratio_to_next") == 4);
  CHECK(j.at("levels").at(2).at("domain").at("hi") == nlohmann::json::array({63, 63, 63}));
  CHECK(j.at("levels").at(0).at("num_cells_covered") == 64);
  CHECK(j.at("fields").at(1).at("name") == "temp");
  CHECK(j.at("fields").at(1).at("min").get<double>() == doctest::Approx(0.625));
  CHECK(j.at("fields").at(1).at("max").get<double>() == doctest::Approx(2.375));
  CHECK_FALSE(j.at("fields").at(0).contains("scan"));

  const auto js = run_info_json(dir / "plt", true);
  CHECK(js.at("scanned") == true);
  const auto& scan = js.at("fields").at(0).at("scan");
  CHECK(scan.at("nan_count") == nan);
  CHECK(scan.at("inf_count") == inf);
  CHECK(scan.at("min") == 3.0);
  CHECK(scan.at("max") == 3.0);
  CHECK(js.at("fields").at(1).at("scan").at("nan_count") == 0);

  std::string text;
  CHECK(test::run_command(std::string(AMRVR_BINARY) + " info " + (dir / "plt").string(), &text) ==
        0);
  CHECK(text.find("3 levels, 6 grids, 5,632 cells (136 covered by finer levels)") !=
        std::string::npos);
  CHECK(text.find("temp: range 0.625 .. 2.375") != std::string::npos);
}

TEST_CASE("amrvr --version prints the version that CMake's project() declares") {
  std::string out;
  REQUIRE(test::run_command(std::string(AMRVR_BINARY) + " --version", &out) == 0);
  CHECK(out == std::string("amrvr ") + AMRVR_VERSION + "\n");
}
