#pragma once
// Progressive refinement (the paper's §5): while the camera moves the viewer renders a coarser
// "transient" level at a reduced image resolution (upscaled to the window); once the camera has
// rested for `rest_seconds` it renders (optionally) the transient level at full resolution, then
// the "still" level at full resolution, and then nothing until the next change. Stages that would
// repeat what is already on screen are skipped. Time is passed in, so tests drive it with numbers.
//
// While a data set streams in (view/progressive_loader.hpp) only levels up to the "available"
// level can be drawn: every request is capped there (and is full quality only once the still level
// is available), so each level that arrives makes the capped request differ from what is on
// screen and next() asks for it again, until the still level is there.
#include <algorithm>
#include <optional>

namespace amrvr::view {

struct RefinementSettings {
  int still_level = -1;      // < 0: the finest level
  int transient_level = -1;  // < 0: two levels coarser than the still level (at least level 0)
  double moving_scale = 0.5; // image resolution while moving, fraction of the window (0, 1]
  double rest_seconds = 0.2; // how long the camera must rest before refinement starts
  // Show the transient level at full resolution before the still level. Off by default: on
  // lavapipe that intermediate frame costs most of a full frame (the per-pixel work dominates),
  // so it delays full quality more than it helps.
  bool intermediate_stage = false;
};

struct RenderRequest {
  int max_level = 0;
  double scale = 1.0;        // fraction of the window resolution
  bool full_quality = false; // the last stage: still level, full resolution
  friend bool operator==(const RenderRequest&, const RenderRequest&) = default;
};

class Refinement {
public:
  // `finest_level` of the data set; settings are checked (DataError) and resolved against it.
  Refinement(const RefinementSettings& settings, int finest_level);

  // The camera or a rendering setting changed at time `now` (seconds, any monotonic clock).
  // `moving` false for one-off changes (a key press) that should go straight to refinement.
  void changed(double now, bool moving = true);
  // What to render at time `now`, or nothing when the screen already shows what is due.
  [[nodiscard]] std::optional<RenderRequest> next(double now) const;
  // Record that `r` was rendered and shown.
  void rendered(const RenderRequest& r);
  // Seconds until next() may have something new (0: now; negative: nothing pending at all).
  [[nodiscard]] double wait_seconds(double now) const;
  // True once the full-quality image of the current view is on screen.
  [[nodiscard]] bool at_full_quality() const {
    return shown_ && shown_->full_quality && !dirty_moving_;
  }

  [[nodiscard]] int still_level() const { return still_; }
  [[nodiscard]] int transient_level() const { return transient_; }
  [[nodiscard]] double moving_scale() const { return moving_scale_; }
  // Change the levels (keys): clamped to [0, finest]; the transient level never exceeds the still.
  void set_still_level(int level);
  // The budget (view/transient_budget.hpp) sets the moving setting: the transient level (clamped to
  // [0, still], and it no longer follows the still level) and the moving scale (0, 1].
  void set_transient(int level, double moving_scale);
  // The finest level that can be drawn now (-1: none yet, next() asks for nothing); default and
  // at most the finest level of the data set.
  void set_available_level(int level);
  [[nodiscard]] int available_level() const { return available_; }

private:
  [[nodiscard]] RenderRequest moving_request() const;
  [[nodiscard]] int capped(int level) const { return std::min(level, available_); }
  int finest_;
  int available_ = 0;
  int still_ = 0;
  int transient_ = 0;
  bool transient_auto_ = false;
  double moving_scale_ = 0.5;
  double rest_seconds_ = 0.2;
  bool intermediate_ = false;
  double last_change_ = 0.0;
  bool dirty_moving_ = false; // a moving change since the last full-quality image
  int stage_ = 0;             // refinement stage reached since the last change
  std::optional<RenderRequest> shown_;
};

} // namespace amrvr::view
