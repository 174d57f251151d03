// Renderer settings -> Vulkan options (see renderer_settings.hpp).
#include "vk/renderer_settings.hpp"

#include "core/error.hpp"

#include <cmath>

namespace amrvr::vk {

ContextOptions context_options(const render::RendererSettings& s) {
  ContextOptions o;
  o.device = s.device;
  if (!(s.gpu_timeout_s >= 0.0) || !std::isfinite(s.gpu_timeout_s))
    throw DataError("renderer.gpu_timeout_s: expected a number of seconds >= 0, got " + std::to_string(s.gpu_timeout_s));
  o.gpu_timeout_s = s.gpu_timeout_s;
  return o;
}

SliceRendererOptions slicer_options(const render::RendererSettings& s) {
  SliceRendererOptions o;
  o.target = parse_target_format(s.target);
  if (s.volume_precision != "float" && s.volume_precision != "half")
    throw DataError("renderer.volume_precision: expected float or half, got '" + s.volume_precision + "'");
  o.half_volume = s.volume_precision == "half";
  if (!(s.gpu_memory_budget_mib > 0.0))
    throw DataError("renderer.gpu_memory_budget_mib: expected a positive number of MiB");
  o.gpu_memory_budget = static_cast<std::uint64_t>(s.gpu_memory_budget_mib * 1048576.0);
  if (s.float16_remedy != "auto" && s.float16_remedy != "off")
    throw DataError("renderer.float16_remedy: expected auto or off, got '" + s.float16_remedy + "'");
  o.float16_remedy = s.float16_remedy == "auto";
  return o;
}

} // namespace amrvr::vk
