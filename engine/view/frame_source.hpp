#pragma once
// Where the viewer's frames come from: the Vulkan slicer (vk/slicer_frame_source.hpp), the exact
// CPU renderer (below) or a coordinator over the network (cluster/remote_frame_source.hpp). The
// viewer resolves each frame, hands it to its one source and shows what comes back; which source
// it is matters only where it is chosen.
#include "amr/hierarchy.hpp"
#include "render/cpu_renderer.hpp"
#include "render/frame.hpp"
#include "render/scene.hpp"
#include "spatial/kd_tree.hpp"

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace amrvr::view {

struct FrameInput {
  const render::ResolvedFrame& frame;
  // The frame's kd-tree, built on demand (a remote source never asks).
  std::function<const spatial::KdTree&()> tree;
  // The view as a scene file says it, for a source that sends it elsewhere.
  const render::Scene& scene;
  bool moving = false;
};

struct SourceFrame {
  render::Image image;
  // Set where the frame arrives ready for display (RGBA8 over the background, row 0 on top);
  // otherwise the viewer makes it from `image`.
  std::optional<std::vector<std::uint8_t>> display;
  int patches = 0;                  // patches drawn (0 where unknown)
  std::uint64_t resident_bytes = 0; // GPU memory the source holds for grid data
};

class FrameSource {
public:
  virtual ~FrameSource() = default;
  [[nodiscard]] virtual SourceFrame render(const FrameInput& in) = 0;
  // "vulkan", "cpu" or "remote": the accuracy front's renderer column, and the title.
  [[nodiscard]] virtual std::string name() const = 0;
  // After a frame, for the title: the target format, or the remote frame's encoding and times.
  [[nodiscard]] virtual std::string status() const = 0;
};

// The exact CPU renderer, with the scene's settings (render::cpu_options).
class CpuFrameSource final : public FrameSource {
public:
  CpuFrameSource(const amr::Hierarchy& h, render::CpuRenderOptions options)
      : h_(h), options_(options) {}
  [[nodiscard]] SourceFrame render(const FrameInput& in) override;
  [[nodiscard]] std::string name() const override { return "cpu"; }
  [[nodiscard]] std::string status() const override { return "cpu"; }

private:
  const amr::Hierarchy& h_;
  render::CpuRenderOptions options_;
};

} // namespace amrvr::view
