// `amrvr devices`: every Vulkan device, its limits, and why it was or wasn't chosen.
#include "commands.hpp"

#ifdef AMRVR_WITH_VULKAN
#include "vk/context.hpp"

#include <nlohmann/json.hpp>
#endif

#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>

namespace amrvr::app {

namespace {

struct DevicesOptions {
  std::string device;
  bool json = false;
  bool validation = false;
};

#ifdef AMRVR_WITH_VULKAN
std::string gib(std::uint64_t bytes) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f GiB",
                static_cast<double>(bytes) / (1024.0 * 1024.0 * 1024.0));
  return buf;
}

void run_devices(const DevicesOptions& o) {
  vk::ContextOptions options;
  options.device = o.device;
  options.validation = o.validation;
  vk::DeviceChoice choice;
  const auto devices = vk::list_devices(options, &choice);
  if (o.json) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& d : devices) {
      nlohmann::json heaps = nlohmann::json::array();
      for (const auto& h : d.heaps)
        heaps.push_back({{"size_bytes", h.size_bytes}, {"device_local", h.device_local}});
      out.push_back({{"index", d.index},
                     {"name", d.name},
                     {"type", vk::to_string(d.kind)},
                     {"api_version", vk::api_version_string(d.api_version)},
                     {"driver", d.driver_name},
                     {"driver_info", d.driver_info},
                     {"heaps", heaps},
                     {"max_image_dimension_3d", d.max_image_dimension_3d},
                     {"max_memory_allocation_count", d.max_memory_allocation_count},
                     {"max_memory_allocation_size", d.max_memory_allocation_size},
                     {"r32f_linear_filter", d.r32f_linear_filter},
                     {"suitable", d.suitable()},
                     {"missing", d.missing},
                     {"chosen", d.chosen},
                     {"verdict", d.verdict}});
    }
    std::printf("%s\n", out.dump(2).c_str());
  } else {
    for (const auto& d : devices) {
      std::printf("[%d] %s%s\n", d.index, d.name.c_str(), d.chosen ? "  (chosen)" : "");
      std::printf("    type %s, Vulkan %s, driver %s%s%s%s\n", vk::to_string(d.kind),
                  vk::api_version_string(d.api_version).c_str(), d.driver_name.c_str(),
                  d.driver_info.empty() ? "" : " (", d.driver_info.c_str(),
                  d.driver_info.empty() ? "" : ")");
      std::string heaps;
      for (const auto& h : d.heaps)
        heaps += (heaps.empty() ? "" : ", ") + gib(h.size_bytes) +
                 (h.device_local ? " device-local" : " host");
      std::printf("    memory heaps: %s\n", heaps.c_str());
      std::printf(
          "    maxImageDimension3D %u, maxMemoryAllocationCount %u, maxMemoryAllocationSize %s\n",
          d.max_image_dimension_3d, d.max_memory_allocation_count,
          gib(d.max_memory_allocation_size).c_str());
      std::printf("    r32f linear filtering: %s\n",
                  d.r32f_linear_filter ? "yes" : "no (use --volume-precision half)");
      std::printf("    %s\n", d.verdict.c_str());
    }
  }
  if (choice.chosen < 0) throw std::runtime_error("no Vulkan device: " + choice.error);
}
#else
void run_devices(const DevicesOptions&) {
  throw std::runtime_error(
      "amrvr was built without Vulkan (configure with -DAMRVR_WITH_VULKAN=ON)");
}
#endif

} // namespace

void add_devices_command(CLI::App& app) {
  auto opts = std::make_shared<DevicesOptions>();
  CLI::App* cmd =
      app.add_subcommand("devices", "List Vulkan devices and why each was or wasn't chosen");
  cmd->add_option("--device", opts->device,
                  "Device to choose: index or case-insensitive name substring");
  cmd->add_flag("--json", opts->json, "Machine-readable output");
  cmd->add_flag("--validation", opts->validation,
                "Create the instance with VK_LAYER_KHRONOS_validation");
  cmd->callback([opts] { run_devices(*opts); });
}

} // namespace amrvr::app
