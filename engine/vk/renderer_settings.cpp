// Renderer settings -> Vulkan options (see renderer_settings.hpp).
#include "vk/renderer_settings.hpp"

namespace amrvr::vk {

ContextOptions context_options(const render::RendererSettings& s) {
  ContextOptions o;
  o.device = s.device;
  o.gpu_timeout_s = render::check_gpu_timeout_s(s.gpu_timeout_s, "renderer.gpu_timeout_s");
  return o;
}

SliceRendererOptions slicer_options(const render::RendererSettings& s) {
  SliceRendererOptions o;
  o.target = s.target;
  o.half_volume = s.volume_precision == render::VolumePrecision::Half;
  o.gpu_memory_budget =
      static_cast<std::uint64_t>(render::check_gpu_memory_budget_mib(
                                     s.gpu_memory_budget_mib, "renderer.gpu_memory_budget_mib") *
                                 1048576.0);
  o.float16_remedy = s.float16_remedy == render::Float16Remedy::Auto;
  o.segments = s.segments;
  return o;
}

} // namespace amrvr::vk
