#pragma once
// Streamed loading for the viewer (issue 5): the structure (headers, boxes, value ranges) is read
// first and the window opens at once; a background thread then reads the cell data of one
// component level by level, coarse first, grid by grid. The viewer renders the finest level whose
// grids are all loaded and goes on to full quality as levels arrive.
//
// Thread safety: the loader thread reads a grid into memory of its own and only then publishes it,
// under the mutex, as an immutable shared_ptr<const vector>; readers (the renderers, through
// source()) copy that pointer under the same mutex. So no reader ever sees a grid that is being
// written, and a published grid is never written again. Grids not loaded yet (a level still
// streaming, another component) are read through the file directly on the caller's thread, like
// an unstreamed hierarchy; direct_reads() counts them so tests can check the viewer stays within
// the loaded levels. The file source must allow concurrent const reads (PlotfileSource opens its
// own stream per read; MemorySource is immutable).
//
// start(), stop() and the destructor belong to the owning thread; progress(), wait_for_level(),
// source() and direct_reads() may be called from any thread.
//
// stop() (the window closed mid-load) takes effect between grids: the grid being read is
// finished and dropped, the thread ends and is joined; a delay (for tests: a slow disk made
// deterministic) is interrupted at once.
#include "amr/hierarchy.hpp"

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace amrvr::view {

struct LoadProgress {
  int num_levels = 0;    // levels to load: 0..num_levels-1
  int levels_loaded = 0; // levels 0..levels_loaded-1 have all their grids
  std::int64_t grids_total = 0;
  std::int64_t grids_loaded = 0;
  std::int64_t cells_total = 0;
  std::int64_t cells_loaded = 0;
  std::uint64_t bytes_loaded = 0; // host bytes held (8 per value)
  double seconds = 0.0;           // since start(), up to the end of loading
  bool done = false;              // every level loaded
  bool stopped = false;           // stop() ended the loading before it was done
  std::string error;              // non-empty: reading failed (the loading ended there)

  // The finest level that can be rendered from loaded data; -1 while level 0 is incomplete.
  [[nodiscard]] int usable_level() const { return levels_loaded - 1; }
  // The level being loaded now (num_levels once done).
  [[nodiscard]] int loading_level() const { return levels_loaded; }
  [[nodiscard]] double fraction() const {
    return cells_total > 0 ? static_cast<double>(cells_loaded) / static_cast<double>(cells_total)
                           : 1.0;
  }
  // "loading level 2/3, 45 %" (of all cells), or "loaded" once done.
  [[nodiscard]] std::string describe() const;
};

struct LoaderOptions {
  int component = 0;
  // Extra wait before each grid; 0 in normal use. For tests and demos of a slow disk
  // (`amrvr view --load-delay-ms`).
  std::chrono::milliseconds delay_per_grid{0};
};

class ProgressiveLoader {
public:
  // `h` must have a source (its cell data); the loader keeps a copy of that source pointer and of
  // the level/grid layout, so `h` may then be pointed at source() (what the viewer does). Does not
  // start reading: start() does.
  ProgressiveLoader(const amr::Hierarchy& h, LoaderOptions options);
  ~ProgressiveLoader(); // stop() and join
  ProgressiveLoader(const ProgressiveLoader&) = delete;
  ProgressiveLoader& operator=(const ProgressiveLoader&) = delete;

  void start();
  // Ends the loading between grids and joins the thread (idempotent; no-op once done).
  void stop();
  [[nodiscard]] LoadProgress progress() const;
  // Blocks until level `level` is loaded, the loading ends, or `timeout` passes; true if loaded.
  bool wait_for_level(int level, std::chrono::milliseconds timeout) const;

  // A GridSource serving the loaded grids (and reading the others through the file directly).
  // It keeps the loader's store alive, so it may outlive the loader.
  [[nodiscard]] std::shared_ptr<const amr::GridSource> source() const { return served_; }
  // Reads through source() that were not served from loaded data.
  [[nodiscard]] std::int64_t direct_reads() const;

private:
  struct Store;
  void run();

  std::shared_ptr<Store> store_;
  std::shared_ptr<const amr::GridSource> served_;
  LoaderOptions options_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
};

} // namespace amrvr::view
