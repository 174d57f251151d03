#include "amr/box.hpp"
#include "amr/box_index.hpp"

#include <doctest/doctest.h>

#include <random>

using amrvr::amr::Box;
using amrvr::amr::BoxIndex;

TEST_CASE("Box refine, coarsen and alignment follow AMReX index conventions") {
  const Box b{{2, 4, 6}, {5, 7, 9}};
  CHECK(b.num_cells() == 4 * 4 * 4);
  CHECK(b.refine(2) == Box{{4, 8, 12}, {11, 15, 19}});
  CHECK(b.refine(2).coarsen(2) == b);
  CHECK(b.refine(4).aligned_to({4, 4, 4}));
  CHECK_FALSE(Box({{1, 0, 0}, {4, 3, 3}}).aligned_to({2, 2, 2}));
  CHECK(Box({{-3, -1, 0}, {-1, 0, 1}}).coarsen(2) == Box{{-2, -1, 0}, {-1, 0, 0}});
  CHECK(Box::floor_div(-1, 4) == -1);
  CHECK(Box::floor_mod(-1, 4) == 3);
  CHECK(b.offset({3, 4, 6}) == 1);
  CHECK(b.offset({2, 5, 6}) == 4);
  CHECK(b.offset({2, 4, 7}) == 16);
  CHECK(Box{}.empty());
  CHECK(b.str() == "((2,4,6) (5,7,9))");
}

TEST_CASE("BoxIndex finds exactly the intersecting boxes (checked against brute force)") {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> pos(0, 200), len(1, 30);
  std::vector<Box> boxes;
  for (int i = 0; i < 500; ++i) {
    amrvr::amr::IntVect lo{pos(rng), pos(rng), pos(rng)};
    boxes.push_back(Box::from_size(lo, {len(rng), len(rng), len(rng)}));
  }
  boxes.push_back(Box{{0, 0, 0}, {230, 230, 230}}); // one huge box
  const BoxIndex index(boxes);
  for (int q = 0; q < 300; ++q) {
    const Box query =
        Box::from_size({pos(rng) - 20, pos(rng), pos(rng)}, {len(rng), len(rng), len(rng)});
    std::vector<int> brute;
    for (int i = 0; i < static_cast<int>(boxes.size()); ++i)
      if (boxes[static_cast<std::size_t>(i)].intersects(query)) brute.push_back(i);
    REQUIRE(index.intersecting(query) == brute);
  }
}
