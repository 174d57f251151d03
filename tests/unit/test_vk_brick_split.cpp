// Splitting grids larger than maxImageDimension3D (vk/brick_split.hpp), checked cell by cell.
#include "vk/brick_split.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <random>
#include <stdexcept>
#include <vector>

using amrvr::amr::Box;
using amrvr::vk::split_box;

TEST_CASE("vk split_box: a grid that fits is one piece") {
  const Box b{{-3, 0, 5}, {60, 10, 40}};
  const auto p = split_box(b, 64, 1);
  REQUIRE(p.size() == 1);
  CHECK(p[0].owned == b);
  CHECK(p[0].stored == b);
}

TEST_CASE("vk split_box: 5000x64x64 with maxImageDimension3D 4096") {
  const Box b = Box::from_size({0, 0, 0}, {5000, 64, 64});
  const auto p = split_box(b, 4096);
  REQUIRE(p.size() == 2);
  CHECK(p[0].owned == Box{{0, 0, 0}, {2499, 63, 63}});
  CHECK(p[1].owned == Box{{2500, 0, 0}, {4999, 63, 63}});
  const auto q = split_box(b, 4096, 1); // one overlap cell on each interior side
  REQUIRE(q.size() == 2);
  CHECK(q[0].stored == Box{{0, 0, 0}, {2500, 63, 63}});
  CHECK(q[1].stored == Box{{2499, 0, 0}, {4999, 63, 63}});
  CHECK_THROWS_AS(split_box(b, 2, 1), std::runtime_error);
}

TEST_CASE("vk split_box: random boxes, every cell owned once, stored boxes fit") {
  std::mt19937 rng(7);
  for (int round = 0; round < 300; ++round) {
    Box b;
    for (int d = 0; d < 3; ++d) {
      b.lo[d] = static_cast<int>(rng() % 41) - 20;
      b.hi[d] = b.lo[d] + static_cast<int>(rng() % 40);
    }
    const int overlap = static_cast<int>(rng() % 3);
    const int max_dim = 2 * overlap + 1 + static_cast<int>(rng() % 12);
    const auto pieces = split_box(b, max_dim, overlap);
    std::vector<int> owners(static_cast<std::size_t>(b.num_cells()), 0);
    int bad = 0;
    for (const auto& p : pieces) {
      bad += !b.contains(p.stored) || !p.stored.contains(p.owned) ||
             p.stored != p.owned.grow(overlap).intersect(b);
      for (int d = 0; d < 3; ++d)
        bad += p.stored.length(d) > max_dim;
      for (int z = p.owned.lo[2]; z <= p.owned.hi[2]; ++z)
        for (int y = p.owned.lo[1]; y <= p.owned.hi[1]; ++y)
          for (int x = p.owned.lo[0]; x <= p.owned.hi[0]; ++x)
            ++owners[static_cast<std::size_t>(b.offset({x, y, z}))];
    }
    CHECK(bad == 0);
    CHECK(std::all_of(owners.begin(), owners.end(), [](int n) { return n == 1; })); // a tiling
  }
}
