#pragma once
// Loads grid data on demand from a hierarchy's GridSource and keeps it, with the bytes resident
// accounted. A budget (0 = unlimited) evicts the least recently used grids; data already handed
// out stays alive through its shared_ptr until the last user drops it.
#include "amr/hierarchy.hpp"

#include <cstdint>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <vector>

namespace amrvr::amr {

using GridData = std::vector<double>;

class GridCache {
public:
  explicit GridCache(const Hierarchy& h, std::uint64_t budget_bytes = 0);

  // Thread-safe. Reads through the source on a miss.
  [[nodiscard]] std::shared_ptr<const GridData> get(GridRef grid, int component);

  [[nodiscard]] std::uint64_t bytes_resident() const;
  [[nodiscard]] std::uint64_t bytes_read_total() const;
  [[nodiscard]] std::int64_t grids_resident() const;
  [[nodiscard]] std::int64_t loads() const;
  void clear();

private:
  struct Key {
    int level, index, component;
    friend auto operator<=>(const Key&, const Key&) = default;
  };
  struct Entry {
    std::shared_ptr<const GridData> data;
    std::list<Key>::iterator lru_pos;
  };
  void evict_locked();

  const Hierarchy& h_;
  std::uint64_t budget_bytes_;
  mutable std::mutex mutex_;
  std::map<Key, Entry> entries_;
  std::list<Key> lru_; // front = most recently used
  std::uint64_t bytes_resident_ = 0;
  std::uint64_t bytes_read_total_ = 0;
  std::int64_t loads_ = 0;
};

} // namespace amrvr::amr
