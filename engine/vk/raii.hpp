#pragma once
// The only amrvr header that includes vulkan_raii.hpp (seconds of compile time per translation
// unit), so only engine/vk sources and the GPU tests that record commands pay for it. Holds the
// Vulkan-Hpp side of Context and the small helpers every Vulkan source uses.
#include "vk/context.hpp"

#include <vulkan/vulkan_raii.hpp>

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace amrvr::vk {

class MemoryAllocator;

// Members in creation order, so they are destroyed in reverse: nothing outlives what it was made
// from.
struct ContextImpl {
  // create_device=false stops after describing the devices (for list_devices()).
  ContextImpl(const ContextOptions& options, bool create_device);
  ~ContextImpl();
  ContextImpl(const ContextImpl&) = delete;
  ContextImpl& operator=(const ContextImpl&) = delete;

  std::shared_ptr<ValidationLog> log = std::make_shared<ValidationLog>();
  std::vector<DeviceInfo> devices;
  int chosen = -1;
  std::string choice_error; // why no device was chosen (chosen == -1)
  bool validation = false;
  bool debug_utils = false; // VK_EXT_debug_utils enabled: objects get names
  double gpu_timeout_s = ContextOptions::kDefaultGpuTimeoutSeconds; // 0: none

  std::unique_ptr<::vk::raii::Context> loader; // dlopen()s libvulkan: absent loader -> clear error
  ::vk::raii::Instance instance{nullptr};
  ::vk::raii::DebugUtilsMessengerEXT messenger{nullptr};
  ::vk::raii::PhysicalDevice physical{nullptr};
  ::vk::PhysicalDeviceProperties properties;
  ::vk::PhysicalDeviceMemoryProperties memory_properties;
  ::vk::raii::Device device{nullptr};
  std::uint32_t queue_family = 0;
  ::vk::raii::Queue queue{nullptr};
  std::unique_ptr<MemoryAllocator> memory;
  ::vk::raii::CommandPool one_shot_pool{nullptr};

  [[nodiscard]] const DeviceInfo& device_info() const {
    return devices.at(static_cast<std::size_t>(chosen));
  }

  // Names an object for validation messages and debuggers; a no-op without VK_EXT_debug_utils.
  template <class Handle> void set_debug_name(const Handle& handle, const std::string& name) const {
    if (!debug_utils || name.empty()) return;
    using CType = typename Handle::CType;
    const auto raw = static_cast<CType>(handle);
    ::vk::DebugUtilsObjectNameInfoEXT info{Handle::objectType, reinterpret_cast<std::uint64_t>(raw),
                                           name.c_str()};
    device.setDebugUtilsObjectNameEXT(info);
  }

  // Every shader here reads images with texelFetch (exact CPU-matching sampling is done by hand),
  // so one kind of sampler serves all: nearest, clamp to edge.
  [[nodiscard]] ::vk::raii::Sampler make_texel_fetch_sampler(const std::string& name) const {
    ::vk::raii::Sampler s(device, ::vk::SamplerCreateInfo{{},
                                                          ::vk::Filter::eNearest,
                                                          ::vk::Filter::eNearest,
                                                          ::vk::SamplerMipmapMode::eNearest,
                                                          ::vk::SamplerAddressMode::eClampToEdge,
                                                          ::vk::SamplerAddressMode::eClampToEdge,
                                                          ::vk::SamplerAddressMode::eClampToEdge});
    set_debug_name(*s, name);
    return s;
  }
};

// Throws std::runtime_error naming the call and the result (for the C-style results Vulkan-Hpp
// returns instead of throwing, e.g. waitForFences' eTimeout).
inline void check(::vk::Result result, const char* what) {
  if (result != ::vk::Result::eSuccess)
    throw std::runtime_error(std::string(what) + " failed: " + ::vk::to_string(result));
}

} // namespace amrvr::vk
