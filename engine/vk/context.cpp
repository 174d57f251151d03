// Instance, validation messenger, device description and choice, logical device.
#include "vk/context.hpp"

#include "core/error.hpp"
#include "vk/memory.hpp"
#include "vk/raii.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

// The one definition of Vulkan-Hpp's default dynamic dispatcher (see engine/CMakeLists.txt).
VULKAN_HPP_DEFAULT_DISPATCH_LOADER_DYNAMIC_STORAGE

namespace amrvr::vk {
namespace {

constexpr const char* kValidationLayer = "VK_LAYER_KHRONOS_validation";
constexpr std::uint32_t kRequiredApi = VK_API_VERSION_1_3;

[[noreturn]] void no_device(const std::string& why) {
  throw std::runtime_error("no Vulkan device: " + why);
}

VKAPI_ATTR VkBool32 VKAPI_CALL on_debug_message(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                VkDebugUtilsMessageTypeFlagsEXT /*types*/,
                                                const VkDebugUtilsMessengerCallbackDataEXT* data,
                                                void* user) {
  auto* log = static_cast<ValidationLog*>(user);
  const bool error = (severity & VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT) != 0;
  if (error)
    log->errors.fetch_add(1);
  else
    log->warnings.fetch_add(1);
  std::string text = std::string(error ? "validation error: " : "validation warning: ") +
                     (data->pMessageIdName ? data->pMessageIdName : "") + ": " +
                     (data->pMessage ? data->pMessage : "");
  for (std::uint32_t i = 0; i < data->objectCount; ++i)
    if (data->pObjects[i].pObjectName)
      text += std::string(" [object '") + data->pObjects[i].pObjectName + "']";
  if (log->print) std::fprintf(stderr, "%s\n", text.c_str());
  const std::scoped_lock lock(log->mutex);
  if (log->messages.size() < ValidationLog::kMaxKept) log->messages.push_back(std::move(text));
  return VK_FALSE; // never abort the call: the counters fail the test instead
}

::vk::DebugUtilsMessengerCreateInfoEXT messenger_info(ValidationLog& log) {
  using Sev = ::vk::DebugUtilsMessageSeverityFlagBitsEXT;
  using Type = ::vk::DebugUtilsMessageTypeFlagBitsEXT;
  return {{},
          Sev::eWarning | Sev::eError,
          Type::eGeneral | Type::eValidation | Type::ePerformance,
          &on_debug_message,
          &log};
}

DeviceKind kind_of(::vk::PhysicalDeviceType t) {
  switch (t) {
  case ::vk::PhysicalDeviceType::eDiscreteGpu:
    return DeviceKind::Discrete;
  case ::vk::PhysicalDeviceType::eIntegratedGpu:
    return DeviceKind::Integrated;
  case ::vk::PhysicalDeviceType::eVirtualGpu:
    return DeviceKind::Virtual;
  case ::vk::PhysicalDeviceType::eCpu:
    return DeviceKind::Cpu;
  default:
    return DeviceKind::Other;
  }
}

// Fills everything `amrvr devices` shows and lists the failed requirements (see
// device_choice.hpp for the list and the reasons).
DeviceInfo describe(const ::vk::raii::PhysicalDevice& pd, int index) {
  DeviceInfo info;
  info.index = index;
  const auto props = pd.getProperties();
  info.name = props.deviceName.data();
  info.kind = kind_of(props.deviceType);
  info.api_version = props.apiVersion;
  info.vendor_id = props.vendorID;
  info.device_id = props.deviceID;
  info.max_image_dimension_3d = props.limits.maxImageDimension3D;
  info.max_memory_allocation_count = props.limits.maxMemoryAllocationCount;
  info.buffer_image_granularity = props.limits.bufferImageGranularity;
  const auto mem = pd.getMemoryProperties();
  for (std::uint32_t h = 0; h < mem.memoryHeapCount; ++h)
    info.heaps.push_back(
        {mem.memoryHeaps[h].size,
         static_cast<bool>(mem.memoryHeaps[h].flags & ::vk::MemoryHeapFlagBits::eDeviceLocal)});

  if (props.apiVersion < kRequiredApi) {
    info.missing.push_back("Vulkan " + api_version_string(props.apiVersion) + " < required 1.3");
    info.driver_name = "?";
    return info; // the 1.2/1.3 property and feature structs cannot be queried
  }
  const auto chain =
      pd.getProperties2<::vk::PhysicalDeviceProperties2, ::vk::PhysicalDeviceDriverProperties,
                        ::vk::PhysicalDeviceMaintenance3Properties>();
  const auto& driver = chain.get<::vk::PhysicalDeviceDriverProperties>();
  info.driver_name = driver.driverName.data();
  info.driver_info = driver.driverInfo.data();
  info.pads_power_of_two_extents = driver.driverID == ::vk::DriverId::eMesaLlvmpipe;
  info.max_memory_allocation_size =
      chain.get<::vk::PhysicalDeviceMaintenance3Properties>().maxMemoryAllocationSize;

  const auto features =
      pd.getFeatures2<::vk::PhysicalDeviceFeatures2, ::vk::PhysicalDeviceVulkan12Features,
                      ::vk::PhysicalDeviceVulkan13Features>();
  const auto& f10 = features.get<::vk::PhysicalDeviceFeatures2>().features;
  const auto& f12 = features.get<::vk::PhysicalDeviceVulkan12Features>();
  const auto& f13 = features.get<::vk::PhysicalDeviceVulkan13Features>();
  if (!f13.dynamicRendering) info.missing.emplace_back("feature dynamicRendering");
  if (!f13.synchronization2) info.missing.emplace_back("feature synchronization2");
  if (!f10.fragmentStoresAndAtomics) info.missing.emplace_back("feature fragmentStoresAndAtomics");
  info.shader_float16 = f12.shaderFloat16 != 0;

  const auto families = pd.getQueueFamilyProperties();
  bool found = false;
  const auto want = ::vk::QueueFlagBits::eGraphics | ::vk::QueueFlagBits::eCompute;
  for (std::uint32_t i = 0; i < families.size() && !found; ++i)
    if ((families[i].queueFlags & want) == want && families[i].queueCount > 0) {
      info.queue_family = i;
      found = true;
    }
  if (!found) info.missing.emplace_back("no queue family with graphics and compute");

  using FF = ::vk::FormatFeatureFlagBits;
  const auto target =
      pd.getFormatProperties(::vk::Format::eR16G16B16A16Sfloat).optimalTilingFeatures;
  if (!(target & FF::eColorAttachmentBlend))
    info.missing.emplace_back("R16G16B16A16_SFLOAT colour attachment with blending");
  const auto r32 = pd.getFormatProperties(::vk::Format::eR32Sfloat).optimalTilingFeatures;
  const auto r16 = pd.getFormatProperties(::vk::Format::eR16Sfloat).optimalTilingFeatures;
  if (!(r32 & FF::eSampledImage)) info.missing.emplace_back("sampled R32_SFLOAT images");
  if (!(r16 & FF::eSampledImage)) info.missing.emplace_back("sampled R16_SFLOAT images");
  info.r32f_linear_filter = static_cast<bool>(r32 & FF::eSampledImageFilterLinear);
  return info;
}

bool has_layer(const ::vk::raii::Context& loader, const char* name) {
  for (const auto& l : loader.enumerateInstanceLayerProperties())
    if (std::strcmp(l.layerName.data(), name) == 0) return true;
  return false;
}

bool has_extension(const std::vector<::vk::ExtensionProperties>& exts, const char* name) {
  return std::any_of(exts.begin(), exts.end(),
                     [&](const auto& e) { return std::strcmp(e.extensionName.data(), name) == 0; });
}

} // namespace

bool validation_requested_by_env() {
  const char* env = std::getenv("AMRVR_VALIDATION");
  return env != nullptr && std::strcmp(env, "1") == 0;
}

ContextImpl::ContextImpl(const ContextOptions& options, bool create_device) {
  log->print = options.print_validation;
  gpu_timeout_s = options.gpu_timeout_s;
  validation = options.validation || validation_requested_by_env();
  try {
    loader = std::make_unique<::vk::raii::Context>();
  } catch (const std::exception& e) {
    no_device(std::string("cannot load the Vulkan loader libvulkan.so.1 (") + e.what() +
              "; install libvulkan1 and a driver such as mesa-vulkan-drivers)");
  }

  std::vector<const char*> layers;
  if (validation) {
    if (!has_layer(*loader, kValidationLayer))
      throw std::runtime_error(std::string("validation requested but ") + kValidationLayer +
                               " is not installed (apt-get install vulkan-validationlayers)");
    layers.push_back(kValidationLayer);
  }
  auto extensions_available = loader->enumerateInstanceExtensionProperties();
  if (validation)
    for (const auto& e :
         loader->enumerateInstanceExtensionProperties(std::string(kValidationLayer)))
      extensions_available.push_back(e);
  std::vector<const char*> extensions;
  debug_utils = has_extension(extensions_available, VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
  if (debug_utils) extensions.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
  ::vk::InstanceCreateFlags flags{};
  // MoltenVK and other portability drivers are listed only when asked for.
  if (has_extension(extensions_available, VK_KHR_PORTABILITY_ENUMERATION_EXTENSION_NAME)) {
    extensions.push_back(VK_KHR_PORTABILITY_ENUMERATION_EXTENSION_NAME);
    flags |= ::vk::InstanceCreateFlagBits::eEnumeratePortabilityKHR;
  }
  if (validation && !debug_utils)
    throw std::runtime_error("validation requested but VK_EXT_debug_utils is unavailable");
  for (const auto& name : options.instance_extensions) {
    if (!has_extension(extensions_available, name.c_str()))
      no_device("instance extension " + name + " is not available (needed to open a window)");
    extensions.push_back(name.c_str());
  }

  const std::uint32_t loader_version = loader->enumerateInstanceVersion();
  const ::vk::ApplicationInfo app{"amrvr", VK_MAKE_API_VERSION(0, 0, 1, 0), "amrvr",
                                  VK_MAKE_API_VERSION(0, 0, 1, 0),
                                  std::min(loader_version, kRequiredApi)};
  ::vk::InstanceCreateInfo ci{flags, &app, layers, extensions};
  // Chained so that instance creation and destruction are validated too.
  const auto debug_ci = messenger_info(*log);
  if (validation) ci.pNext = &debug_ci;
  try {
    instance = ::vk::raii::Instance(*loader, ci);
  } catch (const ::vk::SystemError& e) {
    no_device(std::string("vkCreateInstance failed (") + e.what() +
              "): no Vulkan driver installed? (Debian: mesa-vulkan-drivers provides lavapipe)");
  }
  if (validation) messenger = ::vk::raii::DebugUtilsMessengerEXT(instance, debug_ci);
  // Instance-level entry points reach any device through the loader's trampolines, so several
  // contexts (tests make one after another) can share the global dispatcher.
  VULKAN_HPP_DEFAULT_DISPATCHER.init(loader->getDispatcher()->vkGetInstanceProcAddr);
  VULKAN_HPP_DEFAULT_DISPATCHER.init(*instance);
  if (loader_version < kRequiredApi)
    no_device("the Vulkan loader is version " + api_version_string(loader_version) +
              ", 1.3 is required");

  ::vk::raii::PhysicalDevices physicals(instance);
  for (std::size_t i = 0; i < physicals.size(); ++i)
    devices.push_back(describe(physicals[i], static_cast<int>(i)));
  const DeviceChoice choice = choose_device(devices, options.device);
  chosen = choice.chosen;
  choice_error = choice.error;
  if (!create_device) return;
  if (chosen < 0) no_device(choice.error);

  physical = std::move(physicals[static_cast<std::size_t>(chosen)]);
  properties = physical.getProperties();
  memory_properties = physical.getMemoryProperties();
  const DeviceInfo& info = device_info();
  queue_family = info.queue_family;

  // Required features plus the optional ones the renderer uses when present.
  const auto have =
      physical.getFeatures2<::vk::PhysicalDeviceFeatures2, ::vk::PhysicalDeviceVulkan11Features,
                            ::vk::PhysicalDeviceVulkan12Features>();
  const auto& h10 = have.get<::vk::PhysicalDeviceFeatures2>().features;
  const auto& h11 = have.get<::vk::PhysicalDeviceVulkan11Features>();
  const auto& h12 = have.get<::vk::PhysicalDeviceVulkan12Features>();
  ::vk::StructureChain<::vk::PhysicalDeviceFeatures2, ::vk::PhysicalDeviceVulkan11Features,
                       ::vk::PhysicalDeviceVulkan12Features, ::vk::PhysicalDeviceVulkan13Features>
      enable;
  auto& e10 = enable.get<::vk::PhysicalDeviceFeatures2>().features;
  e10.fragmentStoresAndAtomics = VK_TRUE;
  e10.multiDrawIndirect = h10.multiDrawIndirect;
  e10.drawIndirectFirstInstance = h10.drawIndirectFirstInstance;
  e10.shaderInt16 = h10.shaderInt16;
  e10.pipelineStatisticsQuery = h10.pipelineStatisticsQuery; // the slicer's fragment count
  e10.samplerAnisotropy = VK_FALSE;
  auto& e11 = enable.get<::vk::PhysicalDeviceVulkan11Features>();
  e11.storageBuffer16BitAccess = h11.storageBuffer16BitAccess;
  auto& e12 = enable.get<::vk::PhysicalDeviceVulkan12Features>();
  e12.shaderFloat16 = h12.shaderFloat16;
  e12.hostQueryReset = h12.hostQueryReset;
  // The slicer's nonuniformEXT image index (shaders/slice.frag, AMRVR_NONUNIFORM) where present.
  e12.shaderSampledImageArrayNonUniformIndexing = h12.shaderSampledImageArrayNonUniformIndexing;
  auto& e13 = enable.get<::vk::PhysicalDeviceVulkan13Features>();
  e13.dynamicRendering = VK_TRUE;
  e13.synchronization2 = VK_TRUE;

  const float priority = 1.0F;
  const ::vk::DeviceQueueCreateInfo qci{{}, queue_family, 1, &priority};
  std::vector<const char*> device_extensions;
  if (options.swapchain) {
    if (!has_extension(physical.enumerateDeviceExtensionProperties(),
                       VK_KHR_SWAPCHAIN_EXTENSION_NAME))
      no_device("'" + info.name + "' has no " + VK_KHR_SWAPCHAIN_EXTENSION_NAME +
                " (needed to open a window)");
    device_extensions.push_back(VK_KHR_SWAPCHAIN_EXTENSION_NAME);
  }
  ::vk::DeviceCreateInfo dci{{}, qci, {}, device_extensions, nullptr};
  dci.pNext = &enable.get<::vk::PhysicalDeviceFeatures2>();
  try {
    device = ::vk::raii::Device(physical, dci);
  } catch (const ::vk::SystemError& e) {
    no_device("vkCreateDevice failed on '" + info.name + "': " + e.what());
  }
  queue = ::vk::raii::Queue(device, queue_family, 0);
  set_debug_name(*device, "amrvr device");
  set_debug_name(*queue, "amrvr queue");

  std::uint64_t block = options.memory_block_bytes;
  if (info.max_memory_allocation_size > 0) block = std::min(block, info.max_memory_allocation_size);
  for (const auto& heap : info.heaps)
    block = std::min(block, std::max<std::uint64_t>(heap.size_bytes / 4, 1ULL << 20U));
  memory = std::make_unique<MemoryAllocator>(*this, block);

  one_shot_pool =
      ::vk::raii::CommandPool(device, {::vk::CommandPoolCreateFlagBits::eTransient |
                                           ::vk::CommandPoolCreateFlagBits::eResetCommandBuffer,
                                       queue_family});
  set_debug_name(*one_shot_pool, "one-shot command pool");
}

ContextImpl::~ContextImpl() {
  if (*device) device.waitIdle();
}

Context::Context(const ContextOptions& options)
    : impl_(std::make_unique<ContextImpl>(options, true)) {}
Context::~Context() = default;

const DeviceInfo& Context::device() const {
  return impl_->device_info();
}
const std::vector<DeviceInfo>& Context::devices() const {
  return impl_->devices;
}
bool Context::validation_enabled() const {
  return impl_->validation;
}
std::uint64_t Context::validation_message_count() const {
  return impl_->log->count();
}
std::uint64_t Context::validation_error_count() const {
  return impl_->log->errors.load();
}
std::vector<std::string> Context::validation_messages() const {
  return impl_->log->kept();
}
std::shared_ptr<const ValidationLog> Context::validation_log() const {
  return impl_->log;
}
MemoryStats Context::memory_stats() const {
  return impl_->memory->stats();
}
void Context::wait_idle() {
  impl_->device.waitIdle();
}

double Context::gpu_timeout() const {
  return impl_->gpu_timeout_s;
}

void Context::set_gpu_timeout(double seconds) {
  if (!(seconds >= 0.0) || !std::isfinite(seconds))
    throw DataError("gpu timeout: expected a number of seconds >= 0, got " +
                    std::to_string(seconds));
  impl_->gpu_timeout_s = seconds;
}

std::vector<DeviceInfo> list_devices(const ContextOptions& options, DeviceChoice* choice) {
  ContextImpl impl(options, false);
  if (choice != nullptr) *choice = DeviceChoice{impl.chosen, impl.choice_error};
  return impl.devices;
}

} // namespace amrvr::vk
