// amrvr node --connect ENDPOINT [--device N] [--name NAME]: a render node (one per GPU; several per
// machine are fine). It serves WORK from the coordinator until SIGINT/SIGTERM: opens the data set
// the scene names (a shared file system), draws its patches with the Vulkan slicer, keeping the
// data set, kd-tree and resident grids across frames, and returns cropped partial images in the
// pixel format each WORK names (float32 for frames drawn into rgba32f, float16 otherwise).
// For tree, swap and radix-k compositing it also binds a peer socket (--peer-listen; its endpoint
// goes to the coordinator in HELLO) and exchanges image pieces with the other nodes directly.
#include "cluster_cli.hpp"
#include "commands.hpp"

#include "cluster/local_nodes.hpp"
#include "cluster/scene_renderer.hpp"
#include "core/error.hpp"

#include <csignal>
#include <cstdio>
#include <sys/prctl.h>
#include <unistd.h>

namespace amrvr::app {
namespace {

struct NodeCli {
  std::string connect;
  std::string device;
  std::string name;
  std::string peer_listen;
  bool exit_with_parent = false;
  CurveCli curve;
};

void run_node(const NodeCli& o) {
  if (o.exit_with_parent) {
    // Started by `amrvr cluster --local`: go when it goes, even if it is SIGKILLed.
    const pid_t parent = getppid();
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() != parent) return;
  }
  cluster::TransportOptions t;
  apply_node_curve(o.curve, t);
  // Plain TCP only to an address this machine alone can reach (a name is looked up anywhere).
  if (!t.curve && !cluster::is_loopback(o.connect))
    throw DataError(
        "--connect " + o.connect +
        ": not a loopback endpoint (127.0.0.0/8, [::1] or localhost); other addresses need CURVE "
        "(--curve-key and --server-key)");
  const std::atomic<bool>& stop = cluster::install_stop_signals();
  cluster::SceneRenderer renderer(
      o.device); // the Vulkan device first: its errors come before any traffic
  char host[256] = {};
  (void)gethostname(host, sizeof host - 1);
  cluster::Hello hello;
  hello.name = o.name.empty() ? std::string(host) + ":" + std::to_string(getpid()) : o.name;
  try {
    hello.device = o.device.empty() ? 0u : static_cast<std::uint32_t>(std::stoul(o.device));
  } catch (const std::exception&) {
    hello.device = 0; // a device name substring: the index is only for logs
  }
  // The peer socket: loopback when the coordinator is (a one-machine cluster); otherwise every
  // interface, which like the coordinator's socket needs CURVE.
  const std::string peer_listen =
      !o.peer_listen.empty()
          ? o.peer_listen
          : (cluster::is_loopback(o.connect) ? "tcp://127.0.0.1:*" : "tcp://*:*");
  if (!t.curve && !cluster::is_loopback(peer_listen))
    throw DataError(
        "--peer-listen " + peer_listen +
        ": not a loopback endpoint; other interfaces need CURVE (--curve-key and --server-key)");
  zmq::context_t ctx;
  cluster::PeerLink peers(ctx, peer_listen, t);
  hello.peer_endpoint = peers.endpoint();
  hello.peer_public_key = peers.public_key();
  cluster::NodeConnection connection(ctx, o.connect, hello, t);
  std::fprintf(stderr, "amrvr node %s: %s, serving %s, peers at %s\n", hello.name.c_str(),
               renderer.device_name().c_str(), o.connect.c_str(), peers.endpoint().c_str());
  cluster::serve(connection, renderer, stop, std::chrono::milliseconds{20}, &peers);
  connection.close();
}

} // namespace

void add_node_command(CLI::App& app) {
  auto o = std::make_shared<NodeCli>();
  auto* cmd = app.add_subcommand(
      "node", "Serve as a render node of a coordinator (until Ctrl-C / SIGTERM)");
  cmd->add_option("--connect", o->connect, "the coordinator's endpoint, e.g. tcp://HOST:5555")
      ->required();
  cmd->add_option("--device", o->device,
                  "Vulkan device: index or name substring (default: the best one)");
  cmd->add_option("--name", o->name, "name in the coordinator's logs (default HOST:PID)");
  cmd->add_option("--peer-listen", o->peer_listen,
                  "endpoint other nodes send image pieces to (default: tcp://127.0.0.1:* when the "
                  "coordinator is on loopback, else tcp://*:*, which needs CURVE)");
  cmd->add_flag("--exit-with-parent", o->exit_with_parent,
                "exit when the parent process exits (local clusters)");
  add_node_curve_options(*cmd, o->curve);
  cmd->callback([o] { run_node(*o); });
}

} // namespace amrvr::app
