// The one intersection routine every backend's custom-primitive callback
// calls: clip the ray to the primitive's region, then march its field (or
// use the closed form where the field is a plain triangle).
#pragma once
#include "bounds.h"
#include "marcher.h"
#include "region.h"
#include "shell_params.h"

#define SDF_STRATEGY_FAST 0       // prism-clipped, over-relaxed, closed forms
#define SDF_STRATEGY_REFERENCE 1  // the seed technique: march the whole box interval

struct IntersectParams {
  int de_kind;
  int strategy;
  DisplacementParams disp;
  MarchSettings march;
};

// Moller-Trumbore; the hit t in (tmin, tmax) or -1.
SDF_DEVICE float intersect_triangle(Ray ray, float3 a, float3 b, float3 c) {
  float3 e1 = b - a, e2 = c - a;
  float3 pv = cross(ray.dir, e2);
  float det = dot(e1, pv);
  if (fabsf(det) < 1e-30f) return -1.0f;
  float inv = 1.0f / det;
  float3 tv = ray.origin - a;
  float u = dot(tv, pv) * inv;
  if (u < 0.0f || u > 1.0f) return -1.0f;
  float3 qv = cross(tv, e1);
  float v = dot(ray.dir, qv) * inv;
  if (v < 0.0f || u + v > 1.0f) return -1.0f;
  float t = dot(e2, qv) * inv;
  return (t > ray.tmin && t < ray.tmax) ? t : -1.0f;
}

// True where F_i is the plain unsigned triangle distance: its zero set is
// the triangle itself, touched but never crossed, so it needs the closed form.
SDF_DEVICE bool field_is_bare_triangle(const SDF_PRIVATE IntersectParams& ip) {
  ShellParams shell = make_shell_params(ip.disp);
  return ip.de_kind == SDF_DE_TRIANGLE && shell.offset == 0.0f && shell.bound == 0.0f;
}

// First surface point of primitive prim on ray within (ray.tmin, ray.tmax).
SDF_DEVICE MarchResult intersect_displaced_primitive(const SDF_PRIVATE IntersectParams& ip,
                                                     const SDF_GLOBAL PackedPrimitive& prim, Ray ray) {
  MarchResult miss = march_miss(ray.tmax);
  float3 a = prim_v0(prim), b = prim_v1(prim), c = prim_v2(prim);
  if (field_is_bare_triangle(ip)) {
    float t = intersect_triangle(ray, a, b, c);
    if (t < 0.0f) return miss;
    miss.hit = true;
    miss.t = t;
    return miss;
  }
  float3 lo, hi;
  primitive_bounds(ip.de_kind, prim, ip.disp, lo, hi);
  float t0 = ray.tmin, t1 = ray.tmax;
  if (!clip_ray_box(ray, lo, hi, t0, t1)) return miss;
  MarchSettings ms = ip.march;
  if (ip.strategy == SDF_STRATEGY_FAST) {
    if (ip.de_kind == SDF_DE_TRIANGLE) {
      float rho = make_shell_params(ip.disp).reach + ms.abs_eps;
      if (!clip_ray_triangle_prism(ray, a, b, c, rho, t0, t1)) return miss;
    }
  } else {
    ms.relax = 1.0f;
  }
  MarchResult r = march_primitive(ip.de_kind, prim, ip.disp, ray, t0, t1, ms);
  if (r.hit && !(r.t > ray.tmin && r.t < ray.tmax)) r.hit = false;
  return r;
}

// Geometric normal at a hit: the field gradient, or the face normal for the
// bare triangle; grad_h and closest as field_normal's (0 for the bare triangle).
SDF_DEVICE float3 displaced_hit_normal(const SDF_PRIVATE IntersectParams& ip,
                                       const SDF_GLOBAL PackedPrimitive& prim, float3 p,
                                       const SDF_PRIVATE TriangleClosest& closest, SDF_PRIVATE float3& grad_h) {
  grad_h = make_f3(0.0f);
  if (field_is_bare_triangle(ip)) return prim_face_normal(prim);
  return field_normal(ip.de_kind, prim, ip.disp, p, closest, grad_h);
}
