#include "spatial/decomposition.hpp"

#include "core/error.hpp"
#include "gen/presets.hpp"
#include "unit/test_kd_tree_support.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <random>

using amrvr::amr::Vec3d;
using amrvr::spatial::Decomposition;
using amrvr::spatial::KdTree;
using amrvr::spatial::Viewpoint;

namespace {

// Every patch assigned exactly once; per-node lists follow the global back-to-front order;
// compositing the nodes in compositing_order gives a back-to-front order of all patches (for
// cost-range by construction; for domain-block because the subtrees are disjoint kd regions);
// metrics recomputed by hand.
void check_structure(const KdTree& t, const Decomposition& d, const Viewpoint& view) {
  const auto& patches = t.patches();
  const auto global = t.back_to_front_view(view);
  std::vector<int> pos(patches.size(), -1);
  for (std::size_t i = 0; i < global.size(); ++i)
    pos[static_cast<std::size_t>(global[i])] = static_cast<int>(i);
  REQUIRE(d.node_patches.size() == static_cast<std::size_t>(d.num_nodes));
  std::vector<int> seen(patches.size(), 0);
  for (const auto& list : d.node_patches) {
    for (std::size_t i = 0; i < list.size(); ++i) {
      ++seen[static_cast<std::size_t>(list[i])];
      if (i > 0)
        CHECK(pos[static_cast<std::size_t>(list[i - 1])] < pos[static_cast<std::size_t>(list[i])]);
    }
  }
  for (int s : seen)
    CHECK(s == 1);
  // The compositing order is a permutation of the nodes ...
  std::vector<int> order = d.compositing_order;
  REQUIRE(order.size() == static_cast<std::size_t>(d.num_nodes));
  std::sort(order.begin(), order.end());
  for (int i = 0; i < d.num_nodes; ++i)
    CHECK(order[static_cast<std::size_t>(i)] == i);
  // ... and concatenating the nodes' lists in it is itself a valid back-to-front order: with
  // the tree's order that is checked exactly for cost-range (equal) and by rays for both.
  std::vector<int> concat;
  for (int node : d.compositing_order)
    for (int p : d.node_patches[static_cast<std::size_t>(node)])
      concat.push_back(p);
  if (d.method == amrvr::spatial::DecompositionMethod::CostRange) CHECK(concat == global);
  double total = 0.0, max_cost = 0.0;
  int loads = 0;
  for (int i = 0; i < d.num_nodes; ++i) {
    double c = 0.0;
    std::vector<std::pair<int, int>> grids;
    for (int p : d.node_patches[static_cast<std::size_t>(i)]) {
      c += patches[static_cast<std::size_t>(p)].cost;
      grids.emplace_back(patches[static_cast<std::size_t>(p)].grid.level,
                         patches[static_cast<std::size_t>(p)].grid.index);
    }
    std::sort(grids.begin(), grids.end());
    grids.erase(std::unique(grids.begin(), grids.end()), grids.end());
    CHECK(d.node_grids[static_cast<std::size_t>(i)].size() == grids.size());
    CHECK(d.node_cost[static_cast<std::size_t>(i)] == doctest::Approx(c));
    loads += static_cast<int>(grids.size());
    total += c;
    max_cost = std::max(max_cost, c);
  }
  CHECK(d.grid_loads == loads);
  CHECK(d.total_cost == doctest::Approx(t.nodes()[0].cost));
  CHECK(d.imbalance == doctest::Approx(max_cost / (total / d.num_nodes)));
  CHECK(d.replication == doctest::Approx(static_cast<double>(loads) / d.distinct_grids));
  CHECK(d.replication >= 1.0);
}

// Along rays, the concatenation in compositing order is back to front (what compositing needs).
void check_composite_rays(const amrvr::amr::Hierarchy& h, const KdTree& t, const Decomposition& d,
                          const Vec3d& eye, std::mt19937& rng) {
  std::vector<int> concat;
  for (int node : d.compositing_order)
    for (int p : d.node_patches[static_cast<std::size_t>(node)])
      concat.push_back(p);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Vec3d> origins, dirs;
  for (int r = 0; r < 30; ++r) {
    const auto& p =
        t.patches()[std::uniform_int_distribution<std::size_t>(0, t.patches().size() - 1)(rng)];
    const auto [lo, hi] = h.world_bounds(t.max_level(), p.fine_box);
    Vec3d dir{};
    for (std::size_t a = 0; a < 3; ++a)
      dir[a] = lo[a] + u(rng) * (hi[a] - lo[a]) - eye[a];
    origins.push_back(eye);
    dirs.push_back(dir);
  }
  amrvr::test::check_rays(h, t, concat, origins, dirs);
}

} // namespace

TEST_CASE("Decompositions assign every patch once, in an order that composites back to front") {
  std::mt19937 rng(4242);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int iter = 0; iter < 60; ++iter) {
    const auto h = amrvr::test::random_hierarchy(rng);
    const KdTree t = KdTree::build(h);
    Vec3d eye{};
    for (std::size_t a = 0; a < 3; ++a)
      eye[a] = h.prob_lo[a] + (3.0 * u(rng) - 1.0) * (h.prob_hi[a] - h.prob_lo[a]);
    const Viewpoint view = Viewpoint::eye(eye);
    for (int n : {1, 2, 3, 5, 8, 16, 40}) {
      CAPTURE(iter);
      CAPTURE(n);
      const auto cr = amrvr::spatial::decompose_cost_range(t, n, view);
      check_structure(t, cr, view);
      const auto db = amrvr::spatial::decompose_domain_block(t, n, view);
      check_structure(t, db, view);
      check_composite_rays(h, t, db, eye, rng);
      // Domain-block subtrees are disjoint kd regions covering the domain.
      std::int64_t cells = 0;
      for (int s : db.node_subtree)
        if (s >= 0) cells += t.nodes()[static_cast<std::size_t>(s)].fine_box.num_cells();
      CHECK(cells == t.nodes()[0].fine_box.num_cells());
      const int leaves = t.stats().leaves;
      const int used = static_cast<int>(std::count_if(
          db.node_subtree.begin(), db.node_subtree.end(), [](int s) { return s >= 0; }));
      CHECK(used == std::min(n, leaves));
      if (n == 1) {
        CHECK(cr.imbalance == doctest::Approx(1.0));
        CHECK(db.replication == doctest::Approx(1.0));
      }
    }
    // Domain-block's assignment does not depend on the viewpoint; cost-range's may.
    const Viewpoint other = Viewpoint::direction({u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5});
    auto a = amrvr::spatial::decompose_domain_block(t, 7, view);
    auto b = amrvr::spatial::decompose_domain_block(t, 7, other);
    for (int i = 0; i < 7; ++i) {
      std::sort(a.node_patches[static_cast<std::size_t>(i)].begin(),
                a.node_patches[static_cast<std::size_t>(i)].end());
      std::sort(b.node_patches[static_cast<std::size_t>(i)].begin(),
                b.node_patches[static_cast<std::size_t>(i)].end());
      CHECK(a.node_patches[static_cast<std::size_t>(i)] ==
            b.node_patches[static_cast<std::size_t>(i)]);
    }
  }
}

TEST_CASE("Cost-range gives each node its equal cost share to within one patch (known answer)") {
  // 8 equal level-0 grids in a row, 4 nodes: exactly 2 grids each, in back-to-front order.
  amrvr::amr::Hierarchy h;
  h.name = "row";
  h.fields = {"f"};
  amrvr::amr::Level l0;
  l0.domain = amrvr::amr::Box{{0, 0, 0}, {31, 3, 3}};
  for (int i = 0; i < 8; ++i)
    l0.grids.push_back({amrvr::amr::Box::from_size({4 * i, 0, 0}, {4, 4, 4}), {}});
  h.levels = {l0};
  const KdTree t = KdTree::build(h, -1, amrvr::spatial::KdTreeOptions{0.0});
  const auto d = amrvr::spatial::decompose_cost_range(t, 4, Viewpoint::eye({-1.0, 0.5, 0.5}));
  for (int i = 0; i < 4; ++i) {
    REQUIRE(d.node_patches[static_cast<std::size_t>(i)].size() == 2);
    CHECK(d.node_cost[static_cast<std::size_t>(i)] == doctest::Approx(128.0));
    // Seen from x < 0, the far end is x = 32: node 0 renders the last two grids.
    for (int p : d.node_patches[static_cast<std::size_t>(i)])
      CHECK(t.patches()[static_cast<std::size_t>(p)].grid.index / 2 == 3 - i);
  }
  CHECK(d.imbalance == doctest::Approx(1.0));
  CHECK(d.replication == doctest::Approx(1.0));
  const auto db = amrvr::spatial::decompose_domain_block(t, 4, Viewpoint::eye({-1.0, 0.5, 0.5}));
  CHECK(db.imbalance == doctest::Approx(1.0));
  CHECK(db.compositing_order == std::vector<int>{3, 2, 1, 0}); // subtrees in pre-order: x ascending
  CHECK(amrvr::spatial::parse_decomposition_method("domain-block") ==
        amrvr::spatial::DecompositionMethod::DomainBlock);
  CHECK_THROWS_AS((void)amrvr::spatial::parse_decomposition_method("round-robin"),
                  amrvr::DataError);
}

TEST_CASE("Decomposition goals on the bubble preset, n = 2..16") {
  const auto h = amrvr::gen::make_preset("bubble");
  const KdTree t = KdTree::build(h);
  Vec3d eye{};
  for (std::size_t a = 0; a < 3; ++a)
    eye[a] = h.prob_lo[a] + (a == 0 ? 2.5 : a == 1 ? 1.7 : -0.8) * (h.prob_hi[a] - h.prob_lo[a]);
  const Viewpoint views[] = {Viewpoint::eye(eye), Viewpoint::direction({0.2, 0.3, -1.0})};
  for (const auto& view : views) {
    for (int n = 2; n <= 16; ++n) {
      CAPTURE(n);
      const auto cr = amrvr::spatial::decompose_cost_range(t, n, view);
      CHECK(cr.imbalance <= 1.05);
      const auto db = amrvr::spatial::decompose_domain_block(t, n, view);
      CHECK(db.replication <= 1.25);
      // Powers of two split a balanced tree evenly; others are what the paper's heuristic gives.
      if ((n & (n - 1)) == 0) CHECK(db.imbalance <= 1.25);
      CHECK(db.imbalance <= 2.0);
    }
  }
}
