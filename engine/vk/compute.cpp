// Compute pipelines declared as data (see compute.hpp).
#include "vk/compute.hpp"

#include <stdexcept>

namespace amrvr::vk {

ComputePipeline::ComputePipeline(Context& ctx, const ComputePipelineDesc& desc)
    : ctx_(ctx), desc_(desc) {
  auto& c = ctx.impl();
  desc_.spirv = {}; // only needed here; the caller's array may be a temporary
  if (desc.spirv.empty())
    throw std::runtime_error("compute pipeline '" + desc.name + "': empty SPIR-V");
  const auto max_push = c.properties.limits.maxPushConstantsSize;
  if (desc.push_constant_bytes > max_push)
    throw std::runtime_error(
        "compute pipeline '" + desc.name + "': " + std::to_string(desc.push_constant_bytes) +
        " bytes of push constants exceed maxPushConstantsSize " + std::to_string(max_push));

  sampler_ = c.make_texel_fetch_sampler(desc.name + " sampler");

  std::vector<::vk::DescriptorSetLayoutBinding> bindings;
  std::uint32_t n_buffers = 0;
  std::uint32_t n_images = 0;
  for (std::uint32_t i = 0; i < desc.bindings.size(); ++i) {
    const bool image = desc.bindings[i] == BindingType::SampledImage3D;
    (image ? n_images : n_buffers) += 1;
    bindings.emplace_back(i,
                          image ? ::vk::DescriptorType::eCombinedImageSampler
                                : ::vk::DescriptorType::eStorageBuffer,
                          1, ::vk::ShaderStageFlagBits::eCompute, image ? &*sampler_ : nullptr);
  }
  set_layout_ =
      ::vk::raii::DescriptorSetLayout(c.device, ::vk::DescriptorSetLayoutCreateInfo{{}, bindings});
  const ::vk::PushConstantRange push{::vk::ShaderStageFlagBits::eCompute, 0,
                                     desc.push_constant_bytes};
  ::vk::PipelineLayoutCreateInfo lci{{}, *set_layout_};
  if (desc.push_constant_bytes > 0) lci.setPushConstantRanges(push);
  layout_ = ::vk::raii::PipelineLayout(c.device, lci);
  module_ = ::vk::raii::ShaderModule(
      c.device, ::vk::ShaderModuleCreateInfo{{}, desc.spirv.size_bytes(), desc.spirv.data()});
  const ::vk::PipelineShaderStageCreateInfo stage{
      {}, ::vk::ShaderStageFlagBits::eCompute, *module_, "main"};
  pipeline_ =
      ::vk::raii::Pipeline(c.device, nullptr, ::vk::ComputePipelineCreateInfo{{}, stage, *layout_});
  c.set_debug_name(*set_layout_, desc.name);
  c.set_debug_name(*layout_, desc.name);
  c.set_debug_name(*module_, desc.name);
  c.set_debug_name(*pipeline_, desc.name);

  std::vector<::vk::DescriptorPoolSize> sizes;
  if (n_buffers > 0) sizes.emplace_back(::vk::DescriptorType::eStorageBuffer, n_buffers);
  if (n_images > 0) sizes.emplace_back(::vk::DescriptorType::eCombinedImageSampler, n_images);
  if (!sizes.empty()) {
    pool_ = ::vk::raii::DescriptorPool(
        c.device, ::vk::DescriptorPoolCreateInfo{
                      ::vk::DescriptorPoolCreateFlagBits::eFreeDescriptorSet, 1, sizes});
    ::vk::raii::DescriptorSets sets(c.device,
                                    ::vk::DescriptorSetAllocateInfo{*pool_, *set_layout_});
    set_ = std::move(sets.front());
    c.set_debug_name(*set_, desc.name);
  }
}

ComputePipeline::~ComputePipeline() = default;

void ComputePipeline::record(::vk::CommandBuffer cmd, const std::vector<BoundResource>& resources,
                             std::span<const std::byte> push, std::array<std::uint32_t, 3> groups) {
  if (resources.size() != desc_.bindings.size())
    throw std::runtime_error("compute pipeline '" + desc_.name +
                             "': " + std::to_string(resources.size()) + " resources bound, " +
                             std::to_string(desc_.bindings.size()) + " declared");
  AMRVR_ASSERT(push.size() == desc_.push_constant_bytes);
  std::vector<::vk::DescriptorBufferInfo> buffer_infos;
  std::vector<::vk::DescriptorImageInfo> image_infos;
  buffer_infos.reserve(resources.size());
  image_infos.reserve(resources.size());
  std::vector<::vk::WriteDescriptorSet> writes;
  for (std::uint32_t i = 0; i < resources.size(); ++i) {
    ::vk::WriteDescriptorSet w{*set_, i, 0, 1};
    if (desc_.bindings[i] == BindingType::StorageBuffer) {
      const auto* const* b = std::get_if<const Buffer*>(&resources[i]);
      AMRVR_ASSERT_MSG(b != nullptr && *b != nullptr, "binding declared as a storage buffer");
      buffer_infos.emplace_back((*b)->handle(), 0, VK_WHOLE_SIZE);
      w.setDescriptorType(::vk::DescriptorType::eStorageBuffer)
          .setPBufferInfo(&buffer_infos.back());
    } else {
      const auto* const* img = std::get_if<const Image3D*>(&resources[i]);
      AMRVR_ASSERT_MSG(img != nullptr && *img != nullptr, "binding declared as a sampled image");
      AMRVR_ASSERT_MSG((*img)->layout == ::vk::ImageLayout::eShaderReadOnlyOptimal,
                       "image not uploaded yet");
      image_infos.emplace_back(nullptr, (*img)->view(), ::vk::ImageLayout::eShaderReadOnlyOptimal);
      w.setDescriptorType(::vk::DescriptorType::eCombinedImageSampler)
          .setPImageInfo(&image_infos.back());
    }
    writes.push_back(w);
  }
  if (!writes.empty()) ctx_.impl().device.updateDescriptorSets(writes, {});
  cmd.bindPipeline(::vk::PipelineBindPoint::eCompute, *pipeline_);
  if (!writes.empty())
    cmd.bindDescriptorSets(::vk::PipelineBindPoint::eCompute, *layout_, 0, *set_, {});
  if (!push.empty())
    cmd.pushConstants(*layout_, ::vk::ShaderStageFlagBits::eCompute, 0,
                      static_cast<std::uint32_t>(push.size()), push.data());
  cmd.dispatch(groups[0], groups[1], groups[2]);
}

void ComputePipeline::dispatch(const std::vector<BoundResource>& resources,
                               std::span<const std::byte> push,
                               std::array<std::uint32_t, 3> groups) {
  submit_one_shot(
      ctx_,
      [&](::vk::CommandBuffer cmd) {
        record(cmd, resources, push, groups);
        // Shader writes visible to the copies and host reads that follow (readback helpers).
        const ::vk::MemoryBarrier2 after{
            ::vk::PipelineStageFlagBits2::eComputeShader, ::vk::AccessFlagBits2::eShaderWrite,
            ::vk::PipelineStageFlagBits2::eAllCommands | ::vk::PipelineStageFlagBits2::eHost,
            ::vk::AccessFlagBits2::eMemoryRead | ::vk::AccessFlagBits2::eHostRead};
        cmd.pipelineBarrier2(::vk::DependencyInfo{{}, after, {}, {}});
      },
      desc_.name.c_str());
}

} // namespace amrvr::vk
