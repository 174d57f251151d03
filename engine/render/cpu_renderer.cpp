#include "render/cpu_renderer.hpp"

#include "amr/ghost_layer.hpp"
#include "amr/grid_cache.hpp"
#include "core/error.hpp"
#include "render/opacity.hpp"
#include "render/ray_walker.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <thread>
#include <utility>

namespace amrvr::render {

CpuRenderOptions cpu_options(const RendererSettings& s) {
  CpuRenderOptions o;
  o.threads = s.threads;
  o.integration = s.cpu_integration;
  o.linear_steps_per_cell = s.linear_steps;
  return o;
}

namespace {

using Clock = std::chrono::steady_clock;

struct PatchData {
  std::shared_ptr<const amr::GridData> data; // over data_box
  amr::Box grid_box;
  amr::Box data_box; // grid_box, grown by its ghost layer for linear sampling
  amr::Box box;
  int index = 0; // into the kd-tree's patches
  int level = 0;
  bool visible = true;
  double linear_step = 0.0; // exact+linear: longest sub-segment
  Vec3 face_lo{};           // world position of the patch's low faces
  Vec3 inv_dx{};            // cells per world unit of the patch's level
};

struct ThreadStats {
  std::int64_t segments = 0, nonfinite = 0, crossing = 0;
};

// Accumulates one pixel; the meaning of each mode is documented in frame.hpp.
class Pixel {
public:
  Pixel(RenderMode mode, const TransferFunction* tf, double ref)
      : mode_(mode), tf_(tf), ref_(ref) {}

  void add(double value, double s, ThreadStats& st) {
    if (!(s > 0.0)) return;
    ++st.segments;
    if (!std::isfinite(value)) {
      ++st.nonfinite;
      return;
    }
    if (tf_ == nullptr) {
      if (mode_ == RenderMode::Emission) {
        for (int c = 0; c < 3; ++c)
          rgba_[c] += value * s;
        rgba_[3] += s;
      } else {
        raw_max_ = std::max(raw_max_, value);
        hit_ = true;
      }
      return;
    }
    const Rgba t = tf_->lookup(value);
    switch (mode_) {
    case RenderMode::Dvr: {
      // -expm1((s/ref)·log1p(-α)): relative-accurate for tiny segments and opacities
      // (opacity.hpp; pow(1 - α, s/ref) would lose all digits for α near 1e-7). In double with
      // the library's log1p/expm1, not the slicer's float formula (slice_dvr_opacity_f32): this
      // renderer is the reference the slicer's float arithmetic is measured against.
      const double w = (1.0 - rgba_[3]) * segment_opacity_stable(t[3], s, ref_);
      for (int c = 0; c < 3; ++c)
        rgba_[c] += w * t[c];
      rgba_[3] += w;
      break;
    }
    case RenderMode::Emission: {
      const double k = t[3] * s / ref_;
      for (int c = 0; c < 3; ++c)
        rgba_[c] += k * t[c];
      rgba_[3] += k;
      break;
    }
    case RenderMode::Mip:
      for (int c = 0; c < 3; ++c)
        rgba_[c] = std::max(rgba_[c], t[c] * t[3]);
      rgba_[3] = std::max(rgba_[3], t[3]);
      break;
    }
  }

  // An opaque dvr pixel cannot change any more.
  [[nodiscard]] bool done() const { return mode_ == RenderMode::Dvr && rgba_[3] >= 1.0; }

  void store(double* out) const {
    if (tf_ == nullptr && mode_ == RenderMode::Mip) {
      const double v = hit_ ? raw_max_ : 0.0;
      out[0] = out[1] = out[2] = v;
      out[3] = hit_ ? 1.0 : 0.0;
      return;
    }
    for (int c = 0; c < 4; ++c)
      out[c] = rgba_[c];
  }

private:
  RenderMode mode_;
  const TransferFunction* tf_;
  double ref_;
  double rgba_[4] = {0, 0, 0, 0};
  double raw_max_ = -std::numeric_limits<double>::infinity();
  bool hit_ = false;
};

class Renderer {
public:
  Renderer(const amr::Hierarchy& h, const spatial::KdTree& tree, const ResolvedFrame& rf,
           const CpuRenderOptions& opt, RenderStats& stats)
      : h_(h), walker_(h, tree), rf_(rf), opt_(opt),
        camera_(*rf.desc.camera, rf.desc.width, rf.desc.height),
        planes_(slice_planes(h, camera_, rf.desc.samples_per_cell)),
        tf_(rf.desc.tf && !rf.desc.tf->empty() ? &*rf.desc.tf : nullptr) {
    load(stats);
  }

  void render_pixel(int i, int j, std::vector<PatchSegment>& segs, std::vector<CellSegment>& cells,
                    double* out, ThreadStats& st) const {
    const Ray ray = camera_.ray(i + 0.5, j + 0.5);
    Pixel px(rf_.desc.mode, tf_, rf_.desc.reference_length);
    walker_.patches_along(ray, segs);
    for (const PatchSegment& seg : segs) {
      const PatchData& pd = patches_[static_cast<std::size_t>(seg.patch)];
      if (!pd.visible) continue;
      if (opt_.integration == CpuIntegration::Slice) {
        slice_patch(ray, seg, pd, px, st);
      } else {
        walker_.cells_along(ray, seg.patch, seg.t0, seg.t1, cells);
        if (rf_.desc.sampling == Sampling::Nearest) {
          for (const CellSegment& c : cells)
            px.add(cell_value(pd, c.cell), c.t1 - c.t0, st);
        } else {
          for (const CellSegment& c : cells) {
            const double s = c.t1 - c.t0;
            const double nf = std::max(1.0, std::ceil(s / pd.linear_step));
            const auto n = static_cast<std::int64_t>(nf);
            const double ds = s / nf;
            for (std::int64_t k = 0; k < n; ++k) {
              const double t = c.t0 + (static_cast<double>(k) + 0.5) * ds;
              px.add(linear_value(pd, ray.origin + t * ray.dir), ds, st);
            }
          }
        }
      }
      if (px.done()) break;
    }
    px.store(out);
  }

private:
  void load(RenderStats& stats) {
    const auto t_start = Clock::now();
    const auto& patches = walker_.tree().patches();
    patches_.resize(patches.size());
    amr::GridCache cache(h_);
    // Linear sampling reads each grid with its ghost layer (amr/ghost_layer.hpp, the rule the
    // slicer's images hold too), filled once per grid however many patches it has.
    const bool ghosts = rf_.desc.sampling == Sampling::Linear;
    std::unique_ptr<amr::GhostFiller> filler;
    if (ghosts) filler = std::make_unique<amr::GhostFiller>(h_, rf_.component, cache);
    std::map<std::pair<int, int>, std::shared_ptr<const amr::GridData>> ghosted;
    for (std::size_t p = 0; p < patches.size(); ++p) {
      const auto& patch = patches[p];
      PatchData& pd = patches_[p];
      pd.index = static_cast<int>(p);
      pd.level = patch.grid.level;
      pd.box = patch.box;
      pd.grid_box = h_.grid(patch.grid).box;
      pd.visible = !invisible_under_tf(rf_, h_.grid(patch.grid));
      if (!pd.visible) {
        ++stats.patches_skipped;
        continue;
      }
      pd.data = cache.get(patch.grid, rf_.component);
      if (static_cast<std::int64_t>(pd.data->size()) != pd.grid_box.num_cells())
        throw DataError(h_.name + ": grid " + std::to_string(patch.grid.index) + " of level " +
                        std::to_string(patch.grid.level) + " has " +
                        std::to_string(pd.data->size()) + " values, expected " +
                        std::to_string(pd.grid_box.num_cells()));
      pd.data_box = pd.grid_box;
      if (ghosts) {
        auto& g = ghosted[{patch.grid.level, patch.grid.index}];
        if (!g) g = std::make_shared<const amr::GridData>(filler->fill(patch.grid));
        pd.data = g;
        pd.data_box = amr::ghosted_box(pd.grid_box);
      }
      double min_dx = std::numeric_limits<double>::infinity();
      for (int a = 0; a < 3; ++a) {
        const int ai = static_cast<int>(p);
        pd.face_lo[a] = walker_.patch_face(ai, a, patch.box.lo[a]);
        const double hi = walker_.patch_face(ai, a, patch.box.hi[a] + 1);
        const double dx = (hi - pd.face_lo[a]) / patch.box.length(a);
        pd.inv_dx[a] = 1.0 / dx;
        min_dx = std::min(min_dx, dx);
      }
      pd.linear_step = min_dx / opt_.linear_steps_per_cell;
    }
    stats.patches = static_cast<int>(patches.size());
    stats.seconds_load = std::chrono::duration<double>(Clock::now() - t_start).count();
  }

  static double cell_value(const PatchData& pd, const amr::IntVect& cell) {
    return (*pd.data)[static_cast<std::size_t>(pd.data_box.offset(cell))];
  }

  // Trilinear on the owning grid and its ghost layer (frame.hpp); position taken relative to
  // the patch so that large world coordinates lose no precision in the fraction. A point inside
  // the grid never reaches the clamp (its stencil lies in the layer); rounding might.
  static double linear_value(const PatchData& pd, const Vec3& p) {
    amr::Vec3d x{};
    for (int a = 0; a < 3; ++a)
      x[a] = pd.box.lo[a] + (p[a] - pd.face_lo[a]) * pd.inv_dx[a];
    return amr::trilinear(pd.data_box, *pd.data, x);
  }

  void slice_patch(const Ray& ray, const PatchSegment& seg, const PatchData& pd, Pixel& px,
                   ThreadStats& st) const {
    const double delta = planes_.spacing[static_cast<std::size_t>(pd.level)];
    const double d0 = glm::dot(ray.origin - planes_.reference_point, planes_.normal);
    const double g = glm::dot(ray.dir, planes_.normal);
    AMRVR_ASSERT(g > 0.0);
    auto t_of = [&](double k) { return (k * delta - d0) / g; };
    double k = std::ceil((d0 + seg.t0 * g) / delta);
    while (t_of(k) < seg.t0)
      k += 1.0;
    while (t_of(k - 1.0) >= seg.t0)
      k -= 1.0;
    double tk = t_of(k);
    // One sample per piece of the crossing, at the piece's midpoint, standing for its length.
    auto add_piece = [&](double a, double b) {
      const Vec3 p = ray.origin + (0.5 * (a + b)) * ray.dir;
      const double v = rf_.desc.sampling == Sampling::Nearest
                           ? cell_value(pd, walker_.patch_cell_at(pd.index, p))
                           : linear_value(pd, p);
      px.add(v, b - a, st);
    };
    if (!(tk < seg.t1)) {
      // A crossing with no plane of its level (a clipped corner, a patch thinner than the plane
      // spacing) is one piece, so nothing is lost. The slicer draws it on the patch's cover quad
      // (slice.frag).
      ++st.crossing;
      add_piece(seg.t0, seg.t1);
      return;
    }
    // The planes cut the crossing into pieces: [t0, first plane), then from each plane to the
    // next plane or the exit. Each is sampled at its midpoint, as slice.frag does (the first
    // plane's fragment draws both of its pieces): a sample at the plane would be a left Riemann
    // sum, which along an axis, with every plane on a cell face, weights each piece by the cell
    // before it. There each piece is one cell, so nearest sampling is exact.
    if (seg.t0 < tk) add_piece(seg.t0, tk);
    while (tk < seg.t1) {
      const double tnext = t_of(k + 1.0);
      add_piece(tk, std::min(tnext, seg.t1));
      k += 1.0;
      tk = tnext;
    }
  }

  const amr::Hierarchy& h_;
  RayWalker walker_;
  const ResolvedFrame& rf_;
  CpuRenderOptions opt_;
  CameraFrame camera_;
  SlicePlanes planes_;
  const TransferFunction* tf_;
  std::vector<PatchData> patches_;
};

} // namespace

CpuRenderResult render_cpu(const amr::Hierarchy& h, const spatial::KdTree& tree,
                           const FrameDescription& frame, const CpuRenderOptions& options) {
  return render_cpu(h, tree, resolve(frame, h), options);
}

CpuRenderResult render_cpu(const amr::Hierarchy& h, const spatial::KdTree& tree,
                           const ResolvedFrame& rf, const CpuRenderOptions& options) {
  if (options.linear_steps_per_cell < 1 || options.linear_steps_per_cell > 4096)
    throw DataError("linear steps per cell must be in 1..4096, got " +
                    std::to_string(options.linear_steps_per_cell));
  if (options.tile_size < 1) throw DataError("tile size must be positive");
  if (options.threads < 0 || options.threads > 1024)
    throw DataError("thread count must be in 0..1024, got " + std::to_string(options.threads));
  if (tree.root() < 0 || tree.nodes().empty())
    throw DataError(h.name + ": the kd-tree is empty (was it built?)");
  for (const auto& p : tree.patches())
    if (p.grid.level > rf.max_level)
      throw DataError("the kd-tree holds level " + std::to_string(p.grid.level) +
                      " patches, the frame asks for max level " + std::to_string(rf.max_level));

  CpuRenderResult result;
  const Renderer renderer(h, tree, rf, options, result.stats);
  const int w = rf.desc.width, ht = rf.desc.height, ts = options.tile_size;
  result.image.width = w;
  result.image.height = ht;
  result.image.rgba.assign(static_cast<std::size_t>(w) * static_cast<std::size_t>(ht) * 4, 0.0);
  const int tiles_x = (w + ts - 1) / ts, tiles_y = (ht + ts - 1) / ts;
  const int num_tiles = tiles_x * tiles_y;
  int threads = options.threads > 0
                    ? options.threads
                    : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  threads = std::min(threads, num_tiles);

  const auto t_start = Clock::now();
  std::atomic<int> next_tile{0};
  std::vector<ThreadStats> per_thread(static_cast<std::size_t>(threads));
  std::exception_ptr failure;
  std::mutex failure_mutex;
  auto work = [&](int tid) {
    try {
      std::vector<PatchSegment> segs;
      std::vector<CellSegment> cells;
      ThreadStats& st = per_thread[static_cast<std::size_t>(tid)];
      for (int tile = next_tile++; tile < num_tiles; tile = next_tile++) {
        const int x0 = (tile % tiles_x) * ts, y0 = (tile / tiles_x) * ts;
        for (int j = y0; j < std::min(y0 + ts, ht); ++j)
          for (int i = x0; i < std::min(x0 + ts, w); ++i) {
            double* out = result.image.rgba.data() +
                          (static_cast<std::size_t>(j) * static_cast<std::size_t>(w) +
                           static_cast<std::size_t>(i)) *
                              4;
            renderer.render_pixel(i, j, segs, cells, out, st);
          }
      }
    } catch (...) {
      const std::lock_guard lock(failure_mutex);
      if (!failure) failure = std::current_exception();
      next_tile = num_tiles;
    }
  };
  if (threads == 1) {
    work(0);
  } else {
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t)
      pool.emplace_back(work, t);
    for (auto& t : pool)
      t.join();
  }
  if (failure) std::rethrow_exception(failure);
  for (const auto& st : per_thread) {
    result.stats.segments += st.segments;
    result.stats.nonfinite_samples += st.nonfinite;
    result.stats.crossing_samples += st.crossing;
  }
  result.stats.rays = static_cast<std::int64_t>(w) * ht;
  result.stats.seconds_render = std::chrono::duration<double>(Clock::now() - t_start).count();
  return result;
}

} // namespace amrvr::render
