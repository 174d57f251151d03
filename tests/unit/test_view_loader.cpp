// Streamed loading (engine/view/progressive_loader.hpp), without Vulkan so it also runs under the
// sanitizers: levels arrive coarse first and complete, served values are the file's (the oracle is
// the original source), a stop mid-load ends between grids, a read error is reported, and readers
// on another thread only ever see published grids (TSan checks the locking).
#include "view/progressive_loader.hpp"

#include "amr/hierarchy.hpp"
#include "core/error.hpp"
#include "gen/presets.hpp"

#include <doctest/doctest.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <thread>
#include <vector>

using namespace amrvr;
using namespace std::chrono_literals;

namespace {

// Wraps a source: records the order of reads, can fail at one grid.
class RecordingSource final : public amr::GridSource {
public:
  explicit RecordingSource(std::shared_ptr<const amr::GridSource> inner,
                           amr::GridRef fail_at = {-1, -1})
      : inner_(std::move(inner)), fail_at_(fail_at) {}
  [[nodiscard]] std::vector<double> read(amr::GridRef g, int component) const override {
    {
      std::lock_guard lock(mutex_);
      order_.push_back(g);
    }
    if (g == fail_at_)
      throw DataError("level " + std::to_string(g.level) + " grid " + std::to_string(g.index) +
                      ": short FAB");
    return inner_->read(g, component);
  }
  [[nodiscard]] std::vector<amr::GridRef> order() const {
    std::lock_guard lock(mutex_);
    return order_;
  }

private:
  std::shared_ptr<const amr::GridSource> inner_;
  amr::GridRef fail_at_;
  mutable std::mutex mutex_;
  mutable std::vector<amr::GridRef> order_;
};

} // namespace

TEST_CASE(
    "loader: every level arrives, coarse first, and is served from memory with the file's values") {
  amr::Hierarchy h = gen::make_preset("small");
  REQUIRE(h.num_levels() >= 3);
  const auto file = h.source();
  auto recording = std::make_shared<RecordingSource>(file);
  h.set_source(recording);
  view::ProgressiveLoader loader(h, {});
  CHECK(loader.progress().usable_level() == -1);
  CHECK(loader.progress().describe() ==
        "loading level 1/" + std::to_string(h.num_levels()) + ", 0 %");
  h.set_source(loader.source());
  loader.start();
  REQUIRE(loader.wait_for_level(h.finest_level(), 20s));
  // done is set just after the last level; wait for it too.
  for (int i = 0; i < 2000 && !loader.progress().done; ++i)
    std::this_thread::sleep_for(1ms);
  const view::LoadProgress p = loader.progress();
  CHECK(p.done);
  CHECK_FALSE(p.stopped);
  CHECK(p.error.empty());
  CHECK(p.usable_level() == h.finest_level());
  CHECK(p.grids_loaded == h.num_grids());
  CHECK(p.cells_loaded == h.num_cells());
  CHECK(p.bytes_loaded == static_cast<std::uint64_t>(h.num_cells()) * 8u);
  CHECK(p.describe() == "loaded");

  // Read order: level by level, and each grid exactly once.
  const auto order = recording->order();
  REQUIRE(static_cast<std::int64_t>(order.size()) == h.num_grids());
  for (std::size_t i = 1; i < order.size(); ++i)
    CHECK(order[i - 1].level <= order[i].level);

  // Served values equal the file's; none of these reads went to the file.
  for (int l = 0; l < h.num_levels(); ++l)
    for (int g = 0; g < static_cast<int>(h.levels[static_cast<std::size_t>(l)].grids.size()); ++g)
      CHECK(h.source()->read({l, g}, 0) == file->read({l, g}, 0));
  CHECK(loader.direct_reads() == 0);
  CHECK(recording->order().size() == order.size());
}

TEST_CASE("loader: stop mid-load ends between grids, readers see only published grids") {
  amr::Hierarchy h = gen::make_preset("small");
  const auto file = h.source();
  // 20 ms before each grid: the whole load takes num_grids × 20 ms.
  view::ProgressiveLoader loader(h, {.component = 0, .delay_per_grid = 20ms});
  h.set_source(loader.source());
  loader.start();

  // A reader thread hammers level 0 while it streams in: every value it gets is the file's.
  std::atomic<bool> reading{true};
  std::atomic<int> mismatches{0}, reads{0};
  std::thread reader([&] {
    const auto expected = file->read({0, 0}, 0);
    while (reading.load()) {
      if (loader.progress().usable_level() >= 0) {
        if (h.source()->read({0, 0}, 0) != expected) ++mismatches;
        ++reads;
      }
      std::this_thread::sleep_for(1ms);
    }
  });
  REQUIRE(loader.wait_for_level(0, 20s));
  // The reader has read while the load goes on (a bound so a starved thread cannot hang this).
  for (int i = 0; i < 20000 && reads.load() == 0; ++i)
    std::this_thread::sleep_for(1ms);
  CHECK(reads.load() > 0);
  loader.stop();
  reading = false;
  reader.join();

  const view::LoadProgress p = loader.progress();
  CHECK(p.stopped);
  CHECK_FALSE(p.done);
  CHECK(p.usable_level() >= 0);
  CHECK(p.grids_loaded < p.grids_total);
  CHECK(p.describe().find("stopped loading level") == 0);
  CHECK(mismatches.load() == 0);
  // Grids never loaded are still readable: through the file, counted as direct.
  const amr::GridRef last{h.finest_level(), static_cast<int>(h.levels.back().grids.size()) - 1};
  CHECK(h.source()->read(last, 0) == file->read(last, 0));
  CHECK(loader.direct_reads() >= 1);
  loader.stop(); // idempotent
}

TEST_CASE(
    "loader: a read error ends the loading with the file's message, levels before it stay usable") {
  amr::Hierarchy h = gen::make_preset("small");
  h.set_source(std::make_shared<RecordingSource>(h.source(), amr::GridRef{1, 0}));
  view::ProgressiveLoader loader(h, {});
  loader.start();
  CHECK_FALSE(loader.wait_for_level(1, 20s));
  const view::LoadProgress p = loader.progress();
  CHECK(p.error.find("level 1 grid 0: short FAB") != std::string::npos);
  CHECK(p.usable_level() == 0);
  CHECK_FALSE(p.done);
  CHECK(p.describe().find("loading failed") == 0);
}

TEST_CASE("loader: bad arguments, and a loader destroyed while loading joins its thread") {
  amr::Hierarchy h = gen::make_preset("small");
  CHECK_THROWS_AS(view::ProgressiveLoader(h, {.component = 5}), DataError);
  CHECK_THROWS_AS(view::ProgressiveLoader(h, {.component = 0, .delay_per_grid = -1ms}), DataError);
  amr::Hierarchy bare = h;
  bare.set_source(nullptr);
  CHECK_THROWS_AS(view::ProgressiveLoader(bare, {}), DataError);
  std::shared_ptr<const amr::GridSource> served;
  {
    // A day before each grid: were the delay waited out rather than interrupted, this test would
    // hang until CTest's timeout fails it (no wall-clock bound of our own to flake).
    view::ProgressiveLoader loader(h, {.component = 0, .delay_per_grid = 24h});
    served = loader.source();
    loader.start();
  } // the destructor stops and joins without waiting out the delay
  // The served source outlives the loader.
  CHECK(served->read({0, 0}, 0) == h.source()->read({0, 0}, 0));
}
