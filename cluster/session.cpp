#include "cluster/session.hpp"
#include "cluster/scene_renderer.hpp"

#include "core/error.hpp"
#include "io/dataset.hpp"
#include "spatial/kd_tree.hpp"

#include <filesystem>
#include <optional>
#include <stdexcept>

namespace amrvr::cluster {

Strategy parse_strategy(const std::string& s) {
  if (s == "gather") return Strategy::Gather;
  if (s == "tree") return Strategy::Tree;
  if (s == "swap" || s == "binary-swap") return Strategy::BinarySwap;
  if (s == "radix-k") return Strategy::RadixK;
  throw DataError("--compositing: expected gather, tree, swap or radix-k, got '" + s + "'");
}

std::string to_string(Strategy s) {
  switch (s) {
  case Strategy::Gather: return "gather";
  case Strategy::Tree: return "tree";
  case Strategy::BinarySwap: return "swap";
  case Strategy::RadixK: return "radix-k";
  }
  return "?";
}

BlendOp blend_op_of(render::RenderMode mode) {
  switch (mode) {
  case render::RenderMode::Dvr: return BlendOp::Over;
  case render::RenderMode::Emission: return BlendOp::Add;
  case render::RenderMode::Mip: return BlendOp::Max;
  }
  return BlendOp::Over;
}

namespace {
using SteadyClock = std::chrono::steady_clock;
double seconds_since(SteadyClock::time_point t) {
  return std::chrono::duration<double>(SteadyClock::now() - t).count();
}
} // namespace

struct Session::Impl {
  std::string dataset;
  std::optional<amr::Hierarchy> h;
  std::optional<spatial::KdTree> tree;
  int tree_level = -2;
  std::uint64_t frame_id = 0;

  const amr::Hierarchy& open(const std::string& spec) {
    if (!h || spec != dataset) {
      tree.reset();
      h.reset();
      h.emplace(io::open_dataset(spec));
      if (h->num_levels() == 0 || h->fields.empty())
        throw DataError(h->name + ": no levels or no fields");
      dataset = spec;
      tree_level = -2;
    }
    return *h;
  }
  const spatial::KdTree& tree_for(int max_level) {
    if (!tree || tree_level != max_level) {
      tree.emplace(spatial::KdTree::build(*h, max_level));
      tree_level = max_level;
    }
    return *tree;
  }
};

Session::Session(Coordinator& coordinator, SessionOptions options,
                 const std::atomic<bool>* cancel)
    : coordinator_(coordinator), options_(options), cancel_(cancel),
      impl_(std::make_unique<Impl>()) {}

Session::~Session() = default;

bool Session::wait_for_nodes(std::size_t n, std::chrono::milliseconds timeout) {
  const auto end = Clock::now() + timeout;
  while (coordinator_.live_nodes().size() < n) {
    const auto now = Clock::now();
    if (now >= end || (cancel_ != nullptr && *cancel_)) return false;
    (void)coordinator_.poll(std::min(std::chrono::duration_cast<std::chrono::milliseconds>(end - now),
                                     std::chrono::milliseconds{100}));
  }
  return true;
}

std::size_t Session::live_nodes() const {
  return coordinator_.live_nodes().size();
}

const amr::Hierarchy& Session::hierarchy() const {
  AMRVR_ASSERT_MSG(impl_->h.has_value(), "Session::hierarchy() before the first frame");
  return *impl_->h;
}

const spatial::KdTree& Session::tree() const {
  AMRVR_ASSERT_MSG(impl_->tree.has_value(), "Session::tree() before the first frame");
  return *impl_->tree;
}

render::Scene Session::wire_scene(const render::Scene& scene) {
  render::Scene out = scene;
  // Nodes may run in another working directory (ssh, Slurm): name the data set absolutely.
  if (out.dataset.rfind("preset:", 0) != 0 && !out.dataset.empty())
    out.dataset = std::filesystem::absolute(out.dataset).lexically_normal().string();
  if (out.tf && !out.tf->file.empty())
    out.tf->file = std::filesystem::absolute(out.tf->file).lexically_normal().string();
  if (out.tf && !out.tf->preset.empty() && !out.tf->range) {
    const amr::Hierarchy& h = impl_->open(scene.dataset);
    const render::FrameDescription f = render::frame_of(scene, h);
    if (f.tf) out.tf->range = std::array<double, 2>{f.tf->vmin(), f.tf->vmax()};
  }
  return out;
}

render::Image Session::render(const render::Scene& scene, FrameReport* report) {
  const auto t0 = SteadyClock::now();
  FrameReport rep;
  const amr::Hierarchy& h = impl_->open(scene.dataset);
  const render::Scene wire = wire_scene(scene);
  const render::ResolvedFrame rf = render::resolve(render::frame_of(wire, h), h);
  const spatial::KdTree& tree = impl_->tree_for(rf.max_level);
  const render::Camera& cam = *rf.desc.camera;
  const spatial::Viewpoint view =
      cam.projection == render::Projection::Perspective
          ? spatial::Viewpoint::eye(cam.eye)
          : spatial::Viewpoint::direction(
                render::CameraFrame(cam, rf.desc.width, rf.desc.height).forward());

  // Joins, reconnections and deaths queued since the last frame first: decompose over the nodes
  // that are really there.
  (void)coordinator_.poll(std::chrono::milliseconds{0});
  const std::size_t live = coordinator_.live_nodes().size();
  if (live == 0) throw std::runtime_error("cluster frame: no live render nodes");
  rep.nodes = static_cast<int>(live);
  rep.decomposition = spatial::decompose(tree, options_.decomposition, rep.nodes, view);
  const spatial::Decomposition& d = rep.decomposition;

  FrameRequest request;
  request.frame_id = ++impl_->frame_id;
  request.settings = render::scene_to_json(wire);
  std::vector<int> part_of_node(d.node_patches.size(), -1);
  for (std::size_t i = 0; i < d.node_patches.size(); ++i) {
    if (d.node_patches[i].empty()) continue; // domain-block may leave nodes idle
    part_of_node[i] = static_cast<int>(request.parts.size());
    request.parts.emplace_back(d.node_patches[i].begin(), d.node_patches[i].end());
  }
  rep.frame_id = request.frame_id;
  rep.has_tf = rf.desc.tf.has_value();
  rep.parts = static_cast<int>(request.parts.size());
  rep.seconds_prepare = seconds_since(t0);

  const auto t1 = SteadyClock::now();
  WorkLoop loop(coordinator_, cancel_);
  FrameOutcome outcome = loop.render_frame(request, options_.frame_deadline);
  rep.seconds_nodes = seconds_since(t1);
  rep.reassigned = outcome.reassigned;
  rep.stale_dropped = outcome.stale_dropped;
  rep.part_seconds = outcome.part_seconds;
  rep.part_bytes = outcome.part_bytes;
  if (!outcome.complete && cancel_ != nullptr && *cancel_)
    throw std::runtime_error("interrupted during cluster frame " + std::to_string(request.frame_id));
  if (!outcome.complete) {
    std::string what;
    for (const auto& m : outcome.missing)
      what += (what.empty() ? "" : "; ") + m;
    throw std::runtime_error("cluster frame " + std::to_string(request.frame_id) +
                             " incomplete: missing " + what);
  }
  for (const auto b : outcome.part_bytes)
    rep.bytes_gathered += b;

  const auto t2 = SteadyClock::now();
  const BlendOp op = blend_op_of(rf.desc.mode);
  // Rank order for the compositor: back to front for `over`; any order (the parts') otherwise.
  std::vector<PartialImage> ranked;
  if (order_matters(op)) {
    for (const int node : d.compositing_order) {
      const int part = part_of_node[static_cast<std::size_t>(node)];
      if (part >= 0) ranked.push_back(std::move(outcome.partials[static_cast<std::size_t>(part)]));
    }
  } else {
    ranked = std::move(outcome.partials);
  }
  AMRVR_ASSERT(ranked.size() == request.parts.size());
  PartialImage result;
  if (options_.compositing == Strategy::Gather || ranked.size() <= 1) {
    result = composite(ranked, op);
  } else {
    const Rect screen{0, 0, rf.desc.width, rf.desc.height};
    const Schedule s = make_schedule(options_.compositing, static_cast<int>(ranked.size()), screen);
    SimulationOptions so;
    so.quantize = true;
    Simulation sim = simulate(s, std::move(ranked), op, so);
    rep.bytes_exchange = sim.total_bytes();
    result = std::move(sim.image);
  }
  render::Image image = image_from_partial(result, rf.desc.width, rf.desc.height);
  rep.seconds_composite = seconds_since(t2);
  rep.seconds_total = seconds_since(t0);
  if (report != nullptr) *report = std::move(rep);
  return image;
}

} // namespace amrvr::cluster
