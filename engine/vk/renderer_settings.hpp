#pragma once
// The one place where a scene's renderer settings (render::RendererSettings, from a scene file or
// the command line) become Vulkan options. `render`, `view`, the cluster nodes and the benches
// all call these, so a setting means the same in each of them.
#include "render/scene.hpp"
#include "vk/context.hpp"
#include "vk/slice_renderer.hpp"

namespace amrvr::vk {

// Device choice and GPU timeout. Windowed use adds its extensions and swapchain to the result.
[[nodiscard]] ContextOptions context_options(const render::RendererSettings& s);
// Target, volume precision, memory budget, float16 remedy, segments. DataError names a bad value.
[[nodiscard]] SliceRendererOptions slicer_options(const render::RendererSettings& s);

} // namespace amrvr::vk
