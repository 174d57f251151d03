// The flat varyings slice.vert hands slice.frag: the fragment's plane and draw-group member, and
// the fields of its patch record that the fragment shader reads. The vertex shader loads the record
// once per vertex, so that fragments do not: llvmpipe (lavapipe) loads a storage buffer lane by
// lane with a bounds check each, which was about 40 % of a bubble frame's fragment time, while a
// flat input is one broadcast of a per-triangle value. Flat values pass bit for bit. Include with
// AMRVR_SLICE_OUT defined in the vertex shader.
#ifndef AMRVR_SHADERS_SLICE_VARYINGS_H
#define AMRVR_SHADERS_SLICE_VARYINGS_H
#ifdef AMRVR_SLICE_OUT
#define AMRVR_SLICE_IO out
#else
#define AMRVR_SLICE_IO in
#endif
layout(location = 0) flat
    AMRVR_SLICE_IO ivec4 v_ids; // plane, member (index in the draw group), K step
layout(location = 1) flat AMRVR_SLICE_IO vec4 v_world_lo;
layout(location = 2) flat AMRVR_SLICE_IO vec4 v_world_hi;
layout(location = 3) flat AMRVR_SLICE_IO vec4 v_own_lo;
layout(location = 4) flat AMRVR_SLICE_IO vec4 v_own_hi;
layout(location = 5) flat AMRVR_SLICE_IO vec4 v_seg_lo;
layout(location = 6) flat AMRVR_SLICE_IO vec4 v_seg_hi;
layout(location = 7) flat AMRVR_SLICE_IO vec4 v_level_inv_dx;
layout(location = 8) flat AMRVR_SLICE_IO ivec4 v_patch_lo;
layout(location = 9) flat AMRVR_SLICE_IO ivec4 v_patch_hi;
layout(location = 10) flat AMRVR_SLICE_IO ivec4 v_grid_lo;
layout(location = 11) flat AMRVR_SLICE_IO ivec4 v_grid_hi;
layout(location = 12) flat AMRVR_SLICE_IO ivec4 v_stored_lo;
#undef AMRVR_SLICE_IO
#endif
