// Grid residency under a byte budget: LRU eviction across frames, reload after eviction, frames
// that need more than the budget, and grids split into pieces.
#include "gpu_fixture.hpp"
#include "gpu_helpers.hpp"

#include "amr/memory_source.hpp"
#include "vk/residency.hpp"

#include <memory>
#include <vector>

using amrvr::amr::Box;
using amrvr::amr::GridRef;
using amrvr::test::GpuFixture;
namespace avk = amrvr::vk;

namespace {

// One level of 8 grids of 8^3 cells in a row along x; the value encodes the cell's position.
amrvr::amr::Hierarchy row_of_grids() {
  amrvr::amr::Hierarchy h;
  h.name = "row";
  h.fields = {"density"};
  h.prob_lo = {0, 0, 0};
  h.prob_hi = {8, 1, 1};
  amrvr::amr::Level level;
  level.domain = Box{{0, 0, 0}, {63, 7, 7}};
  for (int g = 0; g < 8; ++g)
    level.grids.push_back({Box{{8 * g, 0, 0}, {8 * g + 7, 7, 7}}, {}});
  h.levels.push_back(level);
  amrvr::amr::fill_from_function(
      h, [](int, const amrvr::amr::Vec3d& c) { return 100.0 * c[0] + 10.0 * c[1] + c[2]; });
  return h;
}

// The GPU image of a piece holds the grid's values over piece.stored.
int wrong_texels(avk::Context& ctx, const amrvr::amr::Hierarchy& h, GridRef g,
                 const avk::ResidentPiece& p) {
  const Box& box = h.grid(g).box;
  const auto values = h.source()->read(g, 0);
  const auto got = amrvr::test::sample_all(ctx, p.image, p.piece.stored);
  int wrong = 0;
  std::size_t i = 0;
  for (int z = p.piece.stored.lo[2]; z <= p.piece.stored.hi[2]; ++z)
    for (int y = p.piece.stored.lo[1]; y <= p.piece.stored.hi[1]; ++y)
      for (int x = p.piece.stored.lo[0]; x <= p.piece.stored.hi[0]; ++x, ++i)
        wrong += got.at(i) !=
                 static_cast<float>(values[static_cast<std::size_t>(box.offset({x, y, z}))]);
  return wrong + static_cast<int>(got.size() - i);
}

} // namespace

TEST_CASE_FIXTURE(GpuFixture, "gpu: residency evicts least recently used grids of earlier frames") {
  const auto h = row_of_grids();
  std::uint64_t grid_bytes = 0;
  {
    avk::GridResidency probe(ctx(), h, 0, avk::VolumePrecision::Float32, 1ULL << 30U);
    grid_bytes = probe.acquire({0, 0}).front().image.memory_bytes();
    probe.flush();
  }
  REQUIRE(grid_bytes >= 8 * 8 * 8 * 4);
  avk::GridResidency res(ctx(), h, 0, avk::VolumePrecision::Float32,
                         3 * grid_bytes + grid_bytes / 2);

  res.begin_frame();
  for (int g = 0; g < 3; ++g)
    res.acquire({0, g});
  res.flush();
  CHECK(res.stats().misses == 3);
  CHECK(res.stats().evictions == 0);

  res.begin_frame();
  res.acquire({0, 3}); // evicts grid 0, the least recently used
  res.acquire({0, 1}); // a hit, now most recently used
  res.flush();
  CHECK_FALSE(res.resident({0, 0}));
  CHECK(res.stats().hits == 1);
  CHECK(res.stats().evictions == 1);

  res.begin_frame();
  const auto& again = res.acquire({0, 0}); // reloaded; evicts grid 2
  res.flush();
  CHECK_FALSE(res.resident({0, 2}));
  CHECK(res.resident({0, 1}));
  CHECK(res.resident({0, 3}));
  REQUIRE(again.size() == 1);
  CHECK(wrong_texels(ctx(), h, {0, 0}, again.front()) == 0);
  CHECK(res.stats().resident_bytes <= res.stats().budget_bytes);
  CHECK(res.stats().over_budget_frames == 0);

  // A frame that needs 4 grids under a budget of 3.5: the frame's own grids are never evicted.
  res.begin_frame();
  for (int g = 4; g < 8; ++g)
    res.acquire({0, g});
  res.flush();
  for (int g = 4; g < 8; ++g)
    CHECK(res.resident({0, g}));
  CHECK(res.stats().resident_grids == 4);
  CHECK(res.stats().over_budget_frames == 1);
  CHECK(res.stats().misses == 9); // 0-2, 3, 0 again, 4-7
  CHECK(res.stats().bytes_uploaded == 9U * 8U * 8U * 8U * 4U);
  for (int g = 4; g < 8; ++g)
    CHECK(wrong_texels(ctx(), h, {0, g}, res.acquire({0, g}).front()) == 0);
}

TEST_CASE_FIXTURE(GpuFixture,
                  "gpu: a grid larger than the image limit is split into overlapping pieces") {
  const auto h = row_of_grids();
  // Pretend maxImageDimension3D is 5: each 8-cell axis becomes 3 pieces of 3, 3 and 2 owned cells
  // stored with one shared cell on each interior side.
  avk::GridResidency res(ctx(), h, 0, avk::VolumePrecision::Float32, 1ULL << 30U, 1, 5);
  res.begin_frame();
  const auto& pieces = res.acquire({0, 5});
  res.flush();
  REQUIRE(pieces.size() == 27);
  std::int64_t owned = 0;
  for (const auto& p : pieces) {
    owned += p.piece.owned.num_cells();
    const auto e = p.image.extent();
    CHECK(e.width <= 5);
    CHECK(e.width == avk::volume_image_extent(static_cast<std::uint32_t>(p.piece.stored.length(0)),
                                              ctx().device()));
    CHECK(wrong_texels(ctx(), h, {0, 5}, p) == 0);
  }
  CHECK(owned == 512);
}
