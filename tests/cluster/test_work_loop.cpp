// The coordinator's frame loop against fake renderers in threads: a cluster frame equals the
// single-process render; killed, frozen, failing and late nodes; stale results.
#include "cluster/work_loop.hpp"
#include "fast_heartbeat.hpp"

#include <doctest/doctest.h>

#include <atomic>
#include <cmath>
#include <stdexcept>
#include <thread>

using namespace amrvr::cluster;
using namespace std::chrono_literals;
using amrvr::test::fast_heartbeat;

namespace {

// Patch p paints 3 pixels at x = p .. p+2 with half-transparent colour depending on p, so
// neighbouring patches overlap and any ordering mistake changes the image.
class StripeRenderer : public PartialRenderer {
public:
  explicit StripeRenderer(bool fail = false, std::chrono::milliseconds delay = {})
      : fail_(fail), delay_(delay) {}
  PartialImage render(std::span<const std::uint32_t> patches, std::string_view settings) override {
    std::this_thread::sleep_for(delay_);
    if (fail_) throw std::runtime_error("out of GPU memory (fake)");
    const float gain = settings == "bright" ? 1.0f : 0.5f;
    std::vector<PartialImage> layers;
    for (const auto p : patches) {
      PartialImage img = PartialImage::transparent({static_cast<std::int32_t>(p), 0, 3, 1});
      for (int x = 0; x < 3; ++x) {
        float* px = img.pixel(static_cast<int>(p) + x, 0);
        px[0] = 0.5f * gain * static_cast<float>((p * 7 + 3) % 11) / 10.0f;
        px[1] = 0.5f * static_cast<float>(x) / 2.0f;
        px[2] = 0.05f;
        px[3] = 0.5f;
      }
      layers.push_back(std::move(img));
    }
    return composite(layers, BlendOp::Over);
  }

private:
  bool fail_;
  std::chrono::milliseconds delay_;
};

enum class Mode { Normal, DieOnWork, FreezeOnWork, StaleFirst, Failing, Slow };

class NodeThread {
public:
  NodeThread(zmq::context_t& ctx, const std::string& endpoint, std::string name, Mode mode,
             const TransportOptions& options = fast_heartbeat(3))
      : thread_([this, &ctx, endpoint, name, mode, options] {
          NodeConnection node(ctx, endpoint, Hello{0, name, "", ""}, options);
          StripeRenderer renderer(mode == Mode::Failing, mode == Mode::Slow ? 500ms : 0ms);
          if (mode == Mode::Normal || mode == Mode::Failing || mode == Mode::Slow) {
            serve(node, renderer, stop_, 10ms);
            return;
          }
          while (!stop_) {
            const auto m = node.poll(10ms);
            const auto* w = m ? std::get_if<Work>(&*m) : nullptr;
            if (w == nullptr) continue;
            if (mode == Mode::DieOnWork) return; // the socket closes without a word: killed
            if (mode == Mode::FreezeOnWork) {
              while (!stop_)
                std::this_thread::sleep_for(5ms);
              return;
            }
            Result stale = to_result(w->frame_id - 1, w->part,
                                     renderer.render(w->patches, w->settings), w->format);
            node.send(stale);
            node.send(to_result(w->frame_id, w->part, renderer.render(w->patches, w->settings),
                                w->format));
          }
        }) {}
  ~NodeThread() {
    stop_ = true;
    thread_.join();
  }

private:
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

void wait_for_nodes(WorkLoop& loop, const Coordinator& c, std::size_t n) {
  const auto end = Clock::now() + 10s; // against a hang; joins take milliseconds
  while (c.live_nodes().size() < n && Clock::now() < end)
    loop.idle(10ms);
  REQUIRE(c.live_nodes().size() == n);
}

FrameRequest request(std::uint64_t frame_id, std::uint32_t patch_count) {
  FrameRequest r;
  r.frame_id = frame_id;
  for (std::uint32_t p = 0; p < patch_count; ++p)
    r.patches.push_back(p);
  r.settings = "bright";
  r.format = PixelFormat::Rgba32F; // exact pixels: the checks below see only the loop's doing
  return r;
}

float error_vs_single_process(const FrameRequest& r, const FrameOutcome& out) {
  StripeRenderer single;
  const PartialImage expected = single.render(r.patches, r.settings);
  const PartialImage got = composite(out.partials, BlendOp::Over);
  float worst = 0;
  for (int x = -1; x < static_cast<int>(r.patches.size()) + 4; ++x)
    for (int c = 0; c < 4; ++c)
      worst = std::max(worst, std::fabs(expected.at(x, 0)[static_cast<std::size_t>(c)] -
                                        got.at(x, 0)[static_cast<std::size_t>(c)]));
  return worst;
}

} // namespace

TEST_CASE("work loop: three nodes render a frame equal to the single-process render, in the "
          "pixel format the request names") {
  zmq::context_t ctx;
  Coordinator coord(ctx, "tcp://127.0.0.1:*", fast_heartbeat(3));
  WorkLoop loop(coord);
  NodeThread a(ctx, coord.endpoint(), "a", Mode::Normal);
  NodeThread b(ctx, coord.endpoint(), "b", Mode::Normal);
  NodeThread c(ctx, coord.endpoint(), "c", Mode::Normal);
  wait_for_nodes(loop, coord, 3);
  std::uint64_t frame_id = 0;
  // The same nodes answer each frame in the format its WORK names, float32 then float16.
  for (const PixelFormat wire : {PixelFormat::Rgba32F, PixelFormat::Rgba16F}) {
    auto r = request(++frame_id, 10);
    r.format = wire;
    const FrameOutcome out = loop.render_frame(r, 10s);
    for (std::size_t i = 0; i < out.partials.size(); ++i)
      CHECK(out.part_bytes[i] == out.partials[i].rect.area() * bytes_per_pixel(wire));
    CHECK(out.complete);
    CHECK(out.parts == 3);
    CHECK(out.nodes_used == 3);
    CHECK(out.reassigned == 0);
    CHECK(out.missing.empty());
    CHECK(error_vs_single_process(r, out) <= (wire == PixelFormat::Rgba32F ? 1e-6f : 5e-3f));
    // The order of the parts is what makes it right: reversed, the image differs.
    FrameOutcome reversed = out;
    std::reverse(reversed.partials.begin(), reversed.partials.end());
    CHECK(error_vs_single_process(r, reversed) > 1e-2f);
  }
}

TEST_CASE("work loop: a node killed mid-frame: its part goes to the living, the frame completes") {
  zmq::context_t ctx;
  Coordinator coord(ctx, "tcp://127.0.0.1:*", fast_heartbeat(3));
  WorkLoop loop(coord);
  NodeThread a(ctx, coord.endpoint(), "a", Mode::Normal);
  NodeThread b(ctx, coord.endpoint(), "doomed", Mode::DieOnWork);
  NodeThread c(ctx, coord.endpoint(), "c", Mode::Normal);
  wait_for_nodes(loop, coord, 3);
  const auto r = request(5, 9);
  // The doomed node closes its socket without a word, so only its heartbeat expiry (150 ms) can
  // free its part; without that the frame would end incomplete at this (generous) deadline.
  const FrameOutcome out = loop.render_frame(r, 10s);
  CHECK(out.complete);
  CHECK(out.reassigned == 1);
  CHECK(out.missing.empty());
  CHECK(error_vs_single_process(r, out) <= 1e-6f);
  CHECK(coord.live_nodes().size() == 2);
  // The next frame uses the two survivors only.
  const FrameOutcome next = loop.render_frame(request(6, 9), 10s);
  CHECK(next.complete);
  CHECK(next.parts == 2);
}

TEST_CASE("work loop: stale results are dropped") {
  zmq::context_t ctx;
  Coordinator coord(ctx, "tcp://127.0.0.1:*", fast_heartbeat(3));
  WorkLoop loop(coord);
  NodeThread a(ctx, coord.endpoint(), "echo", Mode::StaleFirst);
  NodeThread b(ctx, coord.endpoint(), "b", Mode::Normal);
  wait_for_nodes(loop, coord, 2);
  const auto r = request(10, 6);
  const FrameOutcome out = loop.render_frame(r, 10s);
  CHECK(out.complete);
  CHECK(out.stale_dropped == 1);
  CHECK(error_vs_single_process(r, out) <= 1e-6f);
}

TEST_CASE("work loop: the missing node is named at the deadline") {
  // The expiry (2 s) is far longer than the frame's deadline (100 ms), so however late a loaded
  // machine runs this thread, the frozen node is still live when the deadline ends the frame: a
  // frame that overran its deadline would see the node declared dead and its part moved.
  const TransportOptions slow_expiry = fast_heartbeat(40);
  zmq::context_t ctx;
  Coordinator coord(ctx, "tcp://127.0.0.1:*", slow_expiry);
  WorkLoop loop(coord);
  CHECK(loop.render_frame(request(1, 4), 50ms).missing ==
        std::vector<std::string>{"no live nodes"});
  NodeThread a(ctx, coord.endpoint(), "ok", Mode::Normal, slow_expiry);
  NodeThread b(ctx, coord.endpoint(), "frozen", Mode::FreezeOnWork, slow_expiry);
  wait_for_nodes(loop, coord, 2);
  const auto start = Clock::now();
  const FrameOutcome out = loop.render_frame(request(2, 4), 100ms);
  CHECK(Clock::now() - start >= 100ms); // not before its deadline
  CHECK(!out.complete);
  CHECK(out.reassigned == 0);
  CHECK(coord.live_nodes().size() == 2);
  REQUIRE(out.missing.size() == 1);
  CHECK(out.missing[0].rfind("node frozen (part ", 0) == 0); // join order decides which part
  CHECK(std::count_if(out.partials.begin(), out.partials.end(),
                      [](const PartialImage& p) { return !p.rect.empty(); }) == 1);
}

TEST_CASE(
    "work loop: a failing renderer's part is reassigned, and failing everywhere is reported") {
  zmq::context_t ctx;
  Coordinator coord(ctx, "tcp://127.0.0.1:*", fast_heartbeat(3));
  WorkLoop loop(coord);
  {
    NodeThread bad(ctx, coord.endpoint(), "bad", Mode::Failing);
    wait_for_nodes(loop, coord, 1);
    const FrameOutcome out = loop.render_frame(request(1, 4), 10s);
    CHECK(!out.complete);
    REQUIRE(out.missing.size() == 1);
    CHECK(out.missing[0] == "part 0 (failed on every node: out of GPU memory (fake))");
    NodeThread good(ctx, coord.endpoint(), "good", Mode::Normal);
    wait_for_nodes(loop, coord, 2);
    const auto r = request(2, 8);
    const FrameOutcome again = loop.render_frame(r, 10s);
    CHECK(again.complete);
    CHECK(again.reassigned == 1);
    CHECK(error_vs_single_process(r, again) <= 1e-6f);
  }
}

TEST_CASE("work loop: a node joining later takes work from the next frame") {
  zmq::context_t ctx;
  Coordinator coord(ctx, "tcp://127.0.0.1:*", fast_heartbeat(3));
  WorkLoop loop(coord);
  NodeThread a(ctx, coord.endpoint(), "a", Mode::Normal);
  NodeThread b(ctx, coord.endpoint(), "b", Mode::Normal);
  wait_for_nodes(loop, coord, 2);
  CHECK(loop.render_frame(request(1, 12), 10s).nodes_used == 2);
  NodeThread late(ctx, coord.endpoint(), "late", Mode::Normal);
  wait_for_nodes(loop, coord, 3);
  const auto r = request(2, 12);
  const FrameOutcome out = loop.render_frame(r, 10s);
  CHECK(out.complete);
  CHECK(out.nodes_used == 3);
  CHECK(out.parts == 3);
  CHECK(error_vs_single_process(r, out) <= 1e-6f);
}

TEST_CASE("work loop: a frame slower than the heartbeat expiry does not kill its node") {
  zmq::context_t ctx;
  Coordinator coord(ctx, "tcp://127.0.0.1:*", fast_heartbeat(3));
  WorkLoop loop(coord);
  NodeThread slow(ctx, coord.endpoint(), "slow", Mode::Slow); // 500 ms per frame, expiry 150 ms
  NodeThread quick(ctx, coord.endpoint(), "quick", Mode::Normal);
  wait_for_nodes(loop, coord, 2);
  const auto r = request(3, 6);
  const FrameOutcome out = loop.render_frame(r, 10s);
  CHECK(out.complete);
  CHECK(out.reassigned == 0);
  CHECK(coord.live_nodes().size() == 2);
  CHECK(error_vs_single_process(r, out) <= 1e-6f);
}
