// Grid images under a byte budget (see residency.hpp).
#include "vk/residency.hpp"

#include "render/opacity.hpp"

#include <algorithm>
#include <cstddef>
#include <span>
#include <stdexcept>

namespace amrvr::vk {

namespace {
// Host memory for the grids a ghost fill reads (the grid, its neighbours, coarser grids): enough
// that the neighbours of grids acquired in traversal order are still held, bounded for data sets
// far larger than it.
constexpr std::uint64_t kGhostHostCacheBytes = 256ULL << 20U;

std::uint64_t values_hash(const std::vector<double>& values) {
  std::uint64_t x = 14695981039346656037ULL; // FNV-1a over the bytes
  for (const std::byte b : std::as_bytes(std::span(values)))
    x = (x ^ static_cast<std::uint64_t>(b)) * 1099511628211ULL;
  return x;
}

} // namespace

GridResidency::GridResidency(Context& ctx, const amr::Hierarchy& h, int component,
                             VolumePrecision precision, std::uint64_t budget_bytes, int overlap,
                             std::uint32_t max_image_dim, bool ghost_layers)
    : ctx_(ctx), h_(&h), component_(component), precision_(precision), overlap_(overlap),
      max_dim_(max_image_dim != 0 ? max_image_dim : ctx.device().max_image_dimension_3d),
      uploader_(ctx), lru_(budget_bytes) {
  // A piece padded by volume_image_extent must still fit the device's limit.
  const DeviceInfo& dev = ctx.device();
  if (dev.pads_power_of_two_extents) max_dim_ = std::min(max_dim_, dev.max_image_dimension_3d - 1);
  if (!h.source())
    throw std::runtime_error("GridResidency: hierarchy '" + h.name + "' has no cell data source");
  stats_.budget_bytes = budget_bytes;
  if (ghost_layers) make_filler();
}

void GridResidency::make_filler() {
  filler_.reset();
  host_cache_ = std::make_unique<amr::GridCache>(*h_, kGhostHostCacheBytes);
  filler_ = std::make_unique<amr::GhostFiller>(*h_, component_, *host_cache_);
}

void GridResidency::replace_hierarchy(const amr::Hierarchy& h) {
  flush();
  if (!h.source())
    throw std::runtime_error("GridResidency: hierarchy '" + h.name + "' has no cell data source");
  h_ = &h;
  // Ghost values come from the neighbours' new values: the filler reads the new hierarchy.
  if (filler_) make_filler();
  to_check_.clear();
  for (const auto& entry : grids_)
    to_check_.insert(entry.first);
}

GridResidency::~GridResidency() = default;

void GridResidency::begin_frame() {
  flush(); // nothing an eviction might destroy may still have a copy pending
  if (frame_over_budget_) ++stats_.over_budget_frames;
  frame_over_budget_ = false;
  lru_.begin_frame();
}

const std::vector<ResidentPiece>& GridResidency::acquire(amr::GridRef grid) {
  const bool resident = lru_.touch(grid);
  if (resident && to_check_.erase(grid) == 0) {
    ++stats_.hits;
    return grids_.at(grid).pieces;
  }
  const amr::Box& grid_box = h_->grid(grid).box;
  const amr::Box box = filler_ ? amr::ghosted_box(grid_box) : grid_box;
  // What the image holds, ghost layer included: a grid whose neighbours changed is uploaded again.
  const std::vector<double> values =
      filler_ ? filler_->fill(grid) : h_->source()->read(grid, component_);
  const std::uint64_t hash = values_hash(values);
  if (resident) {
    if (hash == grids_.at(grid).hash) {
      ++stats_.unchanged;
      return grids_.at(grid).pieces;
    }
    ++stats_.changed;
    // The same box in the same format: the new images take the old ones' place in the budget.
    uploader_.flush();
    ghost_bytes_ -= grids_.at(grid).ghost_bytes;
    grids_.erase(grid);
    lru_.erase(grid);
  }
  ++stats_.misses;
  const render::PrecisionClip clip =
      render::count_precision_clip(values, precision_ == VolumePrecision::Float16);
  stats_.values_uploaded += static_cast<std::uint64_t>(clip.values - clip.nonfinite);
  stats_.values_clamped += static_cast<std::uint64_t>(clip.overflow);
  ResidentGrid rg;
  rg.hash = hash;
  std::uint64_t bytes = 0;
  // A ghosted grid is split like any box: the pieces' owned boxes tile it (ghost cells included),
  // so patch ∩ owned still tiles each patch.
  for (const BoxPiece& p : split_box(box, static_cast<int>(max_dim_), overlap_)) {
    const std::string name = h_->name + " level " + std::to_string(grid.level) + " grid " +
                             std::to_string(grid.index) + " piece " +
                             std::to_string(rg.pieces.size());
    rg.pieces.push_back(
        {p, upload_volume(ctx_, uploader_, box, values, p.stored, precision_, name), box});
    bytes += rg.pieces.back().image.memory_bytes();
  }
  if (filler_)
    rg.ghost_bytes = static_cast<std::uint64_t>(box.num_cells() - grid_box.num_cells()) *
                     volume_texel_bytes(precision_);
  // Evicting after the new images exist means the budget is briefly exceeded by one grid, but it
  // is charged with what the driver really allocated (alignment and tiling included), not an
  // estimate.
  for (const amr::GridRef& victim : lru_.make_room(bytes)) {
    ghost_bytes_ -= grids_.at(victim).ghost_bytes;
    grids_.erase(victim);
    to_check_.erase(victim);
    ++stats_.evictions;
  }
  ghost_bytes_ += rg.ghost_bytes;
  lru_.insert(grid, bytes);
  frame_over_budget_ = frame_over_budget_ || lru_.over_budget();
  stats_.bytes_uploaded +=
      static_cast<std::uint64_t>(box.num_cells()) * volume_texel_bytes(precision_);
  return grids_.emplace(grid, std::move(rg)).first->second.pieces;
}

void GridResidency::flush() {
  uploader_.flush();
}

ResidencyStats GridResidency::stats() const {
  ResidencyStats s = stats_;
  s.resident_bytes = lru_.resident_bytes();
  s.resident_grids = lru_.size();
  s.ghost_bytes = ghost_bytes_;
  if (frame_over_budget_) ++s.over_budget_frames;
  return s;
}

} // namespace amrvr::vk
