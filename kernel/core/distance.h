// Distance estimators DE_i of one primitive, each sized from its triangle:
// the triangle itself (unsigned, exact), or a sphere or an axis-aligned cube
// centred at its centroid (signed, exact). All three are exact Euclidean
// distances (signed for the sphere and box) to a closed set, hence
// 1-Lipschitz: |DE(p) - DE(q)| <= |p - q|. The marcher's L = 1 + Lip(h) rests
// on that.
//
// Every function is robust for degenerate input (coincident or collinear
// vertices): divisions are guarded, so finite input gives finite output.
#pragma once
#include "math.h"

enum DistanceKind { SDF_DE_TRIANGLE = 0, SDF_DE_SPHERE = 1, SDF_DE_BOX = 2, SDF_DE_COUNT = 3 };

SDF_DEVICE float de_sign(float x) { return x > 0.0f ? 1.0f : (x < 0.0f ? -1.0f : 0.0f); }

// Squared distance from p to the segment [a, a + e], given pa = p - a. A zero
// length segment is its start point.
SDF_DEVICE float segment_dist2(float3 pa, float3 e) {
  float ee = dot(e, e);
  float t = ee > 0.0f ? clamp(dot(e, pa) / ee, 0.0f, 1.0f) : 0.0f;
  return dot2(e * t - pa);
}

// True where the triangle's normal is trustworthy: twice the area exceeds
// 1e-6 of |ab| |ac| (the angle at a is above ~1e-6 rad). Slivers thinner than
// that are measured as their three edges, off by at most half their width.
SDF_DEVICE bool triangle_has_plane(float3 ab, float3 ac, float nn) {
  return nn > (1.0e-6f * dot2(ab)) * (1.0e-6f * dot2(ac)) && nn > 0.0f;
}

// --- triangle --------------------------------------------------------------------

// The plane normal ab x ac with its component along the longest edge removed.
// The cross product of two nearly parallel edges has a direction error of
// about eps / sin(angle) in every direction; a tilt along the long axis moves
// the plane distance by that times the length (1e-3 of it on a 1:1e4 cap
// sliver), while a roll about the long axis moves it by at most that times the
// sliver's width, i.e. by about eps * length. Re-orthogonalising keeps only
// the roll.
SDF_DEVICE float3 triangle_plane_normal(float3 ab, float3 ac, float3 bc) {
  float3 n = cross(ab, ac);
  float3 e = ab;
  if (dot2(ac) > dot2(e)) e = ac;
  if (dot2(bc) > dot2(e)) e = bc;
  float ee = dot2(e);
  return ee > 0.0f ? n - e * (dot(n, e) / ee) : n;
}

// Exact unsigned distance to the triangle abc (after Inigo Quilez's udTriangle):
// inside the prism over the triangle (p on the inner side of all three edge
// planes) it is the distance to the plane, elsewhere the nearest edge.
SDF_DEVICE float ud_triangle(float3 p, float3 a, float3 b, float3 c) {
  float3 ba = b - a, pa = p - a;
  float3 cb = c - b, pb = p - b;
  float3 ac = a - c, pc = p - c;
  float3 nor = triangle_plane_normal(ba, ac, cb);
  float nn = dot(nor, nor);
  if (triangle_has_plane(ba, ac, nn)) {
    float inside = de_sign(dot(cross(ba, nor), pa)) + de_sign(dot(cross(cb, nor), pb)) +
                   de_sign(dot(cross(ac, nor), pc));
    if (inside >= 2.0f) {
      float np = dot(nor, pa);
      return sqrtf(np * np / nn);
    }
  }
  return sqrtf(fminf(fminf(segment_dist2(pa, ba), segment_dist2(pb, cb)), segment_dist2(pc, ac)));
}

// Whether ud_triangle measures this triangle by its plane at all (slivers
// are measured by their edges only).
SDF_DEVICE bool triangle_is_planar(float3 a, float3 b, float3 c) {
  float3 ba = b - a, cb = c - b, ac = a - c;
  float3 nor = triangle_plane_normal(ba, ac, cb);
  return triangle_has_plane(ba, ac, dot(nor, nor));
}

struct TriangleClosest {
  float3 point;      // closest point of the triangle to p
  float wa, wb, wc;  // its barycentric weights (>= 0, sum 1): point = wa a + wb b + wc c
  float distance;    // |p - point|
};

// Closest point of the segment from a to b: weight t of b, the point and
// the distance measured from a (more accurate than from the weighted sum).
SDF_DEVICE TriangleClosest segment_closest(float3 p, float3 a, float3 b) {
  float3 e = b - a, pa = p - a;
  float ee = dot(e, e);
  float t = ee > 0.0f ? clamp(dot(e, pa) / ee, 0.0f, 1.0f) : 0.0f;
  TriangleClosest r;
  r.point = a + e * t;
  r.wa = 1.0f - t;
  r.wb = t;
  r.wc = 0.0f;
  r.distance = length(pa - e * t);
  return r;
}

// The nearest point of the three edges: exact for a degenerate triangle, and
// the answer wherever the projection onto the plane leaves the triangle.
SDF_DEVICE TriangleClosest triangle_closest_on_edges(float3 p, float3 a, float3 b, float3 c) {
  TriangleClosest r = segment_closest(p, a, b);
  TriangleClosest s = segment_closest(p, b, c);
  if (s.distance < r.distance) {
    r = s;
    r.wc = s.wb;  // weights (0, 1 - t, t)
    r.wb = s.wa;
    r.wa = 0.0f;
  }
  s = segment_closest(p, c, a);
  if (s.distance < r.distance) {
    r = s;
    r.wa = s.wb;  // weights (t, 0, 1 - t)
    r.wc = s.wa;
    r.wb = 0.0f;
  }
  return r;
}

// Closest point by region tests: project p onto the plane and take the
// barycentric weights of the projection from signed sub-areas,
//   v = ((p - a) x ac) . n / |n|^2,  w = (ab x (p - a)) . n / |n|^2,  n = ab x ac
// (the component of p - a along n drops out of both), n from
// triangle_plane_normal. All three weights >= 0: the face region, the
// projection is the answer. Otherwise the closest point
// is on the boundary, and the nearest of the three segments is exact.
// Ericson's formulation (Real-Time Collision Detection 5.1.5) classifies with
// differences of products of dot products, which cancel to sin^2 of the
// smallest angle: on a 1:200 sliver it put the point 3x too far away. The
// sub-area weights err by about eps / sin instead. A triangle without a
// trustworthy plane is its three edges.
SDF_DEVICE TriangleClosest triangle_closest_point(float3 p, float3 a, float3 b, float3 c) {
  float3 ab = b - a, ac = c - a, ap = p - a;
  float3 n = triangle_plane_normal(ab, ac, c - b);
  float nn = dot(n, n);
  if (!triangle_has_plane(ab, ac, nn)) return triangle_closest_on_edges(p, a, b, c);
  float v = dot(cross(ap, ac), n) / nn;
  float w = dot(cross(ab, ap), n) / nn;
  float u = 1.0f - v - w;
  if (!(u >= 0.0f && v >= 0.0f && w >= 0.0f)) return triangle_closest_on_edges(p, a, b, c);
  // Face region: the point is the projection (accurate even where the
  // weights are not, on slivers), the weights serve interpolation only.
  TriangleClosest r;
  float3 nu = n / sqrtf(nn);
  float h = dot(nu, ap);
  r.point = p - nu * h;
  r.wa = u;
  r.wb = v;
  r.wc = w;
  r.distance = fabsf(h);
  return r;
}

// v / |v| computed after scaling by the largest component, so that tiny
// (denormal-range) vectors still give a unit result; +z for the zero vector.
SDF_DEVICE float3 de_unit(float3 v) {
  float m = max_component(abs(v));
  if (!(m > 0.0f)) return make_f3(0.0f, 0.0f, 1.0f);
  return normalize(v / m);
}

// A unit normal of the triangle's plane oriented towards p; for a degenerate
// triangle some unit vector perpendicular to its longest edge (any is a valid
// subgradient of the distance at a point of the triangle).
SDF_DEVICE float3 triangle_normal_towards(float3 p, float3 a, float3 b, float3 c) {
  float3 ab = b - a, ac = c - a;
  float3 n = cross(ab, ac);
  if (!triangle_has_plane(ab, ac, dot2(n))) {
    float3 e = ab, bc = c - b;
    if (dot2(ac) > dot2(e)) e = ac;
    if (dot2(bc) > dot2(e)) e = bc;
    e = de_unit(e);
    float3 axis = fabsf(e.x) <= fabsf(e.y) && fabsf(e.x) <= fabsf(e.z) ? make_f3(1.0f, 0.0f, 0.0f)
                  : fabsf(e.y) <= fabsf(e.z)                           ? make_f3(0.0f, 1.0f, 0.0f)
                                                                       : make_f3(0.0f, 0.0f, 1.0f);
    n = cross(e, axis);
  }
  n = de_unit(n);
  return dot(n, p - a) < 0.0f ? -n : n;
}

// --- sphere and cube sized from the triangle -----------------------------------------

// Centroid m and size R = half the mean centroid-to-vertex distance. For an
// equilateral triangle that is its inradius (the circumradius is twice it):
// the sphere fills the triangle's middle without reaching far past its edges,
// so neighbouring primitives of a mesh overlap only a little.
SDF_DEVICE void triangle_sphere(float3 a, float3 b, float3 c, SDF_PRIVATE float3& m, SDF_PRIVATE float& R) {
  m = (a + b + c) * (1.0f / 3.0f);
  R = (length(a - m) + length(b - m) + length(c - m)) * (1.0f / 6.0f);
}

// Signed distance to the ball |p - m| <= R: exact, 1-Lipschitz.
SDF_DEVICE float sd_sphere(float3 p, float3 m, float R) { return length(p - m) - R; }

// Signed distance to the cube |p - m|_inf <= R: exact (distance to the box
// outside, minus the distance to its surface inside), 1-Lipschitz.
SDF_DEVICE float sd_cube(float3 p, float3 m, float R) {
  float3 q = abs(p - m) - make_f3(R);
  return length(max(q, make_f3(0.0f))) + fminf(max_component(q), 0.0f);
}

// --- dispatch ----------------------------------------------------------------------

SDF_DEVICE float de_eval(int kind, float3 a, float3 b, float3 c, float3 p) {
  if (kind == SDF_DE_SPHERE || kind == SDF_DE_BOX) {
    float3 m;
    float R;
    triangle_sphere(a, b, c, m, R);
    return kind == SDF_DE_SPHERE ? sd_sphere(p, m, R) : sd_cube(p, m, R);
  }
  return ud_triangle(p, a, b, c);
}

// DE with its unit gradient. Where the gradient does not exist (on the
// triangle, at the sphere centre, on the cube's medial planes) a unit
// subgradient is returned: the face normal towards p, +z, the dominant axis.
// The triangle distance's gradient at p from p's closest point t of it.
SDF_DEVICE float3 de_triangle_grad(float3 p, float3 a, float3 b, float3 c, const SDF_PRIVATE TriangleClosest& t) {
  // Within ~8 ulps of the coordinates (or below 1e-18, where |d|^2 leaves the
  // normal float range) the direction of d is rounding noise: the face normal
  // is the better subgradient there.
  float noise = fmaxf(1.0e-6f * max_component(abs(p)), 1.0e-18f);
  return t.distance > noise ? de_unit(p - t.point) : triangle_normal_towards(p, a, b, c);
}

SDF_DEVICE float de_eval_grad(int kind, float3 a, float3 b, float3 c, float3 p, SDF_PRIVATE float3& grad) {
  if (kind == SDF_DE_SPHERE || kind == SDF_DE_BOX) {
    float3 m;
    float R;
    triangle_sphere(a, b, c, m, R);
    float3 d = p - m;
    if (kind == SDF_DE_SPHERE) {
      float l = length(d);
      grad = l > 1.0e-18f ? d / l : make_f3(0.0f, 0.0f, 1.0f);
      return l - R;
    }
    float3 q = abs(d) - make_f3(R);
    float3 qo = max(q, make_f3(0.0f));
    float lout = length(qo);
    if (lout > 1.0e-18f) {
      grad = make_f3(qo.x * de_sign(d.x), qo.y * de_sign(d.y), qo.z * de_sign(d.z)) / lout;
      return lout;
    }
    // Inside (or on) the cube: the nearest face is the axis of the largest q.
    float qm = max_component(q);
    if (q.x >= q.y && q.x >= q.z)
      grad = make_f3(d.x < 0.0f ? -1.0f : 1.0f, 0.0f, 0.0f);
    else if (q.y >= q.z)
      grad = make_f3(0.0f, d.y < 0.0f ? -1.0f : 1.0f, 0.0f);
    else
      grad = make_f3(0.0f, 0.0f, d.z < 0.0f ? -1.0f : 1.0f);
    return fminf(qm, 0.0f);
  }
  TriangleClosest t = triangle_closest_point(p, a, b, c);
  grad = de_triangle_grad(p, a, b, c, t);
  return t.distance;
}

// Axis-aligned box of the set where DE <= 0: the triangle, or the ball / cube.
SDF_DEVICE void de_base_bounds(int kind, float3 a, float3 b, float3 c, SDF_PRIVATE float3& lo,
                               SDF_PRIVATE float3& hi) {
  if (kind == SDF_DE_SPHERE || kind == SDF_DE_BOX) {
    float3 m;
    float R;
    triangle_sphere(a, b, c, m, R);
    lo = m - make_f3(R);
    hi = m + make_f3(R);
    return;
  }
  lo = min(min(a, b), c);
  hi = max(max(a, b), c);
}
