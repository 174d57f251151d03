#include "view/refinement.hpp"

#include "core/error.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace amrvr::view {

Refinement::Refinement(const RefinementSettings& s, int finest_level) : finest_(finest_level) {
  if (finest_level < 0) throw DataError("viewer: the data set has no levels");
  if (!(s.moving_scale > 0.0 && s.moving_scale <= 1.0))
    throw DataError("--moving-scale: expected a number in (0, 1], got " +
                    std::to_string(s.moving_scale));
  if (!(s.rest_seconds >= 0.0) || !std::isfinite(s.rest_seconds))
    throw DataError("--rest-ms: expected a non-negative number");
  if (s.still_level > finest_level)
    throw DataError("--max-level " + std::to_string(s.still_level) +
                    ": the data set's finest level is " + std::to_string(finest_level));
  if (s.transient_level > finest_level)
    throw DataError("--transient-level " + std::to_string(s.transient_level) +
                    ": the data set's finest level is " + std::to_string(finest_level));
  available_ = finest_level;
  moving_scale_ = s.moving_scale;
  rest_seconds_ = s.rest_seconds;
  intermediate_ = s.intermediate_stage;
  transient_auto_ = s.transient_level < 0;
  transient_ = s.transient_level;
  set_still_level(s.still_level < 0 ? finest_level : s.still_level);
  dirty_moving_ = false;
  stage_ = 0;
}

void Refinement::set_still_level(int level) {
  still_ = std::clamp(level, 0, finest_);
  // Two levels down: with ratio 2 that is 1/64 of the cells (bubble's ratio 4 makes it 1/128); one
  // level down leaves too much for interactive moving frames on a CPU device (the README's viewer
  // table has the frame rates).
  if (transient_auto_) transient_ = std::max(0, still_ - 2);
  transient_ = std::min(transient_, still_);
  shown_.reset(); // levels changed: what is on screen is stale
  stage_ = 0;
}

void Refinement::set_transient(int level, double moving_scale) {
  if (!(moving_scale > 0.0 && moving_scale <= 1.0))
    throw DataError("moving scale: expected a number in (0, 1], got " +
                    std::to_string(moving_scale));
  transient_auto_ = false;
  transient_ = std::clamp(level, 0, still_);
  moving_scale_ = moving_scale;
  shown_.reset();
  stage_ = 0;
}

void Refinement::set_available_level(int level) {
  available_ = std::clamp(level, -1, finest_);
}

void Refinement::changed(double now, bool moving) {
  last_change_ = now;
  dirty_moving_ = moving;
  shown_.reset();
  stage_ = 0;
}

RenderRequest Refinement::moving_request() const {
  return {capped(transient_), moving_scale_,
          transient_ == still_ && moving_scale_ == 1.0 && still_ <= available_};
}

std::optional<RenderRequest> Refinement::next(double now) const {
  if (available_ < 0) return std::nullopt; // nothing loaded yet
  const bool resting = !dirty_moving_ || now - last_change_ >= rest_seconds_;
  if (!resting) {
    const RenderRequest r = moving_request();
    if (shown_ == r) return std::nullopt; // nothing new to draw until the camera moves or rests
    return r;
  }
  // Refinement stages after the rest: transient level at full resolution, then the still level.
  const bool still_available = still_ <= available_;
  const RenderRequest stages[2] = {
      {capped(transient_), 1.0, transient_ == still_ && still_available},
      {capped(still_), 1.0, still_available}};
  for (int i = stage_; i < 2; ++i) {
    if (shown_ == stages[i]) continue;
    // The transient stage is worth it only when it differs from the final one and from what the
    // screen shows (a resting camera that never moved goes straight to full quality).
    if (i == 0 && (!intermediate_ || stages[0] == stages[1] || !shown_)) continue;
    return stages[i];
  }
  return std::nullopt;
}

void Refinement::rendered(const RenderRequest& r) {
  shown_ = r;
  if (r.scale == 1.0) stage_ = r.full_quality ? 2 : 1;
  if (r.full_quality) dirty_moving_ = false;
}

double Refinement::wait_seconds(double now) const {
  if (next(now)) return 0.0;
  if (dirty_moving_) return std::max(0.0, rest_seconds_ - (now - last_change_));
  return -1.0;
}

} // namespace amrvr::view
