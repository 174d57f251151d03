// Renderer settings (render/renderer_settings.hpp): every name parses back to its value, bad
// names and numbers are named, each setting given on the command line reaches the scene the
// command renders, and the scene's settings reach the CPU renderer's options.
#include "render/renderer_settings.hpp"

#include "core/error.hpp"
#include "render/cpu_renderer.hpp"
#include "render/scene.hpp"
#include "support/renderer_settings_given.hpp"
#include "support/temp_dir.hpp"

#include <doctest/doctest.h>

#include <string>

using namespace amrvr;
using namespace amrvr::render;

namespace {

template <class E, class Parse> void check_names(std::initializer_list<E> values, Parse parse) {
  for (const E v : values) {
    CAPTURE(to_string(v));
    CHECK(parse(to_string(v), "here") == v);
  }
}

std::string error_of(auto&& f) {
  try {
    f();
  } catch (const DataError& e) {
    return e.what();
  }
  return "";
}

} // namespace

TEST_CASE(
    "renderer settings: every name parses back to its value, a bad one is named with the choices") {
  check_names({RendererKind::Vulkan, RendererKind::Cpu}, parse_renderer_kind);
  check_names({TargetFormat::Rgba16f, TargetFormat::Rgba8, TargetFormat::Rgba32f},
              parse_target_format);
  check_names({VolumePrecision::Float, VolumePrecision::Half}, parse_volume_precision);
  check_names({CpuIntegration::Exact, CpuIntegration::Slice}, parse_cpu_integration);
  check_names({Float16Remedy::Auto, Float16Remedy::Off}, parse_float16_remedy);
  check_names({SliceSegments::Exact, SliceSegments::Classic, SliceSegments::Cells,
               SliceSegments::Preintegrated},
              parse_slice_segments);
  CHECK(error_of([] { (void)parse_slice_segments("cell", "--segments"); }) ==
        "--segments: expected exact, classic, cells or preintegrated, got 'cell'");
  CHECK(error_of([] { (void)parse_target_format("rgb565", "--target"); }) ==
        "--target: expected rgba16f, rgba8 or rgba32f, got 'rgb565'");
  CHECK(error_of([] { (void)parse_float16_remedy("Auto", "s.json: renderer.float16_remedy"); }) ==
        "s.json: renderer.float16_remedy: expected auto or off, got 'Auto'");
  CHECK(error_of([] {
          (void)check_gpu_memory_budget_mib(0.0, "--gpu-memory-budget");
        }).find("--gpu-memory-budget: expected a positive number of MiB, got 0") == 0);
  CHECK(error_of([] {
          (void)check_gpu_timeout_s(-1.0, "--gpu-timeout");
        }).find("--gpu-timeout: expected") == 0);
  CHECK(error_of([] {
          (void)check_linear_steps(0, "--linear-steps");
        }).find("--linear-steps: expected 1..1024") == 0);
  CHECK(error_of([] {
          (void)check_threads(-1, "--threads");
        }).find("--threads: expected a thread count") == 0);
  CHECK(check_threads(0, "--threads") == 0);
  CHECK(check_gpu_timeout_s(0.0, "--gpu-timeout") == 0.0);
}

TEST_CASE("renderer settings: the scene's settings reach the CPU renderer's options") {
  RendererSettings s;
  s.threads = 3;
  s.cpu_integration = CpuIntegration::Slice;
  s.linear_steps = 5;
  const CpuRenderOptions o = cpu_options(s);
  CHECK(o.threads == 3);
  CHECK(o.integration == CpuIntegration::Slice);
  CHECK(o.linear_steps_per_cell == 5);
  CHECK(cpu_options(RendererSettings{}).integration == CpuIntegration::Exact);
}

TEST_CASE("renderer settings: each one given to `render` reaches the scene it renders, away from "
          "its default") {
  test::TempDir dir("amrvr-settings");
  const std::string scene_file = (dir / "s.json").string();
  std::string out;
  const int rc = test::run_command(std::string(AMRVR_BINARY) +
                                       " render preset:small --size 16 --quiet --out " +
                                       (dir / "x.png").string() + test::kRendererSettingsGiven +
                                       " --save-scene " + scene_file + " 2>&1",
                                   &out);
  INFO(out);
  REQUIRE(rc == 0);
  test::check_renderer_settings_given(read_scene(scene_file).renderer);
}
