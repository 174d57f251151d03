#pragma once
// Cameras in world coordinates (the hierarchy's prob_lo/prob_hi units). This file is the ONE
// place that defines image orientation and pixel centres; every renderer (CPU, Vulkan, cluster)
// uses CameraFrame::ray() or the matrices below, which agree with it exactly.
//
// Image convention
//   * An image is W columns by H rows. Row 0 is the top of the image (the `up` side), column 0 the
//     left (the side of -right, right = forward × up).
//   * Pixel (i, j) = (column, row) has its centre at continuous pixel coordinates
//     (px, py) = (i + 0.5, j + 0.5), i.e. at ((i + 0.5) / W, (j + 0.5) / H) of the image plane.
//   * Normalized image coordinates: x = 2 px / W - 1 (left -1 .. right +1),
//     y = 1 - 2 py / H (bottom -1 .. top +1).
//
// Perspective (eye, center, up, vertical field of view fov_y in degrees)
//   forward f = normalize(center - eye), right r = normalize(f × up), true up u = r × f,
//   tan_half_h = tan(fov_y / 2), tan_half_w = tan_half_h · W / H.
//   ray(px, py): origin = eye, dir = normalize(f + x·tan_half_w·r + y·tan_half_h·u), t >= 0
//   (no near plane beyond the eye itself; the eye may be inside the domain).
//
// Orthographic (center, view direction `dir` from the viewer into the scene, up, width, height)
//   f = normalize(dir), r and u as above, height = width · H / W when not given.
//   ray(px, py): origin = center + x·(width/2)·r + y·(height/2)·u, dir = f, and the ray is the
//   whole line (t from -infinity): the viewpoint is at infinity, so everything along the line is
//   in front of the viewer, also material "behind" the centre plane.
//
// Ray parameters t are world distances (dir is a unit vector).
//
// Default view (Camera::default_view): perspective, fov_y = 30°, looking at the domain centre c
// from eye = c - D·normalize(kDefaultViewDir), up = +z, with D chosen so that the domain's bounding
// sphere (radius R = half the diagonal) just fits the smaller of the vertical and horizontal
// fields of view: D = R / sin(min(fov_y, fov_x) / 2).
//
// Matrices for a GPU (GLM's column-major dmat4, element (row, col) at m[col][row]):
//   view_matrix(): world → eye space, right-handed, the camera looks down -z_eye, +y_eye = u,
//     +x_eye = r; for orthographic the eye-space origin is `center`.
//   projection_matrix(near, far): eye → Vulkan clip space: x_ndc -1 left .. +1 right,
//     y_ndc -1 TOP .. +1 bottom (Vulkan's framebuffer y points down, so row 0 is y_ndc = -1),
//     depth 0 at `near`, 1 at `far` (zero-to-one). With a standard viewport (x, y, W, H) the pixel
//     (i, j) centre is exactly where CameraFrame::ray(i + 0.5, j + 0.5) goes. For orthographic
//     views near and far may be negative (distances along f from the centre plane).
#include "amr/hierarchy.hpp"

#include <glm/geometric.hpp>
#include <glm/mat4x4.hpp>

namespace amrvr::render {

using Vec3 = amr::Vec3d;
using Mat4 = glm::dmat4; // column-major: element (row, col) at m[col][row]

enum class Projection { Perspective, Orthographic };

// The one default view direction (from the viewer into the scene): an oblique view that shows
// three faces of the domain. The default perspective view looks along it, and an orthographic
// view without a direction (--ortho, a scene's "dir" absent, the kd-tree commands) uses it.
inline constexpr Vec3 kDefaultViewDir{-1.0, -0.8, -0.6};
inline constexpr Vec3 kDefaultUp{0.0, 0.0, 1.0};

struct Ray {
  Vec3 origin{};
  Vec3 dir{};         // unit length
  double t_min = 0.0; // 0 perspective, -inf orthographic
};

struct Camera {
  Projection projection = Projection::Perspective;
  Vec3 eye{0, 0, 0};    // perspective only
  Vec3 center{0, 0, 0}; // look-at point (perspective) or centre of the view plane (ortho)
  Vec3 up{0, 0, 1};
  double fov_y_deg = 30.0; // perspective only
  Vec3 view_dir{0, 0, -1}; // orthographic only: from the viewer into the scene
  double width = 1.0;      // orthographic only, world units
  double height = 0.0;     // orthographic only; 0 = width · H / W

  static Camera perspective(const Vec3& eye, const Vec3& center, const Vec3& up, double fov_y_deg);
  static Camera orthographic(const Vec3& center, const Vec3& view_dir, const Vec3& up, double width,
                             double height = 0.0);
  // The documented oblique view framing the box [lo, hi] for an image of W × H pixels.
  static Camera default_view(const Vec3& lo, const Vec3& hi, int width_px, int height_px);

  // Throws DataError (prefixed by `what`) for a degenerate camera: zero view direction, up
  // parallel to it, field of view outside (0, 180), non-positive or non-finite extent.
  void validate(const char* what = "camera") const;
};

// A camera bound to an image size, with its basis precomputed; cheap to copy.
class CameraFrame {
public:
  CameraFrame(const Camera& camera, int width_px, int height_px);

  // The ray through continuous pixel position (px, py); pixel (i, j) centre is (i+0.5, j+0.5).
  [[nodiscard]] Ray ray(double px, double py) const;

  [[nodiscard]] Mat4 view_matrix() const;
  [[nodiscard]] Mat4 projection_matrix(double near_dist, double far_dist) const;
  [[nodiscard]] Mat4 world_to_clip(double near_dist, double far_dist) const;

  [[nodiscard]] const Camera& camera() const { return camera_; }
  [[nodiscard]] int width_px() const { return width_px_; }
  [[nodiscard]] int height_px() const { return height_px_; }
  [[nodiscard]] const Vec3& forward() const { return f_; }
  [[nodiscard]] const Vec3& right() const { return r_; }
  [[nodiscard]] const Vec3& true_up() const { return u_; }
  // Perspective: tan of the half angles. Orthographic: half the world width/height.
  [[nodiscard]] double half_w() const { return half_w_; }
  [[nodiscard]] double half_h() const { return half_h_; }
  // Perspective: the eye. Orthographic: the centre of the view plane.
  [[nodiscard]] const Vec3& origin() const { return o_; }

private:
  Camera camera_;
  int width_px_, height_px_;
  Vec3 f_{}, r_{}, u_{}, o_{};
  double half_w_ = 0.0, half_h_ = 0.0;
};

} // namespace amrvr::render
