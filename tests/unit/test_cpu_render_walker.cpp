// The renderer's ray walk through kd-tree leaves and patch cells, against brute force: segments
// tile the ray, every segment lies in the finest grid there, and the order agrees with the
// kd-tree's own back-to-front traversal.
#include "support/render_oracles.hpp"

#include "gen/presets.hpp"
#include "render/ray_walker.hpp"
#include "spatial/kd_tree.hpp"

#include <doctest/doctest.h>

#include <random>

using namespace amrvr;

namespace {

// The level of the finest grid containing p.
int finest_level_at(const amr::Hierarchy& h, const amr::Vec3d& p) {
  for (int l = h.finest_level(); l >= 0; --l)
    for (const auto& g : h.levels[static_cast<std::size_t>(l)].grids) {
      const auto [lo, hi] = h.world_bounds(l, g.box);
      if (p[0] >= lo[0] && p[0] < hi[0] && p[1] >= lo[1] && p[1] < hi[1] && p[2] >= lo[2] &&
          p[2] < hi[2])
        return l;
    }
  return -1;
}

void check_walks(const amr::Hierarchy& h, int rays, std::uint32_t seed) {
  const spatial::KdTree tree = spatial::KdTree::build(h);
  const render::RayWalker walker(h, tree);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.3, 1.3), dir(-1.0, 1.0);
  const render::Vec3 size = h.prob_hi - h.prob_lo;
  std::vector<render::PatchSegment> segs;
  std::vector<render::CellSegment> cells;
  int walked = 0, inside_eyes = 0;
  for (int r = 0; r < rays; ++r) {
    render::Ray ray;
    for (int a = 0; a < 3; ++a)
      ray.origin[a] = h.prob_lo[a] + u(rng) * size[a];
    if (r % 7 == 0) ray.origin[0] = h.prob_lo[0] + 0.5 * size[0]; // on a likely split plane
    render::Vec3 d{dir(rng), dir(rng), dir(rng)};
    if (r % 11 == 0) d = {0.0, 0.0, 1.0}; // along an axis
    if (glm::length(d) < 1e-3) continue;
    ray.dir = glm::normalize(d);
    const bool ortho = r % 3 == 0;
    ray.t_min = ortho ? -std::numeric_limits<double>::infinity() : 0.0;
    walker.patches_along(ray, segs);
    double t0 = 0, t1 = 0;
    const bool hit = walker.clip_to_domain(ray, t0, t1);
    CHECK(hit == !segs.empty());
    if (!hit) continue;
    ++walked;
    inside_eyes += !ortho && ray.t_min == t0;
    CHECK(segs.front().t0 == t0);
    CHECK(segs.back().t1 == t1);
    // Front-to-back positions in the kd-tree's own back-to-front list must decrease.
    const auto order = ortho ? tree.back_to_front_ortho(ray.dir) : tree.back_to_front(ray.origin);
    std::vector<int> rank(tree.patches().size(), -1);
    for (std::size_t k = 0; k < order.size(); ++k)
      rank[static_cast<std::size_t>(order[k])] = static_cast<int>(k);
    for (std::size_t k = 0; k < segs.size(); ++k) {
      const auto& s = segs[k];
      REQUIRE(s.t0 < s.t1);
      if (k > 0) {
        CHECK(s.t0 == segs[k - 1].t1);
        CHECK(rank[static_cast<std::size_t>(s.patch)] <
              rank[static_cast<std::size_t>(segs[k - 1].patch)]);
      }
      const auto& patch = tree.patches()[static_cast<std::size_t>(s.patch)];
      const render::Vec3 mid = ray.origin + (0.5 * (s.t0 + s.t1)) * ray.dir;
      if (s.t1 - s.t0 > 1e-9 * glm::length(size))
        CHECK(finest_level_at(h, mid) == patch.grid.level);
      walker.cells_along(ray, s.patch, s.t0, s.t1, cells);
      REQUIRE(!cells.empty());
      CHECK(cells.front().t0 == s.t0);
      CHECK(cells.back().t1 == s.t1);
      for (std::size_t c = 0; c < cells.size(); ++c) {
        if (c > 0) CHECK(cells[c].t0 == cells[c - 1].t1);
        CHECK(patch.box.contains(cells[c].cell));
        const render::Vec3 cm = ray.origin + (0.5 * (cells[c].t0 + cells[c].t1)) * ray.dir;
        const auto [lo, hi] =
            h.world_bounds(patch.grid.level, amr::Box{cells[c].cell, cells[c].cell});
        const double tol = 1e-9 * glm::length(size);
        for (int a = 0; a < 3; ++a) {
          CHECK(cm[a] >= lo[a] - tol);
          CHECK(cm[a] <= hi[a] + tol);
        }
      }
    }
  }
  CHECK(walked > rays / 4);
  CHECK(inside_eyes > 0);
}

} // namespace

TEST_CASE("Ray walk: segments tile rays, lie in the finest grid, and follow the kd-tree order") {
  amr::Hierarchy h = test::multi_level_hierarchy();
  amr::fill_from_function(h, [](int, const amr::Vec3d&) { return 1.0; });
  check_walks(h, 3000, 17);
}

TEST_CASE("Ray walk: the same on the small and constant presets") {
  for (const std::string name : {"small", "constant"}) {
    CAPTURE(name);
    check_walks(gen::make_preset(name), 400, 5);
  }
}
