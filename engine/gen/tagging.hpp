#pragma once
// Error estimation: which cells of a level need the next finer level. Criteria are evaluated on
// the field at cell centres, as an AMR code evaluates them on its solution, then the flags are
// widened by a buffer (AMReX's n_error_buf) so features do not leave the fine grids at once.
#include "amr/box.hpp"
#include "amr/hierarchy.hpp"

#include <cstdint>
#include <functional>
#include <vector>

namespace amrvr::gen {

using ScalarField = std::function<double(const amr::Vec3d&)>;

// Flags over an index box, x fastest, box.num_cells() entries; nonzero means "refine".
using Flags = std::vector<std::uint8_t>;

// Where the cells of one level lie in space: index (i, j, k) has its centre at
// prob_lo + (index + 0.5) * dx (level domains start at index 0).
struct LevelGeometry {
  amr::Vec3d prob_lo{0, 0, 0};
  amr::Vec3d dx{1, 1, 1};
  [[nodiscard]] amr::Vec3d center(int i, int j, int k) const {
    return {prob_lo[0] + (i + 0.5) * dx[0], prob_lo[1] + (j + 0.5) * dx[1],
            prob_lo[2] + (k + 0.5) * dx[2]};
  }
};

// f(center) > threshold.
[[nodiscard]] Flags tag_by_value(const ScalarField& f, double threshold, const LevelGeometry& g,
                                 const amr::Box& region);

// Largest undivided central difference max_d |f(c + dx_d) - f(c - dx_d)| / 2 > threshold. Being
// undivided, it keeps flagging a discontinuity on every level and stops flagging a smooth
// feature once the cells resolve it.
[[nodiscard]] Flags tag_by_gradient(const ScalarField& f, double threshold, const LevelGeometry& g,
                                    const amr::Box& region);

// Dilates the flags by a (2n+1)^3 cube; cells outside `region` count as unflagged.
[[nodiscard]] Flags buffer_flags(const Flags& flags, const amr::Box& region, int n);

enum class Morph { Dilate, Erode };
// One pass of a 1-D running maximum (Dilate) or minimum (Erode) of width 2n+1 along axis d of
// flags over a box of `size`; cells beyond the array count as unflagged for Dilate and flagged
// for Erode (outside the domain, nesting asks nothing). Results are 0 or 1.
void morph_axis(Flags& f, const amr::IntVect& size, int d, int n, Morph op);

// The error estimator a generator hands to the regridder: flags for the cells of `region` on
// `level` (before buffering).
using Tagger =
    std::function<Flags(int level, const LevelGeometry& geometry, const amr::Box& region)>;

} // namespace amrvr::gen
