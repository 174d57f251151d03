#version 450
// The shader-toolchain check from day one: a test dispatches this on lavapipe with validation on
// and reads the ramp back, proving glslang, SPIR-V embedding, pipelines and readback work.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x = kFillRampLocalSize) in;
layout(std430, binding = kFillRampBinding) writeonly buffer Out { float values[]; };
layout(push_constant) uniform Push { FillRampPush p; };

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i < p.count) values[i] = p.scale * float(i) + p.offset;
}
