#pragma once
// A scene's renderer settings: the "renderer" object of a scene file (scene.hpp) and the command
// line's renderer options. Each choice is an enum, parsed once, where the scene file or the
// command line is read, by the functions here; each number is checked by one function here. So a
// setting reads and means the same in `render`, `view`, the cluster nodes and the benches, which
// all turn settings into options with render::cpu_options or vk::slicer_options/context_options.
#include <string>
#include <string_view>

namespace amrvr::render {

enum class RendererKind { Vulkan, Cpu };
enum class TargetFormat { Rgba16f, Rgba8, Rgba32f }; // the Vulkan slicer's colour target
enum class VolumePrecision { Float, Half };          // the Vulkan grid images: R32F or R16F
enum class CpuIntegration { Exact, Slice };          // render/cpu_renderer.hpp
// Auto: an rgba16f dvr frame predicted to stagnate is drawn into rgba32f (docs/numerics.md).
enum class Float16Remedy { Auto, Off };
// What ray length a slice fragment stands for and how it is integrated (vk::SliceRenderer).
// Exact: the pixel's own segment to the next plane, clipped to the patch, sampled at its
// midpoint (for a patch's first plane also the piece from the patch entry, at its own midpoint),
// as the CPU slice integration does. Classic: the level's plane spacing Δ_L, sampled at the plane
// (the classic slicer). Cells: the exact segment, integrated over the cells it crosses with
// nearest sampling (a short walk per fragment): the exact CPU renderer's integral.
// Preintegrated: the exact segment with linear sampling, its field taken as linear from the
// value at its front to the value at its back and integrated through the TF's running integrals
// (render/preintegration.hpp): a narrow TF peak crossed between samples still counts.
enum class SliceSegments { Exact, Classic, Cells, Preintegrated };

struct RendererSettings {
  RendererKind name = RendererKind::Vulkan;
  TargetFormat target = TargetFormat::Rgba16f;
  VolumePrecision volume_precision = VolumePrecision::Float;
  double gpu_memory_budget_mib = 1024.0;
  CpuIntegration cpu_integration = CpuIntegration::Exact;
  int linear_steps = 8;
  int threads = 0;    // CPU renderer threads; 0: all cores
  std::string device; // Vulkan device: "" the best one, an index or a name part
  Float16Remedy float16_remedy = Float16Remedy::Auto;
  double gpu_timeout_s = 600.0; // vk::ContextOptions::gpu_timeout_s; 0: no limit
  SliceSegments segments = SliceSegments::Exact;
};

// Names as scene files and options write them: "vulkan", "rgba16f", "half", "slice", "off".
[[nodiscard]] const char* to_string(RendererKind v);
[[nodiscard]] const char* to_string(TargetFormat v);
[[nodiscard]] const char* to_string(VolumePrecision v);
[[nodiscard]] const char* to_string(CpuIntegration v);
[[nodiscard]] const char* to_string(Float16Remedy v);
[[nodiscard]] const char* to_string(SliceSegments v);

// Parse a name; otherwise DataError "<where>: expected a or b, got 'x'". `where` names the
// place: "scene.json: renderer.target" or "--target".
[[nodiscard]] RendererKind parse_renderer_kind(std::string_view text, const std::string& where);
[[nodiscard]] TargetFormat parse_target_format(std::string_view text, const std::string& where);
[[nodiscard]] VolumePrecision parse_volume_precision(std::string_view text,
                                                     const std::string& where);
[[nodiscard]] CpuIntegration parse_cpu_integration(std::string_view text, const std::string& where);
[[nodiscard]] Float16Remedy parse_float16_remedy(std::string_view text, const std::string& where);
[[nodiscard]] SliceSegments parse_slice_segments(std::string_view text, const std::string& where);

// The numbers' rules; each returns its value or throws DataError "<where>: expected ..., got v".
double check_gpu_memory_budget_mib(double mib, const std::string& where); // > 0
double check_gpu_timeout_s(double seconds, const std::string& where);     // >= 0, finite
int check_linear_steps(int steps, const std::string& where);              // 1..1024
int check_threads(int threads, const std::string& where);                 // 0..1024

} // namespace amrvr::render
