// Renderer setting names and rules (see renderer_settings.hpp).
#include "render/renderer_settings.hpp"

#include "core/error.hpp"

#include <cmath>
#include <sstream>

namespace amrvr::render {

namespace {

template <class E> struct Named {
  E value;
  const char* name;
};

constexpr Named<RendererKind> kRendererKinds[] = {{RendererKind::Vulkan, "vulkan"},
                                                  {RendererKind::Cpu, "cpu"}};
constexpr Named<TargetFormat> kTargetFormats[] = {{TargetFormat::Rgba16f, "rgba16f"},
                                                  {TargetFormat::Rgba8, "rgba8"},
                                                  {TargetFormat::Rgba32f, "rgba32f"}};
constexpr Named<VolumePrecision> kVolumePrecisions[] = {{VolumePrecision::Float, "float"},
                                                        {VolumePrecision::Half, "half"}};
constexpr Named<CpuIntegration> kCpuIntegrations[] = {{CpuIntegration::Exact, "exact"},
                                                      {CpuIntegration::Slice, "slice"}};
constexpr Named<Float16Remedy> kFloat16Remedies[] = {{Float16Remedy::Auto, "auto"},
                                                     {Float16Remedy::Off, "off"}};
constexpr Named<SliceSegments> kSliceSegments[] = {{SliceSegments::Exact, "exact"},
                                                   {SliceSegments::Classic, "classic"},
                                                   {SliceSegments::Cells, "cells"},
                                                   {SliceSegments::Preintegrated, "preintegrated"}};

template <class E, std::size_t N> const char* name_in(const Named<E> (&names)[N], E v) {
  for (const auto& n : names)
    if (n.value == v) return n.name;
  return "?";
}

template <class E, std::size_t N>
E parse_in(const Named<E> (&names)[N], std::string_view text, const std::string& where) {
  std::string list;
  for (std::size_t i = 0; i < N; ++i) {
    if (text == names[i].name) return names[i].value;
    list += std::string(i == 0 ? "" : i + 1 == N ? " or " : ", ") + names[i].name;
  }
  throw DataError(where + ": expected " + list + ", got '" + std::string(text) + "'");
}

std::string number_text(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

} // namespace

const char* to_string(RendererKind v) {
  return name_in(kRendererKinds, v);
}
const char* to_string(TargetFormat v) {
  return name_in(kTargetFormats, v);
}
const char* to_string(VolumePrecision v) {
  return name_in(kVolumePrecisions, v);
}
const char* to_string(CpuIntegration v) {
  return name_in(kCpuIntegrations, v);
}
const char* to_string(Float16Remedy v) {
  return name_in(kFloat16Remedies, v);
}
const char* to_string(SliceSegments v) {
  return name_in(kSliceSegments, v);
}

RendererKind parse_renderer_kind(std::string_view text, const std::string& where) {
  return parse_in(kRendererKinds, text, where);
}
TargetFormat parse_target_format(std::string_view text, const std::string& where) {
  return parse_in(kTargetFormats, text, where);
}
VolumePrecision parse_volume_precision(std::string_view text, const std::string& where) {
  return parse_in(kVolumePrecisions, text, where);
}
CpuIntegration parse_cpu_integration(std::string_view text, const std::string& where) {
  return parse_in(kCpuIntegrations, text, where);
}
Float16Remedy parse_float16_remedy(std::string_view text, const std::string& where) {
  return parse_in(kFloat16Remedies, text, where);
}
SliceSegments parse_slice_segments(std::string_view text, const std::string& where) {
  return parse_in(kSliceSegments, text, where);
}

double check_gpu_memory_budget_mib(double mib, const std::string& where) {
  if (!(mib > 0.0) || !std::isfinite(mib))
    throw DataError(where + ": expected a positive number of MiB, got " + number_text(mib));
  return mib;
}

double check_gpu_timeout_s(double seconds, const std::string& where) {
  if (!(seconds >= 0.0) || !std::isfinite(seconds))
    throw DataError(where + ": expected a number of seconds >= 0 (0: no limit), got " +
                    number_text(seconds));
  return seconds;
}

int check_linear_steps(int steps, const std::string& where) {
  if (steps < 1 || steps > 1024)
    throw DataError(where + ": expected 1..1024 sub-steps per cell, got " + std::to_string(steps));
  return steps;
}

int check_threads(int threads, const std::string& where) {
  if (threads < 0 || threads > 1024)
    throw DataError(where + ": expected a thread count in 0..1024 (0: all cores), got " +
                    std::to_string(threads));
  return threads;
}

} // namespace amrvr::render
