#include "cluster/session.hpp"
#include "cluster/scene_renderer.hpp"

#include "core/error.hpp"
#include "io/dataset.hpp"
#include "io/series.hpp"
#include "render/level_of_detail.hpp"
#include "render/stagnation.hpp"
#include "spatial/kd_tree.hpp"

#include <algorithm>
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
  case Strategy::Gather:
    return "gather";
  case Strategy::Tree:
    return "tree";
  case Strategy::BinarySwap:
    return "swap";
  case Strategy::RadixK:
    return "radix-k";
  }
  return "?";
}

PixelFormat wire_format(const amr::Hierarchy& h, const spatial::KdTree& tree,
                        const render::ResolvedFrame& rf, const render::RendererSettings& r) {
  // The nodes make this same choice (the one rule, from the same scene, data set and tree), so
  // the pixels travel at the precision they were drawn in. Compositing is in float32 anyway.
  const render::FrameTarget t = render::choose_frame_target(
      h, tree, rf, r.target, r.float16_remedy == render::Float16Remedy::Auto);
  return t.target == render::TargetFormat::Rgba32f ? PixelFormat::Rgba32F : PixelFormat::Rgba16F;
}

BlendOp blend_op_of(render::RenderMode mode) {
  switch (mode) {
  case render::RenderMode::Dvr:
    return BlendOp::Over;
  case render::RenderMode::Emission:
    return BlendOp::Add;
  case render::RenderMode::Mip:
    return BlendOp::Max;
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
  int step = 0;
  std::optional<amr::Hierarchy> h;
  std::optional<spatial::KdTree> tree;
  int tree_level = -2;
  std::uint64_t frame_id = 0;

  const amr::Hierarchy& open(const std::string& spec, int spec_step) {
    if (!h || spec != dataset || spec_step != step) {
      tree.reset();
      h.reset();
      h.emplace(io::open_step(spec, spec_step));
      step = spec_step;
      if (h->num_levels() == 0 || h->fields.empty())
        throw DataError(h->name + ": no levels or no fields");
      dataset = spec;
      tree_level = -2;
    }
    return *h;
  }
  // The frame's tree: cached per max level, or built for this frame's camera with level of
  // detail (the nodes build the same one from the same wire scene, so patch indices agree).
  const spatial::KdTree& tree_for(const render::ResolvedFrame& rf) {
    if (rf.desc.lod_pixels > 0.0) {
      tree.emplace(render::frame_tree(*h, rf));
      tree_level = -2;
    } else if (!tree || tree_level != rf.max_level) {
      tree.emplace(spatial::KdTree::build(*h, rf.max_level));
      tree_level = rf.max_level;
    }
    return *tree;
  }
};

Session::Session(Coordinator& coordinator, SessionOptions options, const std::atomic<bool>* cancel)
    : coordinator_(coordinator), options_(options), cancel_(cancel),
      impl_(std::make_unique<Impl>()) {}

Session::~Session() = default;

bool Session::wait_for_nodes(std::size_t n, std::chrono::milliseconds timeout) {
  const auto end = Clock::now() + timeout;
  while (coordinator_.live_nodes().size() < n) {
    const auto now = Clock::now();
    if (now >= end || (cancel_ != nullptr && *cancel_)) return false;
    (void)coordinator_.poll(
        std::min(std::chrono::duration_cast<std::chrono::milliseconds>(end - now),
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
  out.dataset = io::absolute_dataset(out.dataset);
  if (out.tf && !out.tf->file.empty())
    out.tf->file = std::filesystem::absolute(out.tf->file).lexically_normal().string();
  if (out.tf && !out.tf->preset.empty() && !out.tf->range) {
    const amr::Hierarchy& h = impl_->open(scene.dataset, scene.step);
    const render::FrameDescription f = render::frame_of(scene, h);
    if (f.tf) out.tf->range = std::array<double, 2>{f.tf->vmin(), f.tf->vmax()};
  }
  return out;
}

render::Image Session::render(const render::Scene& scene, FrameReport* report) {
  const auto t0 = SteadyClock::now();
  FrameReport rep;
  const amr::Hierarchy& h = impl_->open(scene.dataset, scene.step);
  const render::Scene wire = wire_scene(scene);
  const render::ResolvedFrame rf = render::resolve(render::frame_of(wire, h), h);
  const spatial::KdTree& tree = impl_->tree_for(rf);
  const render::Camera& cam = *rf.desc.camera;
  const spatial::Viewpoint view =
      cam.projection == render::Projection::Perspective
          ? spatial::Viewpoint::eye(cam.eye)
          : spatial::Viewpoint::direction(
                render::CameraFrame(cam, rf.desc.width, rf.desc.height).forward());
  const BlendOp op = blend_op_of(rf.desc.mode);
  const std::string settings = render::scene_to_json(wire);
  const PixelFormat format = wire_format(h, tree, rf, wire.renderer);
  rep.format = format;
  rep.has_tf = rf.desc.tf.has_value();
  Strategy strategy = options_.compositing;
  int exchange_failures = 0;

  // One attempt per pass: a frame composited between nodes that loses a node (or an ERROR, or
  // the deadline) is rendered again from scratch on the nodes live then; after two failed
  // exchanges the frame falls back to gather, which reassigns the parts of dead nodes itself.
  for (;;) {
    const auto ta = SteadyClock::now();
    // Joins, reconnections and deaths queued since the last frame first: decompose over the
    // nodes that are really there.
    (void)coordinator_.poll(std::chrono::milliseconds{0});
    const std::vector<NodeId> live = coordinator_.live_nodes();
    if (live.empty()) throw std::runtime_error("cluster frame: no live render nodes");
    rep.nodes = static_cast<int>(live.size());
    rep.decomposition = spatial::decompose(tree, options_.decomposition, rep.nodes, view);
    const spatial::Decomposition& d = rep.decomposition;
    // Parts in rank order: back to front for `over`; any order (the nodes') otherwise.
    std::vector<std::vector<std::uint32_t>> ranked;
    const auto add_part = [&](int node) {
      const auto& np = d.node_patches[static_cast<std::size_t>(node)];
      if (!np.empty()) ranked.emplace_back(np.begin(), np.end()); // domain-block may idle nodes
    };
    if (order_matters(op))
      for (const int node : d.compositing_order)
        add_part(node);
    else
      for (std::size_t i = 0; i < d.node_patches.size(); ++i)
        add_part(static_cast<int>(i));
    const std::uint64_t frame_id = ++impl_->frame_id;
    rep.frame_id = frame_id;
    rep.parts = static_cast<int>(ranked.size());
    rep.seconds_prepare += seconds_since(rep.attempts == 0 ? t0 : ta);
    ++rep.attempts;
    const Rect screen{0, 0, rf.desc.width, rf.desc.height};

    bool peers_known = true;
    for (std::size_t r = 0; r < ranked.size() && r < live.size(); ++r) {
      const NodeInfo* info = coordinator_.find(live[r]);
      peers_known = peers_known && info != nullptr && !info->hello.peer_endpoint.empty();
    }
    const bool exchange = strategy != Strategy::Gather && ranked.size() >= 2 && peers_known;
    WorkLoop loop(coordinator_, cancel_);
    const auto t1 = SteadyClock::now();

    if (!exchange) {
      // Gather: every part's partial image to the coordinator, composited here in rank order.
      rep.compositing = to_string(Strategy::Gather);
      FrameRequest request;
      request.frame_id = frame_id;
      request.settings = settings;
      request.format = format;
      request.parts = std::move(ranked);
      FrameOutcome outcome = loop.render_frame(request, options_.frame_deadline);
      rep.seconds_nodes += seconds_since(t1);
      rep.reassigned += outcome.reassigned;
      rep.stale_dropped += outcome.stale_dropped;
      rep.part_seconds = outcome.part_seconds;
      rep.part_bytes = outcome.part_bytes;
      if (!outcome.complete && cancel_ != nullptr && *cancel_)
        throw std::runtime_error("interrupted during cluster frame " + std::to_string(frame_id));
      if (!outcome.complete) {
        std::string what;
        for (const auto& m : outcome.missing)
          what += (what.empty() ? "" : "; ") + m;
        throw std::runtime_error("cluster frame " + std::to_string(frame_id) +
                                 " incomplete: missing " + what);
      }
      for (const auto b : outcome.part_bytes)
        rep.bytes_gathered += b;
      for (const double t : outcome.render_seconds)
        rep.seconds_render_max = std::max(rep.seconds_render_max, t);
      const auto t2 = SteadyClock::now();
      const PartialImage result = composite(outcome.partials, op);
      render::Image image = image_from_partial(result, rf.desc.width, rf.desc.height);
      rep.final_pieces = static_cast<int>(outcome.partials.size());
      rep.seconds_composite += seconds_since(t2);
      rep.seconds_total = seconds_since(t0);
      if (report != nullptr) *report = std::move(rep);
      return image;
    }

    // Between the nodes: each rank gets its rounds of the schedule with its WORK.
    const int ranks = static_cast<int>(ranked.size());
    const Schedule schedule = exchange_schedule(strategy, ranks, screen);
    ExchangeRequest request;
    request.frame_id = frame_id;
    request.settings = settings;
    std::vector<PeerAddress> peers;
    for (int r = 0; r < ranks; ++r) {
      const NodeInfo* info = coordinator_.find(live[static_cast<std::size_t>(r)]);
      peers.push_back({info->hello.peer_endpoint, info->hello.peer_public_key});
      request.nodes.push_back(live[static_cast<std::size_t>(r)]);
    }
    const auto deadline_ms = static_cast<std::uint32_t>(
        std::clamp<std::int64_t>(options_.frame_deadline.count(), 1, 0xffffffffLL));
    for (int r = 0; r < ranks; ++r)
      request.plans.push_back(plan_for(schedule, r, op, format, peers, deadline_ms));
    request.parts = std::move(ranked);
    ExchangeOutcome outcome = loop.exchange_frame(request, options_.frame_deadline);
    rep.seconds_nodes += seconds_since(t1);
    rep.stale_dropped += outcome.stale_dropped;
    if (!outcome.complete) {
      if (cancel_ != nullptr && *cancel_)
        throw std::runtime_error("interrupted during cluster frame " + std::to_string(frame_id));
      rep.retries.push_back("frame " + std::to_string(frame_id) + " (" + to_string(strategy) +
                            " on " + std::to_string(ranks) + " nodes): " + outcome.failure);
      if (++exchange_failures >= 2) strategy = Strategy::Gather;
      continue;
    }
    rep.compositing = to_string(strategy);
    rep.part_seconds = outcome.rank_seconds;
    rep.part_bytes = outcome.rank_bytes;
    rep.bytes_exchange = outcome.peer_bytes;
    rep.final_pieces = 0;
    for (std::size_t r = 0; r < outcome.pieces.size(); ++r) {
      rep.bytes_gathered += outcome.rank_bytes[r];
      if (!outcome.pieces[r].rect.empty()) ++rep.final_pieces;
      rep.seconds_render_max = std::max(rep.seconds_render_max, outcome.render_seconds[r]);
      rep.seconds_exchange = std::max(rep.seconds_exchange, outcome.exchange_seconds[r]);
    }
    const auto t2 = SteadyClock::now();
    // The final pieces are disjoint (swap, radix-k) or one (tree): this only places them.
    const PartialImage result = composite(outcome.pieces, op);
    render::Image image = image_from_partial(result, rf.desc.width, rf.desc.height);
    rep.seconds_composite += seconds_since(t2);
    rep.seconds_total = seconds_since(t0);
    if (report != nullptr) *report = std::move(rep);
    return image;
  }
}

} // namespace amrvr::cluster
