// Memory type choice and block management for the sub-allocator (see memory.hpp).
#include "vk/memory.hpp"

#include <algorithm>
#include <cstdio>
#include <stdexcept>

namespace amrvr::vk {
namespace {

std::string mib(std::uint64_t bytes) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f MiB", static_cast<double>(bytes) / (1024.0 * 1024.0));
  return buf;
}

} // namespace

MemoryAllocator::MemoryAllocator(const ContextImpl& ctx, std::uint64_t block_bytes)
    : ctx_(ctx), block_bytes_(block_bytes) {}

MemoryAllocator::~MemoryAllocator() = default;

std::uint32_t MemoryAllocator::choose_type(std::uint32_t type_bits, MemoryUsage usage,
                                           const std::string& what) const {
  using MP = ::vk::MemoryPropertyFlagBits;
  ::vk::MemoryPropertyFlags required;
  ::vk::MemoryPropertyFlags preferred;
  switch (usage) {
  case MemoryUsage::GpuOnly:
    required = MP::eDeviceLocal;
    break;
  case MemoryUsage::Upload:
    required = MP::eHostVisible | MP::eHostCoherent;
    break;
  case MemoryUsage::Readback:
    required = MP::eHostVisible | MP::eHostCoherent;
    preferred = MP::eHostCached; // reading uncached memory is slow on discrete GPUs
    break;
  }
  const auto& mp = ctx_.memory_properties;
  int best = -1;
  int best_score = -1;
  for (std::uint32_t i = 0; i < mp.memoryTypeCount; ++i) {
    if ((type_bits & (1U << i)) == 0) continue;
    const auto flags = mp.memoryTypes[i].propertyFlags;
    if ((flags & required) != required) continue;
    int score = ((flags & preferred) == preferred) ? 2 : 0;
    // Staging memory that is not device-local keeps VRAM for images on discrete GPUs, and
    // GPU-only resources leave the small host-visible VRAM window (BAR) to others.
    if (usage == MemoryUsage::Upload && !(flags & MP::eDeviceLocal)) score += 1;
    if (usage == MemoryUsage::GpuOnly && !(flags & MP::eHostVisible)) score += 1;
    if (score > best_score) {
      best = static_cast<int>(i);
      best_score = score;
    }
  }
  if (best < 0)
    throw std::runtime_error("no memory type for " + what + ": type bits " +
                             std::to_string(type_bits) + ", required flags " +
                             ::vk::to_string(required));
  return static_cast<std::uint32_t>(best);
}

MemoryBlock& MemoryAllocator::new_block(std::uint32_t type_index, ResourceKind kind,
                                        std::uint64_t size, bool dedicated,
                                        const std::string& what) {
  const auto& info = ctx_.device_info();
  if (info.max_memory_allocation_count > 0 && blocks_.size() >= info.max_memory_allocation_count)
    throw std::runtime_error("cannot allocate memory for " + what + ": already " +
                             std::to_string(blocks_.size()) + " blocks = maxMemoryAllocationCount");
  if (info.max_memory_allocation_size > 0 && size > info.max_memory_allocation_size)
    throw std::runtime_error(what + " needs " + mib(size) + ", more than maxMemoryAllocationSize " +
                             mib(info.max_memory_allocation_size));
  ::vk::raii::DeviceMemory memory{nullptr};
  try {
    memory = ::vk::raii::DeviceMemory(ctx_.device, ::vk::MemoryAllocateInfo{size, type_index});
  } catch (const ::vk::SystemError& e) {
    const auto stats_now = stats();
    throw std::runtime_error("vkAllocateMemory of a " + mib(size) + " block for " + what +
                             " failed (" + e.what() + "); " + std::to_string(stats_now.blocks) +
                             " blocks, " + mib(stats_now.bytes_reserved) + " already reserved");
  }
  auto block = std::make_unique<MemoryBlock>(std::move(memory), size);
  block->type_index = type_index;
  block->kind = kind;
  block->dedicated = dedicated;
  if (ctx_.memory_properties.memoryTypes[type_index].propertyFlags &
      ::vk::MemoryPropertyFlagBits::eHostVisible)
    block->mapped = static_cast<std::byte*>(block->memory.mapMemory(0, VK_WHOLE_SIZE));
  ctx_.set_debug_name(*block->memory, std::string(dedicated ? "dedicated block: " : "block type ") +
                                          (dedicated ? what : std::to_string(type_index)));
  blocks_.push_back(std::move(block));
  return *blocks_.back();
}

Allocation MemoryAllocator::allocate(const ::vk::MemoryRequirements& req, MemoryUsage usage,
                                     ResourceKind kind, const std::string& what) {
  const std::uint32_t type = choose_type(req.memoryTypeBits, usage, what);
  const std::uint64_t alignment = std::max<std::uint64_t>(req.alignment, 1);
  Allocation a;
  a.size = req.size;
  if (req.size > block_bytes_ / 2) {
    // Big resources get their own block: sharing would leave most of a block unusable.
    a.block = &new_block(type, kind, req.size, true, what);
    a.offset = *a.block->ranges.allocate(req.size, 1);
  } else {
    for (auto& b : blocks_) {
      if (b->dedicated || b->type_index != type || b->kind != kind) continue;
      if (const auto off = b->ranges.allocate(req.size, alignment)) {
        a.block = b.get();
        a.offset = *off;
        break;
      }
    }
    if (!a.block) {
      a.block = &new_block(type, kind, block_bytes_, false, what);
      a.offset = *a.block->ranges.allocate(req.size, alignment);
    }
  }
  bytes_allocated_ += a.size;
  ++allocations_;
  return a;
}

void MemoryAllocator::free(Allocation& a) {
  if (!a.block) return;
  a.block->ranges.free(a.offset);
  bytes_allocated_ -= a.size;
  --allocations_;
  // Empty blocks go back to the driver so a budget eviction really returns memory, except one
  // spare shared block per pool, so that freeing and reallocating one resource does not thrash.
  const auto spare = [&](const MemoryBlock& b) {
    return &b != a.block && !b.dedicated && b.type_index == a.block->type_index &&
           b.kind == a.block->kind && b.ranges.empty();
  };
  if (a.block->ranges.empty() &&
      (a.block->dedicated ||
       std::any_of(blocks_.begin(), blocks_.end(), [&](const auto& b) { return spare(*b); }))) {
    const auto it = std::find_if(blocks_.begin(), blocks_.end(),
                                 [&](const auto& b) { return b.get() == a.block; });
    AMRVR_ASSERT(it != blocks_.end());
    blocks_.erase(it);
  }
  a = Allocation{};
}

MemoryStats MemoryAllocator::stats() const {
  MemoryStats s;
  s.bytes_allocated = bytes_allocated_;
  s.allocations = allocations_;
  s.blocks = blocks_.size();
  for (const auto& b : blocks_)
    s.bytes_reserved += b->ranges.capacity();
  return s;
}

} // namespace amrvr::vk
