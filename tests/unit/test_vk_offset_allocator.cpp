// The GPU memory sub-allocator's bookkeeping (vk/offset_allocator.hpp), checked without a GPU:
// known answers, then random sequences against a byte-map model.
#include "vk/offset_allocator.hpp"

#include <doctest/doctest.h>

#include <cstdint>
#include <random>
#include <vector>

using amrvr::vk::OffsetAllocator;

TEST_CASE("vk offset allocator: first fit with alignment, known answers") {
  OffsetAllocator a(1000);
  CHECK(a.allocate(100, 1) == 0U);
  CHECK(a.allocate(50, 64) == 128U); // free [100,1000) aligned up to 128, leaving [100,128)
  CHECK(a.allocate(20, 4) == 100U);  // first fit reuses the alignment hole
  CHECK(a.allocate(8, 4) == 120U);   // [120,128) is the next hole
  CHECK(a.used_bytes() == 178U);
  CHECK(a.allocation_count() == 4U);
  CHECK(a.check_invariants());
  CHECK_FALSE(a.allocate(900, 1).has_value()); // 822 bytes free at the end, not 900
  CHECK(a.largest_free_range() == 1000U - 178U);
  a.free(128);
  a.free(100);
  a.free(120);
  a.free(0);
  CHECK(a.empty());
  CHECK(a.free_range_count() == 1U); // everything coalesced back into one range
  CHECK(a.largest_free_range() == 1000U);
  CHECK(a.check_invariants());
}

TEST_CASE("vk offset allocator: exact fit and exhaustion") {
  OffsetAllocator a(256);
  CHECK(a.allocate(256, 256) == 0U);
  CHECK_FALSE(a.allocate(1, 1).has_value());
  CHECK(a.free_bytes() == 0U);
  a.free(0);
  CHECK(a.allocate(128, 128) == 0U);
  CHECK(a.allocate(128, 128) == 128U);
  CHECK(a.check_invariants());
}

TEST_CASE("vk offset allocator: random sequences match a byte-map model") {
  std::mt19937 rng(12345);
  for (int round = 0; round < 20; ++round) {
    const std::uint64_t cap = 512 + rng() % 4096;
    OffsetAllocator a(cap);
    std::vector<int> owner(cap, -1); // model: which allocation owns each byte
    struct Live {
      std::uint64_t offset, size;
    };
    std::vector<Live> live;
    for (int step = 0; step < 400; ++step) {
      if (live.empty() || rng() % 3 != 0) {
        const std::uint64_t size = 1 + rng() % 200;
        const std::uint64_t align = std::uint64_t{1} << (rng() % 8);
        // Model first fit: free runs in offset order, each tried at its aligned start.
        std::optional<std::uint64_t> expect;
        for (std::uint64_t s = 0; s < cap && !expect;) {
          if (owner[s] >= 0) {
            ++s;
            continue;
          }
          std::uint64_t e = s;
          while (e < cap && owner[e] < 0)
            ++e;
          const std::uint64_t at = (s + align - 1) / align * align;
          if (at < e && e - at >= size) expect = at;
          s = e;
        }
        const auto got = a.allocate(size, align);
        REQUIRE(got == expect);
        if (got) {
          CHECK(*got % align == 0);
          for (std::uint64_t i = *got; i < *got + size; ++i)
            owner[i] = static_cast<int>(live.size());
          live.push_back({*got, size});
        }
      } else {
        const std::size_t k = rng() % live.size();
        a.free(live[k].offset);
        for (std::uint64_t i = live[k].offset; i < live[k].offset + live[k].size; ++i)
          owner[i] = -1;
        live[k] = live.back();
        live.pop_back();
        for (std::size_t j = 0; j < live.size(); ++j)
          for (std::uint64_t i = live[j].offset; i < live[j].offset + live[j].size; ++i)
            owner[i] = static_cast<int>(j);
      }
      REQUIRE(a.check_invariants());
    }
    std::uint64_t used = 0;
    for (const auto& l : live)
      used += l.size;
    CHECK(a.used_bytes() == used);
  }
}
