// Cluster sessions end to end: a coordinator Session in this process and real `amrvr node`
// processes (LP_NUM_THREADS=1 each) on lavapipe. Oracle: the single-process Vulkan slicer drawing
// every patch of the same frame; the cluster image must match it, relative to the frame's peak,
// within 1e-4 where the frame is drawn into rgba32f (its partial images travel as float32) and
// 2e-3 in the default rgba16f target, for every mode, both decompositions and every compositing
// strategy.
// Tree, swap and radix-k run between the nodes (peer sockets): the report must show pieces sent
// node to node and only final pieces at the coordinator. Also: a node SIGKILLed mid-session
// (gather) and mid-frame (tree, swap), a node joining later, a malformed message. Without Vulkan
// these cases are not built (the ASan build runs the transport, codec and CURVE tests instead).
#include "cluster/local_nodes.hpp"
#include "cluster/scene_renderer.hpp"
#include "cluster/session.hpp"
#include "io/dataset.hpp"
#include "render/level_of_detail.hpp"
#include "render/scene.hpp"
#include "spatial/kd_tree.hpp"

#include <doctest/doctest.h>

#ifdef AMRVR_WITH_VULKAN
#include "vk/context.hpp"
#include "vk/slice_renderer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <memory>
#include <thread>

using namespace amrvr;
using namespace std::chrono_literals;

namespace {

cluster::TransportOptions quiet_transport() {
  cluster::TransportOptions t;
  t.log = [](std::string_view) {};
  return t;
}

cluster::LocalNodeOptions node_options() {
  cluster::LocalNodeOptions o;
  o.executable = AMRVR_BINARY;
  return o;
}

// A coordinator, its session and `n` node processes; everything stops with the object.
struct LocalCluster {
  zmq::context_t ctx;
  cluster::Coordinator coordinator;
  cluster::LocalNodes nodes;
  cluster::Session session;
  explicit LocalCluster(int n)
      : coordinator(ctx, "tcp://127.0.0.1:*", quiet_transport()),
        session(coordinator, cluster::SessionOptions{}) {
    for (int i = 0; i < n; ++i)
      nodes.start(coordinator.endpoint(), "test-" + std::to_string(i), node_options());
    REQUIRE(session.wait_for_nodes(static_cast<std::size_t>(n), 60s));
  }
};

LocalCluster& shared_cluster() {
  static LocalCluster c(3);
  return c;
}

LocalCluster& two_node_cluster() {
  static LocalCluster c(2);
  return c;
}

// The single-process oracle: one slicer drawing all patches, kept per data set. `stats`: what
// the slicer drew into (the target the cluster's wire format must follow).
struct Reference {
  std::unique_ptr<vk::Context> ctx;
  std::map<std::string, amr::Hierarchy> datasets;
  render::Image render(const render::Scene& scene, vk::SliceRenderStats* stats = nullptr) {
    if (!ctx) {
      setenv("LP_NUM_THREADS", "1", 1);
      ctx = std::make_unique<vk::Context>();
    }
    auto it = datasets.find(scene.dataset);
    if (it == datasets.end())
      it = datasets.emplace(scene.dataset, io::open_dataset(scene.dataset)).first;
    const amr::Hierarchy& h = it->second;
    const render::ResolvedFrame rf = render::resolve(render::frame_of(scene, h), h);
    const spatial::KdTree tree = render::frame_tree(h, rf);
    vk::SliceRendererOptions so;
    so.target = scene.renderer.target;
    vk::SliceRenderer slicer(*ctx, h, so);
    return slicer.render(tree, rf, stats);
  }
};

Reference& reference() {
  static Reference r;
  return r;
}

render::Scene scene_of(const std::string& dataset, render::RenderMode mode, int max_level = -1) {
  render::Scene s;
  s.dataset = dataset;
  s.frame.width = 96;
  s.frame.height = 96;
  s.frame.mode = mode;
  s.frame.max_level = max_level;
  s.renderer.name = amrvr::render::RendererKind::Vulkan;
  // A float32 target on both sides: then the difference is the cluster's own doing (the order
  // of float32 compositing), and the partial images travel as float32.
  s.renderer.target = amrvr::render::TargetFormat::Rgba32f;
  if (mode != render::RenderMode::Dvr) {
    render::TfSpec tf;
    tf.preset = "viridis";
    s.tf = tf;
  }
  return s;
}

double max_abs_diff(const render::Image& a, const render::Image& b) {
  REQUIRE(a.width == b.width);
  REQUIRE(a.height == b.height);
  double d = 0.0;
  for (std::size_t i = 0; i < a.rgba.size(); ++i)
    d = std::max(d, std::abs(a.rgba[i] - b.rgba[i]));
  return d;
}

double peak(const render::Image& a) {
  double m = 0.0;
  for (const double v : a.rgba)
    m = std::max(m, std::abs(v));
  return m;
}

double max_alpha(const render::Image& a) {
  double m = 0.0;
  for (std::size_t i = 3; i < a.rgba.size(); i += 4)
    m = std::max(m, a.rgba[i]);
  return m;
}

// What a frame's report must say about how it was composited.
void check_compositing(const cluster::FrameReport& rep, cluster::Strategy strategy) {
  CHECK(rep.attempts == 1);
  CHECK(rep.compositing == cluster::to_string(strategy));
  if (strategy == cluster::Strategy::Gather) {
    CHECK(rep.bytes_exchange == 0);
    CHECK(rep.final_pieces == rep.parts);
    return;
  }
  // The pieces went node to node; the coordinator got only the final ones: the tree's root
  // image, or one owned region per node for swap and radix-k (disjoint, so together no more
  // than the screen's pixels).
  CHECK(rep.bytes_exchange > 0);
  if (strategy == cluster::Strategy::Tree)
    CHECK(rep.final_pieces == 1);
  else
    CHECK(rep.final_pieces >= 2);
  CHECK(rep.part_bytes.size() == static_cast<std::size_t>(rep.parts));
}

// Issue 17: relative to the peak, 1e-4 for rgba32f frames, 2e-3 in the default target. Returns
// the largest difference over the cases, relative to the peak.
double check_equal_to_reference(LocalCluster& c, const render::Scene& scene, int nodes = 3) {
  const render::Scene wire = c.session.wire_scene(scene);
  vk::SliceRenderStats ref_stats;
  const render::Image ref = reference().render(wire, &ref_stats);
  REQUIRE(max_alpha(ref) > 0.05); // the frame shows something, so a blank image cannot pass
  // The wire carries what the single process drew into: float32 for rgba32f (asked, or chosen
  // for an emission frame or a dvr frame predicted to stagnate), float16 otherwise.
  const bool exact = ref_stats.target == render::TargetFormat::Rgba32f;
  const double bound =
      (scene.renderer.target == render::TargetFormat::Rgba32f ? 1e-4 : 2e-3) * peak(ref);
  double worst = 0.0;
  for (const auto method :
       {spatial::DecompositionMethod::CostRange, spatial::DecompositionMethod::DomainBlock})
    for (const auto strategy : {cluster::Strategy::Gather, cluster::Strategy::Tree,
                                cluster::Strategy::BinarySwap, cluster::Strategy::RadixK}) {
      c.session.set_options({method, strategy, 60s});
      cluster::FrameReport rep;
      const render::Image img = c.session.render(scene, &rep);
      INFO(scene.dataset, " ", render::to_string(scene.frame.mode), " ",
           render::to_string(scene.renderer.target), " (drawn into ",
           render::to_string(ref_stats.target), ") ", spatial::to_string(method), " ",
           cluster::to_string(strategy), " on ", nodes);
      CHECK(rep.nodes == nodes);
      CHECK(rep.parts >= 2);
      check_compositing(rep, strategy);
      CHECK(rep.format == (exact ? cluster::PixelFormat::Rgba32F : cluster::PixelFormat::Rgba16F));
      const double d = max_abs_diff(img, ref);
      worst = std::max(worst, d / peak(ref));
      CAPTURE(d);
      CAPTURE(bound);
      CHECK(d <= bound);
      // Gathered pixels: every partial image for gather, at most a screen's worth for the
      // tree's one image or the disjoint owned regions.
      if (strategy != cluster::Strategy::Gather)
        CHECK(rep.bytes_gathered <= static_cast<std::size_t>(img.width * img.height) *
                                        cluster::bytes_per_pixel(rep.format));
    }
  return worst;
}

} // namespace

TEST_CASE("cluster: small on 3 nodes equals the single process in every mode and target, both "
          "decompositions and every compositing strategy, oblique perspective views") {
  // Issue 17 part 3: 48x36 keeps the 3 x 2 x 2 x 4 frames cheap on lavapipe, and the same three
  // node processes serve them all. Each mode gets its own oblique view.
  LocalCluster& c = shared_cluster();
  const std::pair<render::RenderMode, render::Camera> views[] = {
      {render::RenderMode::Dvr,
       render::Camera::perspective({1.6, -1.2, 1.1}, {0.5, 0.5, 0.5}, {0, 0, 1}, 35.0)},
      {render::RenderMode::Emission,
       render::Camera::perspective({-0.9, 1.7, -0.6}, {0.45, 0.55, 0.5}, {0, 0, 1}, 40.0)},
      {render::RenderMode::Mip,
       render::Camera::perspective({1.9, 1.3, -0.8}, {0.5, 0.45, 0.55}, {0, 0, 1}, 38.0)},
  };
  for (const auto& [mode, camera] : views)
    for (const auto target :
         {render::TargetFormat::Rgba32f, render::TargetFormat::Rgba16f /* the default */}) {
      render::Scene s = scene_of("preset:small", mode);
      s.frame.width = 48;
      s.frame.height = 36;
      s.frame.camera = camera;
      s.renderer.target = target;
      const double worst = check_equal_to_reference(c, s);
      MESSAGE(std::string(render::to_string(mode))
              << " " << std::string(render::to_string(target))
              << ": largest cluster vs single-process difference " << worst << " of the peak");
    }
}

TEST_CASE("cluster: a dvr frame kept in rgba16f on 3 nodes is within 2e-3 of the single process" *
          doctest::may_fail()) {
  // The default target's dvr frames of the case above are predicted to stagnate and drawn into
  // rgba32f; at half a sample per cell and max level 1 the prediction holds rgba16f, so float16
  // partial images composite `over` here. Not met yet (may_fail): each node rounds its partial
  // image along its own blend path from transparent, so the two float16 images differ by more
  // than 2e-3 (docs/numerics.md).
  LocalCluster& c = shared_cluster();
  render::Scene s = scene_of("preset:small", render::RenderMode::Dvr, 1);
  s.frame.width = 48;
  s.frame.height = 36;
  s.frame.samples_per_cell = 0.5;
  s.frame.camera = render::Camera::perspective({1.6, -1.2, 1.1}, {0.5, 0.5, 0.5}, {0, 0, 1}, 35.0);
  s.renderer.target = render::TargetFormat::Rgba16f;
  vk::SliceRenderStats st;
  (void)reference().render(c.session.wire_scene(s), &st);
  REQUIRE(st.target == render::TargetFormat::Rgba16f);
  MESSAGE("dvr rgba16f, drawn into rgba16f: largest cluster vs single-process difference "
          << check_equal_to_reference(c, s) << " of the peak");
}

TEST_CASE("cluster: bubble on 3 nodes equals the single-process slicer") {
  LocalCluster& c = shared_cluster();
  render::Scene s = scene_of("preset:bubble", render::RenderMode::Dvr, 1);
  s.frame.camera = render::Camera::perspective({1.6, -1.2, 1.1}, {0.5, 0.5, 0.5}, {0, 0, 1}, 35.0);
  check_equal_to_reference(c, s);
}

TEST_CASE("cluster: a level-of-detail frame on 3 nodes equals the single-process one") {
  // The coordinator and every node build the same camera-dependent tree from the wire scene, so
  // the patch indices of WORK name the same patches.
  LocalCluster& c = shared_cluster();
  render::Scene s = scene_of("preset:bubble", render::RenderMode::Dvr);
  s.frame.camera = render::Camera::perspective({1.6, -1.2, 1.1}, {0.5, 0.5, 0.5}, {0, 0, 1}, 35.0);
  const render::Image full = reference().render(c.session.wire_scene(s));
  s.frame.lod_pixels = 2.0;
  const render::Image lod = reference().render(c.session.wire_scene(s));
  CHECK(max_abs_diff(full, lod) > 1e-3); // level of detail drew coarser levels
  check_equal_to_reference(c, s);
}

TEST_CASE("cluster: small and bubble on 2 nodes equal the single-process slicer") {
  LocalCluster& c = two_node_cluster();
  check_equal_to_reference(c, scene_of("preset:small", render::RenderMode::Dvr), 2);
  render::Scene s = scene_of("preset:bubble", render::RenderMode::Dvr, 1);
  s.frame.camera = render::Camera::perspective({1.6, -1.2, 1.1}, {0.5, 0.5, 0.5}, {0, 0, 1}, 35.0);
  check_equal_to_reference(c, s, 2);
}

TEST_CASE("cluster: a malformed message gets ERROR and the frame still renders") {
  LocalCluster& c = shared_cluster();
  zmq::socket_t rogue(c.ctx, zmq::socket_type::dealer);
  rogue.set(zmq::sockopt::linger, 0);
  rogue.connect(c.coordinator.endpoint());
  // A WORK from protocol version 99: well framed, wrong version.
  const std::string bad_id("AMRVR\x63\x00", 7);
  rogue.send(zmq::buffer(bad_id), zmq::send_flags::sndmore);
  rogue.send(zmq::str_buffer("\x03"), zmq::send_flags::sndmore);
  rogue.send(zmq::str_buffer(""), zmq::send_flags::sndmore);
  rogue.send(zmq::str_buffer(""), zmq::send_flags::none);
  const render::Scene scene = scene_of("preset:small", render::RenderMode::Dvr);
  c.session.set_options({});
  const render::Image img = c.session.render(scene, nullptr);
  // The rogue's reply arrived during the frame: an ERROR, nothing else.
  zmq_pollitem_t items[] = {{rogue.handle(), 0, ZMQ_POLLIN, 0}};
  REQUIRE(zmq::poll(items, 1, std::chrono::milliseconds{2000}) == 1);
  cluster::Frames reply;
  zmq::message_t part;
  do {
    REQUIRE(rogue.recv(part, zmq::recv_flags::none));
    reply.push_back(part.to_string());
  } while (part.more());
  const cluster::Message m = cluster::decode(reply);
  REQUIRE(std::holds_alternative<cluster::Error>(m));
  CHECK(std::get<cluster::Error>(m).code == cluster::ErrorCode::VersionMismatch);
  CHECK(c.session.live_nodes() == 3);
  CHECK(max_abs_diff(img, reference().render(c.session.wire_scene(scene))) < 5e-3);
}

TEST_CASE("cluster: a node SIGKILLed mid-session and a node joining later") {
  LocalCluster c(3);
  const render::Scene scene = scene_of("preset:small", render::RenderMode::Dvr);
  const render::Image ref = reference().render(c.session.wire_scene(scene));
  cluster::FrameReport rep;
  (void)c.session.render(scene, &rep);
  CHECK(rep.parts == 3);

  // Killed between frames, the node is still live for the coordinator: the next frame hands it
  // work, which never comes back, until the heartbeat expiry (3 s) moves its part elsewhere. Only
  // the expiry can save this frame: without it the frame would end at its deadline (120 s) and
  // render() would throw naming the missing node.
  c.nodes.kill_hard(c.nodes.pids().front());
  const render::Image after_kill = c.session.render(scene, &rep);
  CHECK(rep.nodes == 3);
  CHECK(rep.reassigned >= 1);
  CHECK(rep.attempts == 1);
  CHECK(max_abs_diff(after_kill, ref) < 5e-3);
  CHECK(c.session.live_nodes() == 2);

  c.nodes.start(c.coordinator.endpoint(), "late", node_options());
  REQUIRE(c.session.wait_for_nodes(3, 60s));
  const render::Image after_join = c.session.render(scene, &rep);
  CHECK(rep.nodes == 3);
  CHECK(rep.parts == 3);
  CHECK(rep.reassigned == 0);
  CHECK(max_abs_diff(after_join, ref) < 5e-3);
}

TEST_CASE(
    "cluster: a node SIGKILLed mid-frame with tree or swap compositing: the frame completes") {
  LocalCluster c(4);
  render::Scene scene = scene_of("preset:bubble", render::RenderMode::Dvr, 1);
  scene.frame.camera =
      render::Camera::perspective({1.6, -1.2, 1.1}, {0.5, 0.5, 0.5}, {0, 0, 1}, 35.0);
  const render::Image ref = reference().render(c.session.wire_scene(scene));
  cluster::FrameReport rep;

  // Tree: the node dies as the frame starts. The coordinator still counts it, so it gets WORK
  // and a rank; the others render and wait in the exchange for its pieces until the heartbeat
  // expiry (3 s) ends the attempt, and the frame runs again on the three left.
  c.session.set_options({spatial::DecompositionMethod::CostRange, cluster::Strategy::Tree, 60s});
  (void)c.session.render(scene, &rep);
  check_compositing(rep, cluster::Strategy::Tree);
  c.nodes.kill_hard(c.nodes.pids()[1]);
  const render::Image tree_img = c.session.render(scene, &rep);
  CHECK(rep.attempts == 2);
  REQUIRE(rep.retries.size() == 1);
  // Ended by the death (the deadline, 60 s, would say "by the deadline"), then one more frame.
  CHECK(rep.retries[0].find("died before its final piece") != std::string::npos);
  CHECK(rep.nodes == 3);
  CHECK(rep.compositing == "tree");
  CHECK(max_abs_diff(tree_img, ref) < 5e-3);
  CHECK(c.session.live_nodes() == 3);

  // Swap: killed while the frame is under way (WORK out, nodes rendering or exchanging).
  c.session.set_options(
      {spatial::DecompositionMethod::CostRange, cluster::Strategy::BinarySwap, 60s});
  (void)c.session.render(scene, &rep);
  check_compositing(rep, cluster::Strategy::BinarySwap);
  const double frame_s = rep.seconds_total;
  const pid_t victim = c.nodes.pids()[2];
  std::thread killer([&] {
    std::this_thread::sleep_for(std::chrono::duration<double>(frame_s * 0.3));
    c.nodes.kill_hard(victim);
  });
  const render::Image swap_img = c.session.render(scene, &rep);
  killer.join();
  MESSAGE("swap frame " << frame_s << " s; with the kill " << rep.seconds_total << " s, attempts "
                        << rep.attempts);
  CHECK(max_abs_diff(swap_img, ref) < 5e-3);
  CHECK(rep.attempts >= 1);
  // Whether the kill came before or after the last piece, the next frame runs on the two left.
  const render::Image next = c.session.render(scene, &rep);
  CHECK(max_abs_diff(next, ref) < 5e-3);
  CHECK(rep.nodes == 2);
  CHECK(c.session.live_nodes() == 2);
}

#endif // AMRVR_WITH_VULKAN
