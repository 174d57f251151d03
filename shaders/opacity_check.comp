#version 450
// Runs the slicer's opacity functions (include/opacity.glsl, as slice.frag calls them) on a list
// of inputs, so a test can hold them against their C++ transcription in render/opacity.hpp.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"
#include "opacity.glsl"

layout(local_size_x = kOpacityCheckLocalSize) in;
// Per input: alpha, segment length s, reference length ref, an argument for expm1_.
layout(std430, binding = kOpacityCheckInBinding) readonly buffer In { vec4 inputs[]; };
// Per input: slice_dvr_opacity(alpha, s, ref), log1p_(-alpha), expm1_(x), 0.
layout(std430, binding = kOpacityCheckOutBinding) writeonly buffer Out { vec4 values[]; };
layout(push_constant) uniform Push { OpacityCheckPush p; };

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= p.count) return;
  const vec4 v = inputs[i];
  values[i] = vec4(slice_dvr_opacity(v.x, v.y, v.z), log1p_(-v.x), expm1_(v.w), 0.0);
}
