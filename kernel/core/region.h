// Ray intervals of the regions that hold a primitive's displaced surface:
// its axis-aligned box (the seed technique) and the tighter triangle prism.
#pragma once
#include "math.h"
#include "primitive.h"

// Slab test; false when the ray misses the box inside [t0, t1].
SDF_DEVICE bool clip_ray_box(Ray ray, float3 lo, float3 hi, SDF_PRIVATE float& t0, SDF_PRIVATE float& t1) {
  float3 inv = make_f3(1.0f / ray.dir.x, 1.0f / ray.dir.y, 1.0f / ray.dir.z);
  float3 ta = (lo - ray.origin) * inv;
  float3 tb = (hi - ray.origin) * inv;
  float3 tn = min(ta, tb), tf = max(ta, tb);
  // NaN from 0 * inf (ray in a slab plane) is dropped by fmaxf / fminf.
  t0 = fmaxf(t0, max_component(tn));
  t1 = fminf(t1, min_component(tf));
  return t0 <= t1;
}

// Clips [t0, t1] to the half-space dot(m, x) <= c (m need not be unit).
SDF_DEVICE bool clip_ray_halfspace(Ray ray, float3 m, float c, SDF_PRIVATE float& t0, SDF_PRIVATE float& t1) {
  float denom = dot(m, ray.dir);
  float dist = c - dot(m, ray.origin);  // >= 0 where the origin is inside
  if (fabsf(denom) < 1e-30f) return dist >= 0.0f;
  float t = dist / denom;
  if (denom > 0.0f) {
    t1 = min_f(t1, t);
  } else {
    t0 = max_f(t0, t);
  }
  return t0 <= t1;
}

// Clips [t0, t1] to the slab lo <= dot(m, x) <= hi; one division for both planes.
SDF_DEVICE bool clip_ray_slab(Ray ray, float3 m, float lo, float hi, SDF_PRIVATE float& t0, SDF_PRIVATE float& t1) {
  float denom = dot(m, ray.dir), at = dot(m, ray.origin);
  if (fabsf(denom) < 1e-30f) return at >= lo && at <= hi && t0 <= t1;
  float inv = 1.0f / denom;
  float ta = (lo - at) * inv, tb = (hi - at) * inv;
  t0 = max_f(t0, min_f(ta, tb));
  t1 = min_f(t1, max_f(ta, tb));
  return t0 <= t1;
}

// Every point within distance rho of triangle (a, b, c) lies in the prism
// bounded by the triangle's plane offset by +-rho and its three edge planes
// pushed out by rho: the Minkowski sum of the triangle and a ball is convex
// and each of those planes supports it. So clipping to the prism never
// loses a zero of F_i when rho >= r + sup(-h).
SDF_DEVICE bool clip_ray_triangle_prism(Ray ray, float3 a, float3 b, float3 c, float rho,
                                        SDF_PRIVATE float& t0, SDF_PRIVATE float& t1) {
  float3 n = cross(b - a, c - a);
  float nlen = length(n);
  if (!(nlen > 0.0f)) return true;  // degenerate: keep the box interval
  n = n * (1.0f / nlen);
  float na = dot(n, a);
  if (!clip_ray_halfspace(ray, n, na + rho, t0, t1)) return false;
  if (!clip_ray_halfspace(ray, -n, -na + rho, t0, t1)) return false;
  float3 verts[3] = {a, b, c};
  for (int e = 0; e < 3; ++e) {
    float3 p = verts[e], q = verts[(e + 1) % 3];
    float3 m = normalize(cross(q - p, n));  // outward for a counter-clockwise triangle about n
    if (!clip_ray_halfspace(ray, m, dot(m, p) + rho, t0, t1)) return false;
  }
  return true;
}
