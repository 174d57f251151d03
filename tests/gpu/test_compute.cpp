// The Vulkan toolchain proof (issue 2): glslang at build time, embedded SPIR-V, a compute
// pipeline, push constants, staging upload, dispatch and readback, all under validation.
#include "gpu_fixture.hpp"

#include "vk/compute.hpp"
#include "vk/resources.hpp"

#include "amrvr/spirv/fill_ramp_comp.h"
#include "shared.h"

#include <cstddef>
#include <vector>

using amrvr::shader::FillRampPush;
using amrvr::test::GpuFixture;
namespace avk = amrvr::vk;

// The GLSL block is std430-like push-constant layout: four 4-byte scalars in declaration order.
static_assert(offsetof(FillRampPush, count) == 0);
static_assert(offsetof(FillRampPush, scale) == 4);
static_assert(offsetof(FillRampPush, offset) == 8);
static_assert(sizeof(FillRampPush) == 16);

TEST_CASE_FIXTURE(GpuFixture,
                  "gpu: fill_ramp compute shader writes every element under validation") {
  constexpr std::uint32_t count = 10000;
  constexpr std::uint32_t tail = 37; // elements past `count` the shader must not touch
  constexpr float sentinel = -7.0F;
  REQUIRE(ctx().validation_enabled());

  avk::Buffer out(ctx(), (count + tail) * sizeof(float),
                  ::vk::BufferUsageFlagBits::eStorageBuffer |
                      ::vk::BufferUsageFlagBits::eTransferSrc |
                      ::vk::BufferUsageFlagBits::eTransferDst,
                  avk::MemoryUsage::GpuOnly, "ramp output");
  {
    const std::vector<float> init(count + tail, sentinel);
    avk::StagingUploader up(ctx());
    up.upload(out, 0, std::as_bytes(std::span(init)));
    up.flush();
    CHECK(up.submits() == 1);
  }

  avk::ComputePipeline fill(ctx(), {.spirv = amrvr_spv_fill_ramp_comp,
                                    .bindings = {avk::BindingType::StorageBuffer},
                                    .push_constant_bytes = sizeof(FillRampPush),
                                    .name = "fill_ramp"});
  const FillRampPush push{.count = count, .scale = 0.25F, .offset = 1.5F, .pad_ = 0};
  const std::uint32_t groups =
      (count + amrvr::shader::kFillRampLocalSize - 1) / amrvr::shader::kFillRampLocalSize;
  fill.dispatch({&out}, avk::push_bytes(push), {groups, 1, 1});

  const auto values = avk::read_buffer_as<float>(ctx(), out, count + tail);
  int wrong = 0;
  int first_wrong = -1;
  for (std::uint32_t i = 0; i < count + tail; ++i) {
    // Exact in float: multiples of 0.25 below 4096 need at most 14 significant bits.
    const float expected = i < count ? 0.25F * static_cast<float>(i) + 1.5F : sentinel;
    if (values[i] != expected) {
      if (first_wrong < 0) first_wrong = static_cast<int>(i);
      ++wrong;
    }
  }
  INFO("first wrong element: " << first_wrong);
  CHECK(wrong == 0);
  CHECK(ctx().validation_message_count() == 0);
}
