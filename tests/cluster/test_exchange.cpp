// Compositing between nodes without a GPU: node threads with fake renderers and real peer
// sockets (PeerLink) run the tree, binary-swap and radix-k plans of WorkLoop::exchange_frame.
// Oracle: the partial images composited at one place in rank order (compositor.hpp's composite,
// itself tested against per-pixel formulas in test_compositor.cpp), within float16 rounding.
// Also: a node that dies before its pieces (the exchange fails fast instead of hanging), stale
// pieces of an earlier frame in a node's queue, and a node's exchange deadline.
#include "cluster/work_loop.hpp"
#include "fast_heartbeat.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <memory>
#include <thread>

using namespace amrvr::cluster;
using namespace std::chrono_literals;
using amrvr::test::fast_heartbeat;

namespace {

// For tests of results rather than of death: a 2 s expiry, so that a 2-core machine busy with
// other tests (ctest -j2 compiling shaders) cannot make a live node thread look dead.
TransportOptions tolerant() {
  TransportOptions o = fast_heartbeat(4);
  o.heartbeat.liveness = 40;
  return o;
}

// Patch p covers a 6x5 block at (3p, p) with colour depending on p: blocks of neighbouring ranks
// overlap, so any ordering or region mistake changes the image.
class BlockRenderer : public PartialRenderer {
public:
  PartialImage render(std::span<const std::uint32_t> patches, std::string_view) override {
    std::vector<PartialImage> layers;
    for (const auto p : patches) {
      const auto q = static_cast<std::int32_t>(p);
      PartialImage img = PartialImage::transparent({3 * q, q, 6, 5});
      for (int y = q; y < q + 5; ++y)
        for (int x = 3 * q; x < 3 * q + 6; ++x) {
          float* px = img.pixel(x, y);
          const float a = 0.3f + 0.05f * static_cast<float>(p % 5);
          px[0] = a * static_cast<float>((p * 7 + 3) % 11) / 10.0f;
          px[1] = a * static_cast<float>(x % 4) / 3.0f;
          px[2] = a * 0.5f;
          px[3] = a;
        }
      layers.push_back(std::move(img));
    }
    return composite(layers, BlendOp::Over);
  }
};

enum class Mode { Normal, DieOnWork };

class PeerNode {
public:
  PeerNode(zmq::context_t& ctx, const std::string& endpoint, std::string name, Mode mode,
           const TransportOptions& opts)
      : peers_(ctx, "tcp://127.0.0.1:*", opts), thread_([this, &ctx, endpoint, name, mode, opts] {
          Hello hello{0, name, peers_.endpoint(), ""};
          NodeConnection node(ctx, endpoint, hello, opts);
          BlockRenderer renderer;
          if (mode == Mode::Normal) {
            serve(node, renderer, stop_, 5ms, &peers_);
            return;
          }
          while (!stop_) {
            const auto m = node.poll(5ms);
            if (m && std::holds_alternative<Work>(*m)) return; // gone without a word
          }
        }) {}
  ~PeerNode() {
    stop_ = true;
    thread_.join();
  }
  PeerLink& peers() { return peers_; }

private:
  std::atomic<bool> stop_{false};
  PeerLink peers_;
  std::thread thread_;
};

struct Cluster {
  zmq::context_t ctx;
  Coordinator coord;
  WorkLoop loop{coord};
  std::vector<std::unique_ptr<PeerNode>> nodes;
  explicit Cluster(int n, int dying = -1, const TransportOptions& opts = fast_heartbeat(4))
      : coord(ctx, "tcp://127.0.0.1:*", opts) {
    for (int i = 0; i < n; ++i) {
      // Appended: GCC 12 warns falsely on "n" + std::to_string(i) (-Wrestrict, PR 105329).
      std::string name = "n";
      name += std::to_string(i);
      nodes.push_back(std::make_unique<PeerNode>(
          ctx, coord.endpoint(), name, i == dying ? Mode::DieOnWork : Mode::Normal, opts));
    }
    const auto end = Clock::now() + 10s; // against a hang; joins take milliseconds
    while (coord.live_nodes().size() < static_cast<std::size_t>(n) && Clock::now() < end)
      loop.idle(10ms);
    REQUIRE(coord.live_nodes().size() == static_cast<std::size_t>(n));
  }
};

const Rect kScreen{0, 0, 40, 16};

// Rank r renders patches {2r, 2r+1}; the request in rank order with each rank's plan.
ExchangeRequest request_for(Coordinator& coord, Strategy s, BlendOp op, std::uint64_t frame_id,
                            std::uint32_t deadline_ms = 5000,
                            PixelFormat format = PixelFormat::Rgba16F) {
  const std::vector<NodeId> live = coord.live_nodes();
  const int n = static_cast<int>(live.size());
  const Schedule schedule = exchange_schedule(s, n, kScreen);
  ExchangeRequest r;
  r.frame_id = frame_id;
  std::vector<PeerAddress> peers;
  for (const auto& id : live)
    peers.push_back({coord.find(id)->hello.peer_endpoint, ""});
  for (int i = 0; i < n; ++i) {
    r.parts.push_back({static_cast<std::uint32_t>(2 * i), static_cast<std::uint32_t>(2 * i + 1)});
    r.nodes.push_back(live[static_cast<std::size_t>(i)]);
    r.plans.push_back(plan_for(schedule, i, op, format, peers, deadline_ms));
  }
  return r;
}

float error_vs_one_place(const ExchangeRequest& r, const ExchangeOutcome& out, BlendOp op) {
  BlockRenderer single;
  std::vector<PartialImage> images;
  for (const auto& p : r.parts)
    images.push_back(single.render(p, {}));
  const PartialImage expected = composite(images, op);
  const PartialImage got = composite(out.pieces, op);
  float worst = 0;
  for (int y = kScreen.y; y < kScreen.h; ++y)
    for (int x = kScreen.x; x < kScreen.w; ++x)
      for (std::size_t c = 0; c < 4; ++c)
        worst = std::max(worst, std::fabs(expected.at(x, y)[c] - got.at(x, y)[c]));
  return worst;
}

} // namespace

TEST_CASE(
    "exchange: tree, swap and radix-k between 3 and 4 node threads equal one-place compositing, "
    "in float16 and float32") {
  for (const int n : {3, 4}) {
    Cluster c(n, -1, tolerant());
    std::uint64_t frame = 0;
    for (const Strategy s : {Strategy::Tree, Strategy::BinarySwap, Strategy::RadixK})
      for (const BlendOp op : {BlendOp::Over, BlendOp::Add, BlendOp::Max})
        for (const PixelFormat format : {PixelFormat::Rgba16F, PixelFormat::Rgba32F}) {
          CAPTURE(n);
          CAPTURE(static_cast<int>(s));
          CAPTURE(static_cast<int>(op));
          CAPTURE(static_cast<int>(format));
          const ExchangeRequest r = request_for(c.coord, s, op, ++frame, 5000, format);
          const ExchangeOutcome out = c.loop.exchange_frame(r, 10s);
          REQUIRE_MESSAGE(out.complete, out.failure);
          // Float32 pieces and results lose nothing: then only the compositing order could differ.
          CHECK(error_vs_one_place(r, out, op) < (format == PixelFormat::Rgba32F ? 1e-6f : 5e-3f));
          CHECK(out.peer_bytes > 0);
          for (std::size_t i = 0; i < out.pieces.size(); ++i)
            CHECK(out.rank_bytes[i] == out.pieces[i].rect.area() * bytes_per_pixel(format));
          // Only final pieces came back: one image from the tree's root; for swap and radix-k
          // disjoint owned regions, together no larger than the screen.
          std::size_t with_pixels = 0, pixels = 0;
          for (const auto& p : out.pieces) {
            with_pixels += p.rect.empty() ? 0 : 1;
            pixels += p.rect.area();
          }
          if (s == Strategy::Tree) CHECK(with_pixels == 1);
          if (s != Strategy::Tree) CHECK(with_pixels >= 2);
          CHECK(pixels <= kScreen.area());
          for (std::size_t i = 0; i < out.pieces.size(); ++i)
            for (std::size_t j = i + 1; j < out.pieces.size(); ++j)
              CHECK(intersect(out.pieces[i].rect, out.pieces[j].rect).empty());
        }
  }
}

TEST_CASE(
    "exchange: a node gone before its pieces ends the frame at its expiry, not the deadline") {
  Cluster c(3, 1);
  // Deadlines (the coordinator's and the nodes') a minute away, the expiry 200 ms: only the death
  // can end this frame within the test's time, and the failure says which path ended it (the
  // deadline would say "no final piece by the deadline").
  const ExchangeRequest r = request_for(c.coord, Strategy::Tree, BlendOp::Over, 1, 60000);
  // Ranks follow join order, so n1's rank is looked up.
  const auto n1 = std::find_if(r.nodes.begin(), r.nodes.end(), [&](const NodeId& id) {
    return c.coord.find(id)->hello.name == "n1";
  });
  REQUIRE(n1 != r.nodes.end());
  const auto n1_rank = std::to_string(n1 - r.nodes.begin());
  const ExchangeOutcome out = c.loop.exchange_frame(r, 60s);
  CHECK_FALSE(out.complete);
  CHECK(out.failure == "node n1 (rank " + n1_rank + ") died before its final piece");
  REQUIRE(out.lost.size() == 1);
  CHECK(c.coord.find(out.lost[0]) == nullptr); // declared dead and forgotten
  // The survivors' exchange of frame 1 waits on rank 1; a newer frame cancels it and runs.
  REQUIRE(c.coord.live_nodes().size() == 2);
  const ExchangeRequest again = request_for(c.coord, Strategy::BinarySwap, BlendOp::Over, 2);
  const ExchangeOutcome ok = c.loop.exchange_frame(again, 10s);
  REQUIRE_MESSAGE(ok.complete, ok.failure);
  CHECK(error_vs_one_place(again, ok, BlendOp::Over) < 5e-3f);
}

TEST_CASE(
    "exchange: stale pieces of an earlier frame are dropped, and a node's deadline is an ERROR") {
  Cluster c(2);
  // A piece of frame 1 that would cover rank 0's whole screen with white, queued before frame 2.
  const std::vector<NodeId> live = c.coord.live_nodes();
  PartialImage white = PartialImage::transparent(kScreen);
  std::fill(white.rgba.begin(), white.rgba.end(), 1.0f);
  Piece stale{1, 0, 1, kScreen, PixelFormat::Rgba32F, pack_pixels(white, PixelFormat::Rgba32F)};
  PeerLink rogue(c.ctx, "tcp://127.0.0.1:*", fast_heartbeat(4));
  const std::string rank0 = c.coord.find(live[0])->hello.peer_endpoint;
  REQUIRE(rogue.send({rank0, ""}, stale));
  REQUIRE(rogue.send({rank0, ""}, stale));
  std::this_thread::sleep_for(50ms);
  const ExchangeRequest r = request_for(c.coord, Strategy::Tree, BlendOp::Over, 2);
  const ExchangeOutcome out = c.loop.exchange_frame(r, 10s);
  REQUIRE_MESSAGE(out.complete, out.failure);
  CHECK(error_vs_one_place(r, out, BlendOp::Over) < 5e-3f);

  // Rank 1 told to receive from rank 0, which sends it nothing: rank 1's deadline (300 ms) passes
  // long before the coordinator's (60 s). The failure is rank 1's ERROR ("node NAME: ..."), not
  // the coordinator's own "no final piece by the deadline".
  ExchangeRequest stuck = request_for(c.coord, Strategy::Tree, BlendOp::Over, 3, 300);
  stuck.plans[1].rounds[0].receives = {0};
  const std::string rank1 = c.coord.find(stuck.nodes[1])->hello.name;
  const ExchangeOutcome late = c.loop.exchange_frame(stuck, 60s);
  CHECK_FALSE(late.complete);
  CAPTURE(late.failure);
  CHECK(late.failure.rfind("node " + rank1 + ": ", 0) == 0);
  CHECK(late.failure.find("no piece from rank 0 in round 0 by the deadline") != std::string::npos);
  CHECK(late.lost.empty());
}
