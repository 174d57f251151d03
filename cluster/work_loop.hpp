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

// Node side: serves WORK until `stop` (checked every `poll_interval`). The renderer runs on a
// worker thread (one call at a time) so heartbeats continue during long frames. A renderer
// exception is answered with ERROR(Internal) for that frame, and serving goes on.
void serve(NodeConnection& node, PartialRenderer& renderer, const std::atomic<bool>& stop,
           PixelFormat wire = PixelFormat::Rgba16F,
           std::chrono::milliseconds poll_interval = std::chrono::milliseconds{20});

struct FrameRequest {
  std::uint64_t frame_id = 0;         // must grow from frame to frame: results of others are stale
  std::vector<std::uint32_t> patches; // back to front
  std::string settings;
  // When non-empty: the frame's parts as given (a decomposition's per-node patch lists, each back
  // to front, none empty, at most one per live node) instead of `patches` split evenly.
  std::vector<std::vector<std::uint32_t>> parts;
};

struct FrameOutcome {
  bool complete = false;
  std::vector<PartialImage> partials; // one per part, back to front (empty where missing)
  std::vector<double> part_seconds;   // per part: frame start until its result was in
  std::vector<std::size_t> part_bytes; // per part: pixel bytes of its result
  std::vector<std::string> missing;   // at the deadline: "node NAME (part i)" or "part i (no node)"
  std::size_t parts = 0;
  std::size_t nodes_used = 0;    // live nodes when the frame started
  std::size_t reassigned = 0;    // parts moved off dead or failing nodes
  std::size_t stale_dropped = 0; // results of other frames or parts no longer theirs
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

private:
  Coordinator& coordinator_;
  const std::atomic<bool>* cancel_ = nullptr;
};

// Contiguous, nearly equal parts of `count` items for `parts` workers: [begin, end) per part.
[[nodiscard]] std::vector<std::pair<std::size_t, std::size_t>> split_evenly(std::size_t count,
                                                                            std::size_t parts);

} // namespace amrvr::cluster
