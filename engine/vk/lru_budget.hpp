#pragma once
// Which resident GPU objects to evict under a byte budget (`--gpu-memory-budget`): least
// recently used first, never one used in the current frame (its image is referenced by the
// frame's commands). Pure bookkeeping, unit-tested without a GPU; GridResidency applies it to
// grid images.
#include "core/error.hpp"

#include <cctype>
#include <cstdint>
#include <list>
#include <string>
#include <unordered_map>
#include <vector>

namespace amrvr::vk {

template <class Key, class Hash = std::hash<Key>> class LruBudget {
public:
  explicit LruBudget(std::uint64_t budget_bytes) : budget_(budget_bytes) {}

  // A new frame: everything used so far becomes evictable.
  void begin_frame() { ++frame_; }

  [[nodiscard]] bool contains(const Key& k) const { return map_.count(k) != 0; }

  // Marks a resident entry used by the current frame (most recently used). False when absent.
  bool touch(const Key& k) {
    const auto it = map_.find(k);
    if (it == map_.end()) return false;
    order_.splice(order_.end(), order_, it->second.pos);
    it->second.frame = frame_;
    return true;
  }

  // The entries to evict, least recently used first, so that `bytes` more fit the budget. Stops
  // early (and the budget is exceeded) when only entries of the current frame are left. Evicted
  // entries are removed from the bookkeeping; the caller frees their memory.
  [[nodiscard]] std::vector<Key> make_room(std::uint64_t bytes) {
    std::vector<Key> evicted;
    while (resident_ + bytes > budget_ && !order_.empty()) {
      const Key& lru = order_.front();
      auto it = map_.find(lru);
      AMRVR_ASSERT(it != map_.end());
      if (it->second.frame == frame_) break; // the rest were all used this frame
      resident_ -= it->second.bytes;
      evicted.push_back(lru);
      map_.erase(it);
      order_.pop_front();
    }
    return evicted;
  }

  // Records a new resident entry, used by the current frame. Call make_room(bytes) first.
  void insert(const Key& k, std::uint64_t bytes) {
    AMRVR_ASSERT(!contains(k));
    order_.push_back(k);
    map_.emplace(k, Entry{std::prev(order_.end()), bytes, frame_});
    resident_ += bytes;
  }

  void erase(const Key& k) {
    const auto it = map_.find(k);
    if (it == map_.end()) return;
    resident_ -= it->second.bytes;
    order_.erase(it->second.pos);
    map_.erase(it);
  }

  [[nodiscard]] std::uint64_t resident_bytes() const { return resident_; }
  [[nodiscard]] std::uint64_t budget_bytes() const { return budget_; }
  [[nodiscard]] std::size_t size() const { return map_.size(); }
  [[nodiscard]] bool over_budget() const { return resident_ > budget_; }
  // Least recently used first.
  [[nodiscard]] std::vector<Key> keys_lru_first() const { return {order_.begin(), order_.end()}; }

private:
  struct Entry {
    typename std::list<Key>::iterator pos;
    std::uint64_t bytes = 0;
    std::uint64_t frame = 0;
  };
  std::uint64_t budget_;
  std::uint64_t resident_ = 0;
  std::uint64_t frame_ = 0;
  std::list<Key> order_; // least recently used at the front
  std::unordered_map<Key, Entry, Hash> map_;
};

// "512M", "2G", "1.5GiB", "65536" -> bytes (K/M/G/T are powers of 1024; a trailing B or iB is
// allowed). Throws DataError naming the option on anything else.
inline std::uint64_t parse_byte_size(const std::string& text,
                                     const std::string& option = "--gpu-memory-budget") {
  std::size_t used = 0;
  double value = 0.0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  std::string unit = text.substr(used);
  for (char& c : unit)
    c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  if (unit.size() > 1 && unit.back() == 'B') unit.pop_back();
  if (unit.size() > 1 && unit.back() == 'I') unit.pop_back();
  double scale = 1.0;
  if (unit == "K")
    scale = 1024.0;
  else if (unit == "M")
    scale = 1024.0 * 1024.0;
  else if (unit == "G")
    scale = 1024.0 * 1024.0 * 1024.0;
  else if (unit == "T")
    scale = 1024.0 * 1024.0 * 1024.0 * 1024.0;
  else if (!unit.empty() && unit != "B")
    used = 0;
  if (used == 0 || !(value >= 0.0) || value * scale > 1.8e19)
    throw DataError(option + ": expected a byte size such as 512M or 2G, got '" + text + "'");
  return static_cast<std::uint64_t>(value * scale);
}

} // namespace amrvr::vk
