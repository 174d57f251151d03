// Binding numbers and push-constant layouts shared by GLSL and C++. Included by both; the C++
// side static_asserts sizes and offsets next to the code that fills these structs.
#ifndef AMRVR_SHADERS_SHARED_H
#define AMRVR_SHADERS_SHARED_H

#ifdef __cplusplus
#include <cstdint>
namespace amrvr::shader {
using uint = std::uint32_t;
#define AMRVR_CONST inline constexpr uint
#else
#define AMRVR_CONST const uint
#endif

// fill_ramp.comp: the toolchain check. Writes out[i] = scale * i + offset for i < count.
AMRVR_CONST kFillRampBinding = 0;
AMRVR_CONST kFillRampLocalSize = 64;

// sample_volume.comp: out[i] = texelFetch(volume, voxel i) with i = x + nx * (y + ny * z).
AMRVR_CONST kSampleVolumeImageBinding = 0;
AMRVR_CONST kSampleVolumeOutBinding = 1;
AMRVR_CONST kSampleVolumeLocalSize = 64;

#ifdef __cplusplus
struct FillRampPush {
  uint count;
  float scale;
  float offset;
  uint pad_;
};
static_assert(sizeof(FillRampPush) == 16);
struct SampleVolumePush {
  uint nx;
  uint ny;
  uint nz;
  uint pad_;
};
static_assert(sizeof(SampleVolumePush) == 16);
} // namespace amrvr::shader
#else
struct FillRampPush {
  uint count;
  float scale;
  float offset;
  uint pad_;
};
struct SampleVolumePush {
  uint nx;
  uint ny;
  uint nz;
  uint pad_;
};
#endif

#undef AMRVR_CONST
#endif
