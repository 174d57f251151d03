// Device ranking and the --device override (vk/device_choice.hpp), on made-up devices.
#include "vk/device_choice.hpp"

#include <doctest/doctest.h>

#include <string>
#include <vector>

using amrvr::vk::choose_device;
using amrvr::vk::DeviceInfo;
using amrvr::vk::DeviceKind;

namespace {

DeviceInfo dev(int index, const std::string& name, DeviceKind kind, std::uint32_t minor = 3) {
  DeviceInfo d;
  d.index = index;
  d.name = name;
  d.kind = kind;
  d.api_version = (1U << 22U) | (minor << 12U);
  return d;
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

} // namespace

TEST_CASE("vk device choice: discrete, then integrated, then virtual, then CPU") {
  std::vector<DeviceInfo> ds{
      dev(0, "llvmpipe (LLVM 15)", DeviceKind::Cpu), dev(1, "Intel UHD", DeviceKind::Integrated),
      dev(2, "NVIDIA H100", DeviceKind::Discrete), dev(3, "virgl", DeviceKind::Virtual)};
  auto c = choose_device(ds, "");
  CHECK(c.chosen == 2);
  CHECK(ds[2].chosen);
  CHECK(contains(ds[2].verdict, "chosen"));
  CHECK(contains(ds[0].verdict, "ranked lower"));
  CHECK(contains(ds[0].verdict, "NVIDIA H100"));
  ds.erase(ds.begin() + 2);
  CHECK(choose_device(ds, "").chosen == 1); // integrated
  ds.erase(ds.begin() + 1);
  CHECK(choose_device(ds, "").chosen == 1); // virtual beats CPU
}

TEST_CASE("vk device choice: unsuitable devices are rejected with their reasons") {
  std::vector<DeviceInfo> ds{dev(0, "Old GPU", DeviceKind::Discrete, 1),
                             dev(1, "llvmpipe", DeviceKind::Cpu)};
  ds[0].missing = {"Vulkan 1.1.0 < required 1.3", "feature dynamicRendering"};
  const auto c = choose_device(ds, "");
  CHECK(c.chosen == 1);
  CHECK(contains(ds[0].verdict, "rejected: Vulkan 1.1.0 < required 1.3; feature dynamicRendering"));
  ds[1].missing = {"no queue family with graphics and compute"};
  const auto none = choose_device(ds, "");
  CHECK(none.chosen == -1);
  CHECK(contains(none.error, "no suitable device"));
  CHECK(contains(none.error, "no queue family"));
  CHECK(contains(none.error, "Old GPU"));
}

TEST_CASE("vk device choice: --device by index or name substring") {
  std::vector<DeviceInfo> ds{dev(0, "NVIDIA H100", DeviceKind::Discrete),
                             dev(1, "llvmpipe (LLVM 15)", DeviceKind::Cpu)};
  CHECK(choose_device(ds, "1").chosen == 1);
  CHECK(contains(ds[1].verdict, "selected by --device 1"));
  CHECK(contains(ds[0].verdict, "not selected"));
  CHECK(choose_device(ds, "LLVMPIPE").chosen == 1); // case-insensitive
  CHECK(choose_device(ds, "h100").chosen == 0);
  const auto bad = choose_device(ds, "7");
  CHECK(bad.chosen == -1);
  CHECK(contains(bad.error, "matches none of the 2 device(s)"));
  CHECK(contains(bad.error, "[1] 'llvmpipe (LLVM 15)'"));
  // Asking for an unsuitable device is an error, not a silent fallback to another one.
  ds[1].missing = {"feature synchronization2"};
  const auto unsuitable = choose_device(ds, "llvm");
  CHECK(unsuitable.chosen == -1);
  CHECK(contains(unsuitable.error, "synchronization2"));
}

TEST_CASE("vk device choice: no devices at all") {
  std::vector<DeviceInfo> ds;
  const auto c = choose_device(ds, "");
  CHECK(c.chosen == -1);
  CHECK(contains(c.error, "no physical devices"));
}
