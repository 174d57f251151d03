#pragma once
// Grid images on the GPU under a byte budget: only the grids a frame asks for are resident; a
// miss reads the grid through the hierarchy's GridSource, splits it into pieces that fit
// maxImageDimension3D, and records the uploads in one staging batch; when the budget is full the
// least recently used grids of earlier frames are evicted (LruBudget). With ghost layers (linear
// sampling, issue 17) each image holds its grid grown by one cell, filled by amr::GhostFiller
// from the neighbouring and coarser grids, which a bounded host cache keeps for the grids that
// follow (acquired in traversal order, neighbours come soon after each other).
//
// Frames are synchronous here: call begin_frame() only after the previous frame's GPU work has
// finished, because evicted images are destroyed at once (a renderer with frames in flight must
// defer that to the frame's fence).
#include "amr/ghost_layer.hpp"
#include "amr/grid_cache.hpp"
#include "amr/hierarchy.hpp"
#include "vk/brick_split.hpp"
#include "vk/lru_budget.hpp"
#include "vk/resources.hpp"
#include "vk/volume.hpp"

#include <cstdint>
#include <functional>
#include <memory>
#include <unordered_map>
#include <unordered_set>
#include <vector>

namespace amrvr::vk {

struct ResidentPiece {
  BoxPiece piece;  // in the grid's level index space
  Image3D image;   // holds piece.stored
  amr::Box values; // the box the grid's values cover: the grid, or ghosted_box of it
};

struct ResidencyStats {
  std::uint64_t hits = 0;
  std::uint64_t misses = 0; // grids loaded and uploaded
  std::uint64_t evictions = 0;
  std::uint64_t bytes_uploaded = 0;
  std::uint64_t resident_bytes = 0; // GPU memory of resident images
  std::uint64_t ghost_bytes = 0;    // of those, texels of ghost layers (cells beyond the grids)
  std::uint64_t budget_bytes = 0;
  std::size_t resident_grids = 0;
  std::uint64_t over_budget_frames = 0; // frames whose own grids alone exceeded the budget
  std::uint64_t values_uploaded = 0;    // finite cell values read for uploads
  std::uint64_t values_clamped = 0;     // of those, beyond the image format's range (clamped)
  // After replace_hierarchy: resident grids read again and found equal to what was uploaded
  // (kept, not uploaded), and those whose values changed (uploaded again; also in misses).
  std::uint64_t unchanged = 0;
  std::uint64_t changed = 0;
};

struct GridRefHash {
  std::size_t operator()(const amr::GridRef& g) const {
    return std::hash<std::uint64_t>{}((std::uint64_t(std::uint32_t(g.level)) << 32U) |
                                      std::uint32_t(g.index));
  }
};

class GridResidency {
public:
  // `overlap` cells are shared between the pieces of a split grid (1 lets linear sampling cross
  // piece boundaries); `max_image_dim` 0 means the device's maxImageDimension3D; `ghost_layers`:
  // each image holds its grid's ghost layer too (what linear sampling reads).
  GridResidency(Context& ctx, const amr::Hierarchy& h, int component, VolumePrecision precision,
                std::uint64_t budget_bytes, int overlap = 1, std::uint32_t max_image_dim = 0,
                bool ghost_layers = false);
  ~GridResidency();
  GridResidency(const GridResidency&) = delete;
  GridResidency& operator=(const GridResidency&) = delete;

  void begin_frame();
  // The grid's pieces, resident from now until a later frame evicts them. Uploads are recorded,
  // not submitted: call flush() after acquiring a frame's grids and before drawing.
  const std::vector<ResidentPiece>& acquire(amr::GridRef grid);
  void flush();
  // The next step of a time series, with the same structure (amr::same_structure) and component:
  // resident grids stay, each marked to be checked; its next acquire reads it (with its ghost
  // layer, from the new step) and uploads it again only where the values differ from those
  // uploaded (a 64-bit hash of them).
  void replace_hierarchy(const amr::Hierarchy& h);

  [[nodiscard]] bool resident(amr::GridRef grid) const { return grids_.count(grid) != 0; }
  // The grids acquired since begin_frame() alone exceed the budget (nothing else is left to
  // evict): a renderer may draw what it has and begin a new frame to make room.
  [[nodiscard]] bool over_budget() const { return lru_.over_budget(); }
  [[nodiscard]] ResidencyStats stats() const;
  [[nodiscard]] bool ghost_layers() const { return filler_ != nullptr; }

private:
  Context& ctx_;
  void make_filler();

  const amr::Hierarchy* h_;
  int component_;
  VolumePrecision precision_;
  int overlap_;
  std::uint32_t max_dim_;
  StagingUploader uploader_;
  LruBudget<amr::GridRef, GridRefHash> lru_;
  struct ResidentGrid {
    std::vector<ResidentPiece> pieces;
    std::uint64_t ghost_bytes = 0;
    std::uint64_t hash = 0; // of the values uploaded
  };
  std::unordered_map<amr::GridRef, ResidentGrid, GridRefHash> grids_;
  std::unique_ptr<amr::GridCache> host_cache_; // ghost layers only
  std::unique_ptr<amr::GhostFiller> filler_;
  std::uint64_t ghost_bytes_ = 0;
  std::unordered_set<amr::GridRef, GridRefHash> to_check_; // since replace_hierarchy
  ResidencyStats stats_;
  bool frame_over_budget_ = false;
};

} // namespace amrvr::vk
