// amrvr cluster --local N DATASET [frame options] [--decomposition ..] [--compositing ..]: a
// one-machine cluster session. Binds a loopback endpoint, starts N `amrvr node` child processes
// (posix_spawn of this binary, LP_NUM_THREADS=1 each), renders the frame on them, writes the same
// outputs as `amrvr render`, and stops every child on exit, on error and on Ctrl-C/SIGTERM.
#include "cluster_cli.hpp"
#include "commands.hpp"

#include "cluster/local_nodes.hpp"
#include "core/error.hpp"

#include <cstdio>
#include <stdexcept>

namespace amrvr::app {
namespace {

struct ClusterCli {
  int local = 0;
  double wait_s = 120.0;
  SessionCli session;
};

void run_cluster(const ClusterCli& o, const FrameOptions& frame) {
  if (o.local < 1 || o.local > 64)
    throw DataError("--local: expected 1..64 nodes, got " + std::to_string(o.local));
  const cluster::SessionOptions so = session_options(o.session);
  (void)cluster_scene(frame); // bad frame options fail before any process starts
  const std::atomic<bool>& stop = cluster::install_stop_signals();
  zmq::context_t ctx;
  cluster::Coordinator coordinator(ctx, "tcp://127.0.0.1:*");
  cluster::LocalNodes nodes; // destroyed before the coordinator: children stop first
  for (int i = 0; i < o.local; ++i)
    nodes.start(coordinator.endpoint(), "local-" + std::to_string(i));
  cluster::Session session(coordinator, so, &stop);
  const auto end = std::chrono::steady_clock::now() +
                   std::chrono::milliseconds(static_cast<long long>(o.wait_s * 1000.0));
  while (
      !session.wait_for_nodes(static_cast<std::size_t>(o.local), std::chrono::milliseconds{200})) {
    if (stop) throw std::runtime_error("interrupted");
    // A node that cannot start (no Vulkan device, bad option) exits: say so instead of waiting.
    const auto exited = nodes.reap_exited();
    if (!exited.empty())
      throw std::runtime_error(exited.front() + " before joining (see its error above)");
    if (std::chrono::steady_clock::now() >= end)
      throw std::runtime_error("only " + std::to_string(session.live_nodes()) + " of " +
                               std::to_string(o.local) + " local nodes joined within " +
                               std::to_string(o.wait_s) + " s");
  }
  render_and_write(session, frame, so);
  if (stop) throw std::runtime_error("interrupted");
}

} // namespace

void add_cluster_command(CLI::App& app) {
  auto o = std::make_shared<ClusterCli>();
  auto* cmd = app.add_subcommand(
      "cluster", "Render one frame on N local render-node processes (a one-machine cluster)");
  cmd->add_option("--local", o->local, "number of local render nodes to start")->required();
  cmd->add_option("--wait", o->wait_s, "seconds to wait for the nodes to join")
      ->capture_default_str();
  add_session_options(*cmd, o->session);
  auto frame = add_frame_options(*cmd);
  cmd->callback([o, frame] { run_cluster(*o, *frame); });
}

} // namespace amrvr::app
