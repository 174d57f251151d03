#include "render/camera.hpp"

#include "core/error.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <string>

namespace amrvr::render {

namespace {

bool finite(const Vec3& v) {
  return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
}

std::string str(const Vec3& v) {
  std::ostringstream s;
  s.precision(17);
  s << v[0] << ',' << v[1] << ',' << v[2];
  return s.str();
}

double deg_to_rad(double d) {
  return d * std::numbers::pi / 180.0;
}

} // namespace

Camera Camera::perspective(const Vec3& eye, const Vec3& center, const Vec3& up, double fov_y_deg) {
  Camera c;
  c.projection = Projection::Perspective;
  c.eye = eye;
  c.center = center;
  c.up = up;
  c.fov_y_deg = fov_y_deg;
  return c;
}

Camera Camera::orthographic(const Vec3& center, const Vec3& view_dir, const Vec3& up, double width,
                            double height) {
  Camera c;
  c.projection = Projection::Orthographic;
  c.center = center;
  c.view_dir = view_dir;
  c.up = up;
  c.width = width;
  c.height = height;
  return c;
}

Camera Camera::default_view(const Vec3& lo, const Vec3& hi, int width_px, int height_px) {
  AMRVR_ASSERT(width_px > 0 && height_px > 0);
  const Vec3 c = 0.5 * (lo + hi);
  const double radius = 0.5 * glm::length(hi - lo);
  const double fov_y = 30.0;
  const double tan_half_y = std::tan(deg_to_rad(fov_y) / 2);
  const double tan_half_x = tan_half_y * width_px / height_px;
  const double half = std::min(std::atan(tan_half_y), std::atan(tan_half_x));
  const double dist = radius / std::sin(half);
  return perspective(c - dist * glm::normalize(kDefaultViewDir), c, kDefaultUp, fov_y);
}

void Camera::validate(const char* what) const {
  const std::string w = what;
  if (!finite(center) || !finite(up)) throw DataError(w + ": center and up must be finite");
  if (glm::length(up) == 0.0) throw DataError(w + ": up vector is zero");
  Vec3 f{};
  if (projection == Projection::Perspective) {
    if (!finite(eye)) throw DataError(w + ": eye must be finite, got " + str(eye));
    f = center - eye;
    if (glm::length(f) == 0.0)
      throw DataError(w + ": eye and center coincide (" + str(eye) + "), no view direction");
    if (!(fov_y_deg > 0.0 && fov_y_deg < 180.0))
      throw DataError(w + ": fov must be in (0, 180) degrees, got " + std::to_string(fov_y_deg));
  } else {
    if (!finite(view_dir) || glm::length(view_dir) == 0.0)
      throw DataError(w + ": view direction must be finite and non-zero, got " + str(view_dir));
    f = view_dir;
    if (!(width > 0.0 && std::isfinite(width)))
      throw DataError(w + ": orthographic width must be positive, got " + std::to_string(width));
    if (!(height >= 0.0 && std::isfinite(height)))
      throw DataError(w + ": orthographic height must be positive (or 0 for W/H aspect), got " +
                      std::to_string(height));
  }
  // Finite coordinates can still have an infinite length (1e200 squared): refuse them here rather
  // than build a camera basis of NaNs.
  if (!std::isfinite(glm::length(f)) || !std::isfinite(glm::length(up)))
    throw DataError(w + ": view direction " + str(f) + " or up " + str(up) +
                    " is too large to normalize");
  const Vec3 fn = glm::normalize(f);
  const Vec3 un = glm::normalize(up);
  if (glm::length(glm::cross(fn, un)) < 1e-9)
    throw DataError(w + ": up " + str(up) + " is parallel to the view direction " + str(f));
}

CameraFrame::CameraFrame(const Camera& camera, int width_px, int height_px)
    : camera_(camera), width_px_(width_px), height_px_(height_px) {
  camera_.validate();
  if (width_px <= 0 || height_px <= 0)
    throw DataError("image size must be positive, got " + std::to_string(width_px) + "x" +
                    std::to_string(height_px));
  const double aspect = static_cast<double>(width_px) / height_px;
  if (camera_.projection == Projection::Perspective) {
    f_ = glm::normalize(camera_.center - camera_.eye);
    o_ = camera_.eye;
    half_h_ = std::tan(deg_to_rad(camera_.fov_y_deg) / 2);
    half_w_ = half_h_ * aspect;
  } else {
    f_ = glm::normalize(camera_.view_dir);
    o_ = camera_.center;
    half_w_ = camera_.width / 2;
    half_h_ = camera_.height > 0.0 ? camera_.height / 2 : half_w_ / aspect;
  }
  r_ = glm::normalize(glm::cross(f_, camera_.up));
  u_ = glm::cross(r_, f_);
}

Ray CameraFrame::ray(double px, double py) const {
  const double x = 2.0 * px / width_px_ - 1.0;
  const double y = 1.0 - 2.0 * py / height_px_;
  Ray ray;
  if (camera_.projection == Projection::Perspective) {
    ray.origin = o_;
    ray.dir = glm::normalize(f_ + (x * half_w_) * r_ + (y * half_h_) * u_);
    ray.t_min = 0.0;
  } else {
    ray.origin = o_ + (x * half_w_) * r_ + (y * half_h_) * u_;
    ray.dir = f_;
    ray.t_min = -std::numeric_limits<double>::infinity();
  }
  return ray;
}

Mat4 CameraFrame::view_matrix() const {
  // Rows of the rotation are r, u, -f; translation moves the origin to the eye/centre.
  Mat4 m(1.0);
  for (int c = 0; c < 3; ++c) {
    m[c][0] = r_[c];
    m[c][1] = u_[c];
    m[c][2] = -f_[c];
  }
  m[3] = {-glm::dot(r_, o_), -glm::dot(u_, o_), glm::dot(f_, o_), 1.0};
  return m;
}

Mat4 CameraFrame::projection_matrix(double near_dist, double far_dist) const {
  AMRVR_ASSERT(far_dist > near_dist);
  Mat4 m(0.0); // m[col][row]
  m[0][0] = 1.0 / half_w_;
  m[1][1] = -1.0 / half_h_; // Vulkan: y_ndc = -1 is the top row
  if (camera_.projection == Projection::Perspective) {
    AMRVR_ASSERT(near_dist > 0.0);
    m[2][2] = far_dist / (near_dist - far_dist);
    m[3][2] = near_dist * far_dist / (near_dist - far_dist);
    m[2][3] = -1.0;
  } else {
    // z_eye = -distance along f; depth = (distance - near) / (far - near).
    m[2][2] = -1.0 / (far_dist - near_dist);
    m[3][2] = -near_dist / (far_dist - near_dist);
    m[3][3] = 1.0;
  }
  return m;
}

Mat4 CameraFrame::world_to_clip(double near_dist, double far_dist) const {
  return projection_matrix(near_dist, far_dist) * view_matrix();
}

} // namespace amrvr::render
