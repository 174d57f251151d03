#pragma once
// The viewer's frames from the Vulkan slicer (view/frame_source.hpp).
#include "view/frame_source.hpp"
#include "vk/slice_renderer.hpp"

namespace amrvr::vk {

class SlicerFrameSource final : public view::FrameSource {
public:
  SlicerFrameSource(Context& ctx, const amr::Hierarchy& h, const SliceRendererOptions& options)
      : renderer_(ctx, h, options), target_(options.target) {}
  [[nodiscard]] view::SourceFrame render(const view::FrameInput& in) override {
    SliceRenderStats st;
    view::SourceFrame f;
    f.image = renderer_.render(in.tree(), in.frame, &st);
    f.patches = st.patches_drawn;
    f.resident_bytes = st.bytes_resident;
    return f;
  }
  [[nodiscard]] std::string name() const override { return "vulkan"; }
  [[nodiscard]] std::string status() const override { return to_string(target_); }

private:
  SliceRenderer renderer_;
  TargetFormat target_;
};

} // namespace amrvr::vk
