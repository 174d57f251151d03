#version 450
// Slice vertices come from slice_geometry.comp's buffer by gl_VertexIndex (no vertex input);
// the draw's firstInstance names the patch within its draw group, whose record goes to the
// fragments as flat varyings (slice_varyings.h).
#extension GL_GOOGLE_include_directive : require
#include "shared.h"
#define AMRVR_SLICE_OUT
#include "slice_varyings.h"

layout(std140, binding = kSliceFrameBinding) uniform Frame { SliceFrame fr; };
layout(std430, binding = kSlicePatchBinding) readonly buffer Patches { SlicePatch patches[]; };
layout(std430, binding = kSliceVertexBinding) readonly buffer Vertices { vec4 vertices[]; };
layout(push_constant) uniform Push { SliceDrawPush pc; };

void main() {
  const vec4 v = vertices[gl_VertexIndex];
  gl_Position = fr.clip * vec4(v.xyz, 1.0);
  const int member = gl_InstanceIndex; // the draw's firstInstance (one instance per draw)
  const SlicePatch P = patches[pc.group_base + uint(member)];
  v_ids = ivec4(int(v.w), member, P.planes.w, 0);
  v_world_lo = P.world_lo;
  v_world_hi = P.world_hi;
  v_own_lo = P.own_lo;
  v_own_hi = P.own_hi;
  v_seg_lo = P.seg_lo;
  v_seg_hi = P.seg_hi;
  v_level_inv_dx = P.level_inv_dx;
  v_patch_lo = P.patch_lo;
  v_patch_hi = P.patch_hi;
  v_grid_lo = P.grid_lo;
  v_grid_hi = P.grid_hi;
  v_stored_lo = P.stored_lo;
}
