#pragma once
// GPU memory sub-allocation (VMA is not packaged on Debian 12, and maxMemoryAllocationCount may be
// 4096 while the `cluster` preset has tens of thousands of grids). Large VkDeviceMemory blocks per
// (memory type, resource kind), carved up by OffsetAllocator. Buffers and optimal-tiling images
// never share a block, so bufferImageGranularity can never put a linear and an optimal resource on
// one page. Requests larger than a block get a dedicated block of their own size.
#include "vk/offset_allocator.hpp"
#include "vk/raii.hpp"

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace amrvr::vk {

enum class MemoryUsage {
  GpuOnly,  // device-local; written by transfers and shaders
  Upload,   // host-visible, coherent, mapped: staging and CPU-written buffers
  Readback, // host-visible, coherent, mapped, cached where possible: results read by the CPU
};

enum class ResourceKind { Linear, Optimal }; // buffers (and linear images) vs optimal images

struct MemoryBlock {
  ::vk::raii::DeviceMemory memory{nullptr};
  OffsetAllocator ranges;
  std::byte* mapped = nullptr; // persistently mapped when host-visible
  std::uint32_t type_index = 0;
  ResourceKind kind = ResourceKind::Linear;
  bool dedicated = false;
  MemoryBlock(::vk::raii::DeviceMemory m, std::uint64_t size)
      : memory(std::move(m)), ranges(size) {}
};

struct Allocation {
  MemoryBlock* block = nullptr;
  std::uint64_t offset = 0;
  std::uint64_t size = 0;
  [[nodiscard]] explicit operator bool() const { return block != nullptr; }
  [[nodiscard]] ::vk::DeviceMemory memory() const { return *block->memory; }
  [[nodiscard]] std::byte* mapped() const {
    return block->mapped ? block->mapped + offset : nullptr;
  }
};

class MemoryAllocator {
public:
  MemoryAllocator(const ContextImpl& ctx, std::uint64_t block_bytes);
  ~MemoryAllocator();
  MemoryAllocator(const MemoryAllocator&) = delete;
  MemoryAllocator& operator=(const MemoryAllocator&) = delete;

  // Throws std::runtime_error naming `what`, the size and the limits when nothing fits.
  [[nodiscard]] Allocation allocate(const ::vk::MemoryRequirements& req, MemoryUsage usage,
                                    ResourceKind kind, const std::string& what);
  void free(Allocation& a);

  [[nodiscard]] MemoryStats stats() const;
  [[nodiscard]] std::uint64_t block_bytes() const { return block_bytes_; }

private:
  [[nodiscard]] std::uint32_t choose_type(std::uint32_t type_bits, MemoryUsage usage,
                                          const std::string& what) const;
  MemoryBlock& new_block(std::uint32_t type_index, ResourceKind kind, std::uint64_t size,
                         bool dedicated, const std::string& what);

  const ContextImpl& ctx_;
  std::uint64_t block_bytes_;
  std::vector<std::unique_ptr<MemoryBlock>> blocks_;
  std::uint64_t bytes_allocated_ = 0;
  std::size_t allocations_ = 0;
};

} // namespace amrvr::vk
