#pragma once
// The render node's PartialRenderer: WORK carries a render::Scene as JSON (scene_to_json) and the
// node's patches back to front; the node draws exactly those patches with the Vulkan slicer and
// returns the trimmed premultiplied partial image (row 0 at the top, like render::Image).
//
// Everything expensive is kept across frames while it stays valid: the opened data set (while
// the scene names the same one), the kd-tree (while the max level is unchanged: the patch indices
// of WORK refer to it, so the coordinator builds the same tree from the same data), and the
// slicer with its grid residency, which uploads only the grids of the patches this node draws and
// keeps them resident for the next frame. A node therefore loads only its own grids.
#include "cluster/work_loop.hpp"
#include "render/frame.hpp"
#include "render/renderer_settings.hpp"

#include <cstdint>
#include <memory>
#include <string>

namespace amrvr::cluster {

struct SceneRendererStats {
  std::uint64_t frames = 0;
  std::uint64_t bytes_uploaded = 0; // grid data uploaded over all frames
  double seconds_render = 0.0;      // the last frame, slicer only
  int patches_drawn = 0;            // the last frame
  // The last frame's renderer settings as this node applied them (target, volume precision,
  // float16 remedy, GPU budget and timeout): what the coordinator's scene asked for.
  render::RendererSettings renderer;
};

// Throws std::runtime_error from the constructor where amrvr is built without Vulkan.
class SceneRenderer : public PartialRenderer {
public:
  // `device`: the Vulkan device (index or name substring, "" for the best one).
  explicit SceneRenderer(const std::string& device = {});
  ~SceneRenderer() override;
  SceneRenderer(const SceneRenderer&) = delete;
  SceneRenderer& operator=(const SceneRenderer&) = delete;

  PartialImage render(std::span<const std::uint32_t> patches, std::string_view settings) override;
  [[nodiscard]] SceneRendererStats stats() const;
  [[nodiscard]] std::string device_name() const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A full render::Image as a PartialImage covering the whole screen, then trimmed.
[[nodiscard]] PartialImage partial_from_image(const render::Image& image);
// A composited PartialImage back into a width × height render::Image (transparent outside).
[[nodiscard]] render::Image image_from_partial(const PartialImage& img, int width, int height);

} // namespace amrvr::cluster
