#version 450
// One slice fragment (issue 4). The fragment's point on its plane is recomputed from
// gl_FragCoord with the same float operations on the same uniforms for every patch, and the patch
// keeps it only if it owns the point by the half-open rule own_lo <= f < own_hi in finest index
// space: each (pixel, plane) point has exactly one owner, whatever the (conservative) polygons
// cover. `precise` keeps the compiler from contracting these operations differently per pipeline.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"
#include "opacity.glsl"
// AMRVR_NONUNIFORM (a second build of this shader, used where the device has
// shaderSampledImageArrayNonUniformIndexing): the image index is marked nonuniformEXT, so a
// device that packs fragments of several draws into one subgroup still samples each one's own
// image. Without it (lavapipe has no such feature) the index relies on being uniform within each
// draw of the multi-draw.
#ifdef AMRVR_NONUNIFORM
#extension GL_EXT_nonuniform_qualifier : require
#define AMRVR_IMAGE_INDEX(i) nonuniformEXT(i)
#else
#define AMRVR_IMAGE_INDEX(i) (i)
#endif

layout(constant_id = kSliceSpecMode) const uint kMode = kSliceModeDvr;
layout(constant_id = kSliceSpecSampling) const int kSampling = 0;
layout(constant_id = kSliceSpecHasTf) const int kHasTf = 1;
layout(constant_id = kSliceSpecTfLog) const int kTfLog = 0;
layout(constant_id = kSliceSpecSegments) const uint kSegments = kSliceSegmentsExact;

layout(std140, binding = kSliceFrameBinding) uniform Frame { SliceFrame fr; };
layout(binding = kSliceTfBinding) uniform sampler3D tf_table;
layout(constant_id = kSliceSpecGroup) const int kGroup = 1;
// The draw group's grid images, indexed by the draw's member of it (v_ids.y, its firstInstance).
layout(binding = kSliceVolumeBinding) uniform texture3D volumes[kGroup];
layout(binding = kSliceVolumeSamplerBinding) uniform sampler volume_sampler;
#include "slice_varyings.h"
layout(location = 0) out vec4 color;

float value_at(ivec3 cell, SlicePatch P) {
  return texelFetch(sampler3D(volumes[AMRVR_IMAGE_INDEX(v_ids.y)], volume_sampler), cell - P.stored_lo.xyz, 0).r;
}

// The TF table's coordinate of a value: x = u·N - 0.5, entry i at x = i (transfer_function.hpp).
float tf_x(float v) {
  const int n = int(fr.target.w);
  float u;
  if (fr.tf_range.z == fr.tf_range.w) {
    u = v < fr.tf_range.z ? -1.0e30 : (v > fr.tf_range.w ? 1.0e30 : 0.5);
  } else if (kTfLog != 0) {
    u = v <= 0.0 ? -1.0e30 : (log2(v) * 0.30102999566398120 - fr.tf_range.x) / (fr.tf_range.y - fr.tf_range.x);
  } else {
    u = (v - fr.tf_range.x) / (fr.tf_range.y - fr.tf_range.x);
  }
  return clamp(u * float(n) - 0.5, -1.0e30, 1.0e30);
}

vec4 tf_lookup(float v) {
  const int n = int(fr.target.w);
  const float x = clamp(tf_x(v), -1.0, float(n));
  const float i0 = floor(x);
  const float w = x - i0;
  const int a = clamp(int(i0), 0, n - 1);
  const int b = clamp(int(i0) + 1, 0, n - 1);
  const vec4 ta = texelFetch(tf_table, ivec3(a, 0, 0), 0);
  const vec4 tb = texelFetch(tf_table, ivec3(b, 0, 0), 0);
  return ta + w * (tb - ta);
}

// The point of plane K on this pixel's ray, as a ray parameter (units of |dir|) and in finest
// index coordinates. ONE function for the plane itself and its neighbours, in every patch.
float plane_t(int K, float d0, float g) {
  precise float t = (float(K) * fr.forward.w - d0) / g;
  return t;
}
bool inside(vec3 lo, vec3 hi, vec3 o, vec3 dir, float t, out vec3 p) {
  precise vec3 q = o + t * dir;
  precise vec3 fi = (q - fr.fine_origin.xyz) * fr.fine_inv_dx.xyz;
  p = q;
  return all(greaterThanEqual(fi, lo)) && all(lessThan(fi, hi));
}

// The field at level index point li (relative to the patch corner): the cell's value, or
// trilinear on the cell centres of the grid and its ghost layer (grid_lo/hi: the ghosted box of a
// linear frame, amr::GhostFiller's values), clamped to them (and to the piece's stored cells).
float field_at(SlicePatch P, vec3 li) {
  if (kSampling == 0) return value_at(clamp(ivec3(floor(li)), P.patch_lo.xyz, P.patch_hi.xyz), P);
  ivec3 i0, i1;
  vec3 w;
  for (int a = 0; a < 3; ++a) {
    const float lo = float(P.grid_lo[a]);
    const float hi = float(P.grid_hi[a]);
    const float gc = clamp(li[a] - 0.5, lo, hi);
    float fl = floor(gc);
    if (fl >= hi && hi > lo) fl = hi - 1.0;
    i0[a] = int(fl);
    i1[a] = min(i0[a] + 1, P.grid_hi[a]);
    w[a] = gc - fl;
  }
  const float v000 = value_at(ivec3(i0.x, i0.y, i0.z), P), v100 = value_at(ivec3(i1.x, i0.y, i0.z), P);
  const float v010 = value_at(ivec3(i0.x, i1.y, i0.z), P), v110 = value_at(ivec3(i1.x, i1.y, i0.z), P);
  const float v001 = value_at(ivec3(i0.x, i0.y, i1.z), P), v101 = value_at(ivec3(i1.x, i0.y, i1.z), P);
  const float v011 = value_at(ivec3(i0.x, i1.y, i1.z), P), v111 = value_at(ivec3(i1.x, i1.y, i1.z), P);
  const float c00 = v000 + w.x * (v100 - v000);
  const float c10 = v010 + w.x * (v110 - v010);
  const float c01 = v001 + w.x * (v101 - v001);
  const float c11 = v011 + w.x * (v111 - v011);
  const float c0 = c00 + w.y * (c10 - c00);
  const float c1 = c01 + w.y * (c11 - c01);
  return c0 + w.z * (c1 - c0);
}

// Adds one piece of ray (value v, length ds) behind what acc holds: the fragment's colour, in the
// blend's meaning (premultiplied over for dvr, a sum for emission, a maximum for mip), so that
// several pieces in ray order make one fragment that the blend treats as one sample. A NaN or Inf
// value, or an empty piece, adds nothing; `any` says whether something was added.
void add_piece(inout vec4 acc, inout bool any, float v, float ds) {
  if (isnan(v) || isinf(v) || !(ds > 0.0)) return;
  if (kHasTf == 0) {
    if (kMode == kSliceModeEmission) acc += vec4(v * ds, v * ds, v * ds, ds);
    else acc = any ? max(acc, vec4(v, v, v, 1.0)) : vec4(v, v, v, 1.0);
  } else {
    const vec4 c = tf_lookup(v);
    if (kMode == kSliceModeDvr) {
      const float a = (1.0 - acc.a) * slice_dvr_opacity(c.a, ds, fr.target.z);
      acc += vec4(c.rgb * a, a);
    } else if (kMode == kSliceModeEmission) {
      acc += vec4(c.rgb * c.a, c.a) * (ds / fr.target.z);
    } else {
      acc = max(acc, vec4(c.rgb * c.a, c.a));
    }
  }
  any = true;
}

// Segments Preintegrated (render/preintegration.hpp, which this transcribes): one piece of length
// ds whose field goes linearly from vf to vb, through the TF's running integrals (rows 1 and 2 of
// tf_table): their difference over the piece's coordinates is the TF's mean over the values it
// crosses. Ends less than one entry apart take the TF at the midpoint value, as in add_piece.
const float kPreintegrationMaxAlpha = 1.0 - 1.0 / 1048576.0; // render::kPreintegrationMaxAlpha
vec4 preintegration_integrand(vec4 c) {
  if (kMode == kSliceModeDvr) {
    const float l = -log1p_(-min(c.a, kPreintegrationMaxAlpha));
    return vec4(c.rgb * l, l);
  }
  return vec4(c.rgb * c.a, c.a);
}
// F at table coordinate x: quadratic between entries (the integrand linear there), linear beyond
// the ends.
vec4 running_integral(int row, float x) {
  const int n = int(fr.target.w);
  const int i = clamp(int(floor(x)), 0, n - 2);
  const float w = x - float(i);
  const vec4 F = texelFetch(tf_table, ivec3(i, row, 0), 0);
  const vec4 fa = preintegration_integrand(texelFetch(tf_table, ivec3(i, 0, 0), 0));
  const vec4 fb = preintegration_integrand(texelFetch(tf_table, ivec3(i + 1, 0, 0), 0));
  if (!(x > 0.0)) return F + (x / float(n)) * fa;
  if (!(x < float(n - 1))) return texelFetch(tf_table, ivec3(n - 1, row, 0), 0) + ((x - float(n - 1)) / float(n)) * fb;
  return F + (w * fa + (0.5 * w * w) * (fb - fa)) / float(n);
}
void add_preintegrated(inout vec4 acc, inout bool any, float vf, float vb, float ds) {
  if (isnan(vf) || isinf(vf) || isnan(vb) || isinf(vb) || !(ds > 0.0)) return;
  const float xf = tf_x(vf), xb = tf_x(vb);
  if (kHasTf == 0 || !(abs(xb - xf) >= 1.0)) {
    // (Raw emission: the midpoint of a linear field is its mean, exactly.)
    add_piece(acc, any, 0.5 * (vf + vb), ds);
    return;
  }
  const int n = int(fr.target.w);
  const int row = kMode == kSliceModeDvr ? 1 : 2;
  const vec4 m = (running_integral(row, xb) - running_integral(row, xf)) * (float(n) / (xb - xf));
  if (kMode == kSliceModeDvr) {
    const float a = -expm1_(-m.a * ds / fr.target.z);
    const float k = m.a > 0.0 ? a / m.a : 0.0;
    acc += (1.0 - acc.a) * vec4(m.rgb * k, a);
  } else {
    acc += m * (ds / fr.target.z);
  }
  any = true;
}

// Segments Cells: the fragment's segment [ta, tb) integrated exactly over the cells it crosses,
// nearest sampling, in ray order, the way the exact CPU renderer integrates a ray. la: the level
// index point at ta; dl: its change per unit of t. Each piece between two faces takes the cell at
// its midpoint, so a face that rounding moves a little only moves weight between two neighbouring
// cells. Every axis whose face the piece reaches advances (a corner crossing gives no empty piece).
void add_cells(inout vec4 acc, inout bool any, SlicePatch P, vec3 la, vec3 dl, float ta, float tb,
               float len) {
  const bvec3 moving = notEqual(dl, vec3(0.0));
  const vec3 inv_dl = vec3(moving.x ? 1.0 / dl.x : 0.0, moving.y ? 1.0 / dl.y : 0.0,
                           moving.z ? 1.0 / dl.z : 0.0);
  const bvec3 up = greaterThan(dl, vec3(0.0));
  vec3 face = mix(ceil(la) - 1.0, floor(la) + 1.0, up);
  const vec3 face_step = mix(vec3(-1.0), vec3(1.0), up);
  float t0 = ta;
  for (int i = 0; i < int(kSliceCellsMaxWalk); ++i) {
    const vec3 tface = mix(vec3(3.0e38), ta + (face - la) * inv_dl, moving);
    float t1 = min(min(tface.x, tface.y), min(tface.z, tb));
    if (i == int(kSliceCellsMaxWalk) - 1) t1 = tb;
    t1 = max(t1, t0);
    const vec3 lm = la + (0.5 * (t0 + t1) - ta) * dl;
    add_piece(acc, any, value_at(clamp(ivec3(floor(lm)), P.patch_lo.xyz, P.patch_hi.xyz), P),
              (t1 - t0) * len);
    face += mix(vec3(0.0), face_step, lessThanEqual(tface, vec3(t1)));
    t0 = t1;
    if (!(t0 < tb)) break;
  }
}

void main() {
  const int plane = v_ids.x;
  const SlicePatch P = SlicePatch(vec4(0.0), vec4(0.0), v_world_lo, v_world_hi, v_own_lo, v_own_hi, v_seg_lo, v_seg_hi,
                                  v_level_inv_dx, v_patch_lo, v_patch_hi, v_grid_lo, v_grid_hi, v_stored_lo,
                                  ivec4(0, 0, 0, v_ids.z));
  const bool ortho = fr.origin.w != 0.0;
  precise vec2 ndc = vec2(2.0 * gl_FragCoord.x / fr.target.x - 1.0, 1.0 - 2.0 * gl_FragCoord.y / fr.target.y);
  precise vec3 offs = ndc.x * fr.right.w * fr.right.xyz + ndc.y * fr.up.w * fr.up.xyz;
  precise vec3 o = ortho ? fr.origin.xyz + offs : fr.origin.xyz;
  precise vec3 dir = ortho ? fr.forward.xyz : fr.forward.xyz + offs;
  precise float g = dot(fr.forward.xyz, dir);
  precise float d0 = dot(o, fr.forward.xyz);
  // Plane and cover fragments (see below) share one code path. llvmpipe (lavapipe) does not branch
  // on an `if`: it runs both sides under a lane mask, so two separate paths cost every fragment
  // both; only a vector whose lanes are all discarded skips the rest. Hence the same tests in the
  // same order on per-lane selected inputs, one ray-box clip, and the cheapest test first. (A loop
  // whose stride differed per lane crashed lavapipe's compiler; this one counts by 1.)
  const bool cover = plane == kSliceCoverPlane;
  if (kSegments == kSliceSegmentsClassic && cover) discard; // the classic slicer has no cover correction
  const int step = P.planes.w;

  // First test. A plane fragment is kept only if the patch owns its point. A cover fragment (of
  // the patch's cover quad, drawn after its planes in the same draw, one per pixel) is kept only
  // where the crossing holds no plane the patch owns: then one sample at the crossing's midpoint
  // stands for all of it, as in the CPU slice integration; crossings with a plane are covered
  // exactly by the plane fragments, so every crossing is counted once. Most cover fragments lie
  // where the crossing is long: the patch's plane nearest its centre's depth is then in it.
  const vec3 mid = 0.5 * (P.world_lo.xyz + P.world_hi.xyz);
  const int kmid = int(round(dot(mid, fr.forward.xyz) / (fr.forward.w * float(step)))) * step;
  const float tk = plane_t(cover ? kmid : plane, d0, g);
  vec3 p;
  const bool in0 = inside(cover ? P.seg_lo.xyz : P.own_lo.xyz, cover ? P.seg_hi.xyz : P.own_hi.xyz, o, dir,
                          tk, p) && (ortho || tk >= 0.0);
  if (in0 == cover) discard;

  // The ray's crossing of the patch [tin, tout): a cover fragment's segment, and a plane
  // fragment's at the patch's first or last plane on the ray.
  float tin = ortho ? -3.0e38 : 0.0;
  float tout = 3.0e38;
  for (int a = 0; a < 3; ++a) {
    if (dir[a] != 0.0) {
      const float t0 = (P.world_lo[a] - o[a]) / dir[a];
      const float t1 = (P.world_hi[a] - o[a]) / dir[a];
      tin = max(tin, min(t0, t1));
      tout = max(min(tout, max(t0, t1)), tin);
    }
  }

  // Candidate planes of the patch's level, each tested for lying in the patch (seg box) on this
  // ray. A plane fragment: its previous and next plane (whether it is the patch's first or last
  // plane on the ray). A cover fragment: the planes kin..kout whose depths bracket [tin, tout]
  // (a crossing longer than a few spacings along forward always holds one, and is discarded);
  // the planes beyond them lie a whole spacing outside the crossing, which no rounding reaches.
  const float dl = fr.forward.w * float(step);
  const float kin = floor((d0 + tin * g) / dl);
  const float kout = ceil((d0 + tout * g) / dl);
  if (cover && (!(tout > tin) || kout - kin > 4.0)) discard;
  const int kfirst = cover ? int(kin) * step : plane - step;
  const int kstride = cover ? step : 2 * step;
  // At most 5, clamped: lanes discarded above still run the loop with their own, possibly long,
  // candidate ranges (llvmpipe runs every instruction after a discard, only masked). No live lane
  // is changed by the clamp: a kept cover fragment has 0 <= kout - kin <= 4.
  const int kcount = cover ? clamp(int(kout - kin), 0, 4) + 1 : (kSegments == kSliceSegmentsClassic ? 0 : 2);
  bool first_owned = false, last_owned = false, any_owned = false;
  vec3 unused;
  for (int j = 0; j < kcount; ++j) {
    const float tc = plane_t(kfirst + j * kstride, d0, g);
    // (tc >= 0 always holds for a plane fragment's next plane: t grows with k and tk >= 0.)
    const bool h = inside(P.seg_lo.xyz, P.seg_hi.xyz, o, dir, tc, unused) && (ortho || tc >= 0.0);
    if (j == 0) first_owned = h;
    last_owned = h;
    any_owned = any_owned || h;
  }
  if (cover && any_owned) discard;
  // Split grids: the piece whose part holds the crossing's midpoint draws a cover sample
  // (half-open: exactly one).
  vec3 pm;
  const bool own_mid = inside(P.own_lo.xyz, P.own_hi.xyz, o, dir, 0.5 * (tin + tout), pm);
  if (cover && !own_mid) discard;

  // The pieces of ray this fragment stands for, each sampled at its midpoint: the segment to the
  // next plane if this patch owns it, else to the patch exit; and where this patch does not own
  // the previous plane, first the piece from the patch entry to this plane (the CPU slice
  // integration's rule; deciding "first" and "last" by the same ownership test makes the pieces
  // of all patches tile the ray also where planes lie exactly on patch faces). A sample at the
  // plane would weight the value at the segment's start by the whole segment, a left Riemann sum:
  // along an axis every plane lies on a cell face, so each piece is one cell and its midpoint the
  // cell's centre, which makes nearest sampling exact there. Classic: the level's plane spacing,
  // sampled at the plane. Cover: the whole crossing, at its midpoint.
  float t_entry = tk, ta = tk, tb = tk;
  float s;
  if (cover) {
    t_entry = ta = tin;
    tb = tout;
  } else if (kSegments != kSliceSegmentsClassic) {
    t_entry = first_owned ? tk : min(tin, tk);
    tb = max(last_owned ? plane_t(plane + step, d0, g) : max(tout, tk), tk);
  }
  const float len = length(dir);
  s = kSegments == kSliceSegmentsClassic && !cover ? float(step) * fr.forward.w : (tb - t_entry) * len;

  if (kMode == kSliceModeCoverage) {
    color = vec4(1.0, s, 0.0, 0.0);
    return;
  }

  // Level index coordinates relative to the patch corner (exact integers), so their precision
  // follows the patch's size, not its distance from the domain corner; dli per unit of t.
  const vec3 l0 = P.seg_lo.xyz / float(P.planes.w);
  const vec3 dli = dir * P.level_inv_dx.xyz;
  vec4 acc = vec4(0.0);
  bool any = false;
  if (kSegments == kSliceSegmentsCells) {
    add_cells(acc, any, P, l0 + ((o + t_entry * dir) - P.world_lo.xyz) * P.level_inv_dx.xyz, dli,
              t_entry, tb, len);
  } else if (kSegments == kSliceSegmentsClassic && !cover) {
    add_piece(acc, any, field_at(P, l0 + (p - P.world_lo.xyz) * P.level_inv_dx.xyz), s);
  } else {
    // One piece, or two for a patch's first plane after its entry (a loop that counts by 1: on
    // llvmpipe a second sample costs only the vectors that hold such a fragment).
    const int pieces = t_entry < ta ? 2 : 1;
    for (int j = 0; j < pieces; ++j) {
      const float a = j == 0 && pieces == 2 ? t_entry : ta;
      const float b = j == 0 && pieces == 2 ? ta : tb;
      if (kSegments == kSliceSegmentsPreintegrated) {
        const vec3 pa = o + a * dir, pb = o + b * dir;
        add_preintegrated(acc, any, field_at(P, l0 + (pa - P.world_lo.xyz) * P.level_inv_dx.xyz),
                          field_at(P, l0 + (pb - P.world_lo.xyz) * P.level_inv_dx.xyz), (b - a) * len);
      } else {
        const vec3 pmid = o + (0.5 * (a + b)) * dir;
        add_piece(acc, any, field_at(P, l0 + (pmid - P.world_lo.xyz) * P.level_inv_dx.xyz), (b - a) * len);
      }
    }
  }
  if (!any) discard;
  color = acc;
}
