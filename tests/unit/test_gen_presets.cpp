// The built-in data sets: valid hierarchies with the stated levels, ratios, domains and sizes,
// reproducible per seed, and `amrvr gen` writing them as plotfiles.
#include "amr/validate.hpp"
#include "core/error.hpp"
#include "gen/presets.hpp"
#include "io/plotfile.hpp"
#include "support/temp_dir.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <string>

using amrvr::amr::Box;
using amrvr::amr::Hierarchy;
namespace gen = amrvr::gen;

namespace {

// FNV-1a over every box and every value's bits.
std::uint64_t hash_hierarchy(const Hierarchy& h) {
  std::uint64_t x = 1469598103934665603ULL;
  auto add = [&](std::uint64_t v) {
    for (int i = 0; i < 8; ++i) {
      x ^= (v >> (8 * i)) & 0xff;
      x *= 1099511628211ULL;
    }
  };
  for (int l = 0; l < h.num_levels(); ++l) {
    const auto& lev = h.levels[static_cast<std::size_t>(l)];
    add(static_cast<std::uint64_t>(lev.ratio_to_next));
    for (int g = 0; g < static_cast<int>(lev.grids.size()); ++g) {
      const Box& b = lev.grids[static_cast<std::size_t>(g)].box;
      for (int d = 0; d < 3; ++d) {
        add(static_cast<std::uint64_t>(b.lo[d]));
        add(static_cast<std::uint64_t>(b.hi[d]));
      }
      for (int c = 0; c < static_cast<int>(h.fields.size()); ++c)
        for (double v : h.source()->read({l, g}, c)) {
          std::uint64_t bits = 0;
          std::memcpy(&bits, &v, sizeof bits);
          add(bits);
        }
    }
  }
  return x;
}

Box finest_domain(const Hierarchy& h) {
  return h.levels.back().domain;
}

// Grid value ranges agree with the data behind them.
void check_ranges(const Hierarchy& h) {
  for (int l = 0; l < h.num_levels(); ++l)
    for (int g = 0; g < static_cast<int>(h.levels[static_cast<std::size_t>(l)].grids.size()); ++g) {
      const auto& grid = h.grid({l, g});
      REQUIRE(grid.ranges.size() == h.fields.size());
      for (int c = 0; c < static_cast<int>(h.fields.size()); ++c) {
        const auto v = h.source()->read({l, g}, c);
        REQUIRE(static_cast<std::int64_t>(v.size()) == grid.box.num_cells());
        const auto [mn, mx] = std::minmax_element(v.begin(), v.end());
        CHECK(grid.ranges[static_cast<std::size_t>(c)].min == *mn);
        CHECK(grid.ranges[static_cast<std::size_t>(c)].max == *mx);
      }
    }
}

} // namespace

TEST_CASE("preset names are listed and an unknown one is refused with the valid ones") {
  const auto names = gen::preset_names();
  CHECK(names == std::vector<std::string>{"small", "bubble", "cluster", "deep", "constant"});
  try {
    (void)gen::make_preset("bubbel");
    FAIL("no exception");
  } catch (const amrvr::DataError& e) {
    const std::string m = e.what();
    CHECK(m.find("bubbel") != std::string::npos);
    for (const auto& n : names)
      CHECK(m.find(n) != std::string::npos);
  }
}

TEST_CASE("preset small: 3 levels of ratio 2 to 64^3, a few tens of grids, valid") {
  const Hierarchy h = gen::make_preset("small");
  CHECK(h.name == "preset:small");
  CHECK_NOTHROW(amrvr::amr::validate(h));
  REQUIRE(h.num_levels() == 3);
  CHECK(h.levels[0].ratio_to_next == 2);
  CHECK(h.levels[1].ratio_to_next == 2);
  CHECK(h.levels[0].domain == Box{{0, 0, 0}, {15, 15, 15}});
  CHECK(finest_domain(h) == Box{{0, 0, 0}, {63, 63, 63}});
  CHECK(h.num_grids() >= 10);
  CHECK(h.num_grids() <= 120);
  CHECK(h.num_cells() <= 150000);
  for (const auto& l : h.levels)
    CHECK(!l.grids.empty());
  CHECK(h.fields == std::vector<std::string>{"density"});
  check_ranges(h);
}

TEST_CASE("preset deep: 16 levels of ratio 2, a few small boxes per level") {
  const Hierarchy h = gen::make_preset("deep");
  CHECK_NOTHROW(amrvr::amr::validate(h));
  REQUIRE(h.num_levels() == 16);
  for (int l = 0; l < 15; ++l)
    CHECK(h.levels[static_cast<std::size_t>(l)].ratio_to_next == 2);
  CHECK(h.levels[15].ratio_to_next == 0);
  CHECK(finest_domain(h).length(0) == 8 * (1 << 15));
  for (const auto& l : h.levels) {
    CHECK(l.grids.size() >= 1);
    CHECK(l.grids.size() <= 8);
    CHECK(l.num_cells() <= 16 * 16 * 16);
  }
  // Cell size of the finest level is 2^-15 of the base's.
  CHECK(h.cell_size(15)[0] == doctest::Approx(h.cell_size(0)[0] / 32768.0));
  check_ranges(h);
}

TEST_CASE("preset constant: one value on 4 levels (ratios 2, 4, 2) with many grids") {
  const Hierarchy h = gen::make_preset("constant");
  CHECK_NOTHROW(amrvr::amr::validate(h));
  REQUIRE(h.num_levels() == 4);
  CHECK(h.levels[0].ratio_to_next == 2);
  CHECK(h.levels[1].ratio_to_next == 4);
  CHECK(h.levels[2].ratio_to_next == 2);
  CHECK(h.num_grids() >= 30);
  CHECK(h.num_grids() <= 250);
  for (int l = 0; l < h.num_levels(); ++l)
    for (int g = 0; g < static_cast<int>(h.levels[static_cast<std::size_t>(l)].grids.size()); ++g)
      for (double v : h.source()->read({l, g}, 0))
        REQUIRE(v == gen::constant_value);
  for (const auto& l : h.levels)
    for (const auto& g : l.grids) {
      CHECK(g.ranges.at(0).min == gen::constant_value);
      CHECK(g.ranges.at(0).max == gen::constant_value);
    }
}

TEST_CASE("preset bubble: Argon-Bubble-like, ratios 2 then 4, 400-900 grids, 2.5-9.5 M cells") {
  const Hierarchy h = gen::make_preset("bubble");
  CHECK_NOTHROW(amrvr::amr::validate(h));
  REQUIRE(h.num_levels() == 3);
  CHECK(h.levels[0].ratio_to_next == 2);
  CHECK(h.levels[1].ratio_to_next == 4);
  CHECK(h.levels[0].domain == Box{{0, 0, 0}, {31, 31, 79}});
  CHECK(finest_domain(h) == Box{{0, 0, 0}, {255, 255, 639}});
  CHECK(h.prob_hi[2] == 2.5);
  const auto dx = h.cell_size(2);
  CHECK(dx[0] == dx[2]);
  CHECK(h.num_grids() >= 400);
  CHECK(h.num_grids() <= 900);
  CHECK(h.num_cells() >= 2'500'000);
  CHECK(h.num_cells() <= 9'500'000);
  CHECK(h.fields == std::vector<std::string>{"density", "vorticity"});
  // The shock and the dense ring are refined: the finest level holds the densest cells.
  double finest_max = 0;
  for (const auto& g : h.levels[2].grids)
    finest_max = std::max(finest_max, g.ranges.at(0).max);
  CHECK(finest_max > 3.0);
}

TEST_CASE("presets are deterministic per seed and differ between seeds") {
  for (const char* name : {"small", "deep", "constant"}) {
    CAPTURE(name);
    const auto a = hash_hierarchy(gen::make_preset(name, 7));
    CHECK(a == hash_hierarchy(gen::make_preset(name, 7)));
    CHECK(a != hash_hierarchy(gen::make_preset(name, 8)));
  }
}

TEST_CASE("the cluster generator on a reduced size: deep ratio-2 nesting, valid, deterministic") {
  const Hierarchy h = gen::make_cluster(3, 5, 16);
  CHECK(h.name == "preset:cluster");
  CHECK_NOTHROW(amrvr::amr::validate(h));
  REQUIRE(h.num_levels() == 5);
  for (int l = 0; l < 4; ++l)
    CHECK(h.levels[static_cast<std::size_t>(l)].ratio_to_next == 2);
  for (const auto& l : h.levels)
    for (const auto& g : l.grids)
      for (int d = 0; d < 3; ++d)
        CHECK(g.box.length(d) <= 16);
  CHECK(h.num_grids() > h.levels[0].grids.size() * 4);
  CHECK(hash_hierarchy(h) == hash_hierarchy(gen::make_cluster(3, 5, 16)));
}

TEST_CASE("amrvr gen writes a plotfile that reads back with the same grids") {
  amrvr::test::TempDir dir("gen");
  const auto out = dir / "small.plt";
  std::string text;
  const int rc = amrvr::test::run_command(
      std::string(AMRVR_BINARY) + " gen --preset small --seed 3 --out " + out.string(), &text);
  INFO(text);
  REQUIRE(rc == 0);
  CHECK(text.find("preset:small seed 3: 3 levels") != std::string::npos);
  const Hierarchy want = gen::make_preset("small", 3);
  const Hierarchy got = amrvr::io::read_plotfile(out);
  REQUIRE(got.num_levels() == want.num_levels());
  for (int l = 0; l < want.num_levels(); ++l) {
    const auto& a = want.levels[static_cast<std::size_t>(l)].grids;
    const auto& b = got.levels[static_cast<std::size_t>(l)].grids;
    REQUIRE(a.size() == b.size());
    for (std::size_t g = 0; g < a.size(); ++g)
      CHECK(a[g].box == b[g].box);
  }
  CHECK(amrvr::test::run_command(std::string(AMRVR_BINARY) + " gen --preset nope --out " +
                                     (dir / "x").string(),
                                 &text) != 0);
  CHECK(text.find("valid presets") != std::string::npos);
}
