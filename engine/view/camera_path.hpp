#pragma once
// Camera paths for scripted viewer runs (`amrvr view --camera-path FILE`): key frames at frame
// numbers, interpolated for every frame in between. JSON, format_version 1, unknown keys rejected:
//   { "format_version": 1,
//     "keyframes": [ {"frame": 0,  "eye": [x,y,z], "center": [x,y,z], "up": [0,0,1], "fov": 30},
//                    {"frame": 30, "eye": [..],    "center": [..]} ] }
// `up` defaults to +z and `fov` to 30; frames are integers ≥ 0, strictly increasing.
// Between two key frames the center and fov are linear in the frame number, the eye's direction
// from the center is rotated at constant angular speed (spherical interpolation) and its
// distance is linear, so a few key frames make a round orbit; `up` is interpolated the same way.
// Before the first key frame the first holds, after the last the last.
#include "render/camera.hpp"

#include <filesystem>
#include <string>
#include <vector>

namespace amrvr::view {

struct KeyFrame {
  int frame = 0;
  render::Vec3 eye{}, center{}, up{0, 0, 1};
  double fov_deg = 30.0;
};

class CameraPath {
public:
  // DataError naming `origin` and the field: "path.json: keyframes[2].eye: expected 3 numbers".
  static CameraPath from_json(const std::string& text, const std::string& origin);
  static CameraPath read(const std::filesystem::path& path);
  explicit CameraPath(std::vector<KeyFrame> keys, const std::string& origin = "camera path");

  [[nodiscard]] render::Camera at(double frame) const;
  [[nodiscard]] int last_frame() const { return keys_.back().frame; }
  [[nodiscard]] const std::vector<KeyFrame>& keys() const { return keys_; }

private:
  std::vector<KeyFrame> keys_;
};

} // namespace amrvr::view
