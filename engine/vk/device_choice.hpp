#pragma once
// Which physical device amrvr runs on, decided on plain data (no Vulkan here, so the ranking and
// the --device override are unit-tested without a GPU). The Vulkan side fills one DeviceInfo per
// physical device, with `missing` listing every requirement it fails; choose_device() ranks them
// and writes a verdict on every device, vk-bootstrap style, so `amrvr devices` can say why a device
// was or wasn't chosen.
//
// Requirements (see context.cpp, which checks them):
//  - Vulkan 1.3 (dynamic rendering and synchronization2 are core there; lavapipe has 1.3.230),
//  - features dynamicRendering, synchronization2, fragmentStoresAndAtomics (coverage counting),
//  - one queue family with graphics and compute (slices are generated and drawn on one queue),
//  - R16G16B16A16_SFLOAT colour attachment with blending and R32_SFLOAT / R16_SFLOAT sampled 3D
//    images (the volume formats).
#include <algorithm>
#include <cctype>
#include <cstdint>
#include <string>
#include <vector>

namespace amrvr::vk {

// Preference order: the smaller, the better.
enum class DeviceKind { Discrete = 0, Integrated = 1, Virtual = 2, Cpu = 3, Other = 4 };

inline const char* to_string(DeviceKind kind) {
  switch (kind) {
  case DeviceKind::Discrete:
    return "discrete GPU";
  case DeviceKind::Integrated:
    return "integrated GPU";
  case DeviceKind::Virtual:
    return "virtual GPU";
  case DeviceKind::Cpu:
    return "CPU";
  case DeviceKind::Other:
    return "other";
  }
  return "other";
}

struct MemoryHeapInfo {
  std::uint64_t size_bytes = 0;
  bool device_local = false;
};

struct DeviceInfo {
  int index = 0; // in vkEnumeratePhysicalDevices order, what --device N names
  std::string name;
  DeviceKind kind = DeviceKind::Other;
  std::uint32_t api_version = 0; // VK_MAKE_API_VERSION packing
  std::string driver_name;
  std::string driver_info;
  std::uint32_t vendor_id = 0;
  std::uint32_t device_id = 0;
  std::vector<MemoryHeapInfo> heaps;
  std::uint32_t max_image_dimension_3d = 0;
  std::uint32_t max_memory_allocation_count = 0;
  std::uint64_t max_memory_allocation_size = 0;
  std::uint64_t buffer_image_granularity = 0;
  std::uint32_t queue_family = 0;  // graphics+compute family, valid when suitable
  bool r32f_linear_filter = false; // float32 volumes can be sampled `linear`
  bool shader_float16 = false;
  // llvmpipe (lavapipe) compiles a fragment shader variant for each combination of the bound
  // images' power-of-two flags (one bit per extent per image), so a draw group of 8 grid images of
  // mixed sizes can need a new JIT compile almost every draw: on deep hierarchies of
  // many small grids this was nearly all of a frame. On such a device every grid image extent
  // that is a power of two is grown by one texel (volume_image_extent), so all are non-power-of-two
  // and one variant serves every draw. Other drivers do not key on extents.
  bool pads_power_of_two_extents = false;

  std::vector<std::string> missing; // failed requirements; empty means suitable
  bool chosen = false;
  std::string verdict; // filled by choose_device()

  [[nodiscard]] bool suitable() const { return missing.empty(); }
};

// "1.3.230" from a packed Vulkan version.
inline std::string api_version_string(std::uint32_t v) {
  return std::to_string((v >> 22U) & 0x7FU) + "." + std::to_string((v >> 12U) & 0x3FFU) + "." +
         std::to_string(v & 0xFFFU);
}

struct DeviceChoice {
  int chosen = -1;   // index into the devices vector, -1 when none
  std::string error; // why none was chosen (set when chosen == -1)
};

// Picks the best suitable device (discrete > integrated > virtual > CPU > other; ties go to the
// newer API version, then the lower index), or the one `spec` names: a decimal index, or a
// case-insensitive substring of the device name (the best-ranked match wins). A device named by
// `spec` that is unsuitable is an error rather than a silent fallback: the user asked for it.
// Writes `chosen` and `verdict` on every device.
inline DeviceChoice choose_device(std::vector<DeviceInfo>& devices, const std::string& spec) {
  DeviceChoice result;
  if (devices.empty()) {
    result.error = "the Vulkan loader reports no physical devices (no driver/ICD installed?)";
    return result;
  }
  const auto lower = [](std::string s) {
    for (char& c : s)
      c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
  };
  const bool by_index = !spec.empty() && std::all_of(spec.begin(), spec.end(), [](char c) {
    return std::isdigit(static_cast<unsigned char>(c)) != 0;
  });
  const auto selected = [&](const DeviceInfo& d) {
    if (spec.empty()) return true;
    if (by_index) return std::to_string(d.index) == spec;
    return lower(d.name).find(lower(spec)) != std::string::npos;
  };
  // a ranks before b
  const auto better = [](const DeviceInfo& a, const DeviceInfo& b) {
    if (a.kind != b.kind) return static_cast<int>(a.kind) < static_cast<int>(b.kind);
    if (a.api_version != b.api_version) return a.api_version > b.api_version;
    return a.index < b.index;
  };
  int best = -1;
  int matches = 0;
  for (std::size_t i = 0; i < devices.size(); ++i) {
    DeviceInfo& d = devices[i];
    d.chosen = false;
    if (!selected(d)) continue;
    ++matches;
    if (!d.suitable()) continue;
    if (best < 0 || better(d, devices[static_cast<std::size_t>(best)])) best = static_cast<int>(i);
  }
  const auto join_missing = [](const DeviceInfo& d) {
    std::string s;
    for (const auto& m : d.missing)
      s += (s.empty() ? "" : "; ") + m;
    return s;
  };
  for (std::size_t i = 0; i < devices.size(); ++i) {
    DeviceInfo& d = devices[i];
    if (static_cast<int>(i) == best) {
      d.chosen = true;
      d.verdict = spec.empty()
                      ? std::string("chosen: best suitable device (") + to_string(d.kind) + ")"
                      : "chosen: selected by --device " + spec;
    } else if (!d.suitable()) {
      d.verdict = "rejected: " + join_missing(d);
    } else if (!selected(d)) {
      d.verdict = "suitable, not selected by --device " + spec;
    } else {
      const DeviceInfo& b = devices[static_cast<std::size_t>(best)];
      d.verdict = std::string("suitable, ranked lower: ") + to_string(d.kind) + " Vulkan " +
                  api_version_string(d.api_version) + " vs " + to_string(b.kind) + " Vulkan " +
                  api_version_string(b.api_version) + " '" + b.name + "'";
    }
  }
  if (best >= 0) {
    result.chosen = best;
    return result;
  }
  if (!spec.empty() && matches == 0) {
    result.error = "--device " + spec + " matches none of the " + std::to_string(devices.size()) +
                   " device(s):";
    for (const auto& d : devices)
      result.error += " [" + std::to_string(d.index) + "] '" + d.name + "'";
  } else {
    result.error = "no suitable device:";
    for (const auto& d : devices)
      if (selected(d))
        result.error += " [" + std::to_string(d.index) + "] '" + d.name + "' " + d.verdict + ";";
    result.error.pop_back();
  }
  return result;
}

} // namespace amrvr::vk
