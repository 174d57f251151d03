#version 450
// Proves a grid's 3D image holds exactly the uploaded values: texelFetch at every voxel, written
// out x fastest (the FAB order), compared on the CPU.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x = kSampleVolumeLocalSize) in;
layout(binding = kSampleVolumeImageBinding) uniform sampler3D volume;
layout(std430, binding = kSampleVolumeOutBinding) writeonly buffer Out { float values[]; };
layout(push_constant) uniform Push { SampleVolumePush p; };

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= p.nx * p.ny * p.nz) return;
  ivec3 c = ivec3(i % p.nx, (i / p.nx) % p.ny, i / (p.nx * p.ny));
  values[i] = texelFetch(volume, c, 0).r;
}
