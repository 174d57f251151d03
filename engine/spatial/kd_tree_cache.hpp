#pragma once
// One homogenizing kd-tree per level limit (§5's coarser approximations), built on first use and
// kept, so switching the level limit back and forth costs nothing after the first time.
#include "core/error.hpp"
#include "spatial/kd_tree.hpp"

#include <memory>
#include <mutex>
#include <vector>

namespace amrvr::spatial {

class KdTreeCache {
public:
  // The hierarchy must outlive the cache.
  explicit KdTreeCache(const amr::Hierarchy& h) : h_(h) {}

  // The tree for `max_level` (< 0 or above the finest level: all levels). The reference stays
  // valid for the cache's lifetime. Thread-safe.
  [[nodiscard]] const KdTree& tree(int max_level) {
    if (h_.levels.empty()) throw DataError(h_.name + ": cannot build a kd-tree: no levels");
    const int finest = h_.finest_level();
    const int l = (max_level < 0 || max_level > finest) ? finest : max_level;
    const std::lock_guard lock(mutex_);
    if (trees_.size() < static_cast<std::size_t>(finest) + 1)
      trees_.resize(static_cast<std::size_t>(finest) + 1);
    auto& slot = trees_[static_cast<std::size_t>(l)];
    if (!slot) slot = std::make_unique<KdTree>(KdTree::build(h_, l));
    return *slot;
  }
  // How many trees have been built so far.
  [[nodiscard]] int built() const {
    const std::lock_guard lock(mutex_);
    int n = 0;
    for (const auto& t : trees_)
      n += t ? 1 : 0;
    return n;
  }

private:
  const amr::Hierarchy& h_;
  mutable std::mutex mutex_;
  std::vector<std::unique_ptr<KdTree>> trees_;
};

} // namespace amrvr::spatial
