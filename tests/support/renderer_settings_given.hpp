#pragma once
// "Each renderer setting given to a command reaches the renderer": the same command-line settings
// for every command's test, each away from its default so none passes by being left alone, and
// the checks that the scene a command renders (or hands its frame source) holds all of them.
#include "render/renderer_settings.hpp"

#include <doctest/doctest.h>

#include <string>

namespace amrvr::test {

// Every setting but the renderer's name (render nodes draw with the slicer only), then all.
inline constexpr const char* kRendererSettingsGivenBesidesName =
    " --target rgba32f --volume-precision half --gpu-memory-budget 77"
    " --cpu-integration slice --linear-steps 3 --threads 2 --float16-remedy off --gpu-timeout 5"
    " --segments classic"; // not cells: the frames given with it sample linearly
inline const std::string kRendererSettingsGiven =
    std::string(" --renderer cpu") + kRendererSettingsGivenBesidesName;

// `name`: the renderer given with the settings (cpu with kRendererSettingsGiven).
inline void check_renderer_settings_given(const render::RendererSettings& r,
                                          render::RendererKind name = render::RendererKind::Cpu) {
  const render::RendererSettings d;
  CHECK(r.name == name);
  if (name == render::RendererKind::Cpu) CHECK(d.name != r.name);
  CHECK(r.target == render::TargetFormat::Rgba32f);
  CHECK(r.volume_precision == render::VolumePrecision::Half);
  CHECK(r.gpu_memory_budget_mib == 77.0);
  CHECK(r.cpu_integration == render::CpuIntegration::Slice);
  CHECK(r.linear_steps == 3);
  CHECK(r.threads == 2);
  CHECK(r.float16_remedy == render::Float16Remedy::Off);
  CHECK(r.gpu_timeout_s == 5.0);
  CHECK(r.segments == render::SliceSegments::Classic);
  CHECK(d.target != r.target);
  CHECK(d.volume_precision != r.volume_precision);
  CHECK(d.gpu_memory_budget_mib != r.gpu_memory_budget_mib);
  CHECK(d.cpu_integration != r.cpu_integration);
  CHECK(d.linear_steps != r.linear_steps);
  CHECK(d.threads != r.threads);
  CHECK(d.float16_remedy != r.float16_remedy);
  CHECK(d.gpu_timeout_s != r.gpu_timeout_s);
  CHECK(d.segments != r.segments);
}

} // namespace amrvr::test
