#include "view/camera_path.hpp"

#include "core/error.hpp"
#include "io/json_reader.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

namespace amrvr::view {

namespace {
using render::Vec3;

// Spherical interpolation of unit vectors; nearly opposite vectors fall back to linear+normalize
// (an orbit key-framed half a turn apart is ambiguous anyway).
Vec3 slerp(const Vec3& a, const Vec3& b, double t) {
  const double c = std::clamp(glm::dot(a, b), -1.0, 1.0);
  const double angle = std::acos(c);
  if (angle < 1e-9) return a;
  if (std::sin(angle) < 1e-6) return glm::normalize((1.0 - t) * a + t * b);
  const double s = std::sin(angle);
  return (std::sin((1.0 - t) * angle) / s) * a + (std::sin(t * angle) / s) * b;
}

} // namespace

CameraPath::CameraPath(std::vector<KeyFrame> keys, const std::string& origin)
    : keys_(std::move(keys)) {
  if (keys_.empty()) throw DataError(origin + ": keyframes: expected at least one key frame");
  for (std::size_t i = 0; i < keys_.size(); ++i) {
    const auto& k = keys_[i];
    const std::string where = origin + ": keyframes[" + std::to_string(i) + "]";
    if (k.frame < 0) throw DataError(where + ".frame: expected a frame number >= 0");
    if (i > 0 && k.frame <= keys_[i - 1].frame)
      throw DataError(where + ".frame: frames must increase (" +
                      std::to_string(keys_[i - 1].frame) + " then " + std::to_string(k.frame) +
                      ")");
    render::Camera::perspective(k.eye, k.center, k.up, k.fov_deg).validate(where.c_str());
  }
}

CameraPath CameraPath::from_json(const std::string& text, const std::string& origin) {
  const io::Json j = io::parse_json(text, origin);
  const io::JsonReader r(j, origin);
  if (!j.is_object()) r.fail("", "expected a JSON object at the top level");
  r.only({"format_version", "keyframes"});
  if (r.integer("format_version", 0, 1 << 30) != 1)
    r.fail("format_version", "expected 1, got " + r.at("format_version").dump());
  std::vector<KeyFrame> keys;
  for (const io::JsonReader& kr : r.array("keyframes")) {
    kr.only({"frame", "eye", "center", "up", "fov"});
    KeyFrame k;
    k.frame = kr.integer("frame", 0, std::numeric_limits<int>::max());
    k.eye = kr.vec3("eye");
    k.center = kr.vec3("center");
    if (kr.has("up")) k.up = kr.vec3("up");
    if (kr.has("fov")) k.fov_deg = kr.number("fov");
    keys.push_back(k);
  }
  return CameraPath(std::move(keys), origin);
}

CameraPath CameraPath::read(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw DataError(path.string() + ": cannot open camera path file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return from_json(ss.str(), path.string());
}

render::Camera CameraPath::at(double frame) const {
  const auto cam = [](const KeyFrame& k) {
    return render::Camera::perspective(k.eye, k.center, k.up, k.fov_deg);
  };
  if (frame <= keys_.front().frame) return cam(keys_.front());
  if (frame >= keys_.back().frame) return cam(keys_.back());
  std::size_t i = 1;
  while (keys_[i].frame < frame)
    ++i;
  const KeyFrame& a = keys_[i - 1];
  const KeyFrame& b = keys_[i];
  const double t = (frame - a.frame) / static_cast<double>(b.frame - a.frame);
  const Vec3 center = (1.0 - t) * a.center + t * b.center;
  const Vec3 oa = a.eye - a.center, ob = b.eye - b.center;
  const double dist = (1.0 - t) * glm::length(oa) + t * glm::length(ob);
  const Vec3 dir = glm::normalize(slerp(glm::normalize(oa), glm::normalize(ob), t));
  Vec3 up = glm::normalize(slerp(glm::normalize(a.up), glm::normalize(b.up), t));
  // Keep up usable: if it ended up parallel to the view direction, take the key frame's.
  if (glm::length(glm::cross(up, dir)) < 1e-6) up = a.up;
  return render::Camera::perspective(center + dist * dir, center, up,
                                     (1.0 - t) * a.fov_deg + t * b.fov_deg);
}

} // namespace amrvr::view
