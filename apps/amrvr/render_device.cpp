#include "render_device.hpp"

#include "core/error.hpp"

#ifdef AMRVR_WITH_VULKAN
#include "vk/renderer_settings.hpp"
#endif

#include <cstdio>
#include <stdexcept>
#include <string>

namespace amrvr::app {

RenderDevice open_render_device(render::Scene& scene, bool required) {
  RenderDevice d;
#ifdef AMRVR_WITH_VULKAN
  if (scene.renderer.name == render::RendererKind::Vulkan) {
    const vk::ContextOptions co = vk::context_options(scene.renderer);
    try {
      d.ctx = std::make_unique<vk::Context>(co);
    } catch (const std::runtime_error& e) {
      if (required || std::string(e.what()).rfind("no Vulkan device", 0) != 0) throw;
      std::fprintf(
          stderr,
          "warning: %s; rendering with the CPU renderer (--renderer vulkan makes this an error)\n",
          e.what());
      scene.renderer.name = render::RendererKind::Cpu;
    }
  }
#else
  if (scene.renderer.name == render::RendererKind::Vulkan) {
    if (required)
      throw DataError("--renderer vulkan: amrvr was built without Vulkan (configure with "
                      "-DAMRVR_WITH_VULKAN=ON)");
    std::fprintf(stderr,
                 "warning: the scene names the Vulkan renderer but amrvr was built without Vulkan; "
                 "rendering with the CPU renderer\n");
    scene.renderer.name = render::RendererKind::Cpu;
  }
#endif
  return d;
}

} // namespace amrvr::app
