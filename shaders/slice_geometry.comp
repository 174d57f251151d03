#version 450
// Slice polygons on the GPU (issue 4): one invocation per polygon slot. Slot j < count of a patch
// cuts the patch's enlarged box with its j-th plane counted from the back, so each patch's planes
// come out back to front. The polygon (3 to 6 corners, sorted by angle around their centroid),
// clipped to the widened view frustum (up to 11 corners), is written as its corners and the
// indices of one triangle strip over them, padded with primitive restarts (see
// kSliceIndicesPerPlane in shared.h). Slot j = count writes the patch's
// cover quad (see kSliceCoverSlots in shared.h) in the same format. Exact shared edges do not
// depend on this geometry: it only has to cover the patch, slice.frag decides ownership.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x = kSliceGeomLocalSize) in;
layout(std430, binding = kSliceGeomPatchBinding) readonly buffer Patches { SlicePatch patches[]; };
layout(std430, binding = kSliceGeomVertexBinding) writeonly buffer Vertices { vec4 vertices[]; };
layout(std430, binding = kSliceGeomDrawBinding) writeonly buffer Draws { uint draws[]; };
layout(std430, binding = kSliceGeomIndexBinding) writeonly buffer Indices { uint indices[]; };
layout(std430, binding = kSliceGeomFrameBinding) readonly buffer FrameBuf { SliceFrame fr; };
layout(push_constant) uniform Push { SliceGeometryPush pc; };

// The smallest-area rectangle around points p[0..7] whose sides are parallel to a line through
// two of them (the minimum-area enclosing rectangle of a convex polygon has a side along one of
// its edges, and every hull edge joins two of the points). Returns corners in order.
void min_area_rect(vec2 p[8], out vec2 r[4]) {
  float best = 3.0e38;
  for (int a = 0; a < 8; ++a) {
    for (int b = a + 1; b < 8; ++b) {
      const vec2 e = p[b] - p[a];
      const float len = length(e);
      if (!(len > 0.0)) continue;
      const vec2 u = e / len, w = vec2(-u.y, u.x);
      vec2 lo = vec2(3.0e38), hi = vec2(-3.0e38);
      for (int i = 0; i < 8; ++i) {
        const vec2 q = vec2(dot(p[i], u), dot(p[i], w));
        lo = min(lo, q);
        hi = max(hi, q);
      }
      const float area = (hi.x - lo.x) * (hi.y - lo.y);
      if (area < best) {
        best = area;
        r[0] = lo.x * u + lo.y * w;
        r[1] = hi.x * u + lo.y * w;
        r[2] = hi.x * u + hi.y * w;
        r[3] = lo.x * u + hi.y * w;
      }
    }
  }
  if (best == 3.0e38) { // all points equal
    r[0] = p[0]; r[1] = p[0]; r[2] = p[0]; r[3] = p[0];
  }
}

void main() {
  // One invocation per polygon slot (x, then y beyond maxComputeWorkGroupCount[0]); its patch is
  // the last one whose first slot is not after it (patches hold consecutive slot ranges).
  const uint slot = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * kSliceGeomLocalSize;
  if (slot >= pc.slot_count || pc.patch_count == 0u) return;
  uint lo = 0u, hi = pc.patch_count - 1u;
  while (lo < hi) {
    const uint mid = (lo + hi + 1u) / 2u;
    if (uint(patches[mid].planes.z) <= slot) lo = mid;
    else hi = mid - 1u;
  }
  const uint pi = lo;
  const SlicePatch P = patches[pi];
  const uint count = uint(P.planes.y);
  const uint j = slot - uint(P.planes.z);
  const uint total = count + kSliceCoverSlots;
  if (j == 0u) { // VkDrawIndexedIndirectCommand: all the patch's slots
    const uint d = pi * kSliceDrawWords;
    draws[d] = total * kSliceIndicesPerPlane;
    draws[d + 1u] = 1u;
    draws[d + 2u] = uint(P.planes.z) * kSliceIndicesPerPlane;
    draws[d + 3u] = uint(P.planes.z) * kSliceCornersPerPlane; // vertexOffset: the patch's first corner
    draws[d + 4u] = pi % pc.group;
  }

  vec3 pts[11];
  int n = 0;
  int K;
  if (j == count) {
    // The cover quad: the smallest bounding rectangle, in a plane orthogonal to forward at the
    // box's far depth, of the box corners projected onto it from the eye (along forward for
    // ortho); 2.5 % fewer fragments of a bubble frame than the rectangle along an arbitrary
    // basis (a hull fan saved as many fragments but cost as much in its extra edges). With
    // a corner near or behind the eye the projection is unbounded: then a rectangle far larger
    // than the frustum, which the clipping below cuts to it.
    K = kSliceCoverPlane;
    const vec3 f = pc.forward.xyz;
    const vec3 helper = abs(f.x) < 0.6 ? vec3(1, 0, 0) : vec3(0, 1, 0);
    const vec3 e1 = normalize(cross(f, helper));
    const vec3 e2 = cross(f, e1);
    const bool ortho = pc.eye.w != 0.0;
    const vec3 eye = pc.eye.xyz;
    float dmin = 3.0e38, dmax = -3.0e38;
    vec3 c[8];
    for (int i = 0; i < 8; ++i) {
      c[i] = vec3((i & 1) != 0 ? P.geom_hi.x : P.geom_lo.x, (i & 2) != 0 ? P.geom_hi.y : P.geom_lo.y,
                  (i & 4) != 0 ? P.geom_hi.z : P.geom_lo.z);
      const float dc = dot(c[i] - eye, f);
      dmin = min(dmin, dc);
      dmax = max(dmax, dc);
    }
    if (ortho || dmax > 0.0) {
      const float D = dmax;
      const vec3 base = eye + D * f;
      vec2 r[4];
      if (ortho || dmin > 0.05 * dmax) {
        vec2 xy[8];
        for (int i = 0; i < 8; ++i) {
          const vec3 q = ortho ? c[i] - eye : (c[i] - eye) * (D / dot(c[i] - eye, f));
          xy[i] = vec2(dot(q, e1), dot(q, e2));
        }
        min_area_rect(xy, r);
      } else {
        const float h = 1.0e4 * D;
        r[0] = vec2(-h, -h); r[1] = vec2(h, -h); r[2] = vec2(h, h); r[3] = vec2(-h, h);
      }
      for (int i = 0; i < 4; ++i) pts[i] = base + r[i].x * e1 + r[i].y * e2;
      n = 4;
    }
  } else {
  K = P.planes.x + int(count - 1u - j) * P.planes.w;
  const vec3 f = pc.forward.xyz;
  const float d = float(K) * pc.forward.w;
  // Any orthonormal basis of the plane orders the corners.
  const vec3 helper = abs(f.x) < 0.6 ? vec3(1, 0, 0) : vec3(0, 1, 0);
  const vec3 e1 = normalize(cross(f, helper));
  const vec3 e2 = cross(f, e1);
  vec3 c[8];
  float dist[8];
  for (int i = 0; i < 8; ++i) {
    c[i] = vec3((i & 1) != 0 ? P.geom_hi.x : P.geom_lo.x, (i & 2) != 0 ? P.geom_hi.y : P.geom_lo.y,
                (i & 4) != 0 ? P.geom_hi.z : P.geom_lo.z);
    dist[i] = dot(c[i], f) - d;
  }
  for (int a = 0; a < 8; ++a) {
    for (int bit = 1; bit < 8; bit <<= 1) {
      if ((a & bit) != 0) continue;
      const int b = a | bit;
      if ((dist[a] < 0.0) != (dist[b] < 0.0) && n < 6) {
        const float t = dist[a] / (dist[a] - dist[b]);
        pts[n++] = mix(c[a], c[b], t);
      }
    }
  }
  vec3 centre = vec3(0.0);
  for (int i = 0; i < n; ++i) centre += pts[i];
  centre /= float(max(n, 1));
  float ang[6];
  for (int i = 0; i < n; ++i) {
    const vec3 q = pts[i] - centre;
    ang[i] = atan(dot(q, e2), dot(q, e1));
  }
  for (int i = 1; i < n; ++i) { // insertion sort by angle
    for (int m = i; m > 0 && ang[m - 1] > ang[m]; --m) {
      const float ta = ang[m]; ang[m] = ang[m - 1]; ang[m - 1] = ta;
      const vec3 tp = pts[m]; pts[m] = pts[m - 1]; pts[m - 1] = tp;
    }
  }
  }
  // Sutherland-Hodgman against the frustum planes, those the polygon crosses (most polygons
  // lie inside all of them: then nothing changes and nothing is copied).
  for (uint ci = 0u; ci < pc.clip_count && n >= 3; ++ci) {
    const vec4 pl = pc.clip[ci];
    bool crosses = false;
    for (int i = 0; i < n; ++i) crosses = crosses || dot(pts[i], pl.xyz) + pl.w < 0.0;
    if (!crosses) continue;
    vec3 outp[11];
    int m = 0;
    for (int i = 0; i < n; ++i) {
      const vec3 a = pts[i];
      const vec3 b = pts[(i + 1) % n];
      const float da = dot(a, pl.xyz) + pl.w;
      const float db = dot(b, pl.xyz) + pl.w;
      if (da >= 0.0 && m < 11) outp[m++] = a;
      if ((da >= 0.0) != (db >= 0.0) && m < 11) outp[m++] = mix(a, b, da / (da - db));
    }
    n = m;
    for (int i = 0; i < n; ++i) pts[i] = outp[i];
  }
  // A polygon whose projection holds no pixel centre makes no fragment (the rasterizer samples
  // pixel centres only; its vertices snap by at most 1/512 pixel, far inside the slack): it is
  // written degenerate, so its corner is shaded once and no triangle is set up. On deep
  // hierarchies most slices of fine patches are such sub-pixel polygons.
  if (n >= 3 && fr.fine_inv_dx.w != 0.0) {
    const bool ortho = fr.origin.w != 0.0;
    vec2 bmin = vec2(3.0e38), bmax = vec2(-3.0e38);
    for (int i = 0; i < n; ++i) {
      const vec3 q = pts[i] - fr.origin.xyz;
      const float z = ortho ? 1.0 : dot(q, fr.forward.xyz); // > 0: clipped to the near plane
      const vec2 ndc = vec2(dot(q, fr.right.xyz) / (z * fr.right.w), dot(q, fr.up.xyz) / (z * fr.up.w));
      const vec2 px = vec2((ndc.x + 1.0) * 0.5 * fr.target.x, (1.0 - ndc.y) * 0.5 * fr.target.y);
      bmin = min(bmin, px);
      bmax = max(bmax, px);
    }
    const float slack = 0.01;
    const vec2 first_centre = max(ceil(bmin - slack - 0.5), vec2(0.0));
    const vec2 last_centre = min(floor(bmax + slack - 0.5), fr.target.xy - 1.0);
    if (any(greaterThan(first_centre, last_centre))) n = 0;
  }
  // Indices count from the patch's first corner (the draw's vertexOffset), so they stay far below
  // the 2^24 - 1 every device takes without fullDrawIndexUint32.
  const uint vbase = slot * kSliceCornersPerPlane;
  const uint ibase = slot * kSliceIndicesPerPlane;
  const uint first = j * kSliceCornersPerPlane;
  if (n < 3) n = 0; // nothing to draw: every index restarts, no corner is referenced
  for (int i = 0; i < n; ++i) vertices[vbase + uint(i)] = vec4(pts[i], float(K));
  // Zigzag across the convex polygon: corners 0, 1, n-1, 2, n-2, ...; each strip triangle lies
  // inside it and together they tile it (the pixels are the fan's: one polygon never overlaps
  // itself, and ties on its diagonals go to exactly one triangle either way).
  for (int k = 0; k < int(kSliceIndicesPerPlane); ++k) {
    const int corner = k == 0 ? 0 : ((k & 1) != 0 ? (k + 1) / 2 : n - k / 2);
    indices[ibase + uint(k)] = k < n ? first + uint(corner) : kSliceRestartIndex;
  }
}
