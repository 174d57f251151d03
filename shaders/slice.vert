#version 450
// Slice vertices come from slice_geometry.comp's buffer by gl_VertexIndex (no vertex input);
// the draw's firstInstance names the patch within its draw group.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(std140, binding = kSliceFrameBinding) uniform Frame { SliceFrame fr; };
layout(std430, binding = kSliceVertexBinding) readonly buffer Vertices { vec4 vertices[]; };
layout(location = 0) flat out int plane;
layout(location = 1) flat out int member; // the patch's index within its draw group

void main() {
  const vec4 v = vertices[gl_VertexIndex];
  gl_Position = fr.clip * vec4(v.xyz, 1.0);
  plane = int(v.w);
  member = gl_InstanceIndex; // the draw's firstInstance (one instance per draw)
}
