#pragma once
// The headless Vulkan context: instance, optional validation messenger, the chosen physical
// device, logical device, one graphics+compute queue, the memory sub-allocator and a pool for
// one-shot command buffers. This header is cheap to include (no Vulkan headers): everything
// Vulkan-Hpp lives in ContextImpl, defined in vk/raii.hpp, which only engine/vk sources include.
#include "vk/device_choice.hpp"

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

namespace amrvr::vk {

struct ContextOptions {
  // VK_LAYER_KHRONOS_validation plus a debug-utils messenger. Also on when the environment has
  // AMRVR_VALIDATION=1. Asking for it where the layer is not installed is an error.
  bool validation = false;
  // Echo each validation message to stderr as it arrives (they are also kept, see below).
  bool print_validation = true;
  // "" picks the best device; a decimal index or a case-insensitive name substring overrides.
  std::string device;
  // Size of each VkDeviceMemory block images and buffers are sub-allocated from; clamped to
  // maxMemoryAllocationSize and a quarter of the smallest suitable heap.
  std::uint64_t memory_block_bytes = 64ULL << 20U;
  // Windowed use (the viewer, vk/window.hpp): extra instance extensions (what
  // glfwGetRequiredInstanceExtensions returns) and VK_KHR_swapchain on the device; a missing one is
  // an error naming it. Headless use leaves both empty. The window checks that the queue presents.
  std::vector<std::string> instance_extensions;
  bool swapchain = false;
  // How long one submission (a frame, an upload batch) may run before it ends with GpuTimeout;
  // 0 waits for ever. The work is never abandoned: after the timeout the device is waited on
  // until it is idle (or lost) and only then is anything destroyed.
  double gpu_timeout_s = kDefaultGpuTimeoutSeconds;
  static constexpr double kDefaultGpuTimeoutSeconds = 600.0;
};

// A submission outlasted ContextOptions::gpu_timeout_s. Thrown only once the device is idle or
// lost, so unwinding may destroy every object the submission used.
class GpuTimeout : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

struct MemoryStats {
  std::uint64_t bytes_allocated = 0; // sum of live sub-allocations
  std::uint64_t bytes_reserved = 0;  // sum of VkDeviceMemory blocks
  std::size_t blocks = 0;      // VkDeviceMemory objects (counts against maxMemoryAllocationCount)
  std::size_t allocations = 0; // live sub-allocations
};

// What the debug messenger reports: warnings and errors are counted (all of them) and kept (the
// first kMaxKept). Shared, so that a test can still read it after the Context is gone and catch
// the messages that destruction produces (leaked objects).
struct ValidationLog {
  static constexpr std::size_t kMaxKept = 256;
  std::atomic<std::uint64_t> warnings{0};
  std::atomic<std::uint64_t> errors{0};
  bool print = true;
  mutable std::mutex mutex;
  std::vector<std::string> messages;

  [[nodiscard]] std::uint64_t count() const { return warnings.load() + errors.load(); }
  [[nodiscard]] std::vector<std::string> kept() const {
    const std::scoped_lock lock(mutex);
    return messages;
  }
};

struct ContextImpl;

// Not thread-safe: one thread records and submits (the one-shot pool and the allocator are
// unsynchronized); the validation counters alone may be read from anywhere.
class Context {
public:
  // Throws std::runtime_error("no Vulkan device: ...") when there is no loader, no driver, or no
  // suitable device, and names the device requirement that failed.
  explicit Context(const ContextOptions& options = {});
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;
  Context(Context&&) = delete;
  Context& operator=(Context&&) = delete;

  // The chosen device, and every device with its verdict.
  [[nodiscard]] const DeviceInfo& device() const;
  [[nodiscard]] const std::vector<DeviceInfo>& devices() const;

  [[nodiscard]] bool validation_enabled() const;
  // Warnings and errors reported by the validation layer (or the loader) since creation.
  [[nodiscard]] std::uint64_t validation_message_count() const;
  [[nodiscard]] std::uint64_t validation_error_count() const;
  // The kept messages (the first 256; the count above keeps counting past them).
  [[nodiscard]] std::vector<std::string> validation_messages() const;
  [[nodiscard]] std::shared_ptr<const ValidationLog> validation_log() const;

  [[nodiscard]] MemoryStats memory_stats() const;
  void wait_idle();
  // ContextOptions::gpu_timeout_s, changeable between submissions (0: no limit).
  [[nodiscard]] double gpu_timeout() const;
  void set_gpu_timeout(double seconds);

  // For engine/vk sources: the Vulkan-Hpp objects (include vk/raii.hpp to use them).
  [[nodiscard]] ContextImpl& impl() { return *impl_; }
  [[nodiscard]] const ContextImpl& impl() const { return *impl_; }

private:
  std::unique_ptr<ContextImpl> impl_;
};

// Every physical device with its verdict, without creating a logical device (for `amrvr
// devices`). `chosen` receives the index of the device a Context with these options would use, or
// -1 with `error` set. Throws "no Vulkan device: ..." only when there is no loader or instance.
std::vector<DeviceInfo> list_devices(const ContextOptions& options, DeviceChoice* choice = nullptr);

// True when AMRVR_VALIDATION=1 is set in the environment.
bool validation_requested_by_env();

} // namespace amrvr::vk
