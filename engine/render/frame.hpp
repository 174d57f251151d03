#pragma once
// What a frame is, independent of which renderer makes it: camera, image size, transfer function,
// mode, sampling, field, max level, quality. The CPU renderer, the Vulkan renderer and scene files
// all share this description and the meaning of their output image.
//
// Modes and their output (RGBA per pixel, premultiplied, row 0 at the top, no background):
//   dvr       emission–absorption, front to back per ray: for each segment of length s with TF
//             colour c (straight) and opacity α per reference length,
//             α_s = 1 - (1 - α)^(s / ref) and  C += (1 - A)·α_s·c,  A += (1 - A)·α_s.
//             Needs a transfer function (resolve() picks `viridis` over the field's range).
//   emission  additive, order-free: with a TF, RGBA = ∫ (c·α, α) ds / ref, i.e. premultiplied TF
//             colour integrated in units of the reference length. Without a TF (raw field):
//             R = G = B = ∫ f ds in world units (what yt's off_axis_projection computes) and
//             A = ∫ ds, the path length inside the domain.
//   mip       maximum over the ray, order-free: with a TF the per-channel maximum of the
//             premultiplied TF colour (c·α, α) of every cell/sample the ray passes with s > 0
//             (what a GPU max blend of premultiplied fragments gives). Without a TF:
//             R = G = B = max f over the ray, A = 1 where the ray meets the domain, else all 0.
// Sampling:
//   nearest   piecewise constant cells of the patch that owns the point.
//   linear    trilinear on cell-centred data of the owning patch's GRID (not just the patch)
//             and its one-cell ghost layer (amr/ghost_layer.hpp, issue 17): same-level
//             neighbours' cells where they exist, else the next coarser level interpolated, and
//             clamp-to-edge only at the domain's edge. So the field is continuous across grids of
//             a level, linear fields are exact across levels too, and the slicer's images hold
//             the same layer.
// Non-finite cell values (NaN, ±Inf) are transparent and counted in RenderStats::nonfinite_samples.
//
// Slice planes (shared with the GPU slicer, issue 4): planes orthogonal to the camera's forward
// direction n; plane k of level L is the set {x : dot(x - p_ref, n) = k · Δ_L} with p_ref the
// domain centre (prob_lo + prob_hi) / 2, Δ_L = Δ_0 / ratio(0→L) / samples_per_cell and
// Δ_0 = the smallest edge of a level-0 cell. Every plane of a coarser level is a plane of every
// finer one (for integer samples_per_cell·ratios).
#include "amr/hierarchy.hpp"
#include "render/camera.hpp"
#include "render/transfer_function.hpp"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace amrvr::render {

enum class RenderMode { Dvr, Emission, Mip };
enum class Sampling { Nearest, Linear };

[[nodiscard]] RenderMode parse_render_mode(const std::string& s); // DataError if unknown
[[nodiscard]] Sampling parse_sampling(const std::string& s);
[[nodiscard]] const char* to_string(RenderMode m);
[[nodiscard]] const char* to_string(Sampling s);
// The level-of-detail rule (FrameDescription::lod_pixels) for scene files, --lod, the viewer's
// --moving-lod and resolve(): returns `pixels` or throws DataError "<where>: expected a number of
// pixels >= 0 (0: off), got v".
double check_lod_pixels(double pixels, const std::string& where);

struct FrameDescription {
  std::optional<Camera> camera; // none: Camera::default_view of the domain
  int width = 512, height = 512;
  std::optional<TransferFunction> tf; // none: raw field (emission, mip); dvr gets a default
  RenderMode mode = RenderMode::Dvr;
  Sampling sampling = Sampling::Nearest;
  std::string field;             // empty: the first field
  int max_level = -1;            // < 0: all levels
  double samples_per_cell = 1.0; // slice planes per cell of each level (GPU and CPU slice)
  double lod_pixels = 0.0;       // > 0: level of detail (render/level_of_detail.hpp); 0: exact
  double reference_length = 0.0; // opacity reference path, world units; 0: level-0 cell
  Vec3 background{0, 0, 0};      // only for display (PNG); never in the raw image
};

// Smallest edge of a level-0 cell: the default reference length and Δ_0 of the slice planes.
[[nodiscard]] double base_cell_size(const amr::Hierarchy& h);

// Value range of a component over the grids up to max_level (< 0: all), from the grids' ranges
// where every grid has them, else read through the hierarchy's source (non-finite values ignored).
[[nodiscard]] amr::FieldRange field_range(const amr::Hierarchy& h, int component,
                                          int max_level = -1);

// A frame with every default filled in for this hierarchy; checks field, sizes, levels, spc.
struct ResolvedFrame {
  FrameDescription desc; // camera and reference_length set, field named
  int component = 0;
  int max_level = 0; // clamped to the hierarchy's finest level
};
[[nodiscard]] ResolvedFrame resolve(const FrameDescription& frame, const amr::Hierarchy& h);

// The one rule for skipping a grid under the transfer function, used by both renderers and the
// float16 stagnation predictor: the largest opacity the frame's TF gives any value in the grid's
// recorded range of the frame's component (the whole table where the grid records no range).
// A grid at 0 adds nothing to the image. 1 where the frame has no TF: raw values are always
// drawn. An empty (default-constructed) TF counts as none, as resolve() makes it.
[[nodiscard]] double max_grid_opacity(const ResolvedFrame& rf, const amr::Grid& grid);
[[nodiscard]] inline bool invisible_under_tf(const ResolvedFrame& rf, const amr::Grid& grid) {
  return !(max_grid_opacity(rf, grid) > 0.0);
}

struct SlicePlanes {
  Vec3 reference_point{};
  Vec3 normal{};               // unit, the camera's forward direction
  std::vector<double> spacing; // Δ_L per level, world units
};
[[nodiscard]] SlicePlanes slice_planes(const amr::Hierarchy& h, const CameraFrame& camera,
                                       double samples_per_cell);

struct RenderStats {
  std::int64_t rays = 0;
  std::int64_t segments = 0;          // cell segments (exact) or samples (linear, slice)
  std::int64_t nonfinite_samples = 0; // NaN/Inf values met (treated as transparent)
  std::int64_t crossing_samples =
      0; // slice mode: plane-less patch crossings, one midpoint sample each
  int patches = 0;
  int patches_skipped = 0; // invisible under the transfer function
  double seconds_load = 0.0;
  double seconds_render = 0.0;
};

// A rendered frame: premultiplied RGBA in double, row-major, row 0 at the top, 4 values a pixel.
struct Image {
  int width = 0, height = 0;
  std::vector<double> rgba;
  [[nodiscard]] const double* pixel(int i, int j) const {
    return rgba.data() + (static_cast<std::size_t>(j) * static_cast<std::size_t>(width) +
                          static_cast<std::size_t>(i)) *
                             4;
  }
};

// For `--raw`: float32 H×W×4, same layout.
[[nodiscard]] std::vector<float> to_float32(const Image& image);
// For PNG: 8-bit RGBA, alpha 255. With a TF: colour composited over the background,
// rgb + (1 - a)·background, clamped to [0, 1], rounded. Raw-field emission/mip (no TF): grey
// (R - min)/(max - min) over the pixels the rays hit (min, max over those pixels), background
// elsewhere.
[[nodiscard]] std::vector<std::uint8_t> to_display_rgba8(const Image& image, bool raw_field,
                                                         const Vec3& background);

} // namespace amrvr::render
