#pragma once
// Randomized, properly nested AMR hierarchies and brute-force helpers shared by the kd-tree,
// traversal and decomposition tests.
#include "amr/box_index.hpp"
#include "amr/hierarchy.hpp"
#include "amr/validate.hpp"
#include "spatial/cost.hpp"
#include "spatial/kd_tree.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace amrvr::test {

// Splits `b` into random disjoint boxes covering it; split positions are multiples of `align`
// relative to index 0, so the pieces stay aligned when `b` is.
inline void random_partition(std::mt19937& rng, const amr::Box& b, int align, double split_prob,
                             std::vector<amr::Box>& out) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<int> axes;
  for (int a = 0; a < 3; ++a)
    if (b.length(a) >= 2 * align) axes.push_back(a);
  if (axes.empty() || u(rng) > split_prob) {
    out.push_back(b);
    return;
  }
  const int a = axes[std::uniform_int_distribution<std::size_t>(0, axes.size() - 1)(rng)];
  const int lo = b.lo[a] / align + 1, hi = (b.hi[a] + 1) / align - 1;
  if (lo > hi) {
    out.push_back(b);
    return;
  }
  const int p = std::uniform_int_distribution<int>(lo, hi)(rng) * align;
  amr::Box l = b, r = b;
  l.hi[a] = p - 1;
  r.lo[a] = p;
  random_partition(rng, l, align, split_prob * 0.93, out);
  random_partition(rng, r, align, split_prob * 0.93, out);
}

struct RandomHierarchyOptions {
  int max_levels = 4;
  bool cover_domain = true; // false: drop some level-0 grids
};

// A valid Berger–Colella hierarchy: level 0 partitions the domain (single-cell grids included),
// finer grids are random aligned boxes nested in the union of the coarser level (so they cross
// coarse grid boundaries), cut into random pieces; ratios drawn from {2, 3, 4}.
inline amr::Hierarchy random_hierarchy(std::mt19937& rng, const RandomHierarchyOptions& opt = {}) {
  auto ri = [&](int a, int b) { return std::uniform_int_distribution<int>(a, b)(rng); };
  std::uniform_real_distribution<double> u(0.0, 1.0);
  amr::Hierarchy h;
  h.name = "random";
  h.fields = {"density"};
  for (int d = 0; d < 3; ++d) {
    h.prob_lo[static_cast<std::size_t>(d)] = -1.0 + 2.0 * u(rng);
    h.prob_hi[static_cast<std::size_t>(d)] = h.prob_lo[static_cast<std::size_t>(d)] + 0.5 + u(rng);
  }
  const int nlev = u(rng) < 0.1 ? 1 : ri(2, opt.max_levels);
  amr::Level l0;
  const amr::IntVect lo{ri(-2, 2) * 4, ri(-2, 2) * 4, 0};
  l0.domain = amr::Box::from_size(lo, {ri(2, 9), ri(2, 9), ri(1, 8)});
  std::vector<amr::Box> boxes;
  random_partition(rng, l0.domain, 1, 0.9, boxes);
  for (const auto& b : boxes)
    if (opt.cover_domain || boxes.size() == 1 || u(rng) < 0.7) l0.grids.push_back({b, {}});
  h.levels.push_back(l0);
  for (int l = 1; l < nlev; ++l) {
    amr::Level& coarse = h.levels.back();
    const int r = ri(2, 4);
    coarse.ratio_to_next = r;
    amr::Level fine;
    fine.domain = coarse.domain.refine(r);
    std::vector<amr::Box> cboxes;
    for (const auto& g : coarse.grids)
      cboxes.push_back(g.box);
    const amr::BoxIndex cindex(cboxes);
    const int attempts = ri(4, 20);
    for (int t = 0; t < attempts; ++t) {
      const amr::IntVect size{ri(1, 4), ri(1, 4), ri(1, 3)};
      amr::IntVect clo{};
      for (int d = 0; d < 3; ++d)
        clo[static_cast<std::size_t>(d)] =
            ri(coarse.domain.lo[static_cast<std::size_t>(d)],
               std::max(coarse.domain.lo[static_cast<std::size_t>(d)],
                        coarse.domain.hi[static_cast<std::size_t>(d)] -
                            size[static_cast<std::size_t>(d)] + 1));
      const amr::Box cb = amr::Box::from_size(clo, size).intersect(coarse.domain);
      if (cb.empty() || cindex.covered_cells(cb) != cb.num_cells()) continue;
      std::vector<amr::Box> pieces;
      random_partition(rng, cb.refine(r), r, 0.6, pieces);
      for (const auto& p : pieces) {
        bool clash = false;
        for (const auto& g : fine.grids)
          clash = clash || g.box.intersects(p);
        if (!clash) fine.grids.push_back({p, {}});
      }
    }
    if (fine.grids.empty()) {
      coarse.ratio_to_next = 0;
      break;
    }
    h.levels.push_back(fine);
  }
  return h;
}

// Finest level (at most max_level) with a grid containing the fine cell `c` (index space of
// `top`), by brute force over all grids; -1 when none.
inline int finest_level_at(const amr::Hierarchy& h, int top, const amr::IntVect& c) {
  for (int l = top; l >= 0; --l) {
    const int r = h.ratio_between(l, top);
    for (const auto& g : h.levels[static_cast<std::size_t>(l)].grids)
      if (g.box.refine(r).contains(c)) return l;
  }
  return -1;
}

// Everything the tree promises, checked by brute force.
inline void check_tree(const amr::Hierarchy& h, const spatial::KdTree& t, std::mt19937& rng) {
  const int top = t.max_level();
  const amr::Box domain = h.levels[static_cast<std::size_t>(top)].domain;
  const auto& nodes = t.nodes();
  const auto& patches = t.patches();
  REQUIRE(t.root() == 0);
  REQUIRE(nodes[0].fine_box == domain);

  // Structure: children partition their parent at the split; costs add up; leaves and patches
  // correspond one to one.
  std::vector<int> leaf_of_patch(patches.size(), -1);
  int empty_leaves = 0;
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    const auto& n = nodes[i];
    if (n.axis < 0) {
      if (n.patch < 0) {
        ++empty_leaves;
        CHECK(n.cost == 0.0);
        continue;
      }
      REQUIRE(n.patch < static_cast<int>(patches.size()));
      CHECK(leaf_of_patch[static_cast<std::size_t>(n.patch)] == -1);
      leaf_of_patch[static_cast<std::size_t>(n.patch)] = static_cast<int>(i);
      CHECK(patches[static_cast<std::size_t>(n.patch)].fine_box == n.fine_box);
      CHECK(n.cost == patches[static_cast<std::size_t>(n.patch)].cost);
      continue;
    }
    const auto& l = nodes[static_cast<std::size_t>(n.left)];
    const auto& r = nodes[static_cast<std::size_t>(n.right)];
    amr::Box el = n.fine_box, er = n.fine_box;
    el.hi[static_cast<std::size_t>(n.axis)] = n.split - 1;
    er.lo[static_cast<std::size_t>(n.axis)] = n.split;
    CHECK(l.fine_box == el);
    CHECK(r.fine_box == er);
    CHECK_FALSE(el.empty());
    CHECK_FALSE(er.empty());
    CHECK(n.cost == doctest::Approx(l.cost + r.cost).epsilon(1e-12));
    CHECK(n.patch == -1);
  }
  for (int leaf : leaf_of_patch)
    CHECK(leaf >= 0);
  CHECK(t.stats().empty_leaves == empty_leaves);
  CHECK(t.stats().patches == static_cast<int>(patches.size()));

  // Each patch shows one grid, inside it, at the grid's resolution.
  std::vector<amr::Box> fine_boxes;
  std::int64_t cells = 0;
  double cost = 0.0;
  for (const auto& p : patches) {
    REQUIRE(p.grid.level >= 0);
    REQUIRE(p.grid.level <= top);
    const auto& g = h.grid(p.grid);
    CHECK(g.box.contains(p.box));
    CHECK_FALSE(p.box.empty());
    CHECK(p.box.refine(h.ratio_between(p.grid.level, top)) == p.fine_box);
    CHECK(p.cost == doctest::Approx(spatial::patch_cost(h, p.grid.level, p.box)));
    fine_boxes.push_back(p.fine_box);
    cells += p.fine_box.num_cells();
    cost += p.cost;
  }
  CHECK(nodes[0].cost == doctest::Approx(cost).epsilon(1e-9));

  // Tiling: pairwise disjoint, and together with the empty leaves exactly the domain; the
  // patches alone cover exactly what level 0 covers.
  const amr::BoxIndex index(fine_boxes);
  for (std::size_t i = 0; i < fine_boxes.size(); ++i)
    for (int j : index.intersecting(fine_boxes[i]))
      CHECK(static_cast<std::size_t>(j) == i);
  std::int64_t level0_cells = 0;
  for (const auto& g : h.levels[0].grids)
    level0_cells += g.box.refine(h.ratio_between(0, top)).num_cells();
  CHECK(cells == level0_cells);
  std::int64_t leaf_cells = 0;
  for (const auto& n : nodes)
    if (n.axis < 0) leaf_cells += n.fine_box.num_cells();
  CHECK(leaf_cells == domain.num_cells());

  // Finest-level coverage at random fine cells, against brute force over all grids.
  auto ri = [&](int a, int b) { return std::uniform_int_distribution<int>(a, b)(rng); };
  for (int s = 0; s < 60; ++s) {
    const amr::IntVect c{ri(domain.lo[0], domain.hi[0]), ri(domain.lo[1], domain.hi[1]),
                         ri(domain.lo[2], domain.hi[2])};
    const int want = finest_level_at(h, top, c);
    const amr::Box cell{c, c};
    const auto hits = index.intersecting(cell);
    if (want < 0) {
      CHECK(hits.empty());
      continue;
    }
    REQUIRE(hits.size() == 1);
    const auto& p = patches[static_cast<std::size_t>(hits[0])];
    CHECK(p.grid.level == want);
    CHECK(h.grid(p.grid).box.refine(h.ratio_between(want, top)).contains(c));
  }
}

struct Segment {
  double enter = 0, exit = 0;
};

// Where the ray o + t d (t >= 0) runs through the open box; false when it misses or only grazes
// a face, edge or corner (no length inside). Rays lying in a face plane graze both neighbours.
inline bool ray_box(const amr::Vec3d& o, const amr::Vec3d& d, const amr::Vec3d& lo,
                    const amr::Vec3d& hi, Segment& s) {
  double t0 = 0.0, t1 = std::numeric_limits<double>::infinity();
  for (std::size_t a = 0; a < 3; ++a) {
    if (d[a] == 0.0) {
      if (!(o[a] > lo[a] && o[a] < hi[a])) return false;
      continue;
    }
    double ta = (lo[a] - o[a]) / d[a], tb = (hi[a] - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  s = {t0, t1};
  return t1 - t0 > 1e-9;
}

// Along every ray, the patches it passes through must come in the emitted order from far to
// near: a patch emitted later lies nearer on the ray than every patch emitted before it.
inline int check_rays(const amr::Hierarchy& h, const spatial::KdTree& t,
                      const std::vector<int>& order, const std::vector<amr::Vec3d>& origins,
                      const std::vector<amr::Vec3d>& dirs) {
  const auto& patches = t.patches();
  std::vector<int> pos(patches.size(), -1);
  for (std::size_t i = 0; i < order.size(); ++i) {
    REQUIRE(pos[static_cast<std::size_t>(order[i])] == -1);
    pos[static_cast<std::size_t>(order[i])] = static_cast<int>(i);
  }
  for (int p : pos)
    REQUIRE(p >= 0);
  std::vector<std::pair<amr::Vec3d, amr::Vec3d>> bounds;
  for (const auto& p : patches)
    bounds.push_back(h.world_bounds(t.max_level(), p.fine_box));
  int checked = 0;
  for (std::size_t r = 0; r < origins.size(); ++r) {
    std::vector<std::pair<int, Segment>> hits;
    for (std::size_t p = 0; p < patches.size(); ++p) {
      Segment s;
      if (ray_box(origins[r], dirs[r], bounds[p].first, bounds[p].second, s))
        hits.emplace_back(pos[p], s);
    }
    std::sort(hits.begin(), hits.end(),
              [](const auto& a, const auto& b) { return a.first < b.first; });
    for (std::size_t i = 1; i < hits.size(); ++i) {
      const double tol = 1e-9 * (1.0 + std::abs(hits[i - 1].second.enter));
      CHECK(hits[i].second.exit <= hits[i - 1].second.enter + tol);
    }
    checked += hits.size() > 1 ? 1 : 0;
  }
  return checked;
}

} // namespace amrvr::test
