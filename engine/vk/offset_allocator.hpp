#pragma once
// The bookkeeping half of the GPU memory sub-allocator, with no Vulkan in it so it is unit-tested
// on the CPU. One OffsetAllocator manages the byte range [0, capacity) of one VkDeviceMemory
// block: first-fit over an offset-ordered free list, coalescing neighbours on free.
//
// Why first-fit over a sorted map rather than a buddy system: grid images have arbitrary sizes
// (a 17x9x33 patch is 20 KiB), so power-of-two rounding would waste up to half of every block,
// and the map gives O(log n) coalescing. Allocation scans free ranges in offset order; with the
// few large holes a block of patch images typically has, that is short.
#include "core/error.hpp"

#include <cstdint>
#include <iterator>
#include <map>
#include <optional>

namespace amrvr::vk {

class OffsetAllocator {
public:
  explicit OffsetAllocator(std::uint64_t capacity) : capacity_(capacity) {
    if (capacity > 0) free_.emplace(0, capacity);
  }

  // Offset of `size` bytes aligned to `alignment` (a power of two), or nothing when no free range
  // fits. A zero-size request is a bug: Vulkan forbids zero-size resources.
  [[nodiscard]] std::optional<std::uint64_t> allocate(std::uint64_t size, std::uint64_t alignment) {
    AMRVR_ASSERT(size > 0);
    AMRVR_ASSERT(alignment > 0 && (alignment & (alignment - 1)) == 0);
    for (auto it = free_.begin(); it != free_.end(); ++it) {
      const std::uint64_t start = it->first;
      const std::uint64_t end = start + it->second;
      const std::uint64_t aligned = (start + alignment - 1) & ~(alignment - 1);
      if (aligned >= end || end - aligned < size) continue;
      // Split the hole into [start, aligned) | allocation | [aligned+size, end).
      free_.erase(it);
      if (aligned > start) free_.emplace(start, aligned - start);
      if (aligned + size < end) free_.emplace(aligned + size, end - aligned - size);
      used_.emplace(aligned, size);
      used_bytes_ += size;
      return aligned;
    }
    return std::nullopt;
  }

  // Returns an allocation made by allocate(); freeing anything else is a bug.
  void free(std::uint64_t offset) {
    const auto used = used_.find(offset);
    AMRVR_ASSERT_MSG(used != used_.end(), "OffsetAllocator::free of an offset never allocated");
    std::uint64_t start = offset;
    std::uint64_t size = used->second;
    used_bytes_ -= size;
    used_.erase(used);
    auto next = free_.lower_bound(start);
    if (next != free_.end() && start + size == next->first) {
      size += next->second;
      next = free_.erase(next);
    }
    if (next != free_.begin()) {
      const auto prev = std::prev(next);
      if (prev->first + prev->second == start) {
        start = prev->first;
        size += prev->second;
        free_.erase(prev);
      }
    }
    free_.emplace(start, size);
  }

  [[nodiscard]] std::uint64_t capacity() const { return capacity_; }
  [[nodiscard]] std::uint64_t used_bytes() const { return used_bytes_; }
  [[nodiscard]] std::uint64_t free_bytes() const { return capacity_ - used_bytes_; }
  [[nodiscard]] std::size_t allocation_count() const { return used_.size(); }
  [[nodiscard]] std::size_t free_range_count() const { return free_.size(); }
  [[nodiscard]] bool empty() const { return used_.empty(); }
  [[nodiscard]] std::uint64_t largest_free_range() const {
    std::uint64_t best = 0;
    for (const auto& [offset, size] : free_)
      best = size > best ? size : best;
    return best;
  }

  // Free and used ranges tile [0, capacity) without overlap, and no two free ranges touch (they
  // would have been coalesced). For tests and debug checks.
  [[nodiscard]] bool check_invariants() const {
    std::map<std::uint64_t, std::pair<std::uint64_t, bool>> all; // offset -> (size, is_free)
    for (const auto& [o, s] : free_)
      all.emplace(o, std::pair{s, true});
    for (const auto& [o, s] : used_)
      if (!all.emplace(o, std::pair{s, false}).second) return false;
    std::uint64_t cursor = 0;
    bool prev_free = false;
    std::uint64_t used_sum = 0;
    for (const auto& [o, entry] : all) {
      if (o != cursor || entry.first == 0) return false;
      if (entry.second && prev_free) return false;
      prev_free = entry.second;
      if (!entry.second) used_sum += entry.first;
      cursor = o + entry.first;
    }
    return cursor == capacity_ && used_sum == used_bytes_;
  }

private:
  std::uint64_t capacity_;
  std::uint64_t used_bytes_ = 0;
  std::map<std::uint64_t, std::uint64_t> free_; // offset -> size
  std::map<std::uint64_t, std::uint64_t> used_; // offset -> size
};

} // namespace amrvr::vk
