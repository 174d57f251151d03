#include "view/camera_controller.hpp"

#include "core/error.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace amrvr::view {

namespace {

// Rodrigues rotation of v about the unit axis k by angle a.
Vec3 rotate(const Vec3& v, const Vec3& k, double a) {
  const double c = std::cos(a), s = std::sin(a);
  return c * v + s * glm::cross(k, v) + (glm::dot(k, v) * (1.0 - c)) * k;
}

// The view direction (from the viewer into the scene) of either projection.
Vec3 view_dir(const render::Camera& c) {
  return c.projection == render::Projection::Perspective ? glm::normalize(c.center - c.eye)
                                                         : glm::normalize(c.view_dir);
}

} // namespace

CameraController::CameraController(const render::Camera& home, const Vec3& lo, const Vec3& hi)
    : camera_(home), home_(home), lo_(lo), hi_(hi), diagonal_(glm::length(hi - lo)) {
  home.validate("viewer camera");
  if (!(diagonal_ > 0.0)) throw DataError("viewer: the domain has zero extent");
}

void CameraController::set_camera(const render::Camera& c) {
  c.validate("viewer camera");
  camera_ = c;
  changed();
}

double CameraController::distance() const {
  if (camera_.projection == render::Projection::Perspective)
    return glm::length(camera_.center - camera_.eye);
  return camera_.width;
}

void CameraController::orbit(double dx_px, double dy_px, int viewport_h) {
  if (viewport_h <= 0 || (dx_px == 0.0 && dy_px == 0.0)) return;
  const double per_px = std::numbers::pi / viewport_h;
  const Vec3 up = glm::normalize(camera_.up);
  Vec3 f = view_dir(camera_);
  // Turntable: dragging right turns the scene right, i.e. the viewer moves left around it.
  f = rotate(f, up, -dx_px * per_px);
  const Vec3 right = glm::normalize(glm::cross(f, up));
  // Elevation, clamped one degree short of either pole.
  const double limit = std::numbers::pi / 2.0 - std::numbers::pi / 180.0;
  const double elevation = std::asin(std::clamp(-glm::dot(f, up), -1.0, 1.0)); // eye above: > 0
  const double target = std::clamp(elevation + dy_px * per_px, -limit, limit);
  f = glm::normalize(rotate(f, right, -(target - elevation)));
  if (camera_.projection == render::Projection::Perspective) {
    const double d = glm::length(camera_.center - camera_.eye);
    camera_.eye = camera_.center - d * f;
  } else {
    camera_.view_dir = f;
  }
  changed();
}

void CameraController::pan(double dx_px, double dy_px, int viewport_w, int viewport_h) {
  if (viewport_w <= 0 || viewport_h <= 0 || (dx_px == 0.0 && dy_px == 0.0)) return;
  const render::CameraFrame frame(camera_, viewport_w, viewport_h);
  // World length of one pixel at the center's depth.
  double per_px = 0.0;
  if (camera_.projection == render::Projection::Perspective)
    per_px = 2.0 * glm::length(camera_.center - camera_.eye) * frame.half_h() / viewport_h;
  else
    per_px = 2.0 * frame.half_h() / viewport_h;
  // The scene follows the cursor: the camera moves the other way (screen y grows downwards).
  const Vec3 move = (-dx_px * per_px) * frame.right() + (dy_px * per_px) * frame.true_up();
  camera_.center = camera_.center + move;
  camera_.eye = camera_.eye + move;
  changed();
}

void CameraController::zoom(double steps) {
  if (steps == 0.0) return;
  const double factor = std::pow(0.9, steps);
  if (camera_.projection == render::Projection::Perspective) {
    const Vec3 offset = camera_.eye - camera_.center;
    const double d = glm::length(offset) * factor;
    // Never onto the center (the view direction would vanish) nor absurdly far out.
    const double clamped = std::clamp(d, diagonal_ * 1e-4, diagonal_ * 1e3);
    camera_.eye = camera_.center + (clamped / glm::length(offset)) * offset;
  } else {
    camera_.width = std::clamp(camera_.width * factor, diagonal_ * 1e-4, diagonal_ * 1e3);
    if (camera_.height > 0.0) camera_.height *= factor;
  }
  changed();
}

void CameraController::fly(double right, double up, double forward) {
  if (right == 0.0 && up == 0.0 && forward == 0.0) return;
  const Vec3 f = view_dir(camera_);
  const Vec3 r = glm::normalize(glm::cross(f, camera_.up));
  const Vec3 u = glm::cross(r, f);
  const Vec3 move = diagonal_ * (right * r + up * u + forward * f);
  camera_.eye = camera_.eye + move;
  camera_.center = camera_.center + move;
  changed();
}

void CameraController::reset() {
  camera_ = home_;
  changed();
}

void CameraController::snap_to_axis(int axis, bool negative) {
  if (axis < 0 || axis > 2) throw DataError("snap_to_axis: axis must be 0, 1 or 2");
  Vec3 dir{0, 0, 0}; // from the viewer into the scene
  dir[static_cast<std::size_t>(axis)] = negative ? 1.0 : -1.0;
  const Vec3 up = axis == 2 ? Vec3{0, 1, 0} : Vec3{0, 0, 1};
  const Vec3 c = 0.5 * (lo_ + hi_);
  camera_ = home_;
  camera_.center = c;
  camera_.up = up;
  if (camera_.projection == render::Projection::Perspective) {
    const double d = glm::length(home_.center - home_.eye);
    camera_.eye = c - d * dir;
  } else {
    camera_.view_dir = dir;
  }
  changed();
}

} // namespace amrvr::view
