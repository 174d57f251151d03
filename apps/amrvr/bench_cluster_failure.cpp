// The failure-detection tables of `amrvr bench cluster`: how long a dead node costs a frame, per
// heartbeat setting, and how closely a frame held up by a frozen node ends at its deadline. These
// are the times the cluster tests no longer bound from above (under load they would flake); the
// tests check the outcome (the part reassigned, the frame complete, the missing node named).
//
// Nodes are threads of this process on loopback, as in tests/cluster/test_work_loop.cpp, built on
// the cluster library's public API only: a coordinator with a WorkLoop, two nodes serving WORK
// with a renderer that paints one pixel per patch (so rendering costs nothing next to the
// heartbeats), and a victim that, on its WORK, either closes its socket without a word (killed)
// or stops polling (frozen). Either way it falls silent when its part is already out, the worst
// moment. The coordinator cannot tell the two apart; both are measured to show that.
#include "bench_cluster_failure.hpp"
#include "bench_stats.hpp"

#include "cluster/work_loop.hpp"

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <thread>
#include <variant>
#include <vector>

namespace amrvr::app {
namespace {

using cluster::Clock;
using Ms = std::chrono::milliseconds;

enum class Death { Killed, Frozen };

// One pixel per patch, in a row from (0, 0): a valid partial image at no cost.
class PixelRenderer : public cluster::PartialRenderer {
public:
  cluster::PartialImage render(std::span<const std::uint32_t> patches,
                               std::string_view /*settings*/) override {
    const auto n = static_cast<std::int32_t>(patches.size());
    cluster::PartialImage img = cluster::PartialImage::transparent({0, 0, n, 1});
    for (std::int32_t x = 0; x < n; ++x)
      img.pixel(x, 0)[3] = 0.5f;
    return img;
  }
};

// A node thread: serves WORK until destroyed, or (as a victim) dies or freezes on its first WORK
// and records when.
class BenchNode {
public:
  BenchNode(zmq::context_t& ctx, const std::string& endpoint, const std::string& name,
            std::optional<Death> death, const cluster::TransportOptions& options)
      : thread_([this, &ctx, endpoint, name, death, options] {
          cluster::NodeConnection node(ctx, endpoint, cluster::Hello{0, name, "", ""}, options);
          if (!death) {
            PixelRenderer renderer;
            cluster::serve(node, renderer, stop_, Ms{5});
            return;
          }
          while (!stop_) {
            const auto m = node.poll(Ms{5});
            if (!m || !std::holds_alternative<cluster::Work>(*m)) continue;
            died_at_ = Clock::now().time_since_epoch().count();
            if (*death == Death::Killed) return; // the socket closes without BYE
            while (!stop_)
              std::this_thread::sleep_for(Ms{5});
          }
        }) {}
  ~BenchNode() {
    stop_ = true;
    thread_.join();
  }
  BenchNode(const BenchNode&) = delete;
  BenchNode& operator=(const BenchNode&) = delete;
  [[nodiscard]] std::optional<Clock::time_point> died_at() const {
    const auto t = died_at_.load();
    if (t == 0) return std::nullopt;
    return Clock::time_point(Clock::duration(t));
  }

private:
  std::atomic<bool> stop_{false};
  std::atomic<Clock::rep> died_at_{0};
  std::thread thread_;
};

double ms_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

// A coordinator with two good nodes and one victim, all joined; the time the coordinator's log
// declared a node dead is kept.
struct BenchCluster {
  zmq::context_t ctx;
  std::mutex mutex;
  std::optional<Clock::time_point> declared_dead;
  std::optional<cluster::Coordinator> coordinator;
  std::optional<cluster::WorkLoop> loop;
  std::vector<std::unique_ptr<BenchNode>> nodes; // the victim last

  BenchCluster(cluster::HeartbeatSettings heartbeat, Death death) {
    cluster::TransportOptions t;
    t.heartbeat = heartbeat;
    t.log = [this](std::string_view line) {
      if (line.find("declared dead") == std::string_view::npos) return;
      const std::lock_guard lock(mutex);
      if (!declared_dead) declared_dead = Clock::now();
    };
    coordinator.emplace(ctx, "tcp://127.0.0.1:*", t);
    loop.emplace(*coordinator);
    cluster::TransportOptions quiet = t;
    quiet.log = [](std::string_view) {};
    for (const char* name : {"good-0", "good-1"})
      nodes.push_back(
          std::make_unique<BenchNode>(ctx, coordinator->endpoint(), name, std::nullopt, quiet));
    nodes.push_back(
        std::make_unique<BenchNode>(ctx, coordinator->endpoint(), "victim", death, quiet));
    const auto end = Clock::now() + std::chrono::seconds{30};
    while (coordinator->live_nodes().size() < nodes.size() && Clock::now() < end)
      loop->idle(Ms{10});
    if (coordinator->live_nodes().size() != nodes.size())
      throw std::runtime_error("bench cluster: the node threads did not join within 30 s");
  }
  ~BenchCluster() {
    nodes.clear(); // the threads go before the coordinator and the context they use
    loop.reset();
    coordinator.reset();
  }
  BenchCluster(const BenchCluster&) = delete;
  BenchCluster& operator=(const BenchCluster&) = delete;
  [[nodiscard]] const BenchNode& victim() const { return *nodes.back(); }
};

cluster::FrameRequest frame(std::uint64_t id) {
  cluster::FrameRequest r;
  r.frame_id = id;
  for (std::uint32_t p = 0; p < 9; ++p)
    r.patches.push_back(p);
  return r;
}

struct DeathRun {
  double declared_ms = 0; // death until the coordinator declared it dead
  double complete_ms = 0; // death until the frame was complete
  bool ok = false;        // complete, with exactly the victim's part reassigned
};

DeathRun death_run(cluster::HeartbeatSettings heartbeat, Death death) {
  BenchCluster c(heartbeat, death);
  const cluster::FrameOutcome out = c.loop->render_frame(frame(1), std::chrono::seconds{60});
  const auto done = Clock::now();
  DeathRun run;
  const auto died = c.victim().died_at();
  const std::lock_guard lock(c.mutex);
  run.ok = out.complete && out.reassigned == 1 && died && c.declared_dead;
  if (run.ok) {
    run.declared_ms = ms_between(*died, *c.declared_dead);
    run.complete_ms = ms_between(*died, done);
  }
  return run;
}

struct DeadlineRun {
  double ended_ms = 0; // frame start until render_frame returned
  bool ok = false;     // incomplete, the frozen node named, nothing reassigned
};

DeadlineRun deadline_run(Ms deadline) {
  // An expiry far beyond the deadline keeps the frozen node live: the deadline ends the frame.
  cluster::HeartbeatSettings long_expiry{Ms{100}, 100};
  BenchCluster c(long_expiry, Death::Frozen);
  const auto start = Clock::now();
  const cluster::FrameOutcome out = c.loop->render_frame(frame(1), deadline);
  DeadlineRun run;
  run.ended_ms = ms_between(start, Clock::now());
  run.ok = !out.complete && out.reassigned == 0 && out.missing.size() == 1 &&
           out.missing[0].rfind("node victim (", 0) == 0;
  return run;
}

std::string median_max(const std::vector<double>& v) {
  if (v.empty()) return "-";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.0f / %.0f", median(v), *std::max_element(v.begin(), v.end()));
  return buf;
}

} // namespace

void bench_cluster_failure(int runs) {
  std::printf("failure detection: 3 node threads in this process on loopback (2 serve, 1 dies on "
              "its WORK), 9 one-pixel patches; median / max of the runs, ms\n\n");
  std::printf("| heartbeat interval x liveness (expiry) | victim | runs | death to declared dead "
              "| death to frame complete | all complete, 1 part reassigned |\n"
              "|---|---|---|---|---|---|\n");
  struct Setting {
    cluster::HeartbeatSettings heartbeat;
    int runs;
    bool frozen_too;
    const char* note;
  };
  // The tests' fast settings, killed and frozen, then the default once, killed only: each run
  // costs its whole 3 s expiry, and the fast rows show the two deaths look alike to the
  // coordinator.
  const Setting settings[] = {{{Ms{50}, 3}, runs, true, ""},
                              {{Ms{100}, 4}, runs, true, ""},
                              {cluster::HeartbeatSettings{}, 1, false, ", the default"}};
  for (const auto& [heartbeat, n, frozen_too, note] : settings) {
    for (const Death death : {Death::Killed, Death::Frozen}) {
      if (death == Death::Frozen && !frozen_too) continue;
      std::vector<double> declared, complete;
      int ok = 0;
      for (int i = 0; i < n; ++i) {
        const DeathRun r = death_run(heartbeat, death);
        if (!r.ok) continue;
        ++ok;
        declared.push_back(r.declared_ms);
        complete.push_back(r.complete_ms);
      }
      std::printf("| %lld ms x %d (%lld ms)%s | %s | %d | %s | %s | %s |\n",
                  static_cast<long long>(heartbeat.interval.count()), heartbeat.liveness,
                  static_cast<long long>(heartbeat.expiry().count()), note,
                  death == Death::Killed ? "killed" : "frozen", n, median_max(declared).c_str(),
                  median_max(complete).c_str(), ok == n ? "yes" : "**no**");
      std::fflush(stdout);
    }
  }

  std::printf("\nA frozen node and a frame deadline shorter than its expiry (10 s): the frame ends "
              "at its deadline, naming the node; median / max of the runs, ms\n\n");
  std::printf("| frame deadline | runs | frame ended after | past the deadline | frozen node "
              "named, nothing reassigned |\n"
              "|---|---|---|---|---|\n");
  for (const Ms deadline : {Ms{100}, Ms{500}}) {
    std::vector<double> ended, late;
    int ok = 0;
    for (int i = 0; i < runs; ++i) {
      const DeadlineRun r = deadline_run(deadline);
      ok += r.ok ? 1 : 0;
      ended.push_back(r.ended_ms);
      late.push_back(r.ended_ms - static_cast<double>(deadline.count()));
    }
    std::printf("| %lld ms | %d | %s | %s | %s |\n", static_cast<long long>(deadline.count()), runs,
                median_max(ended).c_str(), median_max(late).c_str(), ok == runs ? "yes" : "**no**");
    std::fflush(stdout);
  }
}

} // namespace amrvr::app
