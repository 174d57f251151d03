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

// opacity_check.comp: out[i] = the slicer's opacity functions (include/opacity.glsl) of in[i].
AMRVR_CONST kOpacityCheckInBinding = 0;
AMRVR_CONST kOpacityCheckOutBinding = 1;
AMRVR_CONST kOpacityCheckLocalSize = 64;

// Slicer (issue 4). slice_geometry.comp: one invocation per polygon slot (plane or cover quad of
// a patch) writes the polygon's corners (up to kSliceCornersPerPlane) and kSliceIndicesPerPlane
// indices: the corners as one triangle strip in zigzag order (0, 1, n-1, 2, n-2, ...), the rest
// primitive-restart indices (kSliceRestartIndex), so each corner is shaded once and a polygon of
// n corners sets up n - 2 triangles, none degenerate (a fan of 9 triangles with unused ones
// repeating the first corner wrote 27 indices a slot and set up 9). Invocation 0 of
// each patch its VkDrawIndexedIndirectCommand, whose firstInstance is the patch's index within
// its draw group. slice.vert/slice.frag draw them: one multi-draw indirect per group of up to
// kSliceSpecGroup patches, whose grid images are the group's descriptor array (a patch's index in
// it is gl_InstanceIndex, uniform within each draw of the multi-draw).
AMRVR_CONST kSliceGeomPatchBinding = 0;
AMRVR_CONST kSliceGeomVertexBinding = 1;
AMRVR_CONST kSliceGeomDrawBinding = 2;
AMRVR_CONST kSliceGeomIndexBinding = 3;
AMRVR_CONST kSliceGeomFrameBinding = 4; // the frame's SliceFrame (pixel-centre cull of polygons)
AMRVR_CONST kSliceGeomLocalSize = 64;
AMRVR_CONST kSliceCornersPerPlane = 11;       // a hexagon clipped by 5 frustum planes
AMRVR_CONST kSliceIndicesPerPlane = 12;       // the strip's 11 corners and a restart
AMRVR_CONST kSliceRestartIndex = 0xFFFFFFFFu; // primitive restart for 32-bit indices
AMRVR_CONST kSliceDrawWords = 5;              // VkDrawIndexedIndirectCommand
AMRVR_CONST kSliceMaxClipPlanes = 5;
AMRVR_CONST kSliceFrameBinding = 0;  // uniform SliceFrame
AMRVR_CONST kSlicePatchBinding = 1;  // readonly SlicePatch[]
AMRVR_CONST kSliceVertexBinding = 2; // readonly vec4[]: xyz world minus domain centre, w plane
// The transfer function, an N x 3 x 1 RGBA32F image: row 0 the table, rows 1 and 2 its running
// extinction and emission integrals (render/preintegration.hpp).
AMRVR_CONST kSliceTfBinding = 3;
AMRVR_CONST kSliceVolumeBinding = 4; // the group's grid pieces, texture3D[group], R32F or R16F
AMRVR_CONST kSliceVolumeSamplerBinding = 5; // one nearest sampler for them (texelFetch only)
// Specialization constant ids of slice.frag.
AMRVR_CONST kSliceSpecMode = 0;     // one of kSliceMode* below
AMRVR_CONST kSliceSpecSampling = 1; // 0 nearest, 1 linear
AMRVR_CONST kSliceSpecHasTf = 2;    // 0: raw field (emission, mip)
AMRVR_CONST kSliceSpecTfLog = 3;    // 1: log10 scale
AMRVR_CONST kSliceSpecSegments = 4; // one of kSliceSegments* below
AMRVR_CONST kSliceSpecGroup = 5;    // grid images per draw group (the descriptor array's size)
// The values of kSliceSpecMode, each with its own blending (SliceRenderer's pipeline).
AMRVR_CONST kSliceModeDvr = 0;      // emission-absorption, premultiplied over, back to front
AMRVR_CONST kSliceModeEmission = 1; // additive
AMRVR_CONST kSliceModeMip = 2;      // maximum intensity (max blending)
AMRVR_CONST kSliceModeCoverage = 3; // test instrument: fragment count and summed segment length
// The values of kSliceSpecSegments (render::SliceSegments, in its order; the C++ side asserts it).
AMRVR_CONST kSliceSegmentsExact = 0;   // the fragment's own ray segment, sampled at its midpoint
AMRVR_CONST kSliceSegmentsClassic = 1; // s = the level's plane spacing, sampled at the plane
AMRVR_CONST kSliceSegmentsCells = 2;   // the own segment cell by cell, nearest: exact integral
AMRVR_CONST kSliceSegmentsPreintegrated = 3; // the own segment, front and back values, TF integrals
// A Cells fragment walks at most this many cells of its segment (a bound for the loop; a segment
// crosses 1 to 3 cells at 1 sample per cell); the rest of a longer one takes the last cell's value.
AMRVR_CONST kSliceCellsMaxWalk = 64;
// After its planes, each drawn patch has kSliceCoverSlots = 1 more polygon slot: one view-
// orthogonal quad behind the patch covering its enlarged box's silhouette (one convex polygon,
// so each pixel gets one fragment), whose vertices carry plane index kSliceCoverPlane (far below
// any real plane index, exact in float). slice.frag keeps it only where the ray's crossing of the
// patch has no plane of its level in it, and then stands one midpoint sample for the whole
// crossing (the CPU slice integration's rule).
AMRVR_CONST kSliceCoverSlots = 1;
#ifdef __cplusplus
inline constexpr int kSliceCoverPlane = -16777216;
#else
const int kSliceCoverPlane = -16777216;
#endif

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
struct OpacityCheckPush {
  uint count;
  uint pad0_;
  uint pad1_;
  uint pad2_;
};
static_assert(sizeof(OpacityCheckPush) == 16);
// All positions are world coordinates minus the domain centre (float precision stays uniform
// over the domain). Planes are indexed in FINEST-level units: plane K lies at distance
// K * fine_delta along forward; a level-L patch draws every ratio(L -> finest)-th of them.
struct SliceFrame {
  float clip[16];       // column-major world-minus-centre -> Vulkan clip
  float origin[4];      // xyz: eye (perspective) or view-plane centre (ortho); w: 1 ortho
  float forward[4];     // w: fine_delta
  float right[4];       // w: half_w
  float up[4];          // w: half_h
  float target[4];      // width, height, reference length, TF entries
  float fine_origin[4]; // prob_lo minus centre
  float fine_inv_dx[4]; // 1 / finest cell size; w: 1 = skip polygons on no pixel centre
  float tf_range[4];    // scaled vmin, scaled vmax, raw vmin, raw vmax
};
static_assert(sizeof(SliceFrame) == 192);
struct SlicePatch {
  float geom_lo[4]; // slightly enlarged patch box (polygons are conservative)
  float geom_hi[4];
  float world_lo[4]; // the patch box (ray segment clipping)
  float world_hi[4];
  float own_lo[4]; // the drawn fine box lo, finest index space: the patch, or its part in
  float own_hi[4]; //   one piece of a split grid; hi + 1
  float seg_lo[4]; // the whole patch's fine box (lo, hi + 1): ray segments are the patch's,
  float seg_hi[4]; //   whichever piece draws the sample
  float level_inv_dx[4];
  std::int32_t patch_lo[4]; // patch box ∩ stored box, its level's index space (nearest clamps
  std::int32_t patch_hi[4]; //   into it)
  std::int32_t grid_lo[4];  // the grid's values (ghosted for linear) ∩ stored (linear clamps)
  std::int32_t grid_hi[4];
  std::int32_t stored_lo[4]; // the image's first texel
  std::int32_t planes[4];    // first K, plane count, first slot, K step
};
static_assert(sizeof(SlicePatch) == 240);
// Polygons are clipped to the view frustum (widened by a few pixels; a near plane for
// perspective) before rasterization: vertices near the eye plane would otherwise leave the
// rasterizer's fixed-point range. Plane i keeps points with dot(p, clip[i].xyz) + clip[i].w >= 0.
struct SliceGeometryPush {
  float forward[4]; // w: fine_delta
  float clip[5][4];
  uint patch_count;
  uint clip_count;
  uint group;      // patches per draw group (firstInstance = patch index mod group)
  uint slot_count; // polygon slots of all patches (one invocation each)
  float eye[4];    // xyz: eye (world minus centre; perspective); w: 1 ortho (cover quads)
};
static_assert(sizeof(SliceGeometryPush) == 128);
struct SliceDrawPush {
  uint group_base; // index of the group's first patch in the patch buffer
};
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
struct OpacityCheckPush {
  uint count;
  uint pad0_;
  uint pad1_;
  uint pad2_;
};
struct SliceFrame {
  mat4 clip;
  vec4 origin;
  vec4 forward;
  vec4 right;
  vec4 up;
  vec4 target;
  vec4 fine_origin;
  vec4 fine_inv_dx;
  vec4 tf_range;
};
struct SlicePatch {
  vec4 geom_lo;
  vec4 geom_hi;
  vec4 world_lo;
  vec4 world_hi;
  vec4 own_lo;
  vec4 own_hi;
  vec4 seg_lo;
  vec4 seg_hi;
  vec4 level_inv_dx;
  ivec4 patch_lo;
  ivec4 patch_hi;
  ivec4 grid_lo;
  ivec4 grid_hi;
  ivec4 stored_lo;
  ivec4 planes;
};
struct SliceGeometryPush {
  vec4 forward;
  vec4 clip[5];
  uint patch_count;
  uint clip_count;
  uint group;
  uint slot_count;
  vec4 eye;
};
struct SliceDrawPush {
  uint group_base; // index of the group's first patch in the patch buffer
};
#endif

#undef AMRVR_CONST
#endif
