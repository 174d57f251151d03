#pragma once
// Builds a Berger–Colella hierarchy the way a block-structured AMR code regrids: level 0 covers
// the domain; for each level, tag cells (tagging.hpp), buffer the tags, keep those that satisfy
// proper nesting, cluster them with Berger–Rigoutsos, clip the boxes to the nesting region,
// refine by the ratio and chop to the maximum grid size. Structure only: fields are filled by
// the caller (presets.hpp).
#include "amr/hierarchy.hpp"
#include "gen/tagging.hpp"

#include <vector>

namespace amrvr::gen {

struct RegridOptions {
  amr::IntVect base_cells{16, 16, 16};
  amr::Vec3d prob_lo{0, 0, 0};
  amr::Vec3d prob_hi{1, 1, 1};
  std::vector<int> ratios;        // ratio from level l to l+1; at most ratios.size()+1 levels
  std::vector<int> max_grid_size; // per level in that level's cells; the last entry repeats
  int n_error_buf = 1;            // tag buffer, in cells of the tagged level
  int n_proper = 1;               // nesting buffer, in cells of the coarser level
  double efficiency = 0.7;        // Berger–Rigoutsos acceptance threshold
  int min_width = 2;              // narrowest cluster side, in cells of the tagged level
  // Grids of the levels above 0 are unions of blocks of this many of their cells per side, as
  // AMReX's blocking_factor: tags are clustered per block of blocking_factor / ratio cells, so
  // no grid is a sliver. 0: blocks of one coarse cell (grids are multiples of the ratio).
  int blocking_factor = 0;
};

// Hierarchy structure (levels, domains, ratios, grids; no fields, no source). Stops early when a
// level flags nothing. Throws DataError on inconsistent options (non-cubic cells, ratio < 2,
// a maximum grid size that is not a multiple of the ratio into its level or of the blocking
// factor, a blocking factor that is not a multiple of every ratio).
[[nodiscard]] amr::Hierarchy build_hierarchy(const RegridOptions& options, const Tagger& tagger);

// Splits `box` into pieces no longer than max_size per side, every cut at a multiple of `align`
// (so a box aligned to a ratio stays aligned); pieces are as equal as the alignment allows.
[[nodiscard]] std::vector<amr::Box> chop(const amr::Box& box, int max_size, int align = 1);

// Per grid of a level, the mask (over grid.box, x fastest) of cells that may be refined under
// proper nesting: every cell within n_proper of it is covered by the level's grids, except where
// that neighbourhood leaves the domain.
[[nodiscard]] std::vector<Flags> nesting_masks(const std::vector<amr::Box>& grids,
                                               const amr::Box& domain, int n_proper);

// Disjoint boxes covering exactly the nonzero cells of `mask` over `box`.
[[nodiscard]] std::vector<amr::Box> boxes_of_mask(const Flags& mask, const amr::Box& box);

} // namespace amrvr::gen
