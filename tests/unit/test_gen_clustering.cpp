// The regridding pieces of engine/gen checked against brute force: Berger–Rigoutsos covers every
// flagged cell with disjoint, efficient boxes; chopping respects size and alignment; buffering
// and nesting masks match their definitions cell by cell; a built hierarchy nests properly.
#include "amr/box_index.hpp"
#include "amr/validate.hpp"
#include "core/error.hpp"
#include "gen/berger_rigoutsos.hpp"
#include "gen/regrid.hpp"
#include "gen/rng.hpp"
#include "gen/tagging.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <set>

using amrvr::amr::Box;
using amrvr::amr::IntVect;
namespace gen = amrvr::gen;

namespace {

std::int64_t points_in(const std::vector<IntVect>& pts, const Box& b) {
  return std::count_if(pts.begin(), pts.end(), [&](const IntVect& p) { return b.contains(p); });
}

// Checks the three promises of berger_rigoutsos on `pts` by brute force.
void check_clustering(const std::vector<IntVect>& pts, const gen::ClusterOptions& o) {
  const std::vector<Box> boxes = gen::berger_rigoutsos(pts, o);
  for (std::size_t i = 0; i < boxes.size(); ++i)
    for (std::size_t j = i + 1; j < boxes.size(); ++j)
      REQUIRE_FALSE(boxes[i].intersects(boxes[j]));
  for (const IntVect& p : pts)
    REQUIRE(std::any_of(boxes.begin(), boxes.end(), [&](const Box& b) { return b.contains(p); }));
  for (const Box& b : boxes) {
    const double eff = static_cast<double>(points_in(pts, b)) / static_cast<double>(b.num_cells());
    const bool minimal = b.length(0) < 2 * o.min_width && b.length(1) < 2 * o.min_width &&
                         b.length(2) < 2 * o.min_width;
    INFO("box " << b.str() << " efficiency " << eff);
    CHECK((eff >= o.efficiency || minimal));
    CHECK(points_in(pts, b) > 0);
  }
}

std::vector<IntVect> cube_points(const Box& b) {
  std::vector<IntVect> p;
  for (int z = b.lo[2]; z <= b.hi[2]; ++z)
    for (int y = b.lo[1]; y <= b.hi[1]; ++y)
      for (int x = b.lo[0]; x <= b.hi[0]; ++x)
        p.push_back({x, y, z});
  return p;
}

} // namespace

TEST_CASE("Berger-Rigoutsos separates two cubes at the hole between them") {
  const Box a{{0, 0, 0}, {3, 3, 3}}, b{{10, 2, 1}, {13, 6, 4}};
  std::vector<IntVect> pts = cube_points(a);
  const auto pb = cube_points(b);
  pts.insert(pts.end(), pb.begin(), pb.end());
  std::vector<Box> boxes = gen::berger_rigoutsos(pts, {0.7, 1});
  REQUIRE(boxes.size() == 2);
  std::sort(boxes.begin(), boxes.end(),
            [](const Box& x, const Box& y) { return x.lo[0] < y.lo[0]; });
  CHECK(boxes[0] == a);
  CHECK(boxes[1] == b);
  // A single full box is accepted as it is.
  CHECK(gen::berger_rigoutsos(cube_points(a), {0.99, 1}) == std::vector<Box>{a});
}

TEST_CASE("Berger-Rigoutsos with efficiency 1 covers an L shape exactly") {
  std::vector<IntVect> pts = cube_points({{0, 0, 0}, {9, 2, 4}});
  const auto leg = cube_points({{0, 3, 0}, {2, 9, 4}});
  pts.insert(pts.end(), leg.begin(), leg.end());
  const auto boxes = gen::berger_rigoutsos(pts, {1.0, 1});
  std::int64_t cells = 0;
  for (const Box& b : boxes)
    cells += b.num_cells();
  CHECK(cells == static_cast<std::int64_t>(pts.size()));
  CHECK(boxes.size() == 2); // the inflection at the corner gives the two arms
  check_clustering(pts, {1.0, 1});
}

TEST_CASE("Berger-Rigoutsos boxes cover all flags, are disjoint and efficient (random clouds)") {
  gen::Rng rng(42);
  for (int trial = 0; trial < 12; ++trial) {
    // Blobs of random density plus scattered single flags, as tagging produces.
    std::set<IntVect> s;
    const int blobs = 1 + static_cast<int>(rng.below(4));
    for (int b = 0; b < blobs; ++b) {
      const double cx = rng.uniform(5, 35), cy = rng.uniform(5, 35), cz = rng.uniform(5, 35);
      const double r = rng.uniform(2, 8);
      for (int z = 0; z < 40; ++z)
        for (int y = 0; y < 40; ++y)
          for (int x = 0; x < 40; ++x)
            if ((x - cx) * (x - cx) + (y - cy) * (y - cy) + (z - cz) * (z - cz) < r * r)
              s.insert({x, y, z});
    }
    for (int i = 0; i < 30; ++i)
      s.insert({static_cast<int>(rng.below(40)), static_cast<int>(rng.below(40)),
                static_cast<int>(rng.below(40))});
    const std::vector<IntVect> pts(s.begin(), s.end());
    const gen::ClusterOptions o{trial % 2 ? 0.7 : 0.9, 1 + trial % 3};
    CAPTURE(trial);
    check_clustering(pts, o);
  }
}

TEST_CASE("cluster_points hands each cluster exactly its own points") {
  std::vector<IntVect> pts = cube_points({{0, 0, 0}, {5, 5, 5}});
  const auto more = cube_points({{9, 9, 9}, {12, 10, 11}});
  pts.insert(pts.end(), more.begin(), more.end());
  const auto clusters = gen::cluster_points(pts, {0.7, 1});
  std::size_t total = 0;
  for (const auto& c : clusters) {
    total += c.end - c.begin;
    for (std::size_t i = c.begin; i < c.end; ++i)
      CHECK(c.box.contains(pts[i]));
  }
  CHECK(total == pts.size());
}

TEST_CASE("chop keeps pieces within the maximum size, aligned, disjoint and covering") {
  // Known answers: 80 cells in at most 32 → 27, 27, 26; with alignment 4 → 28, 28, 24.
  const auto p1 = gen::chop({{0, 0, 0}, {79, 0, 0}}, 32, 1);
  REQUIRE(p1.size() == 3);
  CHECK(p1[0].length(0) == 27);
  CHECK(p1[2].length(0) == 26);
  const auto p4 = gen::chop({{0, 0, 0}, {79, 3, 3}}, 32, 4);
  REQUIRE(p4.size() == 3);
  CHECK(p4[0].length(0) == 28);
  CHECK(p4[2].length(0) == 24);

  const Box big{{-8, 4, 12}, {99, 31, 143}};
  for (int align : {1, 2, 4}) {
    for (int max_size : {8, 16, 32}) {
      const auto pieces = gen::chop(big, max_size, align);
      std::int64_t cells = 0;
      for (std::size_t i = 0; i < pieces.size(); ++i) {
        const Box& b = pieces[i];
        CHECK(big.contains(b));
        CHECK(b.aligned_to({align, align, align}));
        for (int d = 0; d < 3; ++d)
          CHECK(b.length(d) <= max_size);
        for (std::size_t j = i + 1; j < pieces.size(); ++j)
          CHECK_FALSE(b.intersects(pieces[j]));
        cells += b.num_cells();
      }
      CHECK(cells == big.num_cells());
    }
  }
}

TEST_CASE("buffer_flags dilates by a cube, clipped at the region") {
  const Box region{{0, 0, 0}, {6, 6, 6}};
  gen::Flags f(static_cast<std::size_t>(region.num_cells()), 0);
  f[static_cast<std::size_t>(region.offset({3, 3, 3}))] = 1;
  f[static_cast<std::size_t>(region.offset({0, 0, 0}))] = 1;
  const auto g = gen::buffer_flags(f, region, 1);
  int n = 0;
  for (int z = 0; z <= 6; ++z)
    for (int y = 0; y <= 6; ++y)
      for (int x = 0; x <= 6; ++x) {
        const bool expect =
            (std::abs(x - 3) <= 1 && std::abs(y - 3) <= 1 && std::abs(z - 3) <= 1) ||
            (x <= 1 && y <= 1 && z <= 1);
        CHECK(static_cast<bool>(g[static_cast<std::size_t>(region.offset({x, y, z}))]) == expect);
        n += expect;
      }
  CHECK(n == 27 + 8);
}

TEST_CASE("gradient tagging flags the cells beside a jump, value tagging the cells above") {
  const gen::LevelGeometry geom{{0, 0, 0}, {0.1, 0.1, 0.1}};
  const Box region{{0, 0, 0}, {9, 2, 2}};
  auto step = [](const amrvr::amr::Vec3d& p) { return p[0] > 0.5 ? 2.0 : 1.0; };
  const auto grad = gen::tag_by_gradient(step, 0.25, geom, region);
  const auto val = gen::tag_by_value(step, 1.5, geom, region);
  for (int x = 0; x <= 9; ++x) {
    CAPTURE(x);
    CHECK(static_cast<bool>(grad[static_cast<std::size_t>(region.offset({x, 1, 1}))]) ==
          (x == 4 || x == 5));
    CHECK(static_cast<bool>(val[static_cast<std::size_t>(region.offset({x, 1, 1}))]) == (x >= 5));
  }
}

TEST_CASE("nesting masks keep cells at least n_proper from uncovered cells, except at the domain") {
  const Box domain{{0, 0, 0}, {31, 31, 31}};
  const std::vector<Box> grids{
      {{0, 0, 0}, {7, 7, 7}}, {{8, 0, 0}, {15, 7, 7}}, {{8, 8, 0}, {11, 13, 5}}};
  const amrvr::amr::BoxIndex index(grids);
  for (int n : {1, 2}) {
    const auto masks = gen::nesting_masks(grids, domain, n);
    for (std::size_t g = 0; g < grids.size(); ++g) {
      const Box& b = grids[g];
      for (int z = b.lo[2]; z <= b.hi[2]; ++z)
        for (int y = b.lo[1]; y <= b.hi[1]; ++y)
          for (int x = b.lo[0]; x <= b.hi[0]; ++x) {
            const Box hood = Box{{x, y, z}, {x, y, z}}.grow(n).intersect(domain);
            const bool nested = index.covered_cells(hood) == hood.num_cells();
            CHECK(static_cast<bool>(masks[g][static_cast<std::size_t>(b.offset({x, y, z}))]) ==
                  nested);
          }
      // boxes_of_mask covers exactly the mask.
      const auto boxes = gen::boxes_of_mask(masks[g], b);
      std::int64_t cells = 0, flagged = 0;
      for (const Box& m : boxes)
        cells += m.num_cells();
      for (auto v : masks[g])
        flagged += v;
      CHECK(cells == flagged);
    }
  }
}

TEST_CASE("build_hierarchy nests properly, covers every tag and respects max grid size") {
  // A shell and an off-centre blob: tags near the domain boundary and in the middle.
  auto f = [](const amrvr::amr::Vec3d& p) {
    const double r = std::sqrt((p[0] - 0.5) * (p[0] - 0.5) + (p[1] - 0.5) * (p[1] - 0.5) +
                               (p[2] - 0.75) * (p[2] - 0.75));
    const double q = std::sqrt((p[0] - 0.1) * (p[0] - 0.1) + (p[1] - 0.9) * (p[1] - 0.9) +
                               (p[2] - 0.2) * (p[2] - 0.2));
    return std::exp(-std::pow((r - 0.3) / 0.03, 2)) + (q < 0.12 ? 1.0 : 0.0);
  };
  const gen::Tagger tagger = [&](int, const gen::LevelGeometry& g, const Box& region) {
    return gen::tag_by_value(f, 0.5, g, region);
  };
  for (int blocking : {0, 8}) {
    CAPTURE(blocking);
    gen::RegridOptions o;
    o.base_cells = {16, 16, 24};
    o.prob_hi = {1.0, 1.0, 1.5};
    o.ratios = {2, 4, 2};
    o.max_grid_size = {8, 16, 16, 32};
    o.n_error_buf = 1;
    o.n_proper = 1;
    o.blocking_factor = blocking;
    auto h = gen::build_hierarchy(o, tagger);
    h.fields = {"f"};
    h.name = "test";
    REQUIRE(h.num_levels() == 4);
    CHECK_NOTHROW(amrvr::amr::validate(h));
    for (int l = 0; l < h.num_levels(); ++l) {
      const auto& lev = h.levels[static_cast<std::size_t>(l)];
      const int max_size = o.max_grid_size[static_cast<std::size_t>(l)];
      int too_big = 0, unblocked = 0;
      for (const auto& g : lev.grids) {
        for (int d = 0; d < 3; ++d)
          too_big += g.box.length(d) > max_size;
        if (l > 0 && blocking > 0) unblocked += !g.box.aligned_to({blocking, blocking, blocking});
      }
      CHECK(too_big == 0);
      CHECK(unblocked == 0);
      if (l == 0) continue;
      const auto& coarse = h.levels[static_cast<std::size_t>(l) - 1];
      const int r = coarse.ratio_to_next;
      const int c = blocking > 0 ? blocking / r : 1;
      std::vector<Box> cb, fb;
      for (const auto& g : coarse.grids)
        cb.push_back(g.box);
      for (const auto& g : lev.grids)
        fb.push_back(g.box.coarsen(r));
      const amrvr::amr::BoxIndex coarse_index(cb), fine_index(fb);
      // Proper nesting: each fine box, coarsened and grown by n_proper, stays on coarse grids.
      int badly_nested = 0;
      for (const Box& b : fb) {
        const Box hood = b.grow(o.n_proper).intersect(coarse.domain);
        badly_nested += coarse_index.covered_cells(hood) != hood.num_cells();
      }
      CHECK(badly_nested == 0);
      // Every tag whose block nesting allows was refined.
      const gen::LevelGeometry geom{h.prob_lo, h.cell_size(l - 1)};
      const auto masks = gen::nesting_masks(cb, coarse.domain, o.n_proper);
      std::int64_t tags = 0, missed = 0;
      for (std::size_t g = 0; g < cb.size(); ++g) {
        const Box& b = cb[g];
        const auto flags = gen::tag_by_value(f, 0.5, geom, b);
        auto nested = [&](int x, int y, int z) {
          return masks[g][static_cast<std::size_t>(b.offset({x, y, z}))] != 0;
        };
        for (int z = b.lo[2]; z <= b.hi[2]; ++z)
          for (int y = b.lo[1]; y <= b.hi[1]; ++y)
            for (int x = b.lo[0]; x <= b.hi[0]; ++x) {
              if (!flags[static_cast<std::size_t>(b.offset({x, y, z}))]) continue;
              const Box block = Box{{x, y, z}, {x, y, z}}.coarsen(c).refine(c);
              bool block_nested = true;
              for (int k = block.lo[2]; k <= block.hi[2]; ++k)
                for (int j = block.lo[1]; j <= block.hi[1]; ++j)
                  for (int i = block.lo[0]; i <= block.hi[0]; ++i)
                    block_nested = block_nested && nested(i, j, k);
              if (!block_nested) continue;
              ++tags;
              missed += fine_index.covered_cells(Box{{x, y, z}, {x, y, z}}) != 1;
            }
      }
      CHECK(tags > 0);
      CHECK(missed == 0);
    }
  }
}

TEST_CASE("build_hierarchy rejects inconsistent options") {
  gen::RegridOptions o;
  o.ratios = {2, 4};
  o.max_grid_size = {16, 16, 18}; // 18 is no multiple of ratio 4
  const gen::Tagger none = [](int, const gen::LevelGeometry&, const Box& r) {
    return gen::Flags(static_cast<std::size_t>(r.num_cells()), 1);
  };
  CHECK_THROWS_AS((void)gen::build_hierarchy(o, none), amrvr::DataError);
  o.max_grid_size = {16};
  o.prob_hi = {1.0, 2.0, 1.0}; // 16 cells over 1 and over 2: not cubes
  CHECK_THROWS_AS((void)gen::build_hierarchy(o, none), amrvr::DataError);
}
