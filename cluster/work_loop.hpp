#pragma once
// One frame of cluster work on top of the transport: the coordinator splits the frame's patches
// (already in back-to-front order) into contiguous parts, one per live node, gathers the partial
// images, drops stale results, hands the parts of dead nodes to the living, and names the nodes
// still missing at the deadline. The node side serves WORK with a PartialRenderer.
#include "cluster/compositor.hpp"
#include "cluster/transport.hpp"

#include <atomic>
#include <chrono>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace amrvr::cluster {

// What a render node does with WORK: patches are in back-to-front order; `settings` is the
// frame's camera and render settings blob as the coordinator sent it.
class PartialRenderer {
public:
  virtual ~PartialRenderer() = default;
  virtual PartialImage render(std::span<const std::uint32_t> patches,
                              std::string_view settings) = 0;
};

// Node side: serves WORK until `stop` (checked every `poll_interval`), answering each in the
// pixel format the WORK names (the frame's precision, chosen by the coordinator). The renderer runs
// on a worker thread (one call at a time) so heartbeats continue during long frames. A renderer
// exception is answered with ERROR(Internal) for that frame, and serving goes on.
//
// A WORK with an exchange plan (and `peers` given) continues on the worker thread after the
// render: the plan's rounds with the other nodes over `peers` (run_exchange), then the RESULT is
// this node's final piece with its timings and peer traffic. WORK of a newer frame cancels the
// exchange under way (the coordinator has given that frame up: a node died) and drops older
// queued WORK; a plan's deadline passing is answered with ERROR(Internal) naming the missing
// piece. Without `peers`, a plan is answered with ERROR(Internal).
class PeerLink;
void serve(NodeConnection& node, PartialRenderer& renderer, const std::atomic<bool>& stop,
           std::chrono::milliseconds poll_interval = std::chrono::milliseconds{20},
           PeerLink* peers = nullptr);

struct ExchangeStats {
  std::size_t bytes_sent = 0;    // pixel bytes of the pieces sent
  std::size_t stale_dropped = 0; // pieces of earlier frames dropped
  double seconds = 0.0;
};
// Thrown by run_exchange when `cancel` turns true.
class ExchangeCancelled : public std::runtime_error {
public:
  ExchangeCancelled() : std::runtime_error("exchange cancelled") {}
};
// One node's rounds of `plan` for frame `frame_id`, starting from its own partial image; returns
// its final piece. `pending` keeps pieces that arrived early (for a later round or frame) across
// calls; pieces of earlier frames are dropped. Throws std::runtime_error at `deadline` naming the
// rank and round still missing, ExchangeCancelled on `cancel`.
[[nodiscard]] PartialImage run_exchange(PeerLink& peers, std::uint64_t frame_id,
                                        const ExchangePlan& plan, PartialImage mine,
                                        std::vector<Piece>& pending, Clock::time_point deadline,
                                        const std::atomic<bool>* cancel, ExchangeStats* stats);

struct FrameRequest {
  std::uint64_t frame_id = 0;         // must grow from frame to frame: results of others are stale
  std::vector<std::uint32_t> patches; // back to front
  std::string settings;
  PixelFormat format = PixelFormat::Rgba16F; // of the partial images (Work::format)
  // When non-empty: the frame's parts as given (a decomposition's per-node patch lists, each back
  // to front, none empty, at most one per live node) instead of `patches` split evenly.
  std::vector<std::vector<std::uint32_t>> parts;
};

struct FrameOutcome {
  bool complete = false;
  std::vector<PartialImage> partials;  // one per part, back to front (empty where missing)
  std::vector<double> part_seconds;    // per part: frame start until its result was in
  std::vector<std::size_t> part_bytes; // per part: pixel bytes of its result
  std::vector<double> render_seconds;  // per part: rendering, as the node measured
  std::vector<std::string> missing; // at the deadline: "node NAME (part i)" or "part i (no node)"
  std::size_t parts = 0;
  std::size_t nodes_used = 0;    // live nodes when the frame started
  std::size_t reassigned = 0;    // parts moved off dead or failing nodes
  std::size_t stale_dropped = 0; // results of other frames or parts no longer theirs
};

// A frame composited between the nodes: rank r renders parts[r] and follows plans[r] (ranks in
// back-to-front order for `over`), returning its final piece to the coordinator.
struct ExchangeRequest {
  std::uint64_t frame_id = 0;
  std::string settings;
  std::vector<std::vector<std::uint32_t>> parts; // per rank, back to front
  std::vector<NodeId> nodes;                     // per rank: a live node each, distinct
  std::vector<ExchangePlan> plans;               // per rank; their format is each WORK's
};
struct ExchangeOutcome {
  bool complete = false;
  std::string failure;                  // why not: a node died, an ERROR, the deadline
  std::vector<PartialImage> pieces;     // per rank: its final piece
  std::vector<double> rank_seconds;     // per rank: WORK out until its RESULT was in
  std::vector<std::size_t> rank_bytes;  // per rank: pixel bytes of its RESULT
  std::vector<double> render_seconds;   // per rank, as the node measured
  std::vector<double> exchange_seconds; // per rank, as the node measured
  std::size_t peer_bytes = 0;           // pixel bytes the nodes sent each other
  std::size_t stale_dropped = 0;
  std::vector<NodeId> lost; // nodes that died or left during the frame
};

class WorkLoop {
public:
  // `cancel` (optional): when it turns true, render_frame returns at its next wake-up (within
  // a heartbeat interval) with the frame incomplete — Ctrl-C must not wait for a deadline.
  explicit WorkLoop(Coordinator& coordinator, const std::atomic<bool>* cancel = nullptr)
      : coordinator_(coordinator), cancel_(cancel) {}
  // Processes coordinator events (joins, deaths) for `duration`, between frames.
  void idle(std::chrono::milliseconds duration);
  // Renders one frame on the nodes live now; a node joining meanwhile takes work from the next
  // frame (only parts orphaned by a death or failure go to it at once). Returns at completion or
  // at `deadline` after the start.
  [[nodiscard]] FrameOutcome render_frame(const FrameRequest& request,
                                          std::chrono::milliseconds deadline);
  // Sends every rank its WORK and plan and waits for all final pieces. Any node of the frame
  // dying or leaving before its RESULT, an ERROR for the frame, or the deadline ends it
  // incomplete at once (the session then renders the frame again on the living nodes).
  [[nodiscard]] ExchangeOutcome exchange_frame(const ExchangeRequest& request,
                                               std::chrono::milliseconds deadline);

private:
  Coordinator& coordinator_;
  const std::atomic<bool>* cancel_ = nullptr;
};

// Contiguous, nearly equal parts of `count` items for `parts` workers: [begin, end) per part.
[[nodiscard]] std::vector<std::pair<std::size_t, std::size_t>> split_evenly(std::size_t count,
                                                                            std::size_t parts);

} // namespace amrvr::cluster
