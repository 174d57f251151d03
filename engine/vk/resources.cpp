// Buffers, 3D images, staging uploads, one-shot submission and readback (see resources.hpp).
#include "vk/resources.hpp"

#include <algorithm>
#include <cstdio>
#include <limits>
#include <stdexcept>

namespace amrvr::vk {

// Past the timeout the work cannot be taken back from the device, and destroying what it uses
// (the fence, its command buffer, the images it reads) while it runs is undefined behaviour: so
// the device is waited on until it is idle, or lost, and only then does GpuTimeout unwind the
// caller.
void wait_fence(const ContextImpl& ctx, const ::vk::raii::Fence& fence, const char* what) {
  const double limit = ctx.gpu_timeout_s;
  const std::uint64_t ns = limit > 0.0 && limit < 1.8e10
                               ? static_cast<std::uint64_t>(limit * 1e9)
                               : std::numeric_limits<std::uint64_t>::max();
  const auto r = ctx.device.waitForFences(*fence, VK_TRUE, ns);
  if (r == ::vk::Result::eTimeout) {
    std::string state = "the device is idle again";
    try {
      ctx.device.waitIdle();
    } catch (const ::vk::SystemError& e) {
      state = std::string("the device is lost (") + e.what() + ")";
    }
    char buf[64];
    std::snprintf(buf, sizeof buf, "%g", limit);
    throw GpuTimeout(std::string(what) + ": the GPU did not finish within the GPU timeout of " +
                     buf + " s (--gpu-timeout SECONDS, 0 for none); the frame was abandoned once " +
                     state);
  }
  check(r, what);
}

namespace {

std::uint32_t format_bytes(::vk::Format f) {
  switch (f) {
  case ::vk::Format::eR32Sfloat:
    return 4;
  case ::vk::Format::eR16Sfloat:
    return 2;
  case ::vk::Format::eR8Unorm:
    return 1;
  case ::vk::Format::eR32G32B32A32Sfloat:
    return 16;
  case ::vk::Format::eR16G16B16A16Sfloat:
    return 8;
  case ::vk::Format::eR8G8B8A8Unorm:
    return 4;
  case ::vk::Format::eR32Uint:
    return 4;
  default:
    throw std::runtime_error("Image3D: unsupported format " + ::vk::to_string(f));
  }
}

} // namespace

// ---- Buffer

Buffer::Buffer(Context& ctx, std::uint64_t size_bytes, ::vk::BufferUsageFlags usage,
               MemoryUsage memory, const std::string& name)
    : ctx_(&ctx.impl()), size_(size_bytes), name_(name) {
  AMRVR_ASSERT(size_bytes > 0);
  buffer_ = ::vk::raii::Buffer(ctx_->device, ::vk::BufferCreateInfo{{}, size_bytes, usage});
  allocation_ =
      ctx_->memory->allocate(buffer_.getMemoryRequirements(), memory, ResourceKind::Linear, name);
  buffer_.bindMemory(allocation_.memory(), allocation_.offset);
  ctx_->set_debug_name(*buffer_, name);
}

void Buffer::release() {
  buffer_.clear(); // the buffer goes before the memory under it
  if (ctx_ && allocation_) ctx_->memory->free(allocation_);
}

Buffer::~Buffer() {
  release();
}

Buffer::Buffer(Buffer&& o) noexcept
    : ctx_(o.ctx_), buffer_(std::move(o.buffer_)), allocation_(std::exchange(o.allocation_, {})),
      size_(o.size_), name_(std::move(o.name_)) {}

Buffer& Buffer::operator=(Buffer&& o) noexcept {
  if (this != &o) {
    release();
    ctx_ = o.ctx_;
    buffer_ = std::move(o.buffer_);
    allocation_ = std::exchange(o.allocation_, {});
    size_ = o.size_;
    name_ = std::move(o.name_);
  }
  return *this;
}

// ---- Image3D

Image3D::Image3D(Context& ctx, const Image3DDesc& desc) : ctx_(&ctx.impl()), desc_(desc) {
  const auto& limits = ctx_->properties.limits;
  const std::uint32_t max_dim = limits.maxImageDimension3D;
  if (desc.width == 0 || desc.height == 0 || desc.depth == 0 || desc.width > max_dim ||
      desc.height > max_dim || desc.depth > max_dim)
    throw std::runtime_error("image '" + desc.name + "' " + std::to_string(desc.width) + "x" +
                             std::to_string(desc.height) + "x" + std::to_string(desc.depth) +
                             " is empty or exceeds maxImageDimension3D " + std::to_string(max_dim) +
                             " (split it with split_box)");
  (void)format_bytes(desc.format);
  const ::vk::ImageCreateInfo ci{{},
                                 ::vk::ImageType::e3D,
                                 desc.format,
                                 ::vk::Extent3D{desc.width, desc.height, desc.depth},
                                 1,
                                 1,
                                 ::vk::SampleCountFlagBits::e1,
                                 ::vk::ImageTiling::eOptimal,
                                 desc.usage,
                                 ::vk::SharingMode::eExclusive,
                                 {},
                                 ::vk::ImageLayout::eUndefined};
  image_ = ::vk::raii::Image(ctx_->device, ci);
  allocation_ = ctx_->memory->allocate(image_.getMemoryRequirements(), MemoryUsage::GpuOnly,
                                       ResourceKind::Optimal, desc.name);
  image_.bindMemory(allocation_.memory(), allocation_.offset);
  view_ = ::vk::raii::ImageView(
      ctx_->device, ::vk::ImageViewCreateInfo{{},
                                              *image_,
                                              ::vk::ImageViewType::e3D,
                                              desc.format,
                                              {},
                                              {::vk::ImageAspectFlagBits::eColor, 0, 1, 0, 1}});
  ctx_->set_debug_name(*image_, desc.name);
  ctx_->set_debug_name(*view_, desc.name + " view");
}

std::uint32_t Image3D::texel_bytes() const {
  return format_bytes(desc_.format);
}

void Image3D::release() {
  view_.clear();
  image_.clear();
  if (ctx_ && allocation_) ctx_->memory->free(allocation_);
}

Image3D::~Image3D() {
  release();
}

Image3D::Image3D(Image3D&& o) noexcept
    : layout(o.layout), ctx_(o.ctx_), desc_(std::move(o.desc_)), image_(std::move(o.image_)),
      allocation_(std::exchange(o.allocation_, {})), view_(std::move(o.view_)) {}

Image3D& Image3D::operator=(Image3D&& o) noexcept {
  if (this != &o) {
    release();
    layout = o.layout;
    ctx_ = o.ctx_;
    desc_ = std::move(o.desc_);
    image_ = std::move(o.image_);
    allocation_ = std::exchange(o.allocation_, {});
    view_ = std::move(o.view_);
  }
  return *this;
}

// ---- commands

void submit_one_shot(Context& ctx, const std::function<void(::vk::CommandBuffer)>& record,
                     const char* what) {
  auto& c = ctx.impl();
  ::vk::raii::CommandBuffers cmds(c.device,
                                  {*c.one_shot_pool, ::vk::CommandBufferLevel::ePrimary, 1});
  ::vk::raii::CommandBuffer& cmd = cmds.front();
  c.set_debug_name(*cmd, what);
  cmd.begin({::vk::CommandBufferUsageFlagBits::eOneTimeSubmit});
  record(*cmd);
  cmd.end();
  ::vk::raii::Fence fence(c.device, ::vk::FenceCreateInfo{});
  const ::vk::CommandBufferSubmitInfo cmd_info{*cmd};
  c.queue.submit2(::vk::SubmitInfo2{{}, {}, cmd_info, {}}, *fence);
  wait_fence(c, fence, what);
}

void transition(::vk::CommandBuffer cmd, ::vk::Image image, ::vk::ImageLayout from,
                ::vk::ImageLayout to, ::vk::PipelineStageFlags2 src_stage,
                ::vk::AccessFlags2 src_access, ::vk::PipelineStageFlags2 dst_stage,
                ::vk::AccessFlags2 dst_access) {
  const ::vk::ImageMemoryBarrier2 barrier{src_stage,
                                          src_access,
                                          dst_stage,
                                          dst_access,
                                          from,
                                          to,
                                          VK_QUEUE_FAMILY_IGNORED,
                                          VK_QUEUE_FAMILY_IGNORED,
                                          image,
                                          {::vk::ImageAspectFlagBits::eColor, 0, 1, 0, 1}};
  cmd.pipelineBarrier2(::vk::DependencyInfo{{}, {}, {}, barrier});
}

// ---- StagingUploader

StagingUploader::StagingUploader(Context& ctx, std::uint64_t capacity_bytes)
    : ctx_(ctx), staging_(ctx, capacity_bytes, ::vk::BufferUsageFlagBits::eTransferSrc,
                          MemoryUsage::Upload, "staging ring") {
  const auto& limits = ctx.impl().properties.limits;
  alignment_ = std::max<std::uint64_t>(16, limits.optimalBufferCopyOffsetAlignment);
  fence_ = ::vk::raii::Fence(ctx.impl().device, ::vk::FenceCreateInfo{});
  ::vk::raii::CommandBuffers cmds(
      ctx.impl().device, {*ctx.impl().one_shot_pool, ::vk::CommandBufferLevel::ePrimary, 1});
  cmd_ = std::move(cmds.front());
  ctx.impl().set_debug_name(*cmd_, "staging uploads");
}

StagingUploader::~StagingUploader() {
  // An unflushed batch is dropped, not submitted: its images may already be gone.
  if (recording_) cmd_.end();
}

void StagingUploader::begin_if_needed() {
  if (recording_) return;
  cmd_.reset();
  cmd_.begin({::vk::CommandBufferUsageFlagBits::eOneTimeSubmit});
  recording_ = true;
}

std::uint64_t StagingUploader::reserve(std::uint64_t size) {
  AMRVR_ASSERT(size <= staging_.size());
  std::uint64_t offset = (head_ + alignment_ - 1) / alignment_ * alignment_;
  if (offset + size > staging_.size()) {
    flush();
    offset = 0;
  }
  head_ = offset + size;
  begin_if_needed();
  return offset;
}

void StagingUploader::upload(Buffer& dst, std::uint64_t dst_offset,
                             std::span<const std::byte> data) {
  AMRVR_ASSERT(dst_offset + data.size() <= dst.size());
  std::uint64_t done = 0;
  while (done < data.size()) {
    const std::uint64_t n = std::min<std::uint64_t>(data.size() - done, staging_.size());
    const std::uint64_t at = reserve(n);
    std::memcpy(staging_.mapped() + at, data.data() + done, n);
    cmd_.copyBuffer(staging_.handle(), dst.handle(), ::vk::BufferCopy{at, dst_offset + done, n});
    done += n;
    bytes_uploaded_ += n;
    ++copies_;
  }
}

void StagingUploader::upload(Image3D& dst, std::span<const std::byte> texels) {
  upload(dst, texels, dst.extent());
}

void StagingUploader::upload(Image3D& dst, std::span<const std::byte> texels, ::vk::Extent3D e) {
  const auto full = dst.extent();
  AMRVR_ASSERT(e.width <= full.width && e.height <= full.height && e.depth <= full.depth);
  const std::uint64_t slice_bytes = std::uint64_t{e.width} * e.height * dst.texel_bytes();
  if (texels.size() != slice_bytes * e.depth)
    throw std::runtime_error("upload to image '" + dst.desc().name +
                             "': " + std::to_string(texels.size()) + " bytes given, " +
                             std::to_string(slice_bytes * e.depth) + " expected");
  if (slice_bytes > staging_.size())
    throw std::runtime_error("upload to image '" + dst.desc().name + "': one z slice (" +
                             std::to_string(slice_bytes) + " bytes) exceeds the staging ring (" +
                             std::to_string(staging_.size()) + " bytes)");
  const std::uint32_t slab =
      static_cast<std::uint32_t>(std::min<std::uint64_t>(e.depth, staging_.size() / slice_bytes));
  const VkImage handle = dst.handle();
  for (std::uint32_t z = 0; z < e.depth; z += slab) {
    const std::uint32_t nz = std::min(slab, e.depth - z);
    const std::uint64_t n = slice_bytes * nz;
    const std::uint64_t at =
        reserve(n); // may flush, which moves pending images to eShaderReadOnlyOptimal
    std::memcpy(staging_.mapped() + at, texels.data() + slice_bytes * z, n);
    if (pending_set_.insert(handle).second) {
      // The first slab may discard the old contents (eUndefined): this call writes every texel
      // that is ever read.
      // Later slabs follow a flush and keep what the earlier ones wrote.
      transition(*cmd_, handle,
                 z == 0 ? ::vk::ImageLayout::eUndefined : ::vk::ImageLayout::eShaderReadOnlyOptimal,
                 ::vk::ImageLayout::eTransferDstOptimal, ::vk::PipelineStageFlagBits2::eAllCommands,
                 ::vk::AccessFlagBits2::eMemoryRead | ::vk::AccessFlagBits2::eMemoryWrite,
                 ::vk::PipelineStageFlagBits2::eCopy, ::vk::AccessFlagBits2::eTransferWrite);
      pending_images_.push_back(handle);
    }
    const ::vk::BufferImageCopy region{at,
                                       0,
                                       0,
                                       {::vk::ImageAspectFlagBits::eColor, 0, 0, 1},
                                       {0, 0, static_cast<std::int32_t>(z)},
                                       {e.width, e.height, nz}};
    cmd_.copyBufferToImage(staging_.handle(), handle, ::vk::ImageLayout::eTransferDstOptimal,
                           region);
    bytes_uploaded_ += n;
    ++copies_;
  }
  dst.layout = ::vk::ImageLayout::eShaderReadOnlyOptimal;
}

void StagingUploader::flush() {
  if (!recording_) return;
  // One barrier call for the whole batch: thousands of grid images per flush are the normal case.
  std::vector<::vk::ImageMemoryBarrier2> to_read;
  to_read.reserve(pending_images_.size());
  for (VkImage img : pending_images_)
    to_read.emplace_back(
        ::vk::PipelineStageFlagBits2::eCopy, ::vk::AccessFlagBits2::eTransferWrite,
        ::vk::PipelineStageFlagBits2::eComputeShader |
            ::vk::PipelineStageFlagBits2::eFragmentShader,
        ::vk::AccessFlagBits2::eShaderSampledRead, ::vk::ImageLayout::eTransferDstOptimal,
        ::vk::ImageLayout::eShaderReadOnlyOptimal, VK_QUEUE_FAMILY_IGNORED, VK_QUEUE_FAMILY_IGNORED,
        img, ::vk::ImageSubresourceRange{::vk::ImageAspectFlagBits::eColor, 0, 1, 0, 1});
  pending_images_.clear();
  pending_set_.clear();
  // Buffer writes become visible to whatever later submissions read them.
  const ::vk::MemoryBarrier2 visible{
      ::vk::PipelineStageFlagBits2::eCopy, ::vk::AccessFlagBits2::eTransferWrite,
      ::vk::PipelineStageFlagBits2::eAllCommands, ::vk::AccessFlagBits2::eMemoryRead};
  cmd_.pipelineBarrier2(::vk::DependencyInfo{{}, visible, {}, to_read});
  cmd_.end();
  recording_ = false;
  auto& c = ctx_.impl();
  c.device.resetFences(*fence_);
  const ::vk::CommandBufferSubmitInfo cmd_info{*cmd_};
  c.queue.submit2(::vk::SubmitInfo2{{}, {}, cmd_info, {}}, *fence_);
  ++submits_;
  wait_fence(c, fence_, "staging upload");
  head_ = 0;
}

// ---- readback

std::vector<std::byte> read_buffer(Context& ctx, const Buffer& src, std::uint64_t offset,
                                   std::uint64_t size) {
  AMRVR_ASSERT(offset + size <= src.size());
  std::vector<std::byte> out(size);
  if (size == 0) return out;
  if (src.mapped() != nullptr) {
    ctx.wait_idle(); // host reads after every device write to it
    std::memcpy(out.data(), src.mapped() + offset, size);
    return out;
  }
  Buffer rb(ctx, size, ::vk::BufferUsageFlagBits::eTransferDst, MemoryUsage::Readback,
            src.name() + " readback");
  submit_one_shot(
      ctx,
      [&](::vk::CommandBuffer cmd) {
        const ::vk::MemoryBarrier2 before{
            ::vk::PipelineStageFlagBits2::eAllCommands, ::vk::AccessFlagBits2::eMemoryWrite,
            ::vk::PipelineStageFlagBits2::eCopy, ::vk::AccessFlagBits2::eTransferRead};
        cmd.pipelineBarrier2(::vk::DependencyInfo{{}, before, {}, {}});
        cmd.copyBuffer(src.handle(), rb.handle(), ::vk::BufferCopy{offset, 0, size});
        const ::vk::MemoryBarrier2 after{
            ::vk::PipelineStageFlagBits2::eCopy, ::vk::AccessFlagBits2::eTransferWrite,
            ::vk::PipelineStageFlagBits2::eHost, ::vk::AccessFlagBits2::eHostRead};
        cmd.pipelineBarrier2(::vk::DependencyInfo{{}, after, {}, {}});
      },
      "buffer readback");
  std::memcpy(out.data(), rb.mapped(), size);
  return out;
}

std::vector<std::byte> read_image(Context& ctx, Image3D& src) {
  const auto e = src.extent();
  const std::uint64_t size = src.texel_count() * src.texel_bytes();
  Buffer rb(ctx, size, ::vk::BufferUsageFlagBits::eTransferDst, MemoryUsage::Readback,
            src.desc().name + " readback");
  const ::vk::ImageLayout restore = src.layout;
  AMRVR_ASSERT_MSG(restore != ::vk::ImageLayout::eUndefined,
                   "read_image of an image never written");
  submit_one_shot(
      ctx,
      [&](::vk::CommandBuffer cmd) {
        transition(cmd, src.handle(), restore, ::vk::ImageLayout::eTransferSrcOptimal,
                   ::vk::PipelineStageFlagBits2::eAllCommands, ::vk::AccessFlagBits2::eMemoryWrite,
                   ::vk::PipelineStageFlagBits2::eCopy, ::vk::AccessFlagBits2::eTransferRead);
        const ::vk::BufferImageCopy region{
            0, 0, 0, {::vk::ImageAspectFlagBits::eColor, 0, 0, 1}, {0, 0, 0}, e};
        cmd.copyImageToBuffer(src.handle(), ::vk::ImageLayout::eTransferSrcOptimal, rb.handle(),
                              region);
        transition(cmd, src.handle(), ::vk::ImageLayout::eTransferSrcOptimal, restore,
                   ::vk::PipelineStageFlagBits2::eCopy, ::vk::AccessFlagBits2::eTransferRead,
                   ::vk::PipelineStageFlagBits2::eAllCommands,
                   ::vk::AccessFlagBits2::eMemoryRead | ::vk::AccessFlagBits2::eMemoryWrite);
        const ::vk::MemoryBarrier2 after{
            ::vk::PipelineStageFlagBits2::eCopy, ::vk::AccessFlagBits2::eTransferWrite,
            ::vk::PipelineStageFlagBits2::eHost, ::vk::AccessFlagBits2::eHostRead};
        cmd.pipelineBarrier2(::vk::DependencyInfo{{}, after, {}, {}});
      },
      "image readback");
  std::vector<std::byte> out(size);
  std::memcpy(out.data(), rb.mapped(), size);
  return out;
}

} // namespace amrvr::vk
