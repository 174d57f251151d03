#pragma once
// The coordinator's side of a cluster session: a render::Scene in, a render::Image out.
//
// Per frame: open the scene's data set and build its kd-tree (both cached while the data set and
// max level stay the same), decompose the patches over the nodes live now (cost-range or
// domain-block, spatial/decomposition.hpp), send each node its patches back to front with the
// scene as the WORK settings, gather the partial images through WorkLoop (which moves the parts
// of dead nodes to the living), and composite: `over` in the decomposition's compositing order
// for dvr, sum for emission and max for mip (no ordering work for those two).
//
// Compositing strategies. Gather: every node returns its partial image and the coordinator
// composites them in order. Tree, BinarySwap and RadixK run between the nodes: each node's WORK
// carries its rounds of the compositor's schedule (exchange_schedule, compositor.hpp) and the
// peer endpoints of the other ranks (from their HELLOs); the nodes send each other pieces (in
// the frame's wire_format) over their peer sockets (PeerLink, transport.hpp) and return only
// their final pieces —
// the whole image from the tree's root, one owned region per node for swap and radix-k, empty
// RESULTs from nodes that keep nothing — which the coordinator places into the image.
//
// Failure. A node that dies or leaves before its final piece, an ERROR for the frame (a node's
// exchange deadline passed) or the frame deadline ends the attempt: the frame is decomposed
// again over the nodes live then and rendered again under a new frame id (whose WORK cancels the
// old exchange on the survivors; their pieces of the old frame are stale and dropped). After two
// failed exchanges the frame falls back to gather. FrameReport::retries says what happened.
#include "cluster/compositor.hpp"
#include "cluster/work_loop.hpp"
#include "render/frame.hpp"
#include "render/scene.hpp"
#include "spatial/decomposition.hpp"

#include <atomic>
#include <chrono>
#include <memory>
#include <string>
#include <vector>

namespace amrvr::cluster {

// "gather", "tree", "swap" (binary swap), "radix-k"; DataError naming the valid names otherwise.
[[nodiscard]] Strategy parse_strategy(const std::string& s);
[[nodiscard]] std::string to_string(Strategy s);
[[nodiscard]] BlendOp blend_op_of(render::RenderMode mode);
// The pixel format of a frame's partial images: float32 where the frame is drawn into rgba32f
// (asked, or chosen by render::choose_frame_target), float16 otherwise (rgba16f, rgba8).
[[nodiscard]] PixelFormat wire_format(const amr::Hierarchy& h, const spatial::KdTree& tree,
                                      const render::ResolvedFrame& rf,
                                      const render::RendererSettings& renderer);

struct SessionOptions {
  spatial::DecompositionMethod decomposition = spatial::DecompositionMethod::CostRange;
  Strategy compositing = Strategy::Gather;
  std::chrono::milliseconds frame_deadline{120000};
};

struct FrameReport {
  std::uint64_t frame_id = 0;
  bool has_tf = false; // the resolved frame has a transfer function (PNG display needs it)
  int nodes = 0;       // live nodes the frame was decomposed over
  int parts = 0;       // nodes that got patches
  std::size_t reassigned = 0;
  std::size_t stale_dropped = 0;
  double seconds_prepare = 0.0;   // data set, kd-tree, resolve, decomposition
  double seconds_nodes = 0.0;     // WORK out until the last RESULT in: render + transfer (gather)
                                  // or render + exchange + final pieces (tree/swap/radix-k)
  double seconds_composite = 0.0; //
  double seconds_total = 0.0;
  std::vector<double> part_seconds;    // per part: WORK out until its RESULT was in
  std::vector<std::size_t> part_bytes; // per part: pixel bytes of its RESULT
  std::size_t bytes_gathered = 0;      // pixel bytes of all RESULTs (gather: all partial images;
                                       // tree/swap/radix-k: the final pieces only)
  std::size_t bytes_exchange = 0;      // tree/swap/radix-k: pixel bytes the nodes sent each other
  double seconds_exchange = 0.0;       // tree/swap/radix-k: the longest exchange (rounds, waits
                                       // for peers included) as the nodes measured it
  double seconds_render_max = 0.0;     // the longest render on a node, as the nodes measured it
  int final_pieces = 0;                // RESULTs with pixels (tree: 1; swap/radix-k: <= nodes)
  std::string compositing;             // what composited the frame ("gather" after a fallback)
  PixelFormat format = PixelFormat::Rgba16F; // of the partial images and pieces (wire_format)
  int attempts = 0;                          // 1, or more when an exchange failed and was rerun
  std::vector<std::string> retries;          // why each earlier attempt failed
  spatial::Decomposition decomposition;
};

class Session {
public:
  // `cancel` (optional) makes waits and frames return early (Ctrl-C).
  Session(Coordinator& coordinator, SessionOptions options,
          const std::atomic<bool>* cancel = nullptr);
  ~Session();

  // Processes joins and deaths until `n` nodes are live; false at the timeout or on cancel.
  bool wait_for_nodes(std::size_t n, std::chrono::milliseconds timeout);
  [[nodiscard]] std::size_t live_nodes() const;

  // Renders one frame on the nodes live now. Throws std::runtime_error naming the missing nodes
  // when the frame cannot complete, DataError for a bad scene.
  [[nodiscard]] render::Image render(const render::Scene& scene, FrameReport* report = nullptr);

  // The scene as the nodes get it: the data set path made absolute, a preset TF's range pinned
  // to the value the coordinator resolved (so nodes need not read every grid for a field range).
  [[nodiscard]] render::Scene wire_scene(const render::Scene& scene);

  // The data set and kd-tree of the last frame (for reports and tests).
  [[nodiscard]] const amr::Hierarchy& hierarchy() const;
  [[nodiscard]] const spatial::KdTree& tree() const;

  void set_options(const SessionOptions& options) { options_ = options; }

private:
  struct Impl;
  Coordinator& coordinator_;
  SessionOptions options_;
  const std::atomic<bool>* cancel_;
  std::unique_ptr<Impl> impl_;
};

} // namespace amrvr::cluster
