#include "spatial/kd_tree.hpp"

#include "amr/box_index.hpp"
#include "amr/validate.hpp"
#include "core/error.hpp"
#include "spatial/cost.hpp"
#include "spatial/kd_tree_cache.hpp"
#include "unit/test_kd_tree_support.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <random>

using amrvr::amr::Box;
using amrvr::amr::Hierarchy;
using amrvr::spatial::KdTree;

namespace {

const amrvr::spatial::KdTreeOptions kPaperLeaves{0.0};

Hierarchy two_level(const Box& fine_box) {
  Hierarchy h;
  h.name = "two-level";
  h.fields = {"f"};
  amrvr::amr::Level l0, l1;
  l0.domain = Box{{0, 0, 0}, {7, 7, 7}};
  l0.ratio_to_next = 2;
  l0.grids.push_back({l0.domain, {}});
  l1.domain = l0.domain.refine(2);
  l1.grids.push_back({fine_box, {}});
  h.levels = {l0, l1};
  return h;
}

} // namespace

TEST_CASE("KdTree of a single-grid hierarchy is one leaf showing the whole grid") {
  Hierarchy h;
  h.name = "one";
  h.fields = {"f"};
  amrvr::amr::Level l0;
  l0.domain = Box{{0, 0, 0}, {3, 4, 5}};
  l0.grids.push_back({l0.domain, {}});
  h.levels = {l0};
  const KdTree t = KdTree::build(h, -1, kPaperLeaves);
  REQUIRE(t.nodes().size() == 1);
  REQUIRE(t.patches().size() == 1);
  CHECK(t.depth() == 0);
  CHECK(t.patches()[0].box == l0.domain);
  CHECK(t.patches()[0].cost == doctest::Approx(120.0));
  CHECK(t.back_to_front({-1, -1, -1}) == std::vector<int>{0});
}

TEST_CASE("KdTree carves a fine grid out of a coarse one (known answer)") {
  // Level 1 [4,11]^3 inside the level-0 grid [0,7]^3 (fine space [0,15]^3): one fine patch with
  // the 8x8x8 fine cells (cost 512 / 4), and coarse patches covering the other 8^3 - 4^3 cells.
  const Hierarchy h = two_level(Box{{4, 4, 4}, {11, 11, 11}});
  amrvr::amr::validate(h);
  const KdTree t = KdTree::build(h, -1, kPaperLeaves);
  int fine = 0;
  std::int64_t coarse_cells = 0;
  for (const auto& p : t.patches()) {
    if (p.grid.level == 1) {
      ++fine;
      CHECK(p.box == Box{{4, 4, 4}, {11, 11, 11}});
      CHECK(p.cost == doctest::Approx(128.0));
    } else {
      coarse_cells += p.box.num_cells();
    }
  }
  CHECK(fine == 1);
  CHECK(coarse_cells == 512 - 64);
  CHECK(t.patches().size() == 7); // one cut per face of the fine grid
  CHECK(t.nodes()[0].cost == doctest::Approx(448.0 + 128.0));
  std::mt19937 rng(1);
  amrvr::test::check_tree(h, t, rng);

  // Limited to level 0, the same hierarchy is one coarse leaf.
  const KdTree t0 = KdTree::build(h, 0, kPaperLeaves);
  CHECK(t0.max_level() == 0);
  REQUIRE(t0.patches().size() == 1);
  CHECK(t0.patches()[0].box == h.levels[0].domain);
  CHECK(KdTree::build(h, 7).max_level() == 1);
}

TEST_CASE("KdTree tiles randomized hierarchies at the finest resolution (brute force)") {
  std::mt19937 rng(12345);
  int multi_level = 0;
  for (int iter = 0; iter < 400; ++iter) {
    const Hierarchy h = amrvr::test::random_hierarchy(rng);
    REQUIRE(amrvr::amr::find_violations(h).empty());
    if (h.num_levels() > 2) ++multi_level;
    const KdTree t = KdTree::build(h, -1, kPaperLeaves);
    CAPTURE(iter);
    amrvr::test::check_tree(h, t, rng);
    amrvr::test::check_tree(h, KdTree::build(h), rng);
    const int limit = std::uniform_int_distribution<int>(0, h.finest_level())(rng);
    amrvr::test::check_tree(h, KdTree::build(h, limit), rng);
  }
  CHECK(multi_level > 100);
}

TEST_CASE("KdTree leaves regions without level-0 grids empty") {
  std::mt19937 rng(99);
  int with_empty = 0;
  for (int iter = 0; iter < 60; ++iter) {
    const Hierarchy h = amrvr::test::random_hierarchy(rng, {4, false});
    REQUIRE(amrvr::amr::find_violations(h).empty());
    const KdTree t = KdTree::build(h);
    CAPTURE(iter);
    amrvr::test::check_tree(h, t, rng);
    if (t.stats().empty_leaves > 0) ++with_empty;
  }
  CHECK(with_empty > 10);
}

TEST_CASE("KdTree rejects overlapping and misaligned grids with DataError") {
  {
    Hierarchy h = two_level(Box{{4, 4, 4}, {11, 11, 11}});
    h.levels[1].grids.push_back({Box{{10, 10, 10}, {13, 13, 13}}, {}});
    CHECK_THROWS_AS(KdTree::build(h), amrvr::DataError);
  }
  {
    Hierarchy h = two_level(Box{{4, 4, 4}, {11, 11, 11}});
    h.levels[1].grids.push_back({Box{{4, 4, 4}, {11, 11, 11}}, {}}); // duplicate
    CHECK_THROWS_AS(KdTree::build(h), amrvr::DataError);
  }
  {
    const Hierarchy h = two_level(Box{{3, 4, 4}, {11, 11, 11}}); // cuts level-0 cells
    CHECK_THROWS_WITH_AS(KdTree::build(h), doctest::Contains("partially refines"),
                         amrvr::DataError);
  }
  {
    Hierarchy h = two_level(Box{{4, 4, 4}, {11, 11, 11}});
    h.levels[1].domain = Box{{0, 0, 0}, {31, 31, 31}};
    CHECK_THROWS_AS(KdTree::build(h), amrvr::DataError);
  }
  {
    Hierarchy h = two_level(Box{{4, 4, 4}, {40, 11, 11}}); // outside the domain
    CHECK_THROWS_AS(KdTree::build(h), amrvr::DataError);
  }
  {
    Hierarchy h;
    h.name = "none";
    CHECK_THROWS_AS(KdTree::build(h), amrvr::DataError);
  }
}

TEST_CASE("KdTree split planes balance cost on a uniform level") {
  // 64 equal level-0 grids: a balanced tree has depth 6 and every split halves the cost.
  Hierarchy h;
  h.name = "uniform";
  h.fields = {"f"};
  amrvr::amr::Level l0;
  l0.domain = Box{{0, 0, 0}, {31, 31, 31}};
  for (int z = 0; z < 4; ++z)
    for (int y = 0; y < 4; ++y)
      for (int x = 0; x < 4; ++x)
        l0.grids.push_back({Box::from_size({8 * x, 8 * y, 8 * z}, {8, 8, 8}), {}});
  h.levels = {l0};
  const KdTree t = KdTree::build(h, -1, kPaperLeaves);
  CHECK(t.patches().size() == 64);
  CHECK(t.depth() == 6);
  CHECK(t.stats().balance == doctest::Approx(0.5));
  CHECK(t.stats().log2_leaves == doctest::Approx(6.0));
}

TEST_CASE("KdTreeCache builds one tree per level limit, lazily") {
  std::mt19937 rng(5);
  Hierarchy h;
  do {
    h = amrvr::test::random_hierarchy(rng);
  } while (h.num_levels() < 3);
  amrvr::spatial::KdTreeCache cache(h);
  CHECK(cache.built() == 0);
  const KdTree& a = cache.tree(1);
  CHECK(cache.built() == 1);
  CHECK(a.max_level() == 1);
  CHECK(&cache.tree(1) == &a);
  const KdTree& all = cache.tree(-1);
  CHECK(all.max_level() == h.finest_level());
  CHECK(&cache.tree(h.finest_level()) == &all);
  CHECK(&cache.tree(h.finest_level() + 5) == &all);
  CHECK(cache.built() == 2);
  CHECK(&cache.tree(1) == &a); // earlier trees stay valid
}

TEST_CASE("KdTree halves costly leaves down to the cost limit or the minimum patch size") {
  // One 64^3 level-0 grid: with a limit of 1/100 of the total every leaf ends below 1% of the
  // cost, and the halving stops at >= 64-cell patches.
  Hierarchy h;
  h.name = "block";
  h.fields = {"f"};
  amrvr::amr::Level l0;
  l0.domain = Box{{0, 0, 0}, {63, 63, 63}};
  l0.grids.push_back({l0.domain, {}});
  h.levels = {l0};
  const KdTree t = KdTree::build(h, -1, amrvr::spatial::KdTreeOptions{0.01});
  CHECK(t.patches().size() == 128); // 262144 cells halved 7 times: 2048-cell patches
  for (const auto& p : t.patches()) {
    CHECK(p.cost <= 0.01 * 262144.0);
    CHECK(p.box.num_cells() == 2048);
  }
  const KdTree tiny = KdTree::build(h, -1, amrvr::spatial::KdTreeOptions{1e-9});
  CHECK(tiny.patches().size() == 4096); // stops at 64-cell patches
  std::mt19937 rng(8);
  amrvr::test::check_tree(h, t, rng);
  amrvr::test::check_tree(h, tiny, rng);
}

TEST_CASE(
    "KdTree handles a finest domain beyond 2^21 cells a side (no 64-bit cell-count overflow)") {
  // 22 levels of ratio 2 over a 4^3 base: the finest domain is 2^23 cells a side, 2^69 cells in
  // all, far past int64. Each level refines one corner 2^3-cell grid of the previous one.
  Hierarchy h;
  h.name = "very-deep";
  h.fields = {"f"};
  amrvr::amr::Level l;
  l.domain = Box{{0, 0, 0}, {3, 3, 3}};
  l.ratio_to_next = 2;
  l.grids.push_back({l.domain, {}});
  h.levels.push_back(l);
  for (int k = 1; k < 22; ++k) {
    amrvr::amr::Level f;
    f.domain = h.levels.back().domain.refine(2);
    f.ratio_to_next = k + 1 < 22 ? 2 : 0;
    f.grids.push_back({Box{{0, 0, 0}, {3, 3, 3}}, {}});
    h.levels.push_back(f);
  }
  REQUIRE(amrvr::amr::find_violations(h).empty());
  const KdTree tree = KdTree::build(h);
  // Finest-level cells tile the domain: patch fine volumes (in double) add up to the domain's.
  double total = 0.0;
  for (const auto& p : tree.patches()) {
    CHECK(p.cost > 0.0);
    total +=
        static_cast<double>(p.fine_box.length(0)) * p.fine_box.length(1) * p.fine_box.length(2);
  }
  CHECK(total == doctest::Approx(std::ldexp(1.0, 69)));
  CHECK(std::isfinite(tree.nodes()[static_cast<std::size_t>(tree.root())].cost));
}
