// Context creation, device choice on the machine's real devices, validation plumbing, memory
// accounting, batched staging, and the `amrvr devices` command.
#include "gpu_fixture.hpp"

#include "support/temp_dir.hpp"
#include "vk/renderer_settings.hpp"
#include "vk/resources.hpp"

#include <nlohmann/json.hpp>

#include <vector>

using amrvr::test::GpuFixture;
using amrvr::test::run_command;
namespace avk = amrvr::vk;

TEST_CASE_FIXTURE(GpuFixture, "gpu: context picks a suitable device and says why") {
  const auto& d = ctx().device();
  CHECK(d.chosen);
  CHECK(d.suitable());
  CHECK(d.api_version >= ((1U << 22U) | (3U << 12U)));
  CHECK(d.max_image_dimension_3d >= 256);
  CHECK(d.verdict.find("chosen") != std::string::npos);
  int chosen = 0;
  for (const auto& other : ctx().devices())
    chosen += other.chosen;
  CHECK(chosen == 1);
  CHECK(ctx().validation_enabled());
}

TEST_CASE("gpu: the validation messenger counts a deliberate misuse") {
  // Proof that the zero-message checks of the other tests can fail.
  avk::ContextOptions quiet;
  quiet.print_validation = false;
  auto ctx = amrvr::test::make_test_context(quiet);
  // VUID-VkBufferCreateInfo-usage-requiredbitmask: a buffer with no usage flags.
  { const ::vk::raii::Buffer bad(ctx->impl().device, ::vk::BufferCreateInfo{{}, 64, {}}); }
  CHECK(ctx->validation_message_count() >= 1);
  CHECK(ctx->validation_error_count() >= 1);
  const auto messages = ctx->validation_messages();
  REQUIRE_FALSE(messages.empty());
  CHECK(messages.front().find("usage") != std::string::npos);
}

TEST_CASE_FIXTURE(GpuFixture, "gpu: staging batches many buffer uploads into one submit") {
  constexpr std::uint32_t pieces = 100;
  constexpr std::uint32_t per_piece = 257; // odd, so copies land at unaligned offsets
  avk::Buffer dst(ctx(), pieces * per_piece * 4,
                  ::vk::BufferUsageFlagBits::eTransferDst |
                      ::vk::BufferUsageFlagBits::eTransferSrc |
                      ::vk::BufferUsageFlagBits::eStorageBuffer,
                  avk::MemoryUsage::GpuOnly, "batched destination");
  avk::StagingUploader up(ctx(), 1 << 20);
  for (std::uint32_t p = 0; p < pieces; ++p) {
    std::vector<std::uint32_t> data(per_piece);
    for (std::uint32_t i = 0; i < per_piece; ++i)
      data[i] = p * 1000003U + i;
    up.upload(dst, std::uint64_t{p} * per_piece * 4, std::as_bytes(std::span(data)));
  }
  up.flush();
  CHECK(up.submits() == 1);
  CHECK(up.copies() == pieces);
  const auto got = avk::read_buffer_as<std::uint32_t>(ctx(), dst, pieces * per_piece);
  int wrong = 0;
  for (std::uint32_t p = 0; p < pieces; ++p)
    for (std::uint32_t i = 0; i < per_piece; ++i)
      wrong += got[p * per_piece + i] != p * 1000003U + i;
  CHECK(wrong == 0);
}

TEST_CASE_FIXTURE(GpuFixture, "gpu: buffers larger than half a block get a dedicated block") {
  const auto before = ctx().memory_stats();
  {
    avk::Buffer big(ctx(), 48ULL << 20U, ::vk::BufferUsageFlagBits::eStorageBuffer,
                    avk::MemoryUsage::GpuOnly, "big");
    avk::Buffer small(ctx(), 4096, ::vk::BufferUsageFlagBits::eStorageBuffer,
                      avk::MemoryUsage::GpuOnly, "small");
    const auto s = ctx().memory_stats();
    CHECK(s.blocks == before.blocks + 2);
    CHECK(s.allocations == before.allocations + 2);
  }
  const auto after = ctx().memory_stats();
  CHECK(after.allocations == before.allocations);
  CHECK(after.blocks <= before.blocks + 1); // the dedicated block is gone; one spare may stay
}

TEST_CASE("gpu: amrvr devices lists the devices and the one chosen") {
  std::string out;
  REQUIRE(run_command(std::string(AMRVR_BINARY) + " devices --json", &out) == 0);
  const auto j = nlohmann::json::parse(out.substr(out.find('[')));
  REQUIRE(j.is_array());
  REQUIRE(!j.empty());
  int chosen = 0;
  for (const auto& d : j) {
    chosen += d.at("chosen").get<bool>();
    CHECK(!d.at("verdict").get<std::string>().empty());
    CHECK(d.at("max_image_dimension_3d").get<std::uint32_t>() > 0);
  }
  CHECK(chosen == 1);
  std::string text;
  REQUIRE(run_command(std::string(AMRVR_BINARY) + " devices", &text) == 0);
  CHECK(text.find("maxImageDimension3D") != std::string::npos);
  CHECK(text.find("(chosen)") != std::string::npos);
}

TEST_CASE("gpu: --device that matches nothing is an error naming the devices") {
  std::string out;
  CHECK(run_command(std::string(AMRVR_BINARY) + " devices --device no-such-gpu-xyz", &out) != 0);
  CHECK(out.find("no Vulkan device: --device no-such-gpu-xyz matches none") != std::string::npos);
  CHECK(run_command(std::string(AMRVR_BINARY) + " devices --device 99", &out) != 0);
}

TEST_CASE("gpu: no Vulkan driver at all is a clear error, not a crash") {
  std::string out;
  // The loader finds no ICD through these variables (VK_DRIVER_FILES for loaders >= 1.3.207).
  const int rc =
      run_command("VK_DRIVER_FILES=/nonexistent/icd.json VK_ICD_FILENAMES=/nonexistent/icd.json " +
                      std::string(AMRVR_BINARY) + " devices",
                  &out);
  INFO(out);
  CHECK(rc == 1);
  CHECK(out.find("error: no Vulkan device") != std::string::npos);
}

// vk::slicer_options and vk::context_options, the one function `render`, `view` and the cluster
// nodes call: each renderer setting of a scene reaches the Vulkan options (no device needed).
TEST_CASE("renderer options: each Vulkan setting of a scene reaches the slicer's and the context's "
          "options") {
  amrvr::render::RendererSettings s;
  const avk::SliceRendererOptions d = avk::slicer_options(s);
  CHECK(d.target == amrvr::render::TargetFormat::Rgba16f);
  CHECK_FALSE(d.half_volume);
  CHECK(d.float16_remedy);
  CHECK(d.gpu_memory_budget == 1024ULL << 20);
  CHECK(d.segments == avk::SliceSegments::Exact);
  s.target = amrvr::render::TargetFormat::Rgba32f;
  s.volume_precision = amrvr::render::VolumePrecision::Half;
  s.gpu_memory_budget_mib = 64.0;
  s.float16_remedy = amrvr::render::Float16Remedy::Off;
  s.device = "llvmpipe";
  s.gpu_timeout_s = 7.5;
  s.segments = amrvr::render::SliceSegments::Cells;
  const avk::SliceRendererOptions o = avk::slicer_options(s);
  CHECK(o.target == amrvr::render::TargetFormat::Rgba32f);
  CHECK(o.half_volume);
  CHECK(o.gpu_memory_budget == 64ULL << 20);
  CHECK_FALSE(o.float16_remedy);
  CHECK(o.segments == avk::SliceSegments::Cells);
  const avk::ContextOptions c = avk::context_options(s);
  CHECK(c.device == "llvmpipe");
  CHECK(c.gpu_timeout_s == 7.5);
}
