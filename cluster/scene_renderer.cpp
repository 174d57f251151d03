#include "cluster/scene_renderer.hpp"

#include "core/error.hpp"
#include "io/dataset.hpp"
#include "io/series.hpp"
#include "render/level_of_detail.hpp"
#include "render/scene.hpp"
#include "spatial/kd_tree.hpp"
#ifdef AMRVR_WITH_VULKAN
#include "vk/context.hpp"
#include "vk/renderer_settings.hpp"
#include "vk/slice_renderer.hpp"
#endif

#include <chrono>
#include <optional>
#include <stdexcept>

namespace amrvr::cluster {

PartialImage partial_from_image(const render::Image& image) {
  PartialImage full = PartialImage::transparent({0, 0, image.width, image.height});
  for (std::size_t i = 0; i < image.rgba.size(); ++i)
    full.rgba[i] = static_cast<float>(image.rgba[i]);
  return trim(full);
}

render::Image image_from_partial(const PartialImage& img, int width, int height) {
  render::Image out;
  out.width = width;
  out.height = height;
  out.rgba.assign(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 4, 0.0);
  const Rect r = intersect(img.rect, {0, 0, width, height});
  for (int y = r.y; y < r.y + r.h; ++y)
    for (int x = r.x; x < r.x + r.w; ++x) {
      const float* p = img.pixel(x, y);
      double* q = out.rgba.data() + (static_cast<std::size_t>(y) * static_cast<std::size_t>(width) +
                                     static_cast<std::size_t>(x)) *
                                        4;
      for (int c = 0; c < 4; ++c)
        q[c] = p[c];
    }
  return out;
}

#ifdef AMRVR_WITH_VULKAN

struct SceneRenderer::Impl {
  vk::Context ctx;
  std::string dataset;
  int step = 0;
  std::optional<amr::Hierarchy> h;
  std::optional<spatial::KdTree> tree;
  int tree_level = -2;
  std::unique_ptr<vk::SliceRenderer> slicer;
  vk::SliceRendererOptions slicer_options;
  SceneRendererStats stats;

  explicit Impl(const std::string& device)
      : ctx([&] {
          vk::ContextOptions o;
          o.device = device;
          return o;
        }()) {}
};

SceneRenderer::SceneRenderer(const std::string& device) : impl_(std::make_unique<Impl>(device)) {}
SceneRenderer::~SceneRenderer() = default;

std::string SceneRenderer::device_name() const {
  return impl_->ctx.device().name;
}

SceneRendererStats SceneRenderer::stats() const {
  return impl_->stats;
}

PartialImage SceneRenderer::render(std::span<const std::uint32_t> patches,
                                   std::string_view settings) {
  Impl& m = *impl_;
  const render::Scene scene = render::scene_from_json(std::string(settings), "WORK settings");
  if (scene.renderer.name != render::RendererKind::Vulkan)
    throw DataError(
        std::string("WORK settings: renderer.name: render nodes draw with \"vulkan\", got \"") +
        render::to_string(scene.renderer.name) + "\"");
  if (!m.h || scene.dataset != m.dataset || scene.step != m.step) {
    m.slicer.reset();
    m.tree.reset();
    m.h.reset();
    m.h.emplace(io::open_step(scene.dataset, scene.step));
    m.dataset = scene.dataset;
    m.step = scene.step;
    m.tree_level = -2;
  }
  const amr::Hierarchy& h = *m.h;
  const render::ResolvedFrame rf = render::resolve(render::frame_of(scene, h), h);
  // As the coordinator's session: level of detail builds this frame's tree.
  if (rf.desc.lod_pixels > 0.0) {
    m.tree.emplace(render::frame_tree(h, rf));
    m.tree_level = -2;
  } else if (!m.tree || m.tree_level != rf.max_level) {
    m.tree.emplace(spatial::KdTree::build(h, rf.max_level));
    m.tree_level = rf.max_level;
  }
  const vk::SliceRendererOptions so = vk::slicer_options(scene.renderer);
  m.ctx.set_gpu_timeout(vk::context_options(scene.renderer).gpu_timeout_s);
  if (!m.slicer || so != m.slicer_options) {
    m.slicer = std::make_unique<vk::SliceRenderer>(m.ctx, h, so);
    m.slicer_options = so;
  }
  const auto n_patches = m.tree->patches().size();
  std::vector<int> order;
  order.reserve(patches.size());
  for (const auto p : patches) {
    if (p >= n_patches)
      throw DataError("WORK: patch " + std::to_string(p) + " out of range (the kd-tree of level " +
                      std::to_string(rf.max_level) + " has " + std::to_string(n_patches) +
                      " patches)");
    order.push_back(static_cast<int>(p));
  }
  vk::SliceRenderStats st;
  const render::Image image = m.slicer->render(*m.tree, rf, std::span<const int>(order), &st);
  ++m.stats.frames;
  m.stats.bytes_uploaded += st.bytes_uploaded;
  m.stats.seconds_render = st.seconds_total;
  m.stats.patches_drawn = st.patches_drawn;
  m.stats.renderer = scene.renderer;
  return partial_from_image(image);
}

#else

struct SceneRenderer::Impl {};

SceneRenderer::SceneRenderer(const std::string&) {
  throw std::runtime_error(
      "render node: amrvr was built without Vulkan (configure with -DAMRVR_WITH_VULKAN=ON)");
}
SceneRenderer::~SceneRenderer() = default;
std::string SceneRenderer::device_name() const {
  return {};
}
SceneRendererStats SceneRenderer::stats() const {
  return {};
}
PartialImage SceneRenderer::render(std::span<const std::uint32_t>, std::string_view) {
  throw std::runtime_error("render node: amrvr was built without Vulkan");
}

#endif

} // namespace amrvr::cluster
