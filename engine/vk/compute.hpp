#pragma once
// A compute pipeline declared as data: SPIR-V, the binding list (binding i is entry i) and the
// push-constant size. dispatch() binds resources, pushes constants and runs one submission.
// Used by the toolchain test and for one-off GPU work (slice geometry in issue 4 records its own
// commands with bind()).
#include "vk/raii.hpp"
#include "vk/resources.hpp"

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <variant>
#include <vector>

namespace amrvr::vk {

enum class BindingType {
  StorageBuffer,
  SampledImage3D, // combined image sampler, nearest, clamp to edge (texelFetch or texture)
};

struct ComputePipelineDesc {
  std::span<const std::uint32_t> spirv;
  std::vector<BindingType> bindings;
  std::uint32_t push_constant_bytes = 0;
  std::string name;
};

using BoundResource = std::variant<const Buffer*, const Image3D*>;

class ComputePipeline {
public:
  ComputePipeline(Context& ctx, const ComputePipelineDesc& desc);
  ~ComputePipeline();
  ComputePipeline(const ComputePipeline&) = delete;
  ComputePipeline& operator=(const ComputePipeline&) = delete;

  // Writes the descriptor set (one per pipeline: do not change resources while a dispatch using
  // them is in flight) and records binding, push constants and the dispatch into `cmd`.
  void record(::vk::CommandBuffer cmd, const std::vector<BoundResource>& resources,
              std::span<const std::byte> push, std::array<std::uint32_t, 3> groups);
  // record() in a one-shot submission, waited for.
  void dispatch(const std::vector<BoundResource>& resources, std::span<const std::byte> push,
                std::array<std::uint32_t, 3> groups);

  [[nodiscard]] ::vk::Pipeline handle() const { return *pipeline_; }
  [[nodiscard]] ::vk::PipelineLayout layout() const { return *layout_; }

private:
  Context& ctx_;
  ComputePipelineDesc desc_;
  ::vk::raii::Sampler sampler_{nullptr};
  ::vk::raii::DescriptorSetLayout set_layout_{nullptr};
  ::vk::raii::PipelineLayout layout_{nullptr};
  ::vk::raii::ShaderModule module_{nullptr};
  ::vk::raii::Pipeline pipeline_{nullptr};
  ::vk::raii::DescriptorPool pool_{nullptr};
  ::vk::raii::DescriptorSet set_{nullptr};
};

template <class Push> std::span<const std::byte> push_bytes(const Push& p) {
  return std::as_bytes(std::span<const Push, 1>(&p, 1));
}

} // namespace amrvr::vk
