// Grid images under a byte budget (see residency.hpp).
#include "vk/residency.hpp"

#include "render/opacity.hpp"

#include <algorithm>
#include <cstddef>
#include <span>
#include <stdexcept>

namespace amrvr::vk {

GridResidency::GridResidency(Context& ctx, const amr::Hierarchy& h, int component,
                             VolumePrecision precision, std::uint64_t budget_bytes, int overlap,
                             std::uint32_t max_image_dim)
    : ctx_(ctx), h_(&h), component_(component), precision_(precision), overlap_(overlap),
      max_dim_(max_image_dim != 0 ? max_image_dim : ctx.device().max_image_dimension_3d),
      uploader_(ctx), lru_(budget_bytes) {
  // A piece padded by volume_image_extent must still fit the device's limit.
  const DeviceInfo& dev = ctx.device();
  if (dev.pads_power_of_two_extents) max_dim_ = std::min(max_dim_, dev.max_image_dimension_3d - 1);
  if (!h.source())
    throw std::runtime_error("GridResidency: hierarchy '" + h.name + "' has no cell data source");
  stats_.budget_bytes = budget_bytes;
}

GridResidency::~GridResidency() = default;

void GridResidency::begin_frame() {
  flush(); // nothing an eviction might destroy may still have a copy pending
  if (frame_over_budget_) ++stats_.over_budget_frames;
  frame_over_budget_ = false;
  lru_.begin_frame();
}

namespace {

std::uint64_t values_hash(const std::vector<double>& values) {
  std::uint64_t x = 14695981039346656037ULL; // FNV-1a over the bytes
  for (const std::byte b : std::as_bytes(std::span(values)))
    x = (x ^ static_cast<std::uint64_t>(b)) * 1099511628211ULL;
  return x;
}

} // namespace

void GridResidency::replace_hierarchy(const amr::Hierarchy& h) {
  flush();
  if (!h.source())
    throw std::runtime_error("GridResidency: hierarchy '" + h.name + "' has no cell data source");
  h_ = &h;
  to_check_.clear();
  for (const auto& entry : grids_)
    to_check_.emplace(entry.first, true);
}

const std::vector<ResidentPiece>& GridResidency::acquire(amr::GridRef grid) {
  std::vector<double> values;
  const bool resident = lru_.touch(grid);
  if (resident && to_check_.erase(grid) == 0) {
    ++stats_.hits;
    return grids_.at(grid);
  }
  values = h_->source()->read(grid, component_);
  if (resident) {
    if (values_hash(values) == hashes_.at(grid)) {
      ++stats_.unchanged;
      return grids_.at(grid);
    }
    ++stats_.changed;
    // The same box in the same format: the new images take the old ones' place in the budget.
    uploader_.flush();
    grids_.erase(grid);
    lru_.erase(grid);
  }
  ++stats_.misses;
  const amr::Box& box = h_->grid(grid).box;
  const render::PrecisionClip clip =
      render::count_precision_clip(values, precision_ == VolumePrecision::Float16);
  stats_.values_uploaded += static_cast<std::uint64_t>(clip.values - clip.nonfinite);
  stats_.values_clamped += static_cast<std::uint64_t>(clip.overflow);
  std::vector<ResidentPiece> pieces;
  std::uint64_t bytes = 0;
  for (const BoxPiece& p : split_box(box, static_cast<int>(max_dim_), overlap_)) {
    const std::string name = h_->name + " level " + std::to_string(grid.level) + " grid " +
                             std::to_string(grid.index) + " piece " + std::to_string(pieces.size());
    pieces.push_back({p, upload_volume(ctx_, uploader_, box, values, p.stored, precision_, name)});
    bytes += pieces.back().image.memory_bytes();
  }
  // Evicting after the new images exist means the budget is briefly exceeded by one grid, but it
  // is charged with what the driver really allocated (alignment and tiling included), not an
  // estimate.
  for (const amr::GridRef& victim : lru_.make_room(bytes)) {
    grids_.erase(victim);
    hashes_.erase(victim);
    to_check_.erase(victim);
    ++stats_.evictions;
  }
  lru_.insert(grid, bytes);
  hashes_[grid] = values_hash(values);
  frame_over_budget_ = frame_over_budget_ || lru_.over_budget();
  stats_.bytes_uploaded +=
      static_cast<std::uint64_t>(box.num_cells()) * volume_texel_bytes(precision_);
  return grids_.emplace(grid, std::move(pieces)).first->second;
}

void GridResidency::flush() {
  uploader_.flush();
}

ResidencyStats GridResidency::stats() const {
  ResidencyStats s = stats_;
  s.resident_bytes = lru_.resident_bytes();
  s.resident_grids = lru_.size();
  if (frame_over_budget_) ++s.over_budget_frames;
  return s;
}

} // namespace amrvr::vk
