#include "render/frame.hpp"

#include "core/error.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace amrvr::render {

RenderMode parse_render_mode(const std::string& s) {
  if (s == "dvr") return RenderMode::Dvr;
  if (s == "emission") return RenderMode::Emission;
  if (s == "mip") return RenderMode::Mip;
  throw DataError("mode: expected dvr, emission or mip, got '" + s + "'");
}

Sampling parse_sampling(const std::string& s) {
  if (s == "nearest") return Sampling::Nearest;
  if (s == "linear") return Sampling::Linear;
  throw DataError("sampling: expected nearest or linear, got '" + s + "'");
}

const char* to_string(RenderMode m) {
  switch (m) {
  case RenderMode::Dvr:
    return "dvr";
  case RenderMode::Emission:
    return "emission";
  case RenderMode::Mip:
    return "mip";
  }
  return "?";
}

double check_lod_pixels(double pixels, const std::string& where) {
  if (!(pixels >= 0.0 && std::isfinite(pixels))) {
    std::ostringstream got;
    got << pixels;
    throw DataError(where + ": expected a number of pixels >= 0 (0: off), got " + got.str());
  }
  return pixels;
}

const char* to_string(Sampling s) {
  return s == Sampling::Nearest ? "nearest" : "linear";
}

double base_cell_size(const amr::Hierarchy& h) {
  AMRVR_ASSERT(h.num_levels() > 0);
  const Vec3 dx = h.cell_size(0);
  return std::min({dx[0], dx[1], dx[2]});
}

amr::FieldRange field_range(const amr::Hierarchy& h, int component, int max_level) {
  const int top = max_level < 0 ? h.finest_level() : std::min(max_level, h.finest_level());
  double lo = std::numeric_limits<double>::infinity();
  double hi = -lo;
  for (int l = 0; l <= top; ++l) {
    const auto& grids = h.levels[static_cast<std::size_t>(l)].grids;
    for (std::size_t g = 0; g < grids.size(); ++g) {
      const auto& ranges = grids[g].ranges;
      const auto c = static_cast<std::size_t>(component);
      if (c < ranges.size() && std::isfinite(ranges[c].min) && std::isfinite(ranges[c].max)) {
        lo = std::min(lo, ranges[c].min);
        hi = std::max(hi, ranges[c].max);
        continue;
      }
      if (!h.source()) throw DataError(h.name + ": no cell data to compute a value range from");
      for (double v : h.source()->read({l, static_cast<int>(g)}, component))
        if (std::isfinite(v)) {
          lo = std::min(lo, v);
          hi = std::max(hi, v);
        }
    }
  }
  if (lo > hi) return {0.0, 0.0};
  return {lo, hi};
}

ResolvedFrame resolve(const FrameDescription& frame, const amr::Hierarchy& h) {
  if (h.num_levels() == 0) throw DataError(h.name + ": the hierarchy has no levels");
  if (h.fields.empty()) throw DataError(h.name + ": the hierarchy has no fields");
  ResolvedFrame r;
  r.desc = frame;
  FrameDescription& d = r.desc;
  if (d.width <= 0 || d.height <= 0 || d.width > 65536 || d.height > 65536)
    throw DataError("image size must be in 1..65536, got " + std::to_string(d.width) + "x" +
                    std::to_string(d.height));
  // An image is held as double RGBA: 2^28 pixels is 8 GiB already.
  if (std::int64_t{d.width} * d.height > (std::int64_t{1} << 28))
    throw DataError("image size " + std::to_string(d.width) + "x" + std::to_string(d.height) +
                    " exceeds 2^28 pixels (16384x16384)");
  if (d.field.empty()) d.field = h.fields.front();
  r.component = h.field_index(d.field);
  if (frame.max_level > h.finest_level())
    throw DataError(h.name + ": max level " + std::to_string(frame.max_level) +
                    " exceeds the finest level " + std::to_string(h.finest_level()));
  r.max_level = frame.max_level < 0 ? h.finest_level() : frame.max_level;
  // A leaf-only hierarchy has holes under its finer levels: a coarser view (max level, level of
  // detail, the viewer's transient levels) would draw them, so every level is drawn instead.
  if (h.kind == amr::HierarchyKind::LeafOnly) r.max_level = h.finest_level();
  d.max_level = r.max_level;
  if (!(d.samples_per_cell > 0.0 && d.samples_per_cell <= 1024.0))
    throw DataError("samples per cell must be in (0, 1024], got " +
                    std::to_string(d.samples_per_cell));
  check_lod_pixels(d.lod_pixels, "level of detail");
  if (h.kind == amr::HierarchyKind::LeafOnly) d.lod_pixels = 0.0;
  if (d.reference_length == 0.0) d.reference_length = base_cell_size(h);
  if (!(d.reference_length > 0.0 && std::isfinite(d.reference_length)))
    throw DataError("reference length must be positive, got " + std::to_string(d.reference_length));
  if (!d.camera) d.camera = Camera::default_view(h.prob_lo, h.prob_hi, d.width, d.height);
  d.camera->validate();
  if (d.tf && d.tf->empty()) d.tf.reset(); // a default-constructed TF holds no table to look up
  if (d.mode == RenderMode::Dvr && !d.tf) {
    const auto range = field_range(h, r.component, r.max_level);
    d.tf = TransferFunction::preset("viridis", range.min, range.max);
  }
  return r;
}

double max_grid_opacity(const ResolvedFrame& rf, const amr::Grid& grid) {
  if (!rf.desc.tf || rf.desc.tf->empty()) return 1.0;
  const auto comp = static_cast<std::size_t>(rf.component);
  if (comp >= grid.ranges.size()) return rf.desc.tf->max_opacity_in(-HUGE_VAL, HUGE_VAL);
  return rf.desc.tf->max_opacity_in(grid.ranges[comp].min, grid.ranges[comp].max);
}

SlicePlanes slice_planes(const amr::Hierarchy& h, const CameraFrame& camera,
                         double samples_per_cell) {
  SlicePlanes p;
  p.reference_point = 0.5 * (h.prob_lo + h.prob_hi);
  p.normal = camera.forward();
  const double d0 = base_cell_size(h);
  for (int l = 0; l < h.num_levels(); ++l)
    p.spacing.push_back(d0 / h.ratio_between(0, l) / samples_per_cell);
  return p;
}

std::vector<float> to_float32(const Image& image) {
  std::vector<float> out(image.rgba.size());
  for (std::size_t i = 0; i < out.size(); ++i)
    out[i] = static_cast<float>(image.rgba[i]);
  return out;
}

std::vector<std::uint8_t> to_display_rgba8(const Image& image, bool raw_field,
                                           const Vec3& background) {
  const std::size_t n =
      static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height);
  std::vector<std::uint8_t> out(n * 4);
  auto to8 = [](double v) {
    if (!(v > 0.0)) return std::uint8_t{0}; // also NaN
    if (v >= 1.0) return std::uint8_t{255};
    return static_cast<std::uint8_t>(std::lround(v * 255.0));
  };
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  if (raw_field)
    for (std::size_t p = 0; p < n; ++p)
      if (image.rgba[p * 4 + 3] > 0.0 && std::isfinite(image.rgba[p * 4])) {
        lo = std::min(lo, image.rgba[p * 4]);
        hi = std::max(hi, image.rgba[p * 4]);
      }
  for (std::size_t p = 0; p < n; ++p) {
    const double* px = &image.rgba[p * 4];
    for (int c = 0; c < 3; ++c) {
      double v = 0.0;
      if (!raw_field) {
        v = px[c] + (1.0 - std::clamp(px[3], 0.0, 1.0)) * background[c];
      } else if (px[3] > 0.0) {
        v = hi > lo ? (px[0] - lo) / (hi - lo) : 1.0;
      } else {
        v = background[c];
      }
      out[p * 4 + static_cast<std::size_t>(c)] = to8(v);
    }
    out[p * 4 + 3] = 255;
  }
  return out;
}

} // namespace amrvr::render
