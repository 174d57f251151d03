#include "spatial/kd_tree.hpp"

#include "unit/test_kd_tree_support.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <random>

using amrvr::amr::Hierarchy;
using amrvr::amr::Vec3d;
using amrvr::spatial::KdTree;

namespace {

Vec3d random_dir(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_int_distribution<int> pick(0, 5);
  Vec3d d{n(rng), n(rng), n(rng)};
  // Some directions parallel to one or two axes, where ties on the split planes matter.
  if (pick(rng) == 0) d[static_cast<std::size_t>(pick(rng) % 3)] = 0.0;
  if (pick(rng) == 0) {
    d = {0, 0, 0};
    d[static_cast<std::size_t>(pick(rng) % 3)] = pick(rng) % 2 ? 1.0 : -1.0;
  }
  if (d[0] == 0 && d[1] == 0 && d[2] == 0) d[0] = 1;
  return d;
}

} // namespace

TEST_CASE("back_to_front orders patches correctly along rays from any eye (brute force)") {
  std::mt19937 rng(2024);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int rays_with_overlap = 0, eyes = 0;
  for (int iter = 0; iter < 100; ++iter) {
    const Hierarchy h = amrvr::test::random_hierarchy(rng, {4, iter % 5 != 0});
    const KdTree t = KdTree::build(h);
    const auto& nodes = t.nodes();
    const auto& patches = t.patches();
    if (patches.empty()) continue;
    Vec3d ext{};
    for (std::size_t a = 0; a < 3; ++a)
      ext[a] = h.prob_hi[a] - h.prob_lo[a];
    for (int e = 0; e < 24; ++e) {
      Vec3d eye{};
      const int kind = e % 4;
      if (kind == 0) { // anywhere, mostly outside
        for (std::size_t a = 0; a < 3; ++a)
          eye[a] = h.prob_lo[a] + (3.0 * u(rng) - 1.0) * ext[a];
      } else if (kind == 1) { // inside
        for (std::size_t a = 0; a < 3; ++a)
          eye[a] = h.prob_lo[a] + u(rng) * ext[a];
      } else if (kind == 2) { // exactly on a split plane
        for (std::size_t a = 0; a < 3; ++a)
          eye[a] = h.prob_lo[a] + (1.4 * u(rng) - 0.2) * ext[a];
        std::vector<int> interior;
        for (std::size_t i = 0; i < nodes.size(); ++i)
          if (nodes[i].axis >= 0) interior.push_back(static_cast<int>(i));
        if (!interior.empty()) {
          const int n =
              interior[std::uniform_int_distribution<std::size_t>(0, interior.size() - 1)(rng)];
          eye[static_cast<std::size_t>(nodes[static_cast<std::size_t>(n)].axis)] = t.split_world(n);
        }
      } else { // on a patch corner
        const auto& p =
            patches[std::uniform_int_distribution<std::size_t>(0, patches.size() - 1)(rng)];
        const auto [lo, hi] = h.world_bounds(t.max_level(), p.fine_box);
        for (std::size_t a = 0; a < 3; ++a)
          eye[a] = u(rng) < 0.5 ? lo[a] : hi[a];
      }
      std::vector<Vec3d> origins, dirs;
      for (int r = 0; r < 40; ++r) {
        origins.push_back(eye);
        if (r % 2 == 0) {
          dirs.push_back(random_dir(rng));
        } else { // aimed at a random point in a random patch, so most rays hit something
          const auto& p =
              patches[std::uniform_int_distribution<std::size_t>(0, patches.size() - 1)(rng)];
          const auto [lo, hi] = h.world_bounds(t.max_level(), p.fine_box);
          Vec3d d{};
          for (std::size_t a = 0; a < 3; ++a)
            d[a] = lo[a] + u(rng) * (hi[a] - lo[a]) - eye[a];
          dirs.push_back(d);
        }
      }
      rays_with_overlap += amrvr::test::check_rays(h, t, t.back_to_front(eye), origins, dirs);
      ++eyes;
    }
  }
  CHECK(eyes > 2000);
  CHECK(rays_with_overlap > 10000); // the check saw many rays through several patches
}

TEST_CASE("back_to_front_ortho orders patches correctly along parallel rays (brute force)") {
  std::mt19937 rng(77);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int rays_with_overlap = 0;
  for (int iter = 0; iter < 40; ++iter) {
    const Hierarchy h = amrvr::test::random_hierarchy(rng);
    const KdTree t = KdTree::build(h);
    Vec3d ext{};
    for (std::size_t a = 0; a < 3; ++a)
      ext[a] = h.prob_hi[a] - h.prob_lo[a];
    const double far = 10.0 * (ext[0] + ext[1] + ext[2]);
    for (int v = 0; v < 12; ++v) {
      const Vec3d d = random_dir(rng);
      const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      std::vector<Vec3d> origins, dirs;
      for (int r = 0; r < 40; ++r) {
        Vec3d o{};
        for (std::size_t a = 0; a < 3; ++a)
          o[a] = h.prob_lo[a] + u(rng) * ext[a] - far * d[a] / len;
        origins.push_back(o);
        dirs.push_back(d);
      }
      rays_with_overlap += amrvr::test::check_rays(h, t, t.back_to_front_ortho(d), origins, dirs);
    }
  }
  CHECK(rays_with_overlap > 3000);
}

TEST_CASE("back_to_front visits the far child first at every split") {
  std::mt19937 rng(3);
  const Hierarchy h = amrvr::test::random_hierarchy(rng);
  const KdTree t = KdTree::build(h);
  const auto& nodes = t.nodes();
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    if (nodes[i].axis < 0) continue;
    const int n = static_cast<int>(i);
    const auto a = static_cast<std::size_t>(nodes[i].axis);
    Vec3d below{0, 0, 0}, above{0, 0, 0}, dir{0, 0, 0};
    below[a] = t.split_world(n) - 1.0;
    above[a] = t.split_world(n) + 1.0;
    CHECK(t.right_first(n, amrvr::spatial::Viewpoint::eye(below)));
    CHECK_FALSE(t.right_first(n, amrvr::spatial::Viewpoint::eye(above)));
    dir[a] = 1.0;
    CHECK(t.right_first(n, amrvr::spatial::Viewpoint::direction(dir)));
    dir[a] = -1.0;
    CHECK_FALSE(t.right_first(n, amrvr::spatial::Viewpoint::direction(dir)));
    // The plane coordinate is the one world_bounds gives the right child's low face.
    const auto rb =
        h.world_bounds(t.max_level(), nodes[static_cast<std::size_t>(nodes[i].right)].fine_box);
    CHECK(t.split_world(n) == rb.first[a]);
  }
}
