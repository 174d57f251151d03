// Remote frames end to end: a real `amrvr coordinator --serve` process with 2 real `amrvr node`
// processes (LP_NUM_THREADS=1 each, lavapipe) answering a RemoteClient in this process. Oracles:
// the same scene through `amrvr cluster --local 2 --out` (same decomposition and compositing: the
// lossless frame must equal its PNG pixel for pixel) and through the single-process `amrvr render`
// (within 2/255 per channel: float16 partial images on the cluster side). Moving frames are JPEG
// within a stated PSNR (28 dB at quality 80). Also a whole CURVE session of real processes on
// loopback: each key is let in only on the socket whose allow-list names it. Without Vulkan
// nothing here is built.
#include "cluster/keys.hpp"
#include "cluster/local_nodes.hpp"
#include "cluster/remote_client.hpp"
#include "io/image.hpp"
#include "render/scene.hpp"
#include "support/image_compare.hpp"
#include "support/temp_dir.hpp"

#include <doctest/doctest.h>

#ifdef AMRVR_WITH_VULKAN
#include "support/xvfb.hpp"
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstring>
#include <fcntl.h>

#include <fstream>
#include <spawn.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

extern char** environ;

using namespace amrvr;
using namespace std::chrono_literals;

using amrvr::test::max_channel_diff;
using amrvr::test::psnr_rgb;

namespace {

// One child process, SIGTERMed (then SIGKILLed) and reaped by the destructor. With `stderr_path`
// its stderr goes to that file.
class Child {
public:
  explicit Child(std::vector<std::string> args, const std::string& stderr_path = {}) {
    std::vector<char*> argv;
    for (auto& a : args)
      argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    if (!stderr_path.empty())
      posix_spawn_file_actions_addopen(&actions, 2, stderr_path.c_str(),
                                       O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int rc = posix_spawn(&pid_, AMRVR_BINARY, &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    REQUIRE_MESSAGE(rc == 0, "posix_spawn: ", std::strerror(rc));
  }
  ~Child() {
    if (pid_ > 0) (void)stop();
  }
  // SIGTERM, wait up to 10 s, else SIGKILL; the exit status (-1 if it had to be killed).
  int stop() {
    ::kill(pid_, SIGTERM);
    int status = 0;
    for (int i = 0; i < 1000; ++i) {
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = 0;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      std::this_thread::sleep_for(10ms);
    }
    ::kill(pid_, SIGKILL);
    while (waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
    pid_ = 0;
    return -1;
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

private:
  pid_t pid_ = 0;
};

std::optional<cluster::RemoteFrame> frame_answering(cluster::RemoteClient& c, std::uint64_t id,
                                                    std::chrono::milliseconds within) {
  const auto end = cluster::Clock::now() + within;
  while (cluster::Clock::now() < end)
    if (auto f = c.poll(100ms); f && f->request_id == id) return f;
  return std::nullopt;
}

// Waits (at most `within`, against hangs) until the file holds `text`.
bool file_shows(const std::filesystem::path& file, const std::string& text,
                std::chrono::milliseconds within) {
  const auto end = cluster::Clock::now() + within;
  while (cluster::Clock::now() < end) {
    std::ifstream in(file);
    const std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (all.find(text) != std::string::npos) return true;
    std::this_thread::sleep_for(100ms);
  }
  return false;
}

cluster::CurveSettings viewer_keys(const cluster::KeyPair& own, const std::string& server_key) {
  cluster::CurveSettings c;
  c.public_key = own.public_key;
  c.secret_key = own.secret_key;
  c.server_public_key = server_key;
  return c;
}

} // namespace

TEST_CASE("remote e2e: coordinator --serve with 2 nodes answers a viewer, JPEG moving, lossless at "
          "rest") {
  test::TempDir dir("amrvr-remote");
  const std::string nodes_ep = "ipc://" + (dir / "nodes").string();
  const std::string view_ep = "ipc://" + (dir / "view").string();

  render::Scene scene;
  scene.dataset = "preset:small";
  scene.frame.width = 64;
  scene.frame.height = 64;
  scene.renderer.name = amrvr::render::RendererKind::Vulkan;
  scene.renderer.target = amrvr::render::TargetFormat::Rgba32f;
  render::Camera cam;
  cam.eye = {1.7, 1.3, 1.4};
  cam.center = {0.5, 0.5, 0.5};
  cam.up = {0, 0, 1};
  scene.frame.camera = cam;
  render::TfSpec tf; // bright enough that most pixels carry colour
  tf.preset = "viridis";
  tf.opacity = 1.0;
  tf.range = std::array<double, 2>{1.0, 1.4};
  scene.tf = tf;
  render::write_scene(dir / "scene.json", scene);

  // The oracles first, while the machine is quiet.
  const std::string bin = AMRVR_BINARY;
  std::string out;
  REQUIRE_MESSAGE(test::run_command("LP_NUM_THREADS=1 " + bin + " render --scene " +
                                        (dir / "scene.json").string() + " --out " +
                                        (dir / "single.png").string() + " --quiet",
                                    &out) == 0,
                  out);
  REQUIRE_MESSAGE(test::run_command(bin + " cluster --local 2 --scene " +
                                        (dir / "scene.json").string() + " --out " +
                                        (dir / "cluster.png").string() + " --quiet",
                                    &out) == 0,
                  out);
  const io::Rgba8Image single = io::read_png(dir / "single.png");
  const io::Rgba8Image clustered = io::read_png(dir / "cluster.png");
  int lit = 0;
  for (std::size_t p = 0; p < single.rgba.size(); p += 4)
    lit += single.rgba[p] + single.rgba[p + 1] + single.rgba[p + 2] > 30 ? 1 : 0;
  REQUIRE(lit > 300); // the frame shows something

  Child coordinator({"amrvr", "coordinator", "--listen", nodes_ep, "--nodes", "2", "--wait", "60",
                     "--serve", view_ep, "preset:small"});
  cluster::LocalNodes nodes;
  cluster::LocalNodeOptions no;
  no.executable = AMRVR_BINARY;
  nodes.start(nodes_ep, "remote-0", no);
  nodes.start(nodes_ep, "remote-1", no);

  cluster::RemoteClientOptions co;
  co.timeout = 60s; // the coordinator serves once both nodes have joined
  cluster::RemoteClient client(view_ep, co);

  // The viewer's scene names another data set: the server renders only its own.
  render::Scene asked = scene;
  asked.dataset = "preset:bubble";
  const auto moving = frame_answering(client, client.request(asked, true), 90s);
  REQUIRE(moving);
  CHECK(moving->encoding == cluster::remote::Encoding::Jpeg);
  CHECK(moving->width == 64);
  const double psnr = psnr_rgb(moving->rgba, clustered.rgba);
  MESSAGE("moving frame: JPEG ", moving->encoded_bytes, " bytes, PSNR ", psnr, " dB; render ",
          moving->render_seconds, " s, round trip ", moving->round_trip_seconds, " s");
  CHECK(psnr > 28.0); // quality 80 on a 64x64 frame with sharp blob edges (measured 31.3 dB)

  const auto still = frame_answering(client, client.request(asked, false), 60s);
  REQUIRE(still);
  CHECK(still->encoding == cluster::remote::Encoding::Png);
  MESSAGE("resting frame: PNG ", still->encoded_bytes,
          " bytes; max channel difference to the "
          "single-process render ",
          max_channel_diff(still->rgba, single.rgba), "/255");
  CHECK(still->rgba == clustered.rgba); // lossless: exactly the cluster's own PNG
  CHECK(max_channel_diff(still->rgba, single.rgba) <= 2);

  CHECK(coordinator.stop() == 0); // SIGTERM ends serving cleanly
}
TEST_CASE("remote e2e: amrvr view --remote shows the coordinator's frames, reduced while moving, "
          "lossless at rest (Xvfb)") {
  if (!test::have_xvfb()) {
    MESSAGE("Xvfb not installed: skipped");
    return;
  }
  test::TempDir dir("amrvr-remote-view");
  const std::string nodes_ep = "ipc://" + (dir / "nodes").string();
  const std::string view_ep = "ipc://" + (dir / "view").string();
  const std::string bin = AMRVR_BINARY;
  // The view the viewer ends on (the last key frame), rendered by one process as the oracle.
  const std::string common = " --size 80x64 --tf viridis --tf-opacity 0.8";
  std::string out;
  REQUIRE_MESSAGE(test::run_command("LP_NUM_THREADS=1 " + bin +
                                        " render preset:small --eye 1.6,-1.2,1.3" + common +
                                        " --out " + (dir / "single.png").string() + " --quiet",
                                    &out) == 0,
                  out);
  {
    std::ofstream path(dir / "path.json");
    path << R"({"format_version": 1, "keyframes": [
      {"frame": 0, "eye": [1.7, 1.3, 1.4], "center": [0.5, 0.5, 0.5]},
      {"frame": 4, "eye": [1.6, -1.2, 1.3], "center": [0.5, 0.5, 0.5]}]})";
  }
  Child coordinator({"amrvr", "coordinator", "--listen", nodes_ep, "--nodes", "2", "--wait", "60",
                     "--serve", view_ep, "preset:small"});
  cluster::LocalNodes nodes;
  cluster::LocalNodeOptions no;
  no.executable = AMRVR_BINARY;
  nodes.start(nodes_ep, "view-0", no);
  nodes.start(nodes_ep, "view-1", no);
  const test::Xvfb x;
  const std::string shot = (dir / "shot.png").string(), times = (dir / "times.csv").string();
  const int rc = test::run_command(
      "DISPLAY=" + x.display() + " " + bin + " view --remote " + view_ep + " preset:small" +
          common + " --camera-path " + (dir / "path.json").string() +
          " --remote-timeout 90 --validation --no-key-list --screenshot " + shot +
          " --frame-times " + times,
      &out);
  CAPTURE(out);
  REQUIRE(rc == 0);
  CHECK(out.find("remote: ") != std::string::npos);
  // Frames while the camera moved came as reduced-size frames, then the full-quality one.
  std::ifstream csv(times);
  std::string line;
  int moving = 0, full = 0;
  while (std::getline(csv, line)) {
    moving += line.find(",moving,") != std::string::npos ? 1 : 0;
    full += line.find(",full,") != std::string::npos ? 1 : 0;
  }
  CHECK(moving >= 1);
  CHECK(full >= 1);
  const io::Rgba8Image got = io::read_png(shot), want = io::read_png(dir / "single.png");
  REQUIRE(got.width == want.width);
  REQUIRE(got.height == want.height);
  int lit = 0;
  for (std::size_t p = 0; p < want.rgba.size(); p += 4)
    lit += want.rgba[p] + want.rgba[p + 1] + want.rgba[p + 2] > 30;
  CHECK(lit > 300);
  // The resting frame is lossless: the cluster's render of the view, within 2/255 of one process.
  CHECK(max_channel_diff(got.rgba, want.rgba) <= 2);
  MESSAGE("view --remote: final frame within ", max_channel_diff(got.rgba, want.rgba),
          "/255 of the single-process render");
  CHECK(coordinator.stop() == 0);
}

TEST_CASE("remote e2e: a CURVE session of real processes admits each key only on the socket that "
          "lists it") {
  test::TempDir dir("amrvr-curve-e2e");
  const cluster::KeyPair coord = cluster::generate_keypair(), node = cluster::generate_keypair(),
                         viewer = cluster::generate_keypair();
  cluster::write_keypair(dir / "coord", coord);
  cluster::write_keypair(dir / "node", node);
  cluster::write_keypair(dir / "viewer", viewer);
  const std::string nodes_ep = "ipc://" + (dir / "nodes").string();
  const std::string view_ep = "ipc://" + (dir / "view").string();
  const std::filesystem::path log = dir / "coordinator.log";
  Child coordinator({"amrvr", "coordinator", "--listen", nodes_ep, "--nodes", "1", "--wait", "120",
                     "--serve", view_ep, "--curve-key", (dir / "coord.key").string(),
                     "--allow-nodes", (dir / "node.pub").string(), "--allow-viewers",
                     (dir / "viewer.pub").string(), "preset:small"},
                    log.string());
  cluster::LocalNodes nodes;
  cluster::LocalNodeOptions no;
  no.executable = AMRVR_BINARY;
  // A viewer's key is refused on the node socket: the coordinator says so, and goes on waiting.
  no.extra_args = {"--curve-key", (dir / "viewer.key").string(), "--server-key",
                   (dir / "coord.pub").string()};
  nodes.start(nodes_ep, "viewer-as-node", no);
  CHECK(file_shows(log, "refused on amrvr-nodes", 90s));
  no.extra_args = {"--curve-key", (dir / "node.key").string(), "--server-key",
                   (dir / "coord.pub").string()};
  nodes.start(nodes_ep, "node", no);

  render::Scene scene;
  scene.dataset = "preset:small";
  scene.frame.width = 32;
  scene.frame.height = 32;
  scene.renderer.name = amrvr::render::RendererKind::Vulkan;
  cluster::RemoteClientOptions co;
  co.timeout = 90s; // the coordinator serves once the node has joined
  co.curve = viewer_keys(viewer, coord.public_key);
  {
    cluster::RemoteClient client(view_ep, co);
    const auto f = frame_answering(client, client.request(scene, false), 120s);
    REQUIRE(f);
    CHECK(f->width == 32);
  }
  // A node's key is refused on the viewer socket: no frame, and the coordinator names the socket.
  co.timeout = 2s;
  co.curve = viewer_keys(node, coord.public_key);
  cluster::RemoteClient node_as_viewer(view_ep, co);
  const std::uint64_t id = node_as_viewer.request(scene, false);
  CHECK_THROWS_AS((void)frame_answering(node_as_viewer, id, 10s), cluster::RemoteError);
  CHECK(file_shows(log, "refused on amrvr-viewers", 10s));
  CHECK(coordinator.stop() == 0);
}
#endif
