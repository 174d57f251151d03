#pragma once
// The viewer's camera controller (issue 5), without a window: what mouse drags, the wheel and the
// fly keys do to a render::Camera. Kept apart from GLFW so unit tests can drive it with numbers.
//
// Orbit is a turntable about the camera's `up` vector through `center` (horizontal drags) and
// about the camera's right vector (vertical drags); the elevation stops one degree short of the
// poles so that `up` never becomes parallel to the view direction. A drag over the full viewport
// height turns the view by 180°. Pan moves eye and center together so that the point at the
// center's depth follows the cursor exactly. Zoom moves the eye towards the center (perspective)
// or shrinks the view width (orthographic) by a factor 0.9 per wheel step. Fly moves eye and
// center together along forward/right/up by a distance in units of the domain diagonal.
#include "render/camera.hpp"

#include <cstdint>

namespace amrvr::view {

using render::Vec3;

class CameraController {
public:
  // `home` is what reset() returns to; lo/hi the domain (fly speed, snap distance).
  CameraController(const render::Camera& home, const Vec3& lo, const Vec3& hi);

  [[nodiscard]] const render::Camera& camera() const { return camera_; }
  // Increments on every change: the viewer re-renders when it differs from what it drew.
  [[nodiscard]] std::uint64_t revision() const { return revision_; }

  void set_camera(const render::Camera& c);
  // Mouse deltas in window pixels; viewport height in the same pixels.
  void orbit(double dx_px, double dy_px, int viewport_h);
  void pan(double dx_px, double dy_px, int viewport_w, int viewport_h);
  // Positive steps move closer (wheel up).
  void zoom(double steps);
  // Local motion (right, up, forward) in units of the domain diagonal.
  void fly(double right, double up, double forward);
  void reset();
  // Look along -axis from the + side (negative = false) or along +axis from the - side, at the
  // distance of the home view, centred on the domain; up is +z, or +y when looking along z.
  void snap_to_axis(int axis, bool negative);

  // Distance from eye to center (perspective) or the view width (orthographic).
  [[nodiscard]] double distance() const;

private:
  void changed() { ++revision_; }
  render::Camera camera_;
  render::Camera home_;
  Vec3 lo_, hi_;
  double diagonal_;
  std::uint64_t revision_ = 0;
};

} // namespace amrvr::view
