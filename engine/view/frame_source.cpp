// The CPU frame source (see frame_source.hpp).
#include "view/frame_source.hpp"

namespace amrvr::view {

SourceFrame CpuFrameSource::render(const FrameInput& in) {
  render::CpuRenderResult r = render::render_cpu(h_, in.tree(), in.frame, options_);
  SourceFrame f;
  f.image = std::move(r.image);
  f.patches = r.stats.patches;
  return f;
}

} // namespace amrvr::view
