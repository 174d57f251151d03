#include "vk/slice_renderer.hpp"

#include "core/error.hpp"
#include "core/half.hpp"
#include "render/camera.hpp"
#include "render/preintegration.hpp"
#include "render/stagnation.hpp"
#include "vk/compute.hpp"
#include "vk/raii.hpp"
#include "vk/residency.hpp"
#include "vk/resources.hpp"

#include <glm/gtc/matrix_transform.hpp>

#include "amrvr/spirv/slice_frag.h"
#include "amrvr/spirv/slice_frag_amrvr_nonuniform.h"
#include "amrvr/spirv/slice_geometry_comp.h"
#include "amrvr/spirv/slice_vert.h"
#include "shared.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <optional>
#include <span>
#include <stdexcept>
#include <tuple>
#include <utility>
#include <vector>

namespace amrvr::vk {

namespace sh = amrvr::shader;
using Clock = std::chrono::steady_clock;

namespace {

::vk::Format vk_format(TargetFormat f) {
  switch (f) {
  case TargetFormat::Rgba16f:
    return ::vk::Format::eR16G16B16A16Sfloat;
  case TargetFormat::Rgba8:
    return ::vk::Format::eR8G8B8A8Unorm;
  case TargetFormat::Rgba32f:
    return ::vk::Format::eR32G32B32A32Sfloat;
  }
  return ::vk::Format::eR16G16B16A16Sfloat;
}

constexpr std::uint32_t kDefaultDrawGroup = 8;

std::uint32_t texel_bytes(TargetFormat f) {
  switch (f) {
  case TargetFormat::Rgba16f:
    return 8;
  case TargetFormat::Rgba8:
    return 4;
  case TargetFormat::Rgba32f:
    return 16;
  }
  return 8;
}

void put(float (&dst)[4], const render::Vec3& v, double w) {
  dst[0] = static_cast<float>(v[0]);
  dst[1] = static_cast<float>(v[1]);
  dst[2] = static_cast<float>(v[2]);
  dst[3] = static_cast<float>(w);
}

void put_int(std::int32_t (&dst)[4], const amr::IntVect& v) {
  dst[0] = v[0];
  dst[1] = v[1];
  dst[2] = v[2];
  dst[3] = 0;
}

// Corner c of the box [lo, hi]: bit a of c picks hi on axis a.
render::Vec3 corner(const render::Vec3& lo, const render::Vec3& hi, int c) {
  return {(c & 1) != 0 ? hi[0] : lo[0], (c & 2) != 0 ? hi[1] : lo[1], (c & 4) != 0 ? hi[2] : lo[2]};
}

::vk::raii::ShaderModule make_module(const ContextImpl& c, std::span<const std::uint32_t> spirv) {
  return ::vk::raii::ShaderModule(
      c.device, ::vk::ShaderModuleCreateInfo{{}, spirv.size_bytes(), spirv.data()});
}

} // namespace

// Outside the anonymous namespace: Impl, which has linkage, holds one (-Wsubobject-linkage where a
// unity build includes this file).
namespace slice_detail {

// A 2D colour attachment that can be copied out.
struct RenderTarget {
  RenderTarget(Context& ctx, TargetFormat fmt, std::uint32_t w, std::uint32_t h)
      : ctx_(&ctx.impl()), format(fmt), width(w), height(h) {
    const ::vk::ImageCreateInfo ci{{},
                                   ::vk::ImageType::e2D,
                                   vk_format(fmt),
                                   ::vk::Extent3D{w, h, 1},
                                   1,
                                   1,
                                   ::vk::SampleCountFlagBits::e1,
                                   ::vk::ImageTiling::eOptimal,
                                   ::vk::ImageUsageFlagBits::eColorAttachment |
                                       ::vk::ImageUsageFlagBits::eTransferSrc,
                                   ::vk::SharingMode::eExclusive,
                                   {},
                                   ::vk::ImageLayout::eUndefined};
    image = ::vk::raii::Image(ctx_->device, ci);
    allocation = ctx_->memory->allocate(image.getMemoryRequirements(), MemoryUsage::GpuOnly,
                                        ResourceKind::Optimal, "slice render target");
    image.bindMemory(allocation.memory(), allocation.offset);
    view = ::vk::raii::ImageView(
        ctx_->device, ::vk::ImageViewCreateInfo{{},
                                                *image,
                                                ::vk::ImageViewType::e2D,
                                                vk_format(fmt),
                                                {},
                                                {::vk::ImageAspectFlagBits::eColor, 0, 1, 0, 1}});
    ctx_->set_debug_name(*image, "slice render target");
  }
  ~RenderTarget() {
    view.clear();
    image.clear();
    if (allocation) ctx_->memory->free(allocation);
  }
  RenderTarget(const RenderTarget&) = delete;
  RenderTarget& operator=(const RenderTarget&) = delete;

  ContextImpl* ctx_;
  TargetFormat format;
  std::uint32_t width, height;
  ::vk::raii::Image image{nullptr};
  Allocation allocation;
  ::vk::raii::ImageView view{nullptr};
};

} // namespace slice_detail

using slice_detail::RenderTarget;

namespace {

// Patches per draw group: one multi-draw indirect and one descriptor set draw up to this many
// patches, each draw's firstInstance selecting its grid image in the set's array. Per-draw
// descriptor and push-constant changes cost a CPU device like lavapipe a large share of a frame
// of many patches (`bench render --draw-group` measures it); within a multi-draw nothing changes.
// The array must fit the fragment stage's limits next to its other resources (uniform, storage
// buffer, TF, colour attachment). Without multiDrawIndirect or drawIndirectFirstInstance: one patch
// per group.
std::uint32_t draw_group_size(const ContextImpl& ci, std::uint32_t asked) {
  const auto features = ci.physical.getFeatures();
  const auto& lim = ci.physical.getProperties().limits;
  if (!features.multiDrawIndirect || !features.drawIndirectFirstInstance) return 1;
  const std::uint32_t fits =
      std::min({lim.maxPerStageDescriptorSampledImages - 1, lim.maxDescriptorSetSampledImages - 1,
                lim.maxPerStageResources - 4, lim.maxDrawIndirectCount});
  const std::uint32_t want = asked == 0 ? kDefaultDrawGroup : asked;
  return std::max<std::uint32_t>(1, std::min(want, fits));
}

// True when the box [lo, hi] (relative to the frame's reference point, like `eye_rel`) projects
// onto no pixel centre of the image. Fragments exist only at pixel centres inside a patch's
// polygons, which lie inside its enlarged box, so such a patch draws nothing and is skipped
// before its grid is even uploaded: on deep hierarchies most fine patches are far smaller than a
// pixel. A box reaching the eye plane is never skipped. `slack_px` covers the rounding of the
// GPU's projection against this one.
bool covers_no_pixel_centre(const render::CameraFrame& cam, bool ortho, int width, int height,
                            const render::Vec3& eye_rel, const render::Vec3& lo,
                            const render::Vec3& hi) {
  constexpr double slack_px = 1e-3;
  double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin, ymin = xmin, ymax = -xmin;
  const render::Vec3& f = cam.forward();
  for (int c = 0; c < 8; ++c) {
    const render::Vec3 q = corner(lo, hi, c) - eye_rel;
    double z = 1.0;
    if (!ortho) {
      z = glm::dot(q, f);
      if (!(z > 0.0)) return false;
    }
    const double nx = glm::dot(q, cam.right()) / (z * cam.half_w());
    const double ny = glm::dot(q, cam.true_up()) / (z * cam.half_h());
    const double px = (nx + 1.0) * 0.5 * width, py = (1.0 - ny) * 0.5 * height;
    xmin = std::min(xmin, px);
    xmax = std::max(xmax, px);
    ymin = std::min(ymin, py);
    ymax = std::max(ymax, py);
  }
  // Pixel centres i + 0.5, i in [0, width).
  const double ix0 = std::max(0.0, std::ceil(xmin - slack_px - 0.5));
  const double ix1 = std::min(width - 1.0, std::floor(xmax + slack_px - 0.5));
  const double iy0 = std::max(0.0, std::ceil(ymin - slack_px - 0.5));
  const double iy1 = std::min(height - 1.0, std::floor(ymax + slack_px - 0.5));
  return ix0 > ix1 || iy0 > iy1;
}

// Near and far distances along the view from the domain's corners (no depth buffer: they only
// bound clipping).
std::pair<double, double> depth_range(const amr::Hierarchy& h, const render::CameraFrame& cam,
                                      const render::Vec3& f, bool ortho) {
  const render::Vec3 lo = h.prob_lo, hi = h.prob_hi;
  double dmin = std::numeric_limits<double>::infinity(), dmax = -dmin;
  const render::Vec3 o = cam.origin();
  for (int c = 0; c < 8; ++c) {
    const double d = glm::dot(corner(lo, hi, c) - o, f);
    dmin = std::min(dmin, d);
    dmax = std::max(dmax, d);
  }
  const double extent = std::max(dmax - dmin, 1e-30);
  if (ortho) return {dmin - 0.01 * extent, dmax + 0.01 * extent};
  const double far_d = std::max(dmax, 0.0) + 0.01 * extent + 1e-30;
  return {far_d * 1e-6, far_d};
}

// The frame's view in coordinates relative to the slice planes' reference point (float32 keeps
// its precision there): what the uniforms, the patch records and the geometry push share.
struct FrameView {
  FrameView(const amr::Hierarchy& h, int fine_level, const render::ResolvedFrame& frame);

  render::CameraFrame cam;
  bool ortho;
  int width, height;
  int fine;                // the tree's finest level
  render::Vec3 centre{};   // the planes' reference point, in world coordinates
  render::Vec3 f{};        // the planes' normal
  double fine_delta = 0.0; // the finest level's plane spacing
  render::Vec3 fine_dx{}, fine_origin{}, eye_rel{};
  double ulp_margin = 0.0; // 16 float32 ulps of the largest coordinate the shaders handle
  double near_d = 0.0, far_d = 0.0;
};

FrameView::FrameView(const amr::Hierarchy& h, int fine_level, const render::ResolvedFrame& frame)
    : cam(*frame.desc.camera, frame.desc.width, frame.desc.height),
      ortho(frame.desc.camera->projection == render::Projection::Orthographic),
      width(frame.desc.width), height(frame.desc.height), fine(fine_level) {
  const render::SlicePlanes planes = render::slice_planes(h, cam, frame.desc.samples_per_cell);
  AMRVR_ASSERT(fine <= frame.max_level && fine < static_cast<int>(planes.spacing.size()));
  centre = planes.reference_point;
  f = planes.normal;
  fine_delta = planes.spacing[static_cast<std::size_t>(fine)];
  fine_dx = h.cell_size(fine);
  fine_origin = h.prob_lo - centre;
  eye_rel = cam.origin() - centre;
  // The domain and the eye bound the coordinates the shaders handle.
  ulp_margin = 16.0 * std::ldexp(1.0, -23) *
               std::max({h.prob_hi[0] - h.prob_lo[0], h.prob_hi[1] - h.prob_lo[1],
                         h.prob_hi[2] - h.prob_lo[2], std::sqrt(glm::dot(eye_rel, eye_rel))});
  std::tie(near_d, far_d) = depth_range(h, cam, f, ortho);
}

// Whether the TF maps log10 of the field.
bool log_scale(const render::TransferFunction* tf) {
  return tf != nullptr && tf->scale() == render::TfScale::Log;
}

// The frame's uniforms (sh::SliceFrame): clip transform, view, finest grid and the TF's range;
// `tf` is null for a raw-field frame.
sh::SliceFrame frame_uniforms(const FrameView& v, bool cull_subpixel, double reference_length,
                              const render::TransferFunction* tf) {
  sh::SliceFrame fr{};
  const render::Mat4 clip = glm::translate(v.cam.world_to_clip(v.near_d, v.far_d), v.centre);
  // Constant NDC depth 0.5: with no depth buffer, depth only decides clipping, and a far plane
  // at 1 - near/w from 1 would clip distant slices by rounding. The compute shader already
  // clipped every polygon to the frustum (near plane included), so nothing is clipped here.
  render::Mat4 flat = clip;
  for (int col = 0; col < 4; ++col)
    flat[col][2] = 0.5 * clip[col][3];
  for (int col = 0; col < 4; ++col)
    for (int row = 0; row < 4; ++row)
      fr.clip[col * 4 + row] = static_cast<float>(flat[col][row]);
  put(fr.origin, v.eye_rel, v.ortho ? 1.0 : 0.0);
  put(fr.forward, v.f, v.fine_delta);
  put(fr.right, v.cam.right(), v.cam.half_w());
  put(fr.up, v.cam.true_up(), v.cam.half_h());
  put(fr.fine_origin, v.fine_origin, 0.0);
  put(fr.fine_inv_dx, render::Vec3{1.0 / v.fine_dx[0], 1.0 / v.fine_dx[1], 1.0 / v.fine_dx[2]},
      cull_subpixel ? 1.0 : 0.0);
  fr.target[0] = static_cast<float>(v.width);
  fr.target[1] = static_cast<float>(v.height);
  fr.target[2] = static_cast<float>(reference_length);
  fr.target[3] = tf != nullptr ? static_cast<float>(tf->entries()) : 1.0F;
  if (tf != nullptr) {
    const bool tf_log = log_scale(tf);
    const double lmin = tf_log ? std::log10(tf->vmin()) : tf->vmin();
    const double lmax = tf_log ? std::log10(tf->vmax()) : tf->vmax();
    fr.tf_range[0] = static_cast<float>(lmin);
    fr.tf_range[1] = static_cast<float>(lmax);
    fr.tf_range[2] = static_cast<float>(tf->vmin());
    fr.tf_range[3] = static_cast<float>(tf->vmax());
  }
  return fr;
}

// The shader's mode: the coverage debug, else the frame's render mode.
sh::uint slice_mode(bool coverage, render::RenderMode mode) {
  return coverage                               ? sh::kSliceModeCoverage
         : mode == render::RenderMode::Dvr      ? sh::kSliceModeDvr
         : mode == render::RenderMode::Emission ? sh::kSliceModeEmission
                                                : sh::kSliceModeMip;
}

// Cells shared by neighbouring pieces of a split grid. A fragment's plane point lies in its
// piece's own part, but it samples at the midpoints of its segment's pieces, up to half a plane
// gap along the ray away: less than a cell per axis at 1 sample per cell for rays within 60° of
// the view direction. Linear sampling reaches one cell beyond that point, and the cell walk of
// segments Cells as far as the segment goes; so 2 cells keep a split grid's image the unsplit
// one there (1 was enough while samples lay on the plane).
constexpr int kSplitOverlap = 2;

// What each segments setting needs of a frame; DataError naming the setting otherwise.
void check_segments(SliceSegments s, const render::FrameDescription& desc) {
  if (s == SliceSegments::Cells && desc.sampling != render::Sampling::Nearest)
    throw DataError("segments cells integrates nearest sampling cell by cell; with " +
                    std::string(render::to_string(desc.sampling)) +
                    " sampling use segments exact or classic");
  if (s == SliceSegments::Preintegrated && desc.sampling != render::Sampling::Linear)
    throw DataError("segments preintegrated integrates linear sampling between a segment's ends; "
                    "with " +
                    std::string(render::to_string(desc.sampling)) +
                    " sampling use segments exact or cells");
  if (s == SliceSegments::Preintegrated && desc.mode == render::RenderMode::Mip)
    throw DataError("segments preintegrated integrates dvr and emission; mip takes the largest "
                    "sample, use segments exact");
}

// The shader's segments constant: render::SliceSegments in its order.
sh::uint segments_constant(SliceSegments s) {
  static_assert(sh::kSliceSegmentsExact == static_cast<sh::uint>(SliceSegments::Exact) &&
                sh::kSliceSegmentsClassic == static_cast<sh::uint>(SliceSegments::Classic) &&
                sh::kSliceSegmentsCells == static_cast<sh::uint>(SliceSegments::Cells) &&
                sh::kSliceSegmentsPreintegrated ==
                    static_cast<sh::uint>(SliceSegments::Preintegrated));
  return static_cast<sh::uint>(s);
}

// A box in the frame's coordinates (world, relative to the planes' reference point).
struct WorldBox {
  render::Vec3 lo{}, hi{};
};

// The finest-level index box `fine_box` in the frame's coordinates.
WorldBox world_box(const FrameView& v, const amr::Box& fine_box) {
  WorldBox b;
  for (int a = 0; a < 3; ++a) {
    const auto ua = static_cast<std::size_t>(a);
    b.lo[ua] = v.fine_origin[ua] + fine_box.lo[ua] * v.fine_dx[ua];
    b.hi[ua] = v.fine_origin[ua] + (fine_box.hi[ua] + 1) * v.fine_dx[ua];
  }
  return b;
}

// The pixel footprint at a box's far side, for the polygon margins.
double pixel_at_far_side(const FrameView& v, const WorldBox& b) {
  double far_dist = 0.0;
  for (int c = 0; c < 8; ++c)
    far_dist = std::max(far_dist, std::abs(glm::dot(corner(b.lo, b.hi, c) - v.eye_rel, v.f)));
  return v.ortho ? 2.0 * v.cam.half_h() / v.height : 2.0 * far_dist * v.cam.half_h() / v.height;
}

// A patch as this frame draws it.
struct PlacedPatch {
  const spatial::Patch* patch;
  const amr::Grid* grid;
  int step;           // its level's refinement ratio to the finest level
  render::Vec3 dx;    // its level's cell size
  WorldBox box;       // the whole patch
  double cell_margin; // the least margin its polygons get
};

PlacedPatch place_patch(const FrameView& v, const amr::Hierarchy& h, const spatial::Patch& patch,
                        const amr::Grid& grid) {
  const int level = patch.grid.level;
  PlacedPatch p{&patch, &grid, h.ratio_between(level, v.fine), h.cell_size(level), {}, 0.0};
  // The whole patch: ray segments are clipped to it and cut at the planes it owns, whichever
  // piece of a split grid draws the sample, so a split grid draws exactly the unsplit image.
  p.box = world_box(v, patch.fine_box);
  p.cell_margin = std::max(0.01 * std::min({p.dx[0], p.dx[1], p.dx[2]}), v.ulp_margin);
  return p;
}

// True when the patch, grown by the least margin any of its pieces' polygons get, covers no
// pixel centre: it draws nothing and its grid need not be uploaded.
bool covers_no_pixel(const FrameView& v, const PlacedPatch& p) {
  const double pm = std::max(p.cell_margin, 0.05 * pixel_at_far_side(v, p.box));
  const render::Vec3 clo{p.box.lo[0] - pm, p.box.lo[1] - pm, p.box.lo[2] - pm};
  const render::Vec3 chi{p.box.hi[0] + pm, p.box.hi[1] + pm, p.box.hi[2] + pm};
  return covers_no_pixel_centre(v.cam, v.ortho, v.width, v.height, v.eye_rel, clo, chi);
}

// The part of a patch one resident piece of its grid draws.
struct DrawnPiece {
  amr::Box box; // patch ∩ piece.owned, level index space
  const ResidentPiece* piece;
  render::Vec3 key;
};

// A split grid's pieces (their owned boxes tile the grid, so patch ∩ owned tile the patch)
// back to front: lexicographically by (z, y, x) slab, farthest first, the kd-tree order of
// the pieces' regular grid.
std::vector<DrawnPiece> pieces_back_to_front(const FrameView& v, const PlacedPatch& p,
                                             const std::vector<ResidentPiece>& pieces) {
  std::vector<DrawnPiece> drawn;
  for (const ResidentPiece& rp : pieces) {
    const amr::Box b = p.patch->box.intersect(rp.piece.owned);
    if (b.empty()) continue;
    const WorldBox wb = world_box(v, b.refine(p.step));
    render::Vec3 key{};
    for (std::size_t a = 0; a < 3; ++a) {
      if (v.ortho)
        key[a] = v.f[a] * (v.f[a] >= 0 ? wb.lo[a] : wb.hi[a]);
      else
        key[a] = std::max({0.0, wb.lo[a] - v.eye_rel[a], v.eye_rel[a] - wb.hi[a]});
    }
    drawn.push_back({b, &rp, key});
  }
  if (drawn.size() > 1)
    std::stable_sort(drawn.begin(), drawn.end(), [](const DrawnPiece& a, const DrawnPiece& b) {
      if (a.key[2] != b.key[2]) return a.key[2] > b.key[2];
      if (a.key[1] != b.key[1]) return a.key[1] > b.key[1];
      return a.key[0] > b.key[0];
    });
  return drawn;
}

// A piece's record for the shaders and how many planes cross it.
struct PieceRecord {
  sh::SlicePatch patch{};
  std::uint32_t planes = 0;
};

// Index corner `v` + `add` as doubles (an upper corner is one past its last cell).
render::Vec3 to_vec3(const amr::IntVect& v, int add) {
  return {double(v[0] + add), double(v[1] + add), double(v[2] + add)};
}

// The sh::SlicePatch of one drawn piece, its planes taking slots from `first_slot` on.
PieceRecord piece_record(const FrameView& v, const PlacedPatch& p, const DrawnPiece& dp,
                         std::uint32_t first_slot) {
  const amr::Box dfine = dp.box.refine(p.step);
  const WorldBox wb = world_box(v, dfine);
  const render::Vec3 &wlo = wb.lo, &whi = wb.hi;
  // Polygons grow by a margin larger than any rasterization or float error (a twentieth of a
  // pixel's footprint at the patch's far side, ~13 units of the usual 8-bit subpixel grid; at
  // least 16 float32 ulps of the frame's coordinates and a hundredth of a cell), so every pixel
  // centre the patch owns is covered; slice.frag throws away what it does not own. More margin
  // is overdraw: every extra fragment is discarded (a tenth of a cell here measurably raised a
  // `bubble` frame's fragment count on lavapipe).
  const double pixel = pixel_at_far_side(v, wb);
  // Near the eye, vertices close to w = 0 would leave the rasterizer's guard band: the margin
  // never brings the box closer to the eye than half its distance.
  double eye_gap = 0.0;
  for (int a = 0; a < 3; ++a) {
    const auto ua = static_cast<std::size_t>(a);
    eye_gap = std::max({eye_gap, wlo[ua] - v.eye_rel[ua], v.eye_rel[ua] - whi[ua]});
  }
  double margin = std::max(p.cell_margin, 0.05 * pixel);
  if (!v.ortho) margin = std::max(p.cell_margin, std::min(margin, 0.5 * eye_gap));
  const render::Vec3 glo{wlo[0] - margin, wlo[1] - margin, wlo[2] - margin};
  const render::Vec3 ghi{whi[0] + margin, whi[1] + margin, whi[2] + margin};
  double dmin = std::numeric_limits<double>::infinity(), dmax = -dmin;
  for (int c = 0; c < 8; ++c) {
    const render::Vec3 q = corner(glo, ghi, c);
    dmin = std::min(dmin, glm::dot(q, v.f));
    dmax = std::max(dmax, glm::dot(q, v.f));
  }
  const double delta_level = v.fine_delta * p.step;
  const double k_lo = std::ceil(dmin / delta_level), k_hi = std::floor(dmax / delta_level);
  PieceRecord r;
  r.planes = static_cast<std::uint32_t>(std::max(0.0, k_hi - k_lo + 1.0));
  sh::SlicePatch& sp = r.patch;
  put(sp.geom_lo, glo, 0.0);
  put(sp.geom_hi, ghi, 0.0);
  put(sp.world_lo, p.box.lo, 0.0);
  put(sp.world_hi, p.box.hi, 0.0);
  put(sp.own_lo, to_vec3(dfine.lo, 0), 0.0);
  put(sp.own_hi, to_vec3(dfine.hi, 1), 0.0);
  put(sp.seg_lo, to_vec3(p.patch->fine_box.lo, 0), 0.0);
  put(sp.seg_hi, to_vec3(p.patch->fine_box.hi, 1), 0.0);
  put(sp.level_inv_dx, render::Vec3{1.0 / p.dx[0], 1.0 / p.dx[1], 1.0 / p.dx[2]}, 0.0);
  // Nearest clamps into the patch as unsplit, within the piece's stored cells; linear clamps to
  // the grid's values (its ghost layer included: a point inside the grid never reaches that
  // clamp), within them too (an unsplit grid stores all of them). The overlap (kSplitOverlap)
  // holds every cell that a fragment of the piece's own part reads; a sample that strays further
  // takes the piece's edge cell instead of reading beyond its image.
  const amr::Box near_box = p.patch->box.intersect(dp.piece->piece.stored);
  const amr::Box linear_box = dp.piece->values.intersect(dp.piece->piece.stored);
  put_int(sp.patch_lo, near_box.lo);
  put_int(sp.patch_hi, near_box.hi);
  put_int(sp.grid_lo, linear_box.lo);
  put_int(sp.grid_hi, linear_box.hi);
  put_int(sp.stored_lo, dp.piece->piece.stored.lo);
  sp.planes[0] = static_cast<std::int32_t>(k_lo) * p.step;
  sp.planes[1] = static_cast<std::int32_t>(r.planes);
  sp.planes[2] = static_cast<std::int32_t>(first_slot);
  sp.planes[3] = p.step;
  return r;
}

// One pass's patch records: the pieces one submission draws, back to front, with their grid
// images and the plane slots their geometry takes (each piece's planes, then its cover quad).
struct PassRecords {
  std::vector<sh::SlicePatch> patches;
  std::vector<const Image3D*> images;
  std::uint32_t slots = 0;

  void add(const PieceRecord& r, const Image3D& image) {
    // The planes, then the cover quad (slice.frag draws plane-less crossings on it).
    slots += r.planes + sh::kSliceCoverSlots;
    patches.push_back(r.patch);
    images.push_back(&image);
  }
};

// What every pass of a frame draws with.
struct FrameResources {
  const FrameView& view;
  const render::ResolvedFrame& frame;
  Buffer& frame_buf; // the frame's uniforms
  RenderTarget& target;
  Buffer& readback;
  const Image3D& tf; // the TF table, or the empty one
  ::vk::Pipeline pipe;
};

// A pass's buffers, grown to what its records need.
struct PassBuffers {
  Buffer& patches;
  Buffer& vertices;
  Buffer& indices;
  Buffer& draws;
};

// The geometry shader's push constants: the view and the frustum it clips polygons to.
sh::SliceGeometryPush geometry_push(const FrameView& v, std::size_t n_patches, std::uint32_t slots,
                                    std::uint32_t group) {
  sh::SliceGeometryPush gp{};
  const render::Vec3& f = v.f;
  const render::Vec3& eye_rel = v.eye_rel;
  const render::CameraFrame& cam = v.cam;
  put(gp.forward, f, v.fine_delta);
  gp.patch_count = static_cast<std::uint32_t>(n_patches);
  put(gp.eye, eye_rel, v.ortho ? 1.0 : 0.0);
  // Frustum widened by 4 pixels on every side.
  const double mw = 1.0 + 8.0 / v.width, mh = 1.0 + 8.0 / v.height;
  const render::Vec3 r = cam.right(), u = cam.true_up();
  std::vector<std::pair<render::Vec3, double>> clips;
  if (!v.ortho) {
    for (const auto& nrm : {r + (mw * cam.half_w()) * f, (mw * cam.half_w()) * f - r,
                            u + (mh * cam.half_h()) * f, (mh * cam.half_h()) * f - u})
      clips.emplace_back(nrm, -glm::dot(eye_rel, nrm));
    clips.emplace_back(f, -glm::dot(eye_rel, f) - 2.0 * v.near_d);
  } else {
    clips.emplace_back(r, -glm::dot(eye_rel, r) + mw * cam.half_w());
    clips.emplace_back(-1.0 * r, glm::dot(eye_rel, r) + mw * cam.half_w());
    clips.emplace_back(u, -glm::dot(eye_rel, u) + mh * cam.half_h());
    clips.emplace_back(-1.0 * u, glm::dot(eye_rel, u) + mh * cam.half_h());
  }
  for (std::size_t i = 0; i < clips.size(); ++i)
    put(gp.clip[i], clips[i].first, clips[i].second);
  gp.clip_count = static_cast<std::uint32_t>(clips.size());
  gp.group = group;
  gp.slot_count = slots;
  return gp;
}

// The target ready to draw on: cleared by the first pass; a later pass blends onto what the
// earlier ones drew (their submissions have finished).
void record_target_ready(::vk::CommandBuffer cmd, ::vk::Image image, bool first_pass) {
  if (first_pass)
    transition(cmd, image, ::vk::ImageLayout::eUndefined,
               ::vk::ImageLayout::eColorAttachmentOptimal, ::vk::PipelineStageFlagBits2::eTopOfPipe,
               {}, ::vk::PipelineStageFlagBits2::eColorAttachmentOutput,
               ::vk::AccessFlagBits2::eColorAttachmentWrite |
                   ::vk::AccessFlagBits2::eColorAttachmentRead);
  else
    transition(cmd, image, ::vk::ImageLayout::eColorAttachmentOptimal,
               ::vk::ImageLayout::eColorAttachmentOptimal,
               ::vk::PipelineStageFlagBits2::eColorAttachmentOutput,
               ::vk::AccessFlagBits2::eColorAttachmentWrite,
               ::vk::PipelineStageFlagBits2::eColorAttachmentOutput,
               ::vk::AccessFlagBits2::eColorAttachmentWrite |
                   ::vk::AccessFlagBits2::eColorAttachmentRead);
}

// The finished target copied into the readback buffer, visible to the host.
void record_readback(::vk::CommandBuffer cmd, const RenderTarget& target, const Buffer& readback) {
  transition(cmd, *target.image, ::vk::ImageLayout::eColorAttachmentOptimal,
             ::vk::ImageLayout::eTransferSrcOptimal,
             ::vk::PipelineStageFlagBits2::eColorAttachmentOutput,
             ::vk::AccessFlagBits2::eColorAttachmentWrite, ::vk::PipelineStageFlagBits2::eCopy,
             ::vk::AccessFlagBits2::eTransferRead);
  const ::vk::BufferImageCopy region{0,         0,
                                     0,         {::vk::ImageAspectFlagBits::eColor, 0, 0, 1},
                                     {0, 0, 0}, {target.width, target.height, 1}};
  cmd.copyImageToBuffer(*target.image, ::vk::ImageLayout::eTransferSrcOptimal, readback.handle(),
                        region);
  const ::vk::MemoryBarrier2 hb{
      ::vk::PipelineStageFlagBits2::eCopy, ::vk::AccessFlagBits2::eTransferWrite,
      ::vk::PipelineStageFlagBits2::eHost, ::vk::AccessFlagBits2::eHostRead};
  cmd.pipelineBarrier2(::vk::DependencyInfo{{}, hb});
}

// The read-back target as a render::Image (premultiplied RGBA as doubles).
render::Image to_image(const Buffer& readback, TargetFormat format, int width, int height) {
  render::Image out;
  out.width = width;
  out.height = height;
  const std::size_t n = std::size_t(width) * std::size_t(height) * 4;
  out.rgba.resize(n);
  const std::byte* src = readback.mapped();
  if (format == TargetFormat::Rgba32f) {
    std::vector<float> v(n);
    std::memcpy(v.data(), src, n * 4);
    for (std::size_t i = 0; i < n; ++i)
      out.rgba[i] = v[i];
  } else if (format == TargetFormat::Rgba16f) {
    std::vector<std::uint16_t> v(n);
    std::memcpy(v.data(), src, n * 2);
    for (std::size_t i = 0; i < n; ++i)
      out.rgba[i] = half_to_float(v[i]);
  } else {
    for (std::size_t i = 0; i < n; ++i)
      out.rgba[i] = static_cast<double>(std::to_integer<unsigned>(src[i])) / 255.0;
  }
  return out;
}

} // namespace

struct SliceRenderer::Impl {
  Impl(Context& c, const amr::Hierarchy& hier, SliceRendererOptions o)
      : ctx(c), hp(&hier), opt(o),
        geometry(c, ComputePipelineDesc{
                        .spirv = amrvr_spv_slice_geometry_comp,
                        .bindings = {BindingType::StorageBuffer, BindingType::StorageBuffer,
                                     BindingType::StorageBuffer, BindingType::StorageBuffer,
                                     BindingType::StorageBuffer},
                        .push_constant_bytes = sizeof(sh::SliceGeometryPush),
                        .name = "slice_geometry"}) {
    static_assert(sh::kSliceGeomPatchBinding == 0 && sh::kSliceGeomVertexBinding == 1 &&
                  sh::kSliceGeomDrawBinding == 2 && sh::kSliceGeomIndexBinding == 3 &&
                  sh::kSliceGeomFrameBinding == 4);
    static_assert(sh::kSliceDrawWords * 4 == sizeof(VkDrawIndexedIndirectCommand));
    auto& ci = ctx.impl();
    sampler = ci.make_texel_fetch_sampler("slice sampler");
    group = draw_group_size(ci, opt.draw_group);
    using SS = ::vk::ShaderStageFlagBits;
    const std::array<::vk::DescriptorSetLayoutBinding, 6> b{
        ::vk::DescriptorSetLayoutBinding{sh::kSliceFrameBinding,
                                         ::vk::DescriptorType::eUniformBuffer, 1,
                                         SS::eVertex | SS::eFragment},
        ::vk::DescriptorSetLayoutBinding{sh::kSlicePatchBinding,
                                         ::vk::DescriptorType::eStorageBuffer, 1, SS::eVertex},
        ::vk::DescriptorSetLayoutBinding{sh::kSliceVertexBinding,
                                         ::vk::DescriptorType::eStorageBuffer, 1, SS::eVertex},
        ::vk::DescriptorSetLayoutBinding{
            sh::kSliceTfBinding, ::vk::DescriptorType::eCombinedImageSampler, 1, SS::eFragment},
        ::vk::DescriptorSetLayoutBinding{sh::kSliceVolumeBinding,
                                         ::vk::DescriptorType::eSampledImage, group, SS::eFragment},
        ::vk::DescriptorSetLayoutBinding{sh::kSliceVolumeSamplerBinding,
                                         ::vk::DescriptorType::eSampler, 1, SS::eFragment,
                                         &*sampler}};
    set_layout =
        ::vk::raii::DescriptorSetLayout(ci.device, ::vk::DescriptorSetLayoutCreateInfo{{}, b});
    const ::vk::PushConstantRange range{SS::eVertex, 0, sizeof(sh::SliceDrawPush)};
    layout = ::vk::raii::PipelineLayout(ci.device,
                                        ::vk::PipelineLayoutCreateInfo{{}, *set_layout, range});
    vert = make_module(ci, amrvr_spv_slice_vert);
    // The nonuniformEXT build where the device can index image arrays non-uniformly (the context
    // enables the feature whenever it is present): correct even if a subgroup mixes draws.
    const bool nonuniform =
        ci.physical
            .getFeatures2<::vk::PhysicalDeviceFeatures2, ::vk::PhysicalDeviceVulkan12Features>()
            .get<::vk::PhysicalDeviceVulkan12Features>()
            .shaderSampledImageArrayNonUniformIndexing == VK_TRUE;
    frag = nonuniform ? make_module(ci, amrvr_spv_slice_frag_amrvr_nonuniform)
                      : make_module(ci, amrvr_spv_slice_frag);
    // An empty transfer function table for raw-field frames (the binding must hold an image).
    dummy_tf = Image3D(
        ctx,
        Image3DDesc{.width = 1, .format = ::vk::Format::eR32G32B32A32Sfloat, .name = "empty tf"});
    StagingUploader up(ctx, 1U << 16U);
    const std::array<float, 4> zero{0, 0, 0, 0};
    up.upload(dummy_tf, std::as_bytes(std::span(zero)));
    up.flush();
    if (opt.count_fragments && ci.physical.getFeatures().pipelineStatisticsQuery) {
      fragment_query = ::vk::raii::QueryPool(
          ci.device, ::vk::QueryPoolCreateInfo{
                         {},
                         ::vk::QueryType::ePipelineStatistics,
                         1,
                         ::vk::QueryPipelineStatisticFlagBits::eFragmentShaderInvocations});
    }
  }

  // What a frame's pipeline is specialized on; pipelines are made once per key and kept.
  struct PipelineKey {
    TargetFormat target = TargetFormat::Rgba16f;
    sh::uint mode = sh::kSliceModeDvr;
    render::Sampling sampling = render::Sampling::Nearest;
    bool has_tf = false;
    bool tf_log = false;
    auto operator<=>(const PipelineKey&) const = default;
  };

  ::vk::Pipeline pipeline(const PipelineKey& key) {
    const auto [target_format, mode, sampling, has_tf, tf_log] = key;
    auto it = pipelines.find(key);
    if (it != pipelines.end()) return **it->second;
    auto& ci = ctx.impl();
    static_assert(sh::kSliceSpecMode == 0 && sh::kSliceSpecSampling == 1 &&
                  sh::kSliceSpecHasTf == 2 && sh::kSliceSpecTfLog == 3 &&
                  sh::kSliceSpecSegments == 4 && sh::kSliceSpecGroup == 5);
    const std::array<std::uint32_t, 6> spec_values{mode,
                                                   sampling == render::Sampling::Linear ? 1U : 0U,
                                                   has_tf ? 1U : 0U,
                                                   tf_log ? 1U : 0U,
                                                   segments_constant(opt.segments),
                                                   group};
    std::array<::vk::SpecializationMapEntry, 6> entries;
    for (std::uint32_t i = 0; i < 6; ++i)
      entries[i] = ::vk::SpecializationMapEntry(i, i * 4U, 4);
    const ::vk::SpecializationInfo spec(6, entries.data(), sizeof spec_values, spec_values.data());
    const std::array<::vk::PipelineShaderStageCreateInfo, 2> stages{
        ::vk::PipelineShaderStageCreateInfo{{}, ::vk::ShaderStageFlagBits::eVertex, *vert, "main"},
        ::vk::PipelineShaderStageCreateInfo{
            {}, ::vk::ShaderStageFlagBits::eFragment, *frag, "main", &spec}};
    const ::vk::PipelineVertexInputStateCreateInfo vertex_input{};
    // Slice polygons are triangle strips separated by restart indices (slice_geometry.comp).
    const ::vk::PipelineInputAssemblyStateCreateInfo assembly{
        {}, ::vk::PrimitiveTopology::eTriangleStrip, VK_TRUE};
    const ::vk::PipelineViewportStateCreateInfo viewport{{}, 1, nullptr, 1, nullptr};
    ::vk::PipelineRasterizationStateCreateInfo raster{};
    raster.setPolygonMode(::vk::PolygonMode::eFill)
        .setCullMode(::vk::CullModeFlagBits::eNone)
        .setLineWidth(1.0F);
    const ::vk::PipelineMultisampleStateCreateInfo multisample{};
    ::vk::PipelineColorBlendAttachmentState blend{};
    blend.setBlendEnable(VK_TRUE).setColorWriteMask(
        ::vk::ColorComponentFlagBits::eR | ::vk::ColorComponentFlagBits::eG |
        ::vk::ColorComponentFlagBits::eB | ::vk::ColorComponentFlagBits::eA);
    using BF = ::vk::BlendFactor;
    if (mode == sh::kSliceModeDvr) { // premultiplied over, back to front
      blend.setSrcColorBlendFactor(BF::eOne).setDstColorBlendFactor(BF::eOneMinusSrcAlpha);
      blend.setSrcAlphaBlendFactor(BF::eOne).setDstAlphaBlendFactor(BF::eOneMinusSrcAlpha);
    } else if (mode == sh::kSliceModeMip) {
      blend.setColorBlendOp(::vk::BlendOp::eMax).setAlphaBlendOp(::vk::BlendOp::eMax);
      blend.setSrcColorBlendFactor(BF::eOne).setDstColorBlendFactor(BF::eOne);
      blend.setSrcAlphaBlendFactor(BF::eOne).setDstAlphaBlendFactor(BF::eOne);
    } else { // emission, coverage: additive
      blend.setSrcColorBlendFactor(BF::eOne).setDstColorBlendFactor(BF::eOne);
      blend.setSrcAlphaBlendFactor(BF::eOne).setDstAlphaBlendFactor(BF::eOne);
    }
    const ::vk::PipelineColorBlendStateCreateInfo blending{
        {}, VK_FALSE, ::vk::LogicOp::eCopy, blend};
    const std::array<::vk::DynamicState, 2> dyn{::vk::DynamicState::eViewport,
                                                ::vk::DynamicState::eScissor};
    const ::vk::PipelineDynamicStateCreateInfo dynamic{{}, dyn};
    const ::vk::Format color_format = vk_format(target_format);
    const ::vk::PipelineRenderingCreateInfo rendering{0, color_format};
    ::vk::GraphicsPipelineCreateInfo gp{{},      stages,    &vertex_input, &assembly,
                                        nullptr, &viewport, &raster,       &multisample,
                                        nullptr, &blending, &dynamic,      *layout};
    gp.setPNext(&rendering);
    auto p = std::make_unique<::vk::raii::Pipeline>(ci.device, nullptr, gp);
    const ::vk::Pipeline handle = **p;
    pipelines.emplace(key, std::move(p));
    return handle;
  }

  Context& ctx;
  const amr::Hierarchy* hp; // set_hierarchy replaces it
  [[nodiscard]] const amr::Hierarchy& h() const { return *hp; }
  SliceRendererOptions opt;
  ComputePipeline geometry;
  ::vk::raii::Sampler sampler{nullptr};
  std::uint32_t group = 1; // patches per draw group (see draw_group_size)
  ::vk::raii::DescriptorSetLayout set_layout{nullptr};
  ::vk::raii::PipelineLayout layout{nullptr};
  ::vk::raii::ShaderModule vert{nullptr};
  ::vk::raii::ShaderModule frag{nullptr};
  std::map<PipelineKey, std::unique_ptr<::vk::raii::Pipeline>> pipelines;
  Image3D dummy_tf;
  std::unique_ptr<GridResidency> residency;
  int residency_component = -1;
  // Fragment shader invocations (count_fragments, where the device has pipelineStatisticsQuery,
  // which the context enables when present).
  ::vk::raii::QueryPool fragment_query{nullptr};
  // Kept between frames.
  Buffer& ensure(Buffer& b, std::uint64_t bytes, ::vk::BufferUsageFlags usage, MemoryUsage memory,
                 const char* name) {
    if (b.size() < bytes) {
      const std::uint64_t grown = std::max(bytes, b.size() + b.size() / 2);
      b = Buffer(); // free first: the old and new buffers never both hold memory
      b = Buffer(ctx, grown, usage, memory, name);
    }
    return b;
  }
  Buffer frame_buf, patch_buf, vertex_buf, index_buf, draw_buf, readback;
  std::unique_ptr<RenderTarget> target;
  Image3D tf_image;
  std::vector<float> tf_texels;
  ::vk::raii::DescriptorPool pool{nullptr};
  std::uint32_t pool_sets = 0;

  // The grids' residency, remade when the frame shows another component or starts or stops
  // sampling linearly (only linear sampling reads ghost layers, so nearest frames upload none).
  void ensure_residency(int component, bool ghost_layers);
  // The frame's target format: as asked, or rgba32f where rgba16f is predicted to stagnate.
  TargetFormat frame_target(const spatial::KdTree& tree, const render::ResolvedFrame& frame,
                            SliceRenderStats& stats);
  // The target, remade where the frame's size or format differs.
  RenderTarget& ensure_target(TargetFormat format, std::uint32_t width, std::uint32_t height);
  // The TF table to bind (uploaded when it changed), or the empty one for a raw-field frame.
  const Image3D& bind_tf(const render::TransferFunction* tf);
  // The patch records of `order`, drawn in as many passes as the GPU memory budget needs.
  void draw_patches(const FrameResources& fr, const spatial::KdTree& tree,
                    std::span<const int> order, SliceRenderStats& stats);
  // One pass: its records' geometry and draws blended onto the target; the last also reads it back.
  void draw_pass(const FrameResources& fr, const PassRecords& pass, bool first_pass, bool last_pass,
                 SliceRenderStats& stats);
  PassBuffers pass_buffers(const PassRecords& pass);
  std::vector<::vk::DescriptorSet> descriptor_sets(const FrameResources& fr,
                                                   const PassRecords& pass, const PassBuffers& b);
  void record_geometry(::vk::CommandBuffer cmd, const FrameResources& fr, const PassRecords& pass,
                       const PassBuffers& b);
  void record_draws(::vk::CommandBuffer cmd, const FrameResources& fr, const PassRecords& pass,
                    const PassBuffers& b, const std::vector<::vk::DescriptorSet>& sets,
                    bool first_pass, SliceRenderStats& stats);
  // Draw groups for `n_patches` patches.
  [[nodiscard]] std::uint32_t group_count(std::size_t n_patches) const {
    return static_cast<std::uint32_t>((n_patches + group - 1) / group);
  }
};

SliceRenderer::SliceRenderer(Context& ctx, const amr::Hierarchy& h, SliceRendererOptions options)
    : impl_(std::make_unique<Impl>(ctx, h, options)) {}

SliceRenderer::~SliceRenderer() = default;

bool SliceRenderer::set_hierarchy(const amr::Hierarchy& h) {
  Impl& m = *impl_;
  const bool same = amr::same_structure(m.h(), h);
  m.hp = &h;
  if (!m.residency) return same;
  if (same)
    m.residency->replace_hierarchy(h);
  else
    m.residency.reset(); // its grids name the old structure's grids
  return same;
}

bool SliceRenderer::counts_fragments() const {
  return static_cast<bool>(*impl_->fragment_query);
}

render::Image SliceRenderer::render(const spatial::KdTree& tree, const render::ResolvedFrame& frame,
                                    SliceRenderStats* stats_out) {
  // Patches back to front (the CPU renderer's order).
  const auto& desc = frame.desc;
  const render::CameraFrame cam(*desc.camera, desc.width, desc.height);
  const auto order = desc.camera->projection == render::Projection::Perspective
                         ? tree.back_to_front(desc.camera->eye)
                         : tree.back_to_front_ortho(cam.forward());
  return render(tree, frame, std::span<const int>(order), stats_out);
}

void SliceRenderer::Impl::ensure_residency(int component, bool ghost_layers) {
  if (residency && residency_component == component && residency->ghost_layers() == ghost_layers)
    return;
  residency.reset();
  residency = std::make_unique<GridResidency>(
      ctx, h(), component, opt.half_volume ? VolumePrecision::Float16 : VolumePrecision::Float32,
      opt.gpu_memory_budget, kSplitOverlap, opt.max_image_dim, ghost_layers);
  residency_component = component;
}

TargetFormat SliceRenderer::Impl::frame_target(const spatial::KdTree& tree,
                                               const render::ResolvedFrame& frame,
                                               SliceRenderStats& stats) {
  // The coverage debug view counts samples additively and must keep the target it asked for.
  if (opt.coverage) return opt.target;
  const auto t_check = Clock::now();
  const render::FrameTarget t =
      render::choose_frame_target(h(), tree, frame, opt.target, opt.float16_remedy);
  stats.target_reason = t.reason;
  stats.float16_checked = t.checked;
  stats.float16_stagnates = t.prediction.stagnates;
  stats.float16_deficit = t.prediction.worst_deficit;
  if (t.checked)
    stats.seconds_float16_check = std::chrono::duration<double>(Clock::now() - t_check).count();
  return t.target;
}

RenderTarget& SliceRenderer::Impl::ensure_target(TargetFormat format, std::uint32_t width,
                                                 std::uint32_t height) {
  if (!target || target->width != width || target->height != height || target->format != format) {
    target.reset();
    target = std::make_unique<RenderTarget>(ctx, format, width, height);
  }
  return *target;
}

// The table and its pre-integration rows as an N x 3 x 1 RGBA32F image (shared.h). The rows
// cost 2N texels and a pass over the table when the TF changes, whatever the segments setting:
// nothing per frame.
const Image3D& SliceRenderer::Impl::bind_tf(const render::TransferFunction* tf) {
  if (tf == nullptr) return dummy_tf;
  const auto& table = tf->table();
  std::vector<float> texels;
  texels.reserve(table.size() * 12);
  const auto add_row = [&](const std::vector<render::Rgba>& row) {
    for (const auto& e : row)
      for (const double c : e)
        texels.push_back(static_cast<float>(c));
  };
  add_row(table);
  // The running integrals follow from the table: computed only when it changes.
  if (!std::equal(texels.begin(), texels.end(), tf_texels.begin(), tf_texels.end())) {
    const render::PreintegrationTables pre = render::preintegrate(*tf);
    add_row(pre.extinction);
    add_row(pre.emission);
    tf_image = Image3D(ctx, Image3DDesc{.width = static_cast<std::uint32_t>(table.size()),
                                        .height = 3,
                                        .format = ::vk::Format::eR32G32B32A32Sfloat,
                                        .name = "transfer function"});
    StagingUploader up(ctx, std::max<std::uint64_t>(1U << 16U, texels.size() * 4 + 256));
    up.upload(tf_image, std::as_bytes(std::span(texels)));
    up.flush();
    texels.resize(table.size() * 4);
    tf_texels = std::move(texels);
  }
  return tf_image;
}

// A frame whose grids do not fit the GPU memory budget is drawn in several passes in draw order,
// each pass's grids evictable once it has finished. Invisible patches are skipped the same way as
// the CPU renderer skips them.
void SliceRenderer::Impl::draw_patches(const FrameResources& fr, const spatial::KdTree& tree,
                                       std::span<const int> order, SliceRenderStats& stats) {
  const auto& patches = tree.patches();
  PassRecords pass;
  std::uint64_t plane_slots = 0;
  double seconds_in_passes = 0.0;
  residency->begin_frame();
  const auto t_upload = Clock::now();
  for (const int pi : order) {
    if (pi < 0 || static_cast<std::size_t>(pi) >= patches.size())
      throw DataError("slice renderer: patch order: index " + std::to_string(pi) +
                      " out of range (the tree has " + std::to_string(patches.size()) +
                      " patches)");
    const spatial::Patch& patch = patches[static_cast<std::size_t>(pi)];
    const amr::Grid& grid = h().grid(patch.grid);
    if (render::invisible_under_tf(fr.frame, grid)) {
      ++stats.patches_skipped;
      continue;
    }
    const PlacedPatch placed = place_patch(fr.view, h(), patch, grid);
    if (opt.cull_subpixel_patches && covers_no_pixel(fr.view, placed)) {
      ++stats.patches_culled;
      continue;
    }
    const std::vector<ResidentPiece>* acquired = &residency->acquire(patch.grid);
    if (residency->over_budget() && !pass.patches.empty()) {
      // This frame's grids exceed the budget: draw what is gathered, then let the next pass
      // evict those grids (least recently used first); this patch's grid stays (a hit, touched).
      residency->flush();
      const auto t_pass = Clock::now();
      draw_pass(fr, pass, stats.passes == 0, false, stats);
      seconds_in_passes += std::chrono::duration<double>(Clock::now() - t_pass).count();
      pass = PassRecords{};
      residency->begin_frame();
      acquired = &residency->acquire(patch.grid);
    }
    ++stats.patches_drawn;
    for (const DrawnPiece& dp : pieces_back_to_front(fr.view, placed, *acquired)) {
      const PieceRecord r = piece_record(fr.view, placed, dp, pass.slots);
      pass.add(r, dp.piece->image);
      plane_slots += r.planes;
      ++stats.pieces_drawn;
    }
  }
  residency->flush();
  stats.seconds_upload =
      std::chrono::duration<double>(Clock::now() - t_upload).count() - seconds_in_passes;
  stats.slices = plane_slots;
  draw_pass(fr, pass, stats.passes == 0, true, stats);
}

void SliceRenderer::Impl::draw_pass(const FrameResources& fr, const PassRecords& pass,
                                    bool first_pass, bool last_pass, SliceRenderStats& stats) {
  const PassBuffers b = pass_buffers(pass);
  const std::vector<::vk::DescriptorSet> sets = descriptor_sets(fr, pass, b);
  const auto t_gpu = Clock::now();
  submit_one_shot(
      ctx,
      [&](::vk::CommandBuffer cmd) {
        if (!pass.patches.empty()) record_geometry(cmd, fr, pass, b);
        record_draws(cmd, fr, pass, b, sets, first_pass, stats);
        if (last_pass) record_readback(cmd, fr.target, fr.readback);
      },
      "slice render");
  stats.seconds_gpu += std::chrono::duration<double>(Clock::now() - t_gpu).count();
  if (*fragment_query) {
    const auto [res, count] = fragment_query.getResult<std::uint64_t>(
        0, 1, sizeof(std::uint64_t),
        ::vk::QueryResultFlagBits::e64 | ::vk::QueryResultFlagBits::eWait);
    if (res == ::vk::Result::eSuccess) stats.fragments += count;
  }
  ++stats.passes;
}

// Kept between frames, grown when a pass needs more; the records are copied in.
PassBuffers SliceRenderer::Impl::pass_buffers(const PassRecords& pass) {
  using BU = ::vk::BufferUsageFlagBits;
  const std::size_t n_patches = pass.patches.size();
  Buffer& patches = ensure(patch_buf, std::max<std::size_t>(1, n_patches) * sizeof(sh::SlicePatch),
                           BU::eStorageBuffer, MemoryUsage::Upload, "slice patches");
  if (n_patches > 0)
    std::memcpy(patches.mapped(), pass.patches.data(), n_patches * sizeof(sh::SlicePatch));
  Buffer& vertices =
      ensure(vertex_buf, std::max<std::uint64_t>(1, pass.slots) * sh::kSliceCornersPerPlane * 16,
             BU::eStorageBuffer, MemoryUsage::GpuOnly, "slice vertices");
  Buffer& indices =
      ensure(index_buf, std::max<std::uint64_t>(1, pass.slots) * sh::kSliceIndicesPerPlane * 4,
             BU::eStorageBuffer | BU::eIndexBuffer, MemoryUsage::GpuOnly, "slice indices");
  Buffer& draws =
      ensure(draw_buf, std::max<std::size_t>(1, n_patches) * sh::kSliceDrawWords * 4,
             BU::eStorageBuffer | BU::eIndirectBuffer, MemoryUsage::GpuOnly, "slice draws");
  return {patches, vertices, indices, draws};
}

// One descriptor set per draw group (they differ in the grid images only); a group's unused
// array entries repeat its first image (every entry must be valid). The pool grows when a pass
// needs more sets, else it is reset.
std::vector<::vk::DescriptorSet> SliceRenderer::Impl::descriptor_sets(const FrameResources& fr,
                                                                      const PassRecords& pass,
                                                                      const PassBuffers& b) {
  auto& ci = ctx.impl();
  const std::size_t n_patches = pass.patches.size();
  const std::uint32_t n_groups = group_count(n_patches);
  const std::uint32_t n_sets = std::max<std::uint32_t>(1, n_groups);
  if (n_sets > pool_sets) {
    pool.clear();
    pool_sets = std::max(n_sets, pool_sets + pool_sets / 2);
    const std::array<::vk::DescriptorPoolSize, 5> cap{
        ::vk::DescriptorPoolSize{::vk::DescriptorType::eUniformBuffer, pool_sets},
        ::vk::DescriptorPoolSize{::vk::DescriptorType::eStorageBuffer, 2 * pool_sets},
        ::vk::DescriptorPoolSize{::vk::DescriptorType::eCombinedImageSampler, pool_sets},
        ::vk::DescriptorPoolSize{::vk::DescriptorType::eSampledImage, group * pool_sets},
        ::vk::DescriptorPoolSize{::vk::DescriptorType::eSampler, pool_sets}};
    pool =
        ::vk::raii::DescriptorPool(ci.device, ::vk::DescriptorPoolCreateInfo{{}, pool_sets, cap});
  } else {
    pool.reset();
  }
  if (n_groups == 0) return {};
  const std::vector<::vk::DescriptorSetLayout> layouts(n_groups, *set_layout);
  const ::vk::DescriptorSetAllocateInfo ai{*pool, layouts};
  std::vector<::vk::DescriptorSet> sets = (*ci.device).allocateDescriptorSets(ai);
  const ::vk::DescriptorBufferInfo fb{fr.frame_buf.handle(), 0, VK_WHOLE_SIZE};
  const ::vk::DescriptorBufferInfo pb{b.patches.handle(), 0, VK_WHOLE_SIZE};
  const ::vk::DescriptorBufferInfo vb{b.vertices.handle(), 0, VK_WHOLE_SIZE};
  const ::vk::DescriptorImageInfo ti{*sampler, fr.tf.view(),
                                     ::vk::ImageLayout::eShaderReadOnlyOptimal};
  std::vector<::vk::DescriptorImageInfo> vis(std::size_t{n_groups} * group);
  std::vector<::vk::WriteDescriptorSet> writes;
  writes.reserve(std::size_t{n_groups} * 5);
  for (std::uint32_t gi = 0; gi < n_groups; ++gi) {
    const std::size_t first = std::size_t{gi} * group;
    for (std::size_t k = 0; k < group; ++k) {
      const std::size_t i = first + k < n_patches ? first + k : first;
      vis[first + k] = ::vk::DescriptorImageInfo{
          {}, pass.images[i]->view(), ::vk::ImageLayout::eShaderReadOnlyOptimal};
    }
    writes.emplace_back(sets[gi], sh::kSliceFrameBinding, 0, 1,
                        ::vk::DescriptorType::eUniformBuffer, nullptr, &fb);
    writes.emplace_back(sets[gi], sh::kSlicePatchBinding, 0, 1,
                        ::vk::DescriptorType::eStorageBuffer, nullptr, &pb);
    writes.emplace_back(sets[gi], sh::kSliceVertexBinding, 0, 1,
                        ::vk::DescriptorType::eStorageBuffer, nullptr, &vb);
    writes.emplace_back(sets[gi], sh::kSliceTfBinding, 0, 1,
                        ::vk::DescriptorType::eCombinedImageSampler, &ti);
    writes.emplace_back(sets[gi], sh::kSliceVolumeBinding, 0, group,
                        ::vk::DescriptorType::eSampledImage, &vis[first]);
  }
  ci.device.updateDescriptorSets(writes, {});
  return sets;
}

// The compute shader writes the pass's slice polygons and indirect draws, then the draws wait.
void SliceRenderer::Impl::record_geometry(::vk::CommandBuffer cmd, const FrameResources& fr,
                                          const PassRecords& pass, const PassBuffers& b) {
  const sh::SliceGeometryPush gp = geometry_push(fr.view, pass.patches.size(), pass.slots, group);
  const std::uint32_t groups = std::max<std::uint32_t>(
      1, (pass.slots + sh::kSliceGeomLocalSize - 1) / sh::kSliceGeomLocalSize);
  const std::uint32_t gx = std::min<std::uint32_t>(groups, 65535U);
  const std::uint32_t gy = (groups + gx - 1) / gx, gz = 1;
  geometry.record(cmd, {&b.patches, &b.vertices, &b.draws, &b.indices, &fr.frame_buf},
                  push_bytes(gp), {gx, gy, gz});
  const ::vk::MemoryBarrier2 mb{
      ::vk::PipelineStageFlagBits2::eComputeShader, ::vk::AccessFlagBits2::eShaderStorageWrite,
      ::vk::PipelineStageFlagBits2::eDrawIndirect | ::vk::PipelineStageFlagBits2::eIndexInput |
          ::vk::PipelineStageFlagBits2::eVertexShader,
      ::vk::AccessFlagBits2::eIndirectCommandRead | ::vk::AccessFlagBits2::eIndexRead |
          ::vk::AccessFlagBits2::eShaderStorageRead};
  cmd.pipelineBarrier2(::vk::DependencyInfo{{}, mb});
}

// The pass's draw groups in order, each one multi-draw of its patches in order: back to front.
void SliceRenderer::Impl::record_draws(::vk::CommandBuffer cmd, const FrameResources& fr,
                                       const PassRecords& pass, const PassBuffers& b,
                                       const std::vector<::vk::DescriptorSet>& sets,
                                       bool first_pass, SliceRenderStats& stats) {
  const RenderTarget& t = fr.target;
  record_target_ready(cmd, *t.image, first_pass);
  const ::vk::ClearValue clear{::vk::ClearColorValue{std::array<float, 4>{0, 0, 0, 0}}};
  const ::vk::RenderingAttachmentInfo color{*t.view,
                                            ::vk::ImageLayout::eColorAttachmentOptimal,
                                            ::vk::ResolveModeFlagBits::eNone,
                                            {},
                                            ::vk::ImageLayout::eUndefined,
                                            first_pass ? ::vk::AttachmentLoadOp::eClear
                                                       : ::vk::AttachmentLoadOp::eLoad,
                                            ::vk::AttachmentStoreOp::eStore,
                                            clear};
  const ::vk::Rect2D area{{0, 0}, {t.width, t.height}};
  if (*fragment_query) {
    cmd.resetQueryPool(*fragment_query, 0, 1);
    cmd.beginQuery(*fragment_query, 0, {});
  }
  cmd.beginRendering(::vk::RenderingInfo{{}, area, 1, 0, color});
  const std::size_t n_patches = pass.patches.size();
  if (n_patches > 0) {
    const std::uint32_t n_groups = group_count(n_patches);
    cmd.bindPipeline(::vk::PipelineBindPoint::eGraphics, fr.pipe);
    cmd.setViewport(
        0, ::vk::Viewport{0, 0, static_cast<float>(t.width), static_cast<float>(t.height), 0, 1});
    cmd.setScissor(0, area);
    cmd.bindIndexBuffer(b.indices.handle(), 0, ::vk::IndexType::eUint32);
    for (std::uint32_t gi = 0; gi < n_groups; ++gi) {
      const std::uint32_t first = gi * group;
      const auto count =
          static_cast<std::uint32_t>(std::min<std::size_t>(group, n_patches - first));
      cmd.bindDescriptorSets(::vk::PipelineBindPoint::eGraphics, *layout, 0, sets[gi], {});
      const sh::SliceDrawPush push{first};
      cmd.pushConstants(*layout, ::vk::ShaderStageFlagBits::eVertex, 0, sizeof push, &push);
      constexpr std::uint32_t stride = sh::kSliceDrawWords * 4;
      cmd.drawIndexedIndirect(b.draws.handle(), std::uint64_t{first} * stride, count, stride);
    }
    stats.draw_groups += static_cast<int>(n_groups);
  }
  cmd.endRendering();
  if (*fragment_query) cmd.endQuery(*fragment_query, 0);
}

render::Image SliceRenderer::render(const spatial::KdTree& tree, const render::ResolvedFrame& frame,
                                    std::span<const int> order, SliceRenderStats* stats_out) {
  Impl& m = *impl_;
  const auto t_start = Clock::now();
  SliceRenderStats stats;
  const auto& desc = frame.desc;
  const FrameView view(m.h(), tree.max_level(), frame);
  const render::TransferFunction* tf = desc.tf && !desc.tf->empty() ? &*desc.tf : nullptr;
  m.ensure_residency(frame.component, frame.desc.sampling == render::Sampling::Linear);

  // Buffers, target, readback and TF table are kept between frames (frames are synchronous) and
  // only grow or change when the frame needs it.
  using BU = ::vk::BufferUsageFlagBits;
  Buffer& frame_buf =
      m.ensure(m.frame_buf, sizeof(sh::SliceFrame), BU::eUniformBuffer | BU::eStorageBuffer,
               MemoryUsage::Upload, "slice frame");
  const sh::SliceFrame uniforms =
      frame_uniforms(view, m.opt.cull_subpixel_patches, desc.reference_length, tf);
  std::memcpy(frame_buf.mapped(), &uniforms, sizeof uniforms);
  const TargetFormat target_format = m.frame_target(tree, frame, stats);
  stats.target = target_format;
  const auto w = static_cast<std::uint32_t>(desc.width),
             hgt = static_cast<std::uint32_t>(desc.height);
  RenderTarget& target = m.ensure_target(target_format, w, hgt);
  Buffer& readback = m.ensure(m.readback, std::uint64_t{w} * hgt * texel_bytes(target_format),
                              BU::eTransferDst, MemoryUsage::Readback, "slice readback");
  const Image3D& tf_bound = m.bind_tf(tf);
  check_segments(m.opt.segments, desc);
  const ::vk::Pipeline pipe = m.pipeline({target_format, slice_mode(m.opt.coverage, desc.mode),
                                          desc.sampling, tf != nullptr, log_scale(tf)});

  m.draw_patches({view, frame, frame_buf, target, readback, tf_bound, pipe}, tree, order, stats);

  render::Image out = to_image(readback, target_format, desc.width, desc.height);
  const auto rs = m.residency->stats();
  stats.bytes_uploaded = rs.bytes_uploaded;
  stats.bytes_resident = rs.resident_bytes;
  stats.bytes_ghost = rs.ghost_bytes;
  stats.values_uploaded = rs.values_uploaded;
  stats.values_clamped = rs.values_clamped;
  stats.grids_uploaded = rs.misses;
  stats.grids_unchanged = rs.unchanged;
  stats.grids_changed = rs.changed;
  stats.seconds_total = std::chrono::duration<double>(Clock::now() - t_start).count();
  if (stats_out != nullptr) *stats_out = stats;
  return out;
}

} // namespace amrvr::vk
