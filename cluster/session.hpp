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
// Compositing strategies. Gather composites at the coordinator in order. Tree, BinarySwap and
// RadixK run the compositor's schedules (compositor.hpp) — but here, at the coordinator, on the
// gathered images with every exchanged piece quantized to the float16 wire format as sockets
// would. So they give the image and the bytes each schedule would move between nodes; the nodes
// do not yet exchange pieces among themselves, so they do not make the frame faster.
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

struct SessionOptions {
  spatial::DecompositionMethod decomposition = spatial::DecompositionMethod::CostRange;
  Strategy compositing = Strategy::Gather;
  std::chrono::milliseconds frame_deadline{120000};
};

struct FrameReport {
  std::uint64_t frame_id = 0;
  bool has_tf = false;    // the resolved frame has a transfer function (PNG display needs it)
  int nodes = 0;          // live nodes the frame was decomposed over
  int parts = 0;          // nodes that got patches
  std::size_t reassigned = 0;
  std::size_t stale_dropped = 0;
  double seconds_prepare = 0.0;   // data set, kd-tree, resolve, decomposition
  double seconds_nodes = 0.0;     // WORK out until the last partial image in: render + transfer
  double seconds_composite = 0.0; //
  double seconds_total = 0.0;
  std::vector<double> part_seconds;    // per part: WORK out until its RESULT was in
  std::vector<std::size_t> part_bytes; // per part: pixel bytes of its RESULT
  std::size_t bytes_gathered = 0;      // pixel bytes of all RESULTs
  std::size_t bytes_exchange = 0;      // Tree/Swap/RadixK: pixel bytes the schedule moves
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
