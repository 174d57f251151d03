// The kd-tree and its traversal on the built-in presets (gen::make_preset), against brute force.
#include "gen/presets.hpp"
#include "io/json_reader.hpp"
#include "spatial/decomposition.hpp"
#include "spatial/kd_tree.hpp"
#include "support/temp_dir.hpp"
#include "unit/test_kd_tree_support.hpp"

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <array>
#include <random>
#include <string>

using amrvr::amr::Vec3d;
using amrvr::spatial::KdTree;

namespace {

void check_preset(const std::string& name) {
  const amrvr::amr::Hierarchy h = amrvr::gen::make_preset(name);
  REQUIRE(amrvr::amr::find_violations(h).empty());
  std::mt19937 rng(31);
  const KdTree t = KdTree::build(h);
  CAPTURE(name);
  MESSAGE(name << ": " << h.num_grids() << " grids, " << t.patches().size() << " patches, depth "
               << t.depth() << ", built in " << t.stats().build_seconds << " s");
  amrvr::test::check_tree(h, t, rng);
  amrvr::test::check_tree(h, KdTree::build(h, h.finest_level() / 2), rng);

  // Rays from eyes outside, inside and on patch corners, and parallel rays.
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const auto& patches = t.patches();
  int overlapping = 0;
  for (int e = 0; e < 6; ++e) {
    Vec3d eye{};
    if (e < 4) {
      const double spread = e < 2 ? 3.0 : 1.0; // 0,1: mostly outside; 2,3: inside
      for (std::size_t a = 0; a < 3; ++a)
        eye[a] =
            h.prob_lo[a] + (spread * u(rng) - (spread - 1.0) / 2.0) * (h.prob_hi[a] - h.prob_lo[a]);
    } else {
      const auto& p =
          patches[std::uniform_int_distribution<std::size_t>(0, patches.size() - 1)(rng)];
      const auto [lo, hi] = h.world_bounds(t.max_level(), p.fine_box);
      for (std::size_t a = 0; a < 3; ++a)
        eye[a] = u(rng) < 0.5 ? lo[a] : hi[a];
    }
    std::vector<Vec3d> origins, dirs;
    for (int r = 0; r < 25; ++r) {
      const auto& p =
          patches[std::uniform_int_distribution<std::size_t>(0, patches.size() - 1)(rng)];
      const auto [lo, hi] = h.world_bounds(t.max_level(), p.fine_box);
      Vec3d d{};
      for (std::size_t a = 0; a < 3; ++a)
        d[a] = lo[a] + u(rng) * (hi[a] - lo[a]) - eye[a];
      origins.push_back(eye);
      dirs.push_back(d);
    }
    overlapping += amrvr::test::check_rays(h, t, t.back_to_front(eye), origins, dirs);
  }
  const Vec3d dir{0.3, -0.5, 0.8};
  std::vector<Vec3d> origins, dirs;
  for (int r = 0; r < 60; ++r) {
    Vec3d o{};
    for (std::size_t a = 0; a < 3; ++a)
      o[a] = h.prob_lo[a] + u(rng) * (h.prob_hi[a] - h.prob_lo[a]) - 10.0 * dir[a];
    origins.push_back(o);
    dirs.push_back(dir);
  }
  overlapping += amrvr::test::check_rays(h, t, t.back_to_front_ortho(dir), origins, dirs);
  CHECK(overlapping > 50);
}

} // namespace

TEST_CASE("KdTree on the small, deep and constant presets: tiling, coverage, ray order") {
  check_preset("small");
  check_preset("deep");
  check_preset("constant");
}

TEST_CASE("KdTree on the bubble preset: tiling, coverage, ray order") {
  check_preset("bubble");
}

TEST_CASE("amrvr patches and amrvr decompose print the tree's patches and decompositions") {
  const amrvr::amr::Hierarchy h = amrvr::gen::make_preset("small");
  const KdTree t = KdTree::build(h);
  const Vec3d eye{0.9, -0.3, 0.4};
  const auto order = t.back_to_front(eye);
  std::string out;
  REQUIRE(amrvr::test::run_command(std::string(AMRVR_BINARY) +
                                       " patches preset:small --json --eye 0.9,-0.3,0.4 2>&1",
                                   &out) == 0);
  const auto j = nlohmann::json::parse(out);
  CHECK(j["depth"] == t.depth());
  CHECK(j["max_level"] == h.finest_level());
  REQUIRE(j["patches"].size() == order.size());
  for (std::size_t i = 0; i < order.size(); ++i) {
    const auto& p = t.patches()[static_cast<std::size_t>(order[i])];
    const auto& jp = j["patches"][i];
    CHECK(jp["grid"] == p.grid.index);
    CHECK(jp["level"] == p.grid.level);
    CHECK(jp["lo"].get<std::array<int, 3>>() == p.box.lo);
    CHECK(jp["hi"].get<std::array<int, 3>>() == p.box.hi);
    const auto [wlo, whi] = h.world_bounds(p.grid.level, p.box);
    CHECK(jp["world_lo"] == nlohmann::json(wlo));
    CHECK(jp["world_hi"] == nlohmann::json(whi));
  }

  REQUIRE(amrvr::test::run_command(std::string(AMRVR_BINARY) +
                                       " decompose preset:small --nodes 2..5 --method "
                                       "domain-block --dir 0,0,1 --json 2>&1",
                                   &out) == 0);
  const auto d = nlohmann::json::parse(out);
  REQUIRE(d["results"].size() == 4);
  for (int n = 2; n <= 5; ++n) {
    const auto want = amrvr::spatial::decompose_domain_block(
        t, n, amrvr::spatial::Viewpoint::direction({0, 0, 1}));
    const auto& r = d["results"][static_cast<std::size_t>(n - 2)];
    CHECK(r["nodes"] == n);
    CHECK(r["method"] == "domain-block");
    CHECK(r["imbalance"].get<double>() == doctest::Approx(want.imbalance));
    CHECK(r["replication"].get<double>() == doctest::Approx(want.replication));
    CHECK(r["compositing_order"].get<std::vector<int>>() == want.compositing_order);
  }
  CHECK(amrvr::test::run_command(
            std::string(AMRVR_BINARY) + " decompose preset:small --nodes 0 2>&1", &out) != 0);
  CHECK(out.find("--nodes") != std::string::npos);
  CHECK(amrvr::test::run_command(std::string(AMRVR_BINARY) + " patches preset:small --eye 1,2 2>&1",
                                 &out) != 0);
  CHECK(out.find("--eye") != std::string::npos);
}
