#include "amr/grid_cache.hpp"

#include "core/error.hpp"

namespace amrvr::amr {

GridCache::GridCache(const Hierarchy& h, std::uint64_t budget_bytes)
    : h_(h), budget_bytes_(budget_bytes) {}

std::shared_ptr<const GridData> GridCache::get(GridRef grid, int component) {
  const Key key{grid.level, grid.index, component};
  {
    std::lock_guard lock(mutex_);
    if (auto it = entries_.find(key); it != entries_.end()) {
      lru_.splice(lru_.begin(), lru_, it->second.lru_pos);
      return it->second.data;
    }
  }
  if (!h_.source()) throw DataError(h_.name + ": hierarchy has no data source");
  // Read outside the lock so threads load different grids concurrently.
  auto data = std::make_shared<const GridData>(h_.source()->read(grid, component));
  const auto expected = h_.grid(grid).box.num_cells();
  AMRVR_ASSERT_MSG(static_cast<std::int64_t>(data->size()) == expected,
                   "GridSource returned the wrong number of values");
  std::lock_guard lock(mutex_);
  if (auto it = entries_.find(key); it != entries_.end()) return it->second.data; // lost a race
  lru_.push_front(key);
  entries_.emplace(key, Entry{data, lru_.begin()});
  const auto bytes = data->size() * sizeof(double);
  bytes_resident_ += bytes;
  bytes_read_total_ += bytes;
  ++loads_;
  evict_locked();
  return data;
}

void GridCache::evict_locked() {
  if (budget_bytes_ == 0) return;
  // Never evict the entry just inserted (front).
  while (bytes_resident_ > budget_bytes_ && lru_.size() > 1) {
    const Key victim = lru_.back();
    lru_.pop_back();
    auto it = entries_.find(victim);
    bytes_resident_ -= it->second.data->size() * sizeof(double);
    entries_.erase(it);
  }
}

std::uint64_t GridCache::bytes_resident() const {
  std::lock_guard lock(mutex_);
  return bytes_resident_;
}
std::uint64_t GridCache::bytes_read_total() const {
  std::lock_guard lock(mutex_);
  return bytes_read_total_;
}
std::int64_t GridCache::grids_resident() const {
  std::lock_guard lock(mutex_);
  return static_cast<std::int64_t>(entries_.size());
}
std::int64_t GridCache::loads() const {
  std::lock_guard lock(mutex_);
  return loads_;
}
void GridCache::clear() {
  std::lock_guard lock(mutex_);
  entries_.clear();
  lru_.clear();
  bytes_resident_ = 0;
}

} // namespace amrvr::amr
