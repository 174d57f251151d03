#pragma once
// What `amrvr coordinator`, `amrvr cluster` and `amrvr bench cluster` share: the session and
// CURVE options and one function that renders the command line's frame on the cluster and writes
// the outputs exactly as `amrvr render` does, so the two commands' files compare directly.
#include "cluster/session.hpp"
#include "cluster/transport.hpp"
#include "frame_options.hpp"

#include <CLI/CLI.hpp>

#include <atomic>
#include <optional>
#include <string>

namespace amrvr::app {

struct SessionCli {
  std::string decomposition = "cost-range";
  std::string compositing = "gather";
  double frame_timeout_s = 120.0;
};
void add_session_options(CLI::App& cmd, SessionCli& o);
[[nodiscard]] cluster::SessionOptions session_options(const SessionCli& o);

// CURVE key files (cluster/keys.hpp). Coordinator: --curve-key (its .key), --allow-nodes and
// --allow-viewers (files of client public keys, one list per socket), --allow-any-key (admit every
// key holder on a socket without a list), --allow (deprecated: one file for both lists). Node and
// viewer: --curve-key (its own .key) and --server-key (the coordinator's .pub).
struct CurveCli {
  std::string key, server_key;
  std::string allow_nodes, allow_viewers, allow;
  bool allow_any_key = false;
};
void add_coordinator_curve_options(CLI::App& cmd, CurveCli& o);
void add_node_curve_options(CLI::App& cmd, CurveCli& o);
// The coordinator's two server sockets, each with its own allow-list (none: plain TCP).
struct CoordinatorCurve {
  std::optional<cluster::CurveSettings> nodes;   // --listen
  std::optional<cluster::CurveSettings> viewers; // --serve
};
// Fails closed, before any socket exists: plain TCP only on loopback; with --curve-key every
// socket needs its allow-list or --allow-any-key (which warns on stderr), loopback included.
// `serve` empty: no viewer socket. Throws DataError naming the option.
[[nodiscard]] CoordinatorCurve coordinator_curve(const CurveCli& o, const std::string& listen,
                                                 const std::string& serve);
void apply_node_curve(const CurveCli& o, cluster::TransportOptions& t);

// The command line's scene for the nodes (scene_from_command_line, so --save-scene writes it);
// DataError unless its renderer is the Vulkan slicer, the only one nodes draw with.
[[nodiscard]] render::Scene cluster_scene(const FrameOptions& frame);

// Renders the frame on the session's nodes, writes --out/--raw, prints a summary unless --quiet
// (with --stats the per-part split). Returns the scene rendered.
void render_and_write(cluster::Session& session, const FrameOptions& frame,
                      const cluster::SessionOptions& options);

} // namespace amrvr::app
