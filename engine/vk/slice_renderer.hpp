#pragma once
// The Vulkan slice renderer (issue 4): patches of the homogenizing kd-tree, back to front, each
// drawn as view-orthogonal slices on the global planes of frame.hpp's SlicePlanes. Slice polygons
// are made by a compute shader (slice_geometry.comp); slice.frag recomputes every fragment's plane
// point from gl_FragCoord with one shared formula and keeps it only where the patch owns it
// (half-open in finest index space), so no pixel of a plane is drawn twice or missed at any patch
// boundary. Each fragment stands for the pixel's own ray segment to the next plane, clipped to the
// patch exactly like the CPU renderer's Slice integration, whose images this one reproduces. A
// crossing with no plane in it is drawn on a cover quad behind the patch as one midpoint sample
// (slice.frag), so the samples tile every ray.
//
// Output: render::Image with the CPU renderer's meaning and orientation (premultiplied RGBA,
// row 0 at the top). Cheap to include: no Vulkan headers.
#include "amr/hierarchy.hpp"
#include "render/frame.hpp"
#include "render/renderer_settings.hpp"
#include "render/stagnation.hpp"
#include "spatial/kd_tree.hpp"
#include "vk/context.hpp"

#include <cstdint>
#include <memory>
#include <span>
#include <string>

namespace amrvr::vk {

using render::SliceSegments; // render/renderer_settings.hpp, with their names
using render::TargetFormat;
using render::to_string;

struct SliceRendererOptions {
  TargetFormat target = TargetFormat::Rgba16f;
  bool half_volume = false; // grid images as R16F instead of R32F
  // A specialization constant (slice.frag's kSegments): the default pays nothing for the others.
  // Cells needs nearest sampling (DataError otherwise).
  SliceSegments segments = SliceSegments::Exact;
  std::uint64_t gpu_memory_budget = 1ULL << 30; // resident grid images
  // Debug: instead of colour, every fragment adds (1, s, 0, 0) with additive blending (use
  // rgba32f): R counts the (pixel, plane) samples, G sums their ray segment lengths.
  bool coverage = false;
  // Count fragment shader invocations into SliceRenderStats::fragments with a pipeline
  // statistics query (where the device has the feature; else it stays 0). Off: no query at all.
  bool count_fragments = false;
  // Largest grid image edge; 0: the device's maxImageDimension3D. Tests force a small one to
  // exercise split grids (each piece drawn as patch ∩ piece.owned, see slice_renderer.cpp).
  std::uint32_t max_image_dim = 0;
  // Issue 7, hard case 1: before an rgba16f dvr frame, render::predict_frame_float16_stagnation
  // (a few sample rays, the TF's largest opacity per patch, float16 rounding toward zero) says
  // whether the frame's float16 accumulation would miss the exact opacity by more than 2e-3;
  // such a frame is drawn into rgba32f instead, and SliceRenderStats says so. Emission frames,
  // whose float16 sums miss on any ray of more than a few slices, always go to rgba32f (issue
  // 17; render::choose_frame_target is the rule). Off: the target as asked, always (tests and
  // the Figure 9 demonstration use that).
  bool float16_remedy = true;
  // Patches per draw group: each group is one descriptor set (its grid images as an array) and
  // one multi-draw indirect. 0: the default (8, or fewer where the device's descriptor limits
  // say so); 1: one draw per patch (also the fallback without multiDrawIndirect or
  // drawIndirectFirstInstance). Images are the same for every value.
  std::uint32_t draw_group = 0;
  // Skip patches whose (margin-enlarged) box projects onto no pixel centre, and write slice
  // polygons that hold none degenerate: they draw nothing, and on deep hierarchies most fine
  // patches and their slices are smaller than a pixel. Off only to test that the image is the
  // same.
  bool cull_subpixel_patches = true;

  // A renderer is rebuilt when any option differs (cluster nodes keep theirs across frames).
  friend bool operator==(const SliceRendererOptions&, const SliceRendererOptions&) = default;
};

struct SliceRenderStats {
  int patches_drawn = 0;
  int patches_skipped = 0;  // invisible under the transfer function
  int patches_culled = 0;   // projected onto no pixel centre (nothing to draw, not uploaded)
  int pieces_drawn = 0;     // draws: a patch of a grid split into images draws one per piece
  int draw_groups = 0;      // multi-draws (descriptor sets bound), draw_group pieces each
  int passes = 0;           // submissions: more than 1 where the frame's grids exceed the budget
  std::uint64_t slices = 0; // plane polygons generated
  std::uint64_t bytes_uploaded = 0;
  std::uint64_t bytes_resident = 0;
  std::uint64_t bytes_ghost = 0; // of bytes_resident, ghost-layer texels (linear sampling)
  double seconds_upload = 0.0;   // grid residency (read + upload)
  double seconds_gpu = 0.0;      // geometry + drawing + readback copy (one submission)
  double seconds_total = 0.0;
  std::uint64_t fragments = 0; // fragment shader invocations (count_fragments only)
  // Since the renderer was made: finite values uploaded, and those beyond the volume format's
  // range, clamped to its largest finite value (a warning's worth with half volumes).
  std::uint64_t values_uploaded = 0;
  std::uint64_t values_clamped = 0;
  // Of the current residency (since the renderer was made, or since set_hierarchy changed the
  // structure): grids uploaded, and after set_hierarchy kept the structure, grids read again
  // and found unchanged (not uploaded) or changed (uploaded again, also in grids_uploaded).
  std::uint64_t grids_uploaded = 0;
  std::uint64_t grids_unchanged = 0;
  std::uint64_t grids_changed = 0;
  // The target this frame was drawn into: options.target, or rgba32f where float16_remedy
  // chose it (render::choose_frame_target: a dvr frame predicted to stagnate, float16_checked
  // saying the prediction ran, or any emission frame); target_reason says which.
  TargetFormat target = TargetFormat::Rgba16f;
  render::TargetReason target_reason = render::TargetReason::AsAsked;
  bool float16_checked = false;
  bool float16_stagnates = false;
  double float16_deficit = 0.0; // predicted worst opacity deficit of rgba16f on the sampled rays
  double seconds_float16_check = 0.0;
};

class SliceRenderer {
public:
  SliceRenderer(Context& ctx, const amr::Hierarchy& h, SliceRendererOptions options = {});
  ~SliceRenderer();
  SliceRenderer(const SliceRenderer&) = delete;
  SliceRenderer& operator=(const SliceRenderer&) = delete;

  // `tree` built from the same hierarchy with frame.max_level. Grids that do not fit one 3D
  // image are split into pieces (GridResidency); each piece draws its part of the patch.
  [[nodiscard]] render::Image render(const spatial::KdTree& tree,
                                     const render::ResolvedFrame& frame,
                                     SliceRenderStats* stats = nullptr);
  // Draws exactly the patches `order` names (indices into tree.patches()), in that order, which
  // must be back to front for this frame's view (a cluster node draws its share of the patches).
  [[nodiscard]] render::Image render(const spatial::KdTree& tree,
                                     const render::ResolvedFrame& frame, std::span<const int> order,
                                     SliceRenderStats* stats = nullptr);

  // The next step of a time series (issue 18): `h` (which must outlive the renderer's use of
  // it) replaces the hierarchy; device, pipelines and buffers stay. Where its structure is the
  // old one's (amr::same_structure; returns true), resident grids stay too and each is uploaded
  // again only if its values changed; otherwise they are dropped and the caller needs a new
  // kd-tree.
  bool set_hierarchy(const amr::Hierarchy& h);

  // count_fragments was asked for and the device can count them.
  [[nodiscard]] bool counts_fragments() const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

} // namespace amrvr::vk
