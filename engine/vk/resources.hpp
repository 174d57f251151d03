#pragma once
// Buffers and 3D images sub-allocated from the context's memory blocks, batched staging uploads,
// one-shot command submission, and readback. All synchronous: each submit waits on its fence,
// so no resource is ever in flight when these functions return.
#include "vk/memory.hpp"
#include "vk/raii.hpp"

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <functional>
#include <span>
#include <string>
#include <unordered_set>
#include <vector>

namespace amrvr::vk {

class Buffer {
public:
  Buffer() = default;
  Buffer(Context& ctx, std::uint64_t size_bytes, ::vk::BufferUsageFlags usage, MemoryUsage memory,
         const std::string& name);
  ~Buffer();
  Buffer(Buffer&& other) noexcept;
  Buffer& operator=(Buffer&& other) noexcept;
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;

  [[nodiscard]] ::vk::Buffer handle() const { return *buffer_; }
  [[nodiscard]] std::uint64_t size() const { return size_; }
  // Host pointer for Upload/Readback buffers (coherent memory: no flush needed), else nullptr.
  [[nodiscard]] std::byte* mapped() const { return allocation_.mapped(); }
  [[nodiscard]] const std::string& name() const { return name_; }

private:
  void release();
  ContextImpl* ctx_ = nullptr;
  ::vk::raii::Buffer buffer_{nullptr};
  Allocation allocation_;
  std::uint64_t size_ = 0;
  std::string name_;
};

struct Image3DDesc {
  std::uint32_t width = 1, height = 1, depth = 1;
  ::vk::Format format = ::vk::Format::eR32Sfloat;
  ::vk::ImageUsageFlags usage = ::vk::ImageUsageFlagBits::eSampled |
                                ::vk::ImageUsageFlagBits::eTransferDst |
                                ::vk::ImageUsageFlagBits::eTransferSrc;
  std::string name;
};

// A device-local, optimal-tiling 3D image with a view of the whole image. Tracks its layout so
// uploads and readbacks put the right barriers next to their copies.
class Image3D {
public:
  Image3D() = default;
  Image3D(Context& ctx, const Image3DDesc& desc);
  ~Image3D();
  Image3D(Image3D&& other) noexcept;
  Image3D& operator=(Image3D&& other) noexcept;
  Image3D(const Image3D&) = delete;
  Image3D& operator=(const Image3D&) = delete;

  [[nodiscard]] ::vk::Image handle() const { return *image_; }
  [[nodiscard]] ::vk::ImageView view() const { return *view_; }
  [[nodiscard]] const Image3DDesc& desc() const { return desc_; }
  [[nodiscard]] ::vk::Extent3D extent() const { return {desc_.width, desc_.height, desc_.depth}; }
  [[nodiscard]] std::uint32_t texel_bytes() const;
  [[nodiscard]] std::uint64_t texel_count() const {
    return std::uint64_t{desc_.width} * desc_.height * desc_.depth;
  }
  [[nodiscard]] std::uint64_t memory_bytes() const { return allocation_.size; }
  ::vk::ImageLayout layout = ::vk::ImageLayout::eUndefined;

private:
  void release();
  ContextImpl* ctx_ = nullptr;
  Image3DDesc desc_;
  ::vk::raii::Image image_{nullptr};
  Allocation allocation_;
  ::vk::raii::ImageView view_{nullptr};
};

// Records `record` into a fresh primary command buffer, submits it alone and waits for its fence
// (timeout: a minute, then std::runtime_error naming `what` instead of a hang).
// Waits for `fence` within the context's GPU timeout (ContextOptions::gpu_timeout_s); past it,
// waits until the device is idle or lost and then throws GpuTimeout naming `what`.
void wait_fence(const ContextImpl& ctx, const ::vk::raii::Fence& fence, const char* what);

void submit_one_shot(Context& ctx, const std::function<void(::vk::CommandBuffer)>& record,
                     const char* what);

// Records a layout transition of a whole colour image with synchronization2 masks.
void transition(::vk::CommandBuffer cmd, ::vk::Image image, ::vk::ImageLayout from,
                ::vk::ImageLayout to, ::vk::PipelineStageFlags2 src_stage,
                ::vk::AccessFlags2 src_access, ::vk::PipelineStageFlags2 dst_stage,
                ::vk::AccessFlags2 dst_access);

// Batches many uploads through one staging buffer: each upload_* copies the data into the staging
// ring and records a copy; flush() submits them all at once and waits. A full ring flushes on its
// own. Images end in eShaderReadOnlyOptimal, readable by compute and fragment shaders. Call
// flush() before using what was uploaded; a batch still open at destruction is dropped.
class StagingUploader {
public:
  explicit StagingUploader(Context& ctx, std::uint64_t capacity_bytes = 32ULL << 20U);
  ~StagingUploader();
  StagingUploader(const StagingUploader&) = delete;
  StagingUploader& operator=(const StagingUploader&) = delete;

  void upload(Buffer& dst, std::uint64_t dst_offset, std::span<const std::byte> data);
  // Whole-image upload; `texels` is x fastest, exactly width*height*depth*texel_bytes bytes.
  // Images larger than the ring go through it in z slabs. `dst.layout` says
  // eShaderReadOnlyOptimal at once, which is true after flush(); the image may be moved but must
  // stay alive until then.
  void upload(Image3D& dst, std::span<const std::byte> texels);
  // The same for the block `region` at the image's origin (texels outside it stay undefined).
  void upload(Image3D& dst, std::span<const std::byte> texels, ::vk::Extent3D region);
  void flush();

  [[nodiscard]] std::uint64_t bytes_uploaded() const { return bytes_uploaded_; }
  [[nodiscard]] std::uint64_t copies() const { return copies_; }
  [[nodiscard]] std::uint64_t submits() const { return submits_; }

private:
  // Reserves `size` bytes of the ring (flushing first when they do not fit); returns the offset.
  std::uint64_t reserve(std::uint64_t size);
  void begin_if_needed();

  Context& ctx_;
  Buffer staging_;
  std::uint64_t head_ = 0;
  std::uint64_t alignment_ = 16;
  ::vk::raii::CommandBuffer cmd_{nullptr};
  ::vk::raii::Fence fence_{nullptr};
  bool recording_ = false;
  // Images with copies in the open batch, moved to eShaderReadOnlyOptimal at flush. Handles, not
  // Image3D pointers: the Image3D objects may be moved (returned, put in containers) before then.
  std::vector<VkImage> pending_images_;
  std::unordered_set<VkImage> pending_set_;
  std::uint64_t bytes_uploaded_ = 0;
  std::uint64_t copies_ = 0;
  std::uint64_t submits_ = 0;
};

// Copies of GPU data back to the CPU (through a readback buffer unless `src` is mapped).
std::vector<std::byte> read_buffer(Context& ctx, const Buffer& src, std::uint64_t offset,
                                   std::uint64_t size);
// The whole image, x fastest; the image's layout is restored afterwards.
std::vector<std::byte> read_image(Context& ctx, Image3D& src);

template <class T>
std::vector<T> read_buffer_as(Context& ctx, const Buffer& src, std::size_t count,
                              std::uint64_t offset = 0) {
  const auto bytes = read_buffer(ctx, src, offset, count * sizeof(T));
  std::vector<T> out(count);
  std::memcpy(out.data(), bytes.data(), bytes.size());
  return out;
}

} // namespace amrvr::vk
