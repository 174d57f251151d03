// LRU eviction under a byte budget (vk/lru_budget.hpp), and byte-size parsing.
#include "vk/lru_budget.hpp"

#include <doctest/doctest.h>

#include <vector>

using amrvr::vk::LruBudget;
using amrvr::vk::parse_byte_size;

TEST_CASE("vk lru budget: evicts least recently used, never the current frame") {
  LruBudget<int> b(100);
  b.begin_frame();
  for (int k = 0; k < 4; ++k) {
    CHECK(b.make_room(25).empty());
    b.insert(k, 25);
  }
  CHECK(b.resident_bytes() == 100);
  // Same frame: everything is pinned, so room cannot be made and the budget is exceeded.
  CHECK(b.make_room(25).empty());
  b.insert(4, 25);
  CHECK(b.over_budget());

  b.begin_frame();
  CHECK(b.touch(0)); // 0 becomes most recently used
  CHECK_FALSE(b.touch(99));
  const auto ev =
      b.make_room(40); // 125 resident: free 65 -> evict 1, 2, 3 (LRU order after the touch)
  CHECK(ev == std::vector<int>{1, 2, 3});
  CHECK(b.resident_bytes() == 50);
  b.insert(5, 40);
  CHECK(b.keys_lru_first() == std::vector<int>{4, 0, 5});
  CHECK_FALSE(b.over_budget());

  b.begin_frame();
  b.touch(4);
  CHECK(b.make_room(30) == std::vector<int>{0}); // 90 + 30 > 100: drop 0 (25) -> 95
  CHECK(b.resident_bytes() == 65);
  b.erase(5);
  CHECK(b.resident_bytes() == 25);
  CHECK(b.size() == 1);
}

TEST_CASE("vk parse_byte_size") {
  CHECK(parse_byte_size("65536") == 65536U);
  CHECK(parse_byte_size("512M") == 512ULL << 20U);
  CHECK(parse_byte_size("2G") == 2ULL << 30U);
  CHECK(parse_byte_size("1.5GiB") == 3ULL << 29U);
  CHECK(parse_byte_size("64kb") == 64ULL << 10U);
  CHECK_THROWS_AS(parse_byte_size("lots"), amrvr::DataError);
  CHECK_THROWS_AS(parse_byte_size("12X"), amrvr::DataError);
  CHECK_THROWS_AS(parse_byte_size("-5M"), amrvr::DataError);
  CHECK_THROWS_WITH_AS(parse_byte_size(""), doctest::Contains("--gpu-memory-budget"),
                       amrvr::DataError);
}
