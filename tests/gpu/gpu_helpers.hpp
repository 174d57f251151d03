#pragma once
// GPU-side checks shared by the GPU tests.
#include "amr/box.hpp"
#include "vk/compute.hpp"
#include "vk/resources.hpp"

#include "amrvr/spirv/sample_volume_comp.h"
#include "shared.h"

#include <vector>

namespace amrvr::test {

// texelFetch at every voxel of the block `e` at the origin of `img` into a buffer, read back.
inline std::vector<float> sample_all(vk::Context& ctx, const vk::Image3D& img, ::vk::Extent3D e) {
  const std::uint32_t n = e.width * e.height * e.depth;
  vk::Buffer out(ctx, n * sizeof(float),
                 ::vk::BufferUsageFlagBits::eStorageBuffer |
                     ::vk::BufferUsageFlagBits::eTransferSrc,
                 vk::MemoryUsage::GpuOnly, "sample_volume output");
  vk::ComputePipeline p(
      ctx, {.spirv = amrvr_spv_sample_volume_comp,
            .bindings = {vk::BindingType::SampledImage3D, vk::BindingType::StorageBuffer},
            .push_constant_bytes = sizeof(amrvr::shader::SampleVolumePush),
            .name = "sample_volume"});
  static_assert(amrvr::shader::kSampleVolumeImageBinding == 0 &&
                amrvr::shader::kSampleVolumeOutBinding == 1);
  const amrvr::shader::SampleVolumePush push{
      .nx = e.width, .ny = e.height, .nz = e.depth, .pad_ = 0};
  p.dispatch(
      {&img, &out}, vk::push_bytes(push),
      {(n + amrvr::shader::kSampleVolumeLocalSize - 1) / amrvr::shader::kSampleVolumeLocalSize, 1,
       1});
  return vk::read_buffer_as<float>(ctx, out, n);
}

// The voxels that hold data of the box `b` (upload_volume may pad an image beyond them).
inline std::vector<float> sample_all(vk::Context& ctx, const vk::Image3D& img, const amr::Box& b) {
  const auto s = b.size();
  return sample_all(ctx, img,
                    ::vk::Extent3D{static_cast<std::uint32_t>(s[0]),
                                   static_cast<std::uint32_t>(s[1]),
                                   static_cast<std::uint32_t>(s[2])});
}

} // namespace amrvr::test
