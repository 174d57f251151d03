#pragma once
// The CPU reference renderer: double precision, one independent computation per pixel, so the
// image is bit for bit the same for any thread count (threads only pick which tiles they do).
//
// Integration (CpuIntegration):
//   Exact  nearest sampling: every ray is cut into cell segments (kd-tree leaves front to back,
//          a 3D DDA inside each patch) and each segment is integrated in closed form
//          (Beer–Lambert for dvr, length-weighted sums for emission, max for mip): the only
//          error is rounding (~1e-15 relative per segment).
//          linear sampling: each cell segment of length s is split into n = ceil(s / h) equal
//          sub-segments with h = (smallest cell edge of the patch's level) / linear_steps_per_cell
//          (default 8), each with the trilinear value at its midpoint (midpoint rule). Where the
//          integrand is smooth the error per cell is <= s·(s/n)²·max|g''| / 24; at the kinks of
//          trilinear interpolation (cell centres) and of the TF table it is first order in s/n.
//   Slice  samples exactly where the GPU slicer does (see SlicePlanes in frame.hpp): inside a
//          patch of level L along the ray's part [t_in, t_out) in it, plane k is sampled iff its
//          ray parameter t_k lies in [t_in, t_out) (half-open: a plane exactly on a patch face
//          belongs to the patch the ray enters there). The planes cut [t_in, t_out) into pieces,
//          [t_in, t_first) and each [t_k, t_{k+1}) clipped to t_out, which tile the ray exactly;
//          each piece is one sample, at its midpoint (issue 17: a sample at the plane was a left
//          Riemann sum; the slicer's first plane fragment draws both of its pieces). A patch
//          crossing with no plane in it gets one sample at its midpoint that stands for the whole
//          crossing (counted in crossing_samples; the slicer draws it on a cover quad). Opacity
//          α' = -expm1(s·log1p(-α)/ref) for the sample's segment length s.
#include "amr/hierarchy.hpp"
#include "render/frame.hpp"
#include "render/renderer_settings.hpp"
#include "spatial/kd_tree.hpp"

namespace amrvr::render {

struct CpuRenderOptions {
  int threads = 0; // 0: std::thread::hardware_concurrency()
  CpuIntegration integration = CpuIntegration::Exact;
  int linear_steps_per_cell = 8; // exact integration with linear sampling
  int tile_size = 16;            // pixels per tile edge
};

// The one place a scene's renderer settings become CPU renderer options (threads, integration,
// linear sub-steps); `render`, `view` and the benches call it.
[[nodiscard]] CpuRenderOptions cpu_options(const RendererSettings& s);

struct CpuRenderResult {
  Image image;
  RenderStats stats;
};

// Renders `frame` of `h` with `tree` (built from `h` with the frame's max level). Throws
// DataError for bad settings (see resolve()).
[[nodiscard]] CpuRenderResult render_cpu(const amr::Hierarchy& h, const spatial::KdTree& tree,
                                         const FrameDescription& frame,
                                         const CpuRenderOptions& options = {});
// The same for a frame already resolved against `h` (resolving can read every grid to find a
// field range, so a caller that needs the ResolvedFrame itself passes it on rather than resolve
// twice).
[[nodiscard]] CpuRenderResult render_cpu(const amr::Hierarchy& h, const spatial::KdTree& tree,
                                         const ResolvedFrame& rf,
                                         const CpuRenderOptions& options = {});

} // namespace amrvr::render
