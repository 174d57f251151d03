#pragma once
// The device a one-process command (`render`, `serve`) draws with, and the one rule for a missing
// one: a renderer chosen on the command line (--renderer, --device, or a scene naming a device)
// must be there; a default Vulkan renderer falls back to the CPU renderer with a warning.
#include "render/scene.hpp"

#ifdef AMRVR_WITH_VULKAN
#include "vk/context.hpp"
#endif

#include <memory>

namespace amrvr::app {

struct RenderDevice {
#ifdef AMRVR_WITH_VULKAN
  std::unique_ptr<vk::Context> ctx; // set where scene.renderer.name is vulkan
#endif
};

// May switch `scene.renderer.name` to cpu (the fallback above); `required`: renderer_given() or a
// scene that names a device.
[[nodiscard]] RenderDevice open_render_device(render::Scene& scene, bool required);

} // namespace amrvr::app
