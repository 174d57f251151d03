#pragma once
// The Vulkan slice renderer (issue 4): patches of the homogenizing kd-tree, back to front, each
// drawn as view-orthogonal slices on the global planes of frame.hpp's SlicePlanes. Slice polygons
// are made by a compute shader (slice_geometry.comp); slice.frag recomputes every fragment's plane
// point from gl_FragCoord with one shared formula and keeps it only where the patch owns it
// (half-open in finest index space), so no pixel of a plane is drawn twice or missed at any patch
// boundary. Each fragment stands for the pixel's own ray segment to the next plane, clipped to the
// patch exactly like the CPU renderer's Slice integration, whose images this one reproduces.
//
// Output: render::Image with the CPU renderer's meaning and orientation (premultiplied RGBA,
// row 0 at the top). Cheap to include: no Vulkan headers.
#include "amr/hierarchy.hpp"
#include "render/frame.hpp"
#include "spatial/kd_tree.hpp"
#include "vk/context.hpp"

#include <cstdint>
#include <memory>
#include <string>

namespace amrvr::vk {

enum class TargetFormat { Rgba16f, Rgba8, Rgba32f };
// "rgba16f", "rgba8", "rgba32f"; DataError otherwise.
[[nodiscard]] TargetFormat parse_target_format(const std::string& s);
[[nodiscard]] const char* to_string(TargetFormat f);

struct SliceRendererOptions {
  TargetFormat target = TargetFormat::Rgba16f;
  bool half_volume = false;                     // grid images as R16F instead of R32F
  std::uint64_t gpu_memory_budget = 1ULL << 30; // resident grid images
  // Debug: instead of colour, every fragment adds (1, s, 0, 0) with additive blending (use
  // rgba32f): R counts the (pixel, plane) samples, G sums their ray segment lengths.
  bool coverage = false;
};

struct SliceRenderStats {
  int patches_drawn = 0;
  int patches_skipped = 0;      // invisible under the transfer function
  std::uint64_t slices = 0;     // plane polygons generated
  std::uint64_t bytes_uploaded = 0;
  std::uint64_t bytes_resident = 0;
  double seconds_upload = 0.0;  // grid residency (read + upload)
  double seconds_gpu = 0.0;     // geometry + drawing + readback copy (one submission)
  double seconds_total = 0.0;
};

class SliceRenderer {
public:
  SliceRenderer(Context& ctx, const amr::Hierarchy& h, SliceRendererOptions options = {});
  ~SliceRenderer();
  SliceRenderer(const SliceRenderer&) = delete;
  SliceRenderer& operator=(const SliceRenderer&) = delete;

  // `tree` built from the same hierarchy with frame.max_level. Grids that do not fit one 3D
  // image (split into pieces) are not supported yet: std::runtime_error names the grid.
  [[nodiscard]] render::Image render(const spatial::KdTree& tree, const render::ResolvedFrame& frame,
                                     SliceRenderStats* stats = nullptr);

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

} // namespace amrvr::vk
