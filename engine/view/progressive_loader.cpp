#include "view/progressive_loader.hpp"

#include "core/error.hpp"

#include <cmath>
#include <cstdio>
#include <functional>
#include <stdexcept>

namespace amrvr::view {

using Clock = std::chrono::steady_clock;

std::string LoadProgress::describe() const {
  if (!error.empty()) return "loading failed: " + error;
  if (done) return "loaded";
  char text[96];
  std::snprintf(text, sizeof text, "%sloading level %d/%d, %.0f %%", stopped ? "stopped " : "",
                loading_level() + 1, num_levels, std::floor(fraction() * 100.0));
  return text;
}

// Everything the loader thread and the readers share; the mutex guards all of it except `file`
// and `cells` (set once before the thread starts, then only read).
struct ProgressiveLoader::Store {
  std::shared_ptr<const amr::GridSource> file;
  int component = 0;
  std::vector<std::vector<std::int64_t>> cells; // [level][grid]

  mutable std::mutex mutex;
  mutable std::condition_variable changed; // a grid was published, or the loading ended
  std::condition_variable wake;            // stop() interrupts the delay
  std::vector<std::vector<std::shared_ptr<const std::vector<double>>>> grids; // [level][grid]
  LoadProgress progress;
  Clock::time_point started{};
  bool running = false; // start() was called and the loading has not ended
  std::int64_t direct_reads = 0;
};

namespace {

class ServedSource final : public amr::GridSource {
public:
  explicit ServedSource(
      std::shared_ptr<void> owner, const std::shared_ptr<const amr::GridSource>& file,
      std::function<std::shared_ptr<const std::vector<double>>(amr::GridRef, int)> lookup)
      : owner_(std::move(owner)), file_(file), lookup_(std::move(lookup)) {}
  [[nodiscard]] std::vector<double> read(amr::GridRef grid, int component) const override {
    if (auto loaded = lookup_(grid, component)) return *loaded; // immutable once published
    return file_->read(grid, component);
  }

private:
  std::shared_ptr<void> owner_;
  std::shared_ptr<const amr::GridSource> file_;
  std::function<std::shared_ptr<const std::vector<double>>(amr::GridRef, int)> lookup_;
};

} // namespace

ProgressiveLoader::ProgressiveLoader(const amr::Hierarchy& h, LoaderOptions options)
    : store_(std::make_shared<Store>()), options_(options) {
  if (!h.source()) throw DataError(h.name + ": no cell data source to load from");
  if (options.component < 0 || options.component >= static_cast<int>(h.fields.size()))
    throw DataError(h.name + ": no component " + std::to_string(options.component) + " to load");
  if (options.delay_per_grid.count() < 0)
    throw DataError("--load-delay-ms: expected a number >= 0");
  Store& s = *store_;
  s.file = h.source();
  s.component = options.component;
  s.progress.num_levels = h.num_levels();
  for (const amr::Level& level : h.levels) {
    auto& cells = s.cells.emplace_back();
    for (const amr::Grid& g : level.grids) {
      cells.push_back(g.box.num_cells());
      s.progress.cells_total += g.box.num_cells();
    }
    s.progress.grids_total += static_cast<std::int64_t>(level.grids.size());
    s.grids.emplace_back(level.grids.size());
  }
  // A hierarchy without levels has nothing to stream.
  if (s.progress.num_levels == 0) s.progress.done = true;
  Store* raw = store_.get();
  served_ = std::make_shared<ServedSource>(
      store_, s.file,
      [raw](amr::GridRef g, int component) -> std::shared_ptr<const std::vector<double>> {
        std::lock_guard lock(raw->mutex);
        if (component == raw->component && g.level >= 0 &&
            g.level < static_cast<int>(raw->grids.size()) && g.index >= 0 &&
            g.index < static_cast<int>(raw->grids[static_cast<std::size_t>(g.level)].size()))
          if (auto p =
                  raw->grids[static_cast<std::size_t>(g.level)][static_cast<std::size_t>(g.index)])
            return p;
        ++raw->direct_reads;
        return nullptr;
      });
}

ProgressiveLoader::~ProgressiveLoader() {
  stop();
}

void ProgressiveLoader::start() {
  if (thread_.joinable()) return;
  {
    std::lock_guard lock(store_->mutex);
    store_->started = Clock::now();
    if (store_->progress.done) return;
    store_->running = true;
  }
  thread_ = std::thread([this] { run(); });
}

void ProgressiveLoader::stop() {
  stop_.store(true);
  {
    std::lock_guard lock(
        store_->mutex); // a notify between the waiter's check and its wait is not lost
    store_->wake.notify_all();
  }
  if (thread_.joinable()) thread_.join();
}

LoadProgress ProgressiveLoader::progress() const {
  std::lock_guard lock(store_->mutex);
  LoadProgress p = store_->progress;
  // thread_ is not read here: progress() may be called from any thread, stop() joins on the
  // owner's.
  if (store_->running)
    p.seconds = std::chrono::duration<double>(Clock::now() - store_->started).count();
  return p;
}

bool ProgressiveLoader::wait_for_level(int level, std::chrono::milliseconds timeout) const {
  std::unique_lock lock(store_->mutex);
  const auto& p = store_->progress;
  store_->changed.wait_for(lock, timeout, [&] {
    return p.levels_loaded > level || p.done || p.stopped || !p.error.empty();
  });
  return p.levels_loaded > level;
}

std::int64_t ProgressiveLoader::direct_reads() const {
  std::lock_guard lock(store_->mutex);
  return store_->direct_reads;
}

void ProgressiveLoader::run() {
  Store& s = *store_;
  const auto finish = [&](auto&& set) {
    std::lock_guard lock(s.mutex);
    set(s.progress);
    s.running = false;
    s.progress.seconds = std::chrono::duration<double>(Clock::now() - s.started).count();
    s.changed.notify_all();
  };
  try {
    for (int l = 0; l < static_cast<int>(s.cells.size()); ++l) {
      const auto& cells = s.cells[static_cast<std::size_t>(l)];
      for (int g = 0; g < static_cast<int>(cells.size()); ++g) {
        if (options_.delay_per_grid.count() > 0) {
          std::unique_lock lock(s.mutex);
          s.wake.wait_for(lock, options_.delay_per_grid, [&] { return stop_.load(); });
        }
        if (stop_.load()) {
          finish([](LoadProgress& p) { p.stopped = true; });
          return;
        }
        // Read outside the lock: readers of other grids are not held up by the disk.
        auto values =
            std::make_shared<const std::vector<double>>(s.file->read({l, g}, s.component));
        if (static_cast<std::int64_t>(values->size()) != cells[static_cast<std::size_t>(g)])
          throw DataError("level " + std::to_string(l) + " grid " + std::to_string(g) + ": read " +
                          std::to_string(values->size()) + " values, the box has " +
                          std::to_string(cells[static_cast<std::size_t>(g)]));
        std::lock_guard lock(s.mutex);
        s.progress.bytes_loaded += values->size() * sizeof(double);
        s.grids[static_cast<std::size_t>(l)][static_cast<std::size_t>(g)] = std::move(values);
        ++s.progress.grids_loaded;
        s.progress.cells_loaded += cells[static_cast<std::size_t>(g)];
        s.changed.notify_all();
      }
      std::lock_guard lock(s.mutex);
      s.progress.levels_loaded = l + 1;
      s.changed.notify_all();
    }
    finish([](LoadProgress& p) { p.done = true; });
  } catch (const std::exception& e) {
    const std::string what = e.what();
    finish([&](LoadProgress& p) { p.error = what; });
  }
}

} // namespace amrvr::view
