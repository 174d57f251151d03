// "Each renderer setting given to each command reaches the renderer", for the cluster: the
// command line of `cluster --local` and `coordinator` gives the scene (--save-scene writes it), and
// the coordinator's session hands that scene to its nodes as the WORK settings, which a node's
// SceneRenderer applies. Every setting is away from its default, so none passes by being left
// alone. Real lavapipe nodes; without Vulkan these cases are not built.
#include "cluster/scene_renderer.hpp"
#include "cluster/session.hpp"
#include "cluster/work_loop.hpp"
#include "render/scene.hpp"
#include "support/renderer_settings_given.hpp"
#include "support/temp_dir.hpp"

#include <doctest/doctest.h>

#ifdef AMRVR_WITH_VULKAN
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <string>
#include <thread>

namespace cl = amrvr::cluster;
namespace rn = amrvr::render;
namespace test = amrvr::test;
using namespace std::chrono_literals;

namespace {

// The frame settings given with the renderer's, each away from its default too.
constexpr const char* kFrameGiven = " --mode emission --sampling linear --max-level 1 --tf magma";

void check_frame_given(const rn::Scene& s) {
  CHECK(s.frame.mode == rn::RenderMode::Emission);
  CHECK(s.frame.sampling == rn::Sampling::Linear);
  CHECK(s.frame.max_level == 1);
  REQUIRE(s.tf);
  CHECK(s.tf->preset == "magma");
}

// A PartialRenderer that keeps the WORK settings it was given and draws with a node's renderer.
class Capturing : public cl::PartialRenderer {
public:
  explicit Capturing(cl::SceneRenderer& inner) : inner_(inner) {}
  cl::PartialImage render(std::span<const std::uint32_t> patches,
                          std::string_view settings) override {
    last_settings = std::string(settings);
    return inner_.render(patches, settings);
  }
  std::string last_settings;

private:
  cl::SceneRenderer& inner_;
};

// What `coordinator` makes of the settings given: it saves its scene before waiting for nodes,
// and none comes, so it ends there with an error.
rn::Scene coordinator_scene(const test::TempDir& dir) {
  std::string out;
  const int rc = test::run_command(
      std::string(AMRVR_BINARY) + " coordinator --nodes 1 --wait 0.1 preset:small" +
          test::kRendererSettingsGivenBesidesName + kFrameGiven + " --size 16x12 --out " +
          (dir / "k.png").string() + " --save-scene " + (dir / "k.json").string() + " 2>&1",
      &out);
  INFO(out);
  CHECK(rc != 0); // no node joins
  CHECK(out.find("only 0 of 1 nodes joined") != std::string::npos);
  return rn::read_scene(dir / "k.json");
}

} // namespace

TEST_CASE("cluster settings: each renderer and frame setting given to `cluster --local` and "
          "`coordinator` reaches the scene they render") {
  test::TempDir dir("amrvr-cluster-settings");
  const std::string settings =
      std::string(test::kRendererSettingsGivenBesidesName) + kFrameGiven + " --size 16x12";
  SUBCASE("cluster --local 1 renders the frame") {
    std::string out;
    const int rc = test::run_command("LP_NUM_THREADS=1 " + std::string(AMRVR_BINARY) +
                                         " cluster --local 1 preset:small" + settings +
                                         " --quiet --out " + (dir / "c.png").string() +
                                         " --save-scene " + (dir / "c.json").string() + " 2>&1",
                                     &out);
    INFO(out);
    REQUIRE(rc == 0);
    const rn::Scene s = rn::read_scene(dir / "c.json");
    test::check_renderer_settings_given(s.renderer, rn::RendererKind::Vulkan);
    check_frame_given(s);
  }
  SUBCASE("coordinator: the scene is read (and saved) before the wait for nodes") {
    const rn::Scene s = coordinator_scene(dir);
    test::check_renderer_settings_given(s.renderer, rn::RendererKind::Vulkan);
    check_frame_given(s);
  }
  SUBCASE("the renderer a node does not have is refused before any node starts") {
    std::string out;
    const int rc = test::run_command(std::string(AMRVR_BINARY) +
                                         " coordinator --nodes 1 preset:small --renderer cpu "
                                         "--out " +
                                         (dir / "x.png").string() + " 2>&1",
                                     &out);
    CHECK(rc != 0);
    CHECK(out.find("--renderer cpu: render nodes draw with the Vulkan slicer") !=
          std::string::npos);
    CHECK(out.find("waiting") == std::string::npos);
  }
}

TEST_CASE("cluster settings: the session's WORK carries every renderer and frame setting, and the "
          "node's renderer applies them") {
  // The scene the coordinator's command line gives (see above), handed to a session here.
  test::TempDir dir("amrvr-cluster-work");
  const rn::Scene scene = coordinator_scene(dir);

  setenv("LP_NUM_THREADS", "1", 1);
  zmq::context_t ctx;
  cl::TransportOptions quiet;
  quiet.log = [](std::string_view) {};
  cl::Coordinator coordinator(ctx, "tcp://127.0.0.1:*", quiet);
  cl::Session session(coordinator, cl::SessionOptions{});
  std::atomic<bool> stop{false};
  std::string captured;
  rn::RendererSettings applied;
  std::thread node([&] {
    cl::SceneRenderer renderer;
    Capturing capturing(renderer);
    cl::NodeConnection connection(ctx, coordinator.endpoint(), cl::Hello{0, "settings", "", ""},
                                  quiet);
    cl::serve(connection, capturing, stop, 10ms);
    captured = capturing.last_settings;
    applied = renderer.stats().renderer;
  });
  struct JoinOnExit { // a failed REQUIRE below must not leave the thread running
    std::atomic<bool>& stop;
    std::thread& t;
    ~JoinOnExit() {
      stop = true;
      if (t.joinable()) t.join();
    }
  } join{stop, node};
  REQUIRE(session.wait_for_nodes(1, 60s));
  CHECK(session.render(scene).width == 16);
  stop = true;
  node.join();

  REQUIRE(!captured.empty());
  const rn::Scene wire = rn::scene_from_json(captured, "WORK settings");
  test::check_renderer_settings_given(wire.renderer, rn::RendererKind::Vulkan);
  check_frame_given(wire);
  test::check_renderer_settings_given(applied, rn::RendererKind::Vulkan);
}

#endif
