// The slicer's opacity on the device against its C++ transcription (issue 16): opacity_check.comp
// runs shaders/include/opacity.glsl, the very functions slice.frag calls, on the same inputs as
// render::slice_dvr_opacity_f32 / log1p_f32 / expm1_f32: to 1 ulp where only the series'
// arithmetic runs, within Vulkan's log/exp precision where those run. So the CPU-side reasoning
// about the GPU's formula (tests/unit/test_hard_cases.cpp, docs/numerics.md) is about what the
// GPU runs.
#include "gpu_fixture.hpp"

#include "render/opacity.hpp"
#include "vk/compute.hpp"
#include "vk/resources.hpp"

#include "amrvr/spirv/opacity_check_comp.h"
#include "shared.h"

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <span>
#include <string>
#include <vector>

using amrvr::shader::OpacityCheckPush;
using amrvr::test::GpuFixture;
namespace avk = amrvr::vk;
namespace render = amrvr::render;

static_assert(offsetof(OpacityCheckPush, count) == 0);
static_assert(sizeof(OpacityCheckPush) == 16);

namespace {

// Distance in units in the last place between two finite floats (monotonic integer mapping of
// the bit patterns, so it counts across 0 and binades); NaN on either side is "infinitely far".
std::int64_t ulp_distance(float a, float b) {
  if (std::isnan(a) || std::isnan(b))
    return std::isnan(a) && std::isnan(b) ? 0 : std::numeric_limits<std::int64_t>::max();
  auto ordered = [](float f) {
    const auto i = static_cast<std::int64_t>(std::bit_cast<std::int32_t>(f));
    return i < 0 ? std::int64_t{std::numeric_limits<std::int32_t>::min()} - i : i;
  };
  return std::abs(ordered(a) - ordered(b));
}

// alpha, s, ref and an expm1_ argument per input (opacity_check.comp's vec4).
using Input = std::array<float, 4>;

std::vector<float> alphas() {
  std::vector<float> a{0.0F, 1.0F, 0.5F, 0.25F};
  for (int k = 0; k <= 80; ++k)
    a.push_back(static_cast<float>(std::pow(10.0, -8.0 + 7.7 * k / 80.0))); // 1e-8 .. 0.5
  for (int k = 1; k <= 24; ++k)
    a.push_back(1.0F - std::ldexp(1.0F, -k)); // up to the float below 1
  for (int k = 0; k <= 40; ++k)
    a.push_back(1.0F - static_cast<float>(std::pow(10.0, -7.0 + 6.0 * k / 40.0)));
  // Both sides of the series' boundary |x| = 1/16, ulp by ulp.
  float lo = 0.0625F, hi = 0.0625F;
  for (int k = 0; k < 8; ++k) {
    a.push_back(lo);
    a.push_back(hi);
    lo = std::nextafter(lo, 0.0F);
    hi = std::nextafter(hi, 1.0F);
  }
  return a;
}

// Segment lengths as fractions of the reference length: 2^-24 .. 2^4 and a few between.
std::vector<float> ratios() {
  std::vector<float> r{0.0F};
  for (int k = -24; k <= 4; ++k) {
    r.push_back(std::ldexp(1.0F, k));
    r.push_back(std::ldexp(1.37F, k));
  }
  return r;
}

std::vector<Input> inputs() {
  // expm1_ also on its own, about its boundary and over its whole range (the opacity only
  // reaches non-positive arguments).
  std::vector<float> xs;
  float lo = -0.0625F, hi = -0.0625F;
  for (int k = 0; k < 8; ++k) {
    xs.push_back(lo);
    xs.push_back(hi);
    xs.push_back(-lo);
    xs.push_back(-hi);
    lo = std::nextafter(lo, 0.0F);
    hi = std::nextafter(hi, -1.0F);
  }
  for (int k = 0; k <= 60; ++k) {
    const auto m = static_cast<float>(std::pow(10.0, -8.0 + 9.0 * k / 60.0)); // 1e-8 .. 10
    xs.push_back(-m);
    xs.push_back(m);
  }
  std::vector<Input> in;
  const std::array<float, 3> refs{1.0F, 0.25F, 3.7F};
  std::size_t j = 0;
  for (const float a : alphas())
    for (const float e : ratios())
      for (const float ref : refs)
        in.push_back({a, e * ref, ref, xs[j++ % xs.size()]});
  return in;
}

} // namespace

TEST_CASE_FIXTURE(
    GpuFixture,
    "gpu: opacity.glsl's functions match their C++ mirror, to 1 ulp on the series and within "
    "Vulkan's log and exp bounds elsewhere") {
  const auto in = inputs();
  const auto count = static_cast<std::uint32_t>(in.size());
  constexpr auto usage = ::vk::BufferUsageFlagBits::eStorageBuffer |
                         ::vk::BufferUsageFlagBits::eTransferSrc |
                         ::vk::BufferUsageFlagBits::eTransferDst;
  avk::Buffer in_buf(ctx(), count * sizeof(Input), usage, avk::MemoryUsage::GpuOnly,
                     "opacity inputs");
  avk::Buffer out_buf(ctx(), count * sizeof(Input), usage, avk::MemoryUsage::GpuOnly,
                      "opacity outputs");
  {
    avk::StagingUploader up(ctx());
    up.upload(in_buf, 0, std::as_bytes(std::span(in)));
    up.flush();
  }
  avk::ComputePipeline check(
      ctx(), {.spirv = amrvr_spv_opacity_check_comp,
              .bindings = {avk::BindingType::StorageBuffer, avk::BindingType::StorageBuffer},
              .push_constant_bytes = sizeof(OpacityCheckPush),
              .name = "opacity_check"});
  const OpacityCheckPush push{.count = count, .pad0_ = 0, .pad1_ = 0, .pad2_ = 0};
  const std::uint32_t groups =
      (count + amrvr::shader::kOpacityCheckLocalSize - 1) / amrvr::shader::kOpacityCheckLocalSize;
  check.dispatch({&in_buf, &out_buf}, avk::push_bytes(push), {groups, 1, 1});
  const auto out = avk::read_buffer_as<Input>(ctx(), out_buf, count);

  // Where only arithmetic runs (the series), the device must compute what the mirror computes, to
  // 1 ulp. Where log or exp run, the device's own precision decides, and the mirror's std::log
  // and std::exp cannot know it: there each result is held to what Vulkan allows (log: 2^-21
  // absolute on [0.5, 2], 3 ulp elsewhere; exp: 3 + 2|x| ulp), plus 1 ulp for the mirror's own
  // rounding (and one for exp(x) - 1's), and the opacity to 2e-5 relative. That follows from those
  // bounds: log1p_'s log branch has |log(1 - alpha)| >= 0.0645, so 2^-21 is at most 7.4e-6 of it,
  // which carries into the opacity at most 1:1 (y e^y / (e^y - 1) <= 1 for y < 0); exp adds at most
  // 3e-6 where -expm1_ >= 0.06; then the roundings.
  struct Worst {
    double err = 0.0; // ulps (exact checks) or relative error (device-precision checks)
    Input at{};
    float gpu = 0.0F, cpu = 0.0F;
  };
  const std::array<const char*, 6> names{"slice_dvr_opacity, series only (ulps)",
                                         "log1p_, series (ulps)",
                                         "expm1_, series (ulps)",
                                         "slice_dvr_opacity, log or exp (relative)",
                                         "log1p_, log (in bound)",
                                         "expm1_, exp (in bound)"};
  std::array<Worst, 6> worst{};
  int beyond = 0;
  const auto note = [&](std::size_t k, double err, bool ok, std::uint32_t i, float gpu, float cpu) {
    if (err > worst[k].err) worst[k] = {err, in[i], gpu, cpu};
    if (!ok && ++beyond <= 20)
      MESSAGE(std::string(names[k])
              << " at alpha " << in[i][0] << " s " << in[i][1] << " ref " << in[i][2] << " x "
              << in[i][3] << ": gpu " << gpu << " cpu " << cpu);
  };
  const auto ulp_of = [](float v) {
    const float m = std::abs(v);
    return static_cast<double>(std::nextafter(m, std::numeric_limits<float>::infinity()) - m);
  };
  constexpr float kSeries = 0.0625F; // opacity.glsl's boundary
  for (std::uint32_t i = 0; i < count; ++i) {
    const auto [a, s, ref, x] = in[i];
    const float l = render::log1p_f32(-a);
    const float y = s * l / ref;
    const std::array<float, 3> cpu{render::slice_dvr_opacity_f32(a, s, ref), l,
                                   render::expm1_f32(x)};
    const std::array<float, 3> gpu{out[i][0], out[i][1], out[i][2]};
    // The opacity: series on both sides unless y is within a few ulps of the boundary, where the
    // device's y (1 ulp away) may take the other branch.
    const bool series_only =
        a < kSeries && a < 1.0F && std::abs(y) < kSeries && ulp_distance(std::abs(y), kSeries) > 4;
    if (series_only) {
      const auto d = static_cast<double>(ulp_distance(gpu[0], cpu[0]));
      note(0, d, d <= 1, i, gpu[0], cpu[0]);
    } else {
      const double rel = cpu[0] == 0.0F
                             ? (gpu[0] == 0.0F ? 0.0 : 1.0)
                             : std::abs(static_cast<double>(gpu[0]) - static_cast<double>(cpu[0])) /
                                   static_cast<double>(cpu[0]);
      note(3, rel, rel <= 2e-5, i, gpu[0], cpu[0]);
    }
    if (a < kSeries) {
      const auto d = static_cast<double>(ulp_distance(gpu[1], cpu[1]));
      note(1, d, d <= 1, i, gpu[1], cpu[1]);
    } else if (a < 1.0F) {
      const double u = 1.0 - static_cast<double>(a);
      const double bound = (u >= 0.5 ? 0x1p-21 : 3.0 * ulp_of(cpu[1])) + ulp_of(cpu[1]);
      const double err = std::abs(static_cast<double>(gpu[1]) - static_cast<double>(cpu[1]));
      note(4, err / bound, err <= bound, i, gpu[1], cpu[1]);
    }
    if (std::abs(x) < kSeries) {
      const auto d = static_cast<double>(ulp_distance(gpu[2], cpu[2]));
      note(2, d, d <= 1, i, gpu[2], cpu[2]);
    } else {
      // Vulkan's exp bound and the mirror's ulp, on exp(x); then the rounding of exp(x) - 1,
      // which both sides do but may round apart once their exp differs.
      const double bound =
          (4.0 + 2.0 * std::abs(static_cast<double>(x))) * ulp_of(std::exp(x)) + ulp_of(cpu[2]);
      const double err = std::abs(static_cast<double>(gpu[2]) - static_cast<double>(cpu[2]));
      note(5, err / bound, err <= bound, i, gpu[2], cpu[2]);
    }
  }
  for (std::size_t k = 0; k < worst.size(); ++k) {
    const Worst& w = worst[k];
    std::printf("opacity mirror: %s worst %.3g (alpha %.9g s %.9g ref %.9g x %.9g: gpu %.9g "
                "cpu %.9g)\n",
                names[k], w.err, static_cast<double>(w.at[0]), static_cast<double>(w.at[1]),
                static_cast<double>(w.at[2]), static_cast<double>(w.at[3]),
                static_cast<double>(w.gpu), static_cast<double>(w.cpu));
  }
  INFO(count << " inputs");
  CHECK(beyond == 0);
  CHECK(worst[0].err <= 1.0);
  CHECK(worst[1].err <= 1.0);
  CHECK(worst[2].err <= 1.0);
  CHECK(worst[3].err <= 2e-5);
  CHECK(worst[4].err <= 1.0);
  CHECK(worst[5].err <= 1.0);
}
