// One primitive's field F_i = DE_i - r + h restricted to one ray, prepared
// once per intersection call so that a march step costs little:
//   * h by value only (displacement_eval);
//   * inside the piece's core, the ray interval where the owner triangle's
//     closest point is known to lie on one feature (its face, one edge or one
//     vertex: shell_piece.h), DE_i is the distance to that feature, which is
//     a few flops instead of the whole triangle distance;
//   * there the feature distance also has tight bounds on its slope along
//     the ray, [slope_lo, slope_hi] inside [-1, 1], so the safe step is
//     F / (Lip(h) - slope_lo) rather than F / (1 + Lip(h)): a ray that leaves
//     a face faster than h can rise never needs a second step there.
// Outside the core (and for the sphere and box estimators) nothing changes.
#pragma once
#include "field.h"

#define SDF_FEATURE_NONE 0
#define SDF_FEATURE_FACE 1    // DE = dot(axis, p) - w on the piece's side of the plane
#define SDF_FEATURE_EDGE 2    // DE = distance to the line through point with unit direction axis
#define SDF_FEATURE_VERTEX 3  // DE = |p - point|

struct RayField {
  int de_kind;
  const SDF_GLOBAL PackedPrimitive* prim;
  DisplacementParams d;
  int feature;
  float3 point, axis;
  float w;
  float core_t0, core_t1;    // empty when core_t0 > core_t1
  float slope_lo, slope_hi;  // bounds of d DE / dt inside the core
  // FACE: the owner's three edge planes (outward, pushed out by edge_margin),
  // so that the distance outside the core needs no full triangle distance.
  const SDF_GLOBAL float4* edge_planes;
  float edge_margin;
  // A face piece with an open edge (shell_piece.h): edge_planes[open_edge]
  // is the wedge's far plane there, open_plane the edge's own (-1: none).
  int open_edge;
  float4 open_plane;
  const SDF_GLOBAL OctaveTable* octaves;  // null: computed per evaluation
};

// The whole-primitive field: no core.
SDF_DEVICE RayField make_ray_field(int de_kind, const SDF_GLOBAL PackedPrimitive* prim,
                                   const SDF_PRIVATE DisplacementParams& d) {
  RayField rf;
  rf.de_kind = de_kind;
  rf.prim = prim;
  rf.d = d;
  rf.feature = SDF_FEATURE_NONE;
  rf.point = make_f3(0.0f);
  rf.axis = make_f3(0.0f);
  rf.w = 0.0f;
  rf.core_t0 = 1.0f;
  rf.core_t1 = 0.0f;
  rf.slope_lo = -1.0f;
  rf.slope_hi = 1.0f;
  rf.edge_planes = 0;
  rf.edge_margin = 0.0f;
  rf.open_edge = -1;
  rf.open_plane = make_f4(0.0f, 0.0f, 0.0f, 0.0f);
  rf.octaves = 0;
  return rf;
}

SDF_DEVICE bool ray_field_in_core(const SDF_PRIVATE RayField& rf, float t) {
  return t >= rf.core_t0 && t <= rf.core_t1;
}

// A face piece's owner distance anywhere: the plane's inside the prism over
// the triangle, else the nearest edge among those p lies beyond (the closest
// point of a triangle is on such an edge).
SDF_DEVICE float face_piece_distance(const SDF_PRIVATE RayField& rf, float3 p) {
  const SDF_GLOBAL PackedPrimitive& prim = *rf.prim;
  float3 v[3] = {prim_v0(prim), prim_v1(prim), prim_v2(prim)};
  float best2 = SDF_FLT_MAX;
  for (int j = 0; j < 3; ++j) {
    float4 pl = j == rf.open_edge ? rf.open_plane : rf.edge_planes[j];
    if (dot(make_f3(pl.x, pl.y, pl.z), p) > pl.w - rf.edge_margin)
      best2 = min_f(best2, segment_dist2(p - v[j], v[(j + 1) % 3] - v[j]));
  }
  return best2 < SDF_FLT_MAX ? sqrtf(best2) : fabsf(dot(rf.axis, p) - rf.w);
}

// F at t, and h there; inside the core also slope = d DE / dt there. The
// feature distance is convex along the ray (linear for a face), so no later
// point of the core has a smaller slope and no earlier one a larger. On the
// edge line or at the vertex itself (no derivative) the smallest slope stands in.
SDF_DEVICE float ray_field_eval_slope(const SDF_PRIVATE RayField& rf, Ray ray, float t, SDF_PRIVATE float& slope,
                                      SDF_PRIVATE float& h) {
  float3 p = ray_at(ray, t);
  float de;
  slope = rf.slope_lo;
  if (rf.feature != SDF_FEATURE_NONE && ray_field_in_core(rf, t)) {
    if (rf.feature == SDF_FEATURE_FACE) {
      de = dot(rf.axis, p) - rf.w;
    } else {
      float3 q = p - rf.point;
      if (rf.feature == SDF_FEATURE_EDGE) q = q - rf.axis * dot(q, rf.axis);
      de = length(q);
      if (de > 0.0f) slope = clamp(dot(q, ray.dir) / de, rf.slope_lo, rf.slope_hi);
    }
  } else if (rf.feature == SDF_FEATURE_FACE) {
    de = face_piece_distance(rf, p);
  } else {
    const SDF_GLOBAL PackedPrimitive& prim = *rf.prim;
    de = de_eval(rf.de_kind, prim_v0(prim), prim_v1(prim), prim_v2(prim), p);
  }
  h = displacement_eval_with(rf.d, rf.octaves, p);
  return de - rf.d.offset + h;
}

SDF_DEVICE float ray_field_eval(const SDF_PRIVATE RayField& rf, Ray ray, float t) {
  float slope, h;
  return ray_field_eval_slope(rf, ray, t, slope, h);
}

// Safe step lengths at t for |F| = a, forward and backward along the ray:
// no zero of F lies closer. The rate bound is lip + 1 everywhere; in the
// core it is lip minus the feature's slope in the direction F moves away
// from zero (no bound needed where that rate is <= 0: F cannot reach zero
// before the core ends). Outside the solid (s = +1) F falls towards zero as
// DE falls, and the slope at t bounds the slopes ahead from below and those
// behind from above (convexity); inside (s = -1) the static bounds serve.
struct StepRates {
  float s, lip_h;
  float inv_full;             // 1 / (1 + Lip(h))
  float fwd_core, back_core;  // rates in the core for s = -1 (may be <= 0)
};

// step_rate: MarchSettings::step_rate, 1 + Lip(h). lip_h is taken back from
// it (not from ShellParams::lip_h) so that every rate of the march follows
// the one constant the settings carry.
SDF_DEVICE StepRates make_step_rates(const SDF_PRIVATE RayField& rf, float s, float step_rate) {
  StepRates r;
  r.s = s;
  r.lip_h = step_rate - 1.0f;
  r.inv_full = 1.0f / step_rate;
  r.fwd_core = r.lip_h + rf.slope_hi;
  r.back_core = r.lip_h - rf.slope_lo;
  return r;
}

SDF_DEVICE float safe_radius(float a, float inv_full, float core_rate, float core_room, bool in_core) {
  float full = a * inv_full;
  if (!in_core) return full;
  float core = core_rate > 0.0f ? a / core_rate : SDF_FLT_MAX;
  return max_f(min_f(core, core_room), full);
}

// slope: d DE / dt at t (ray_field_eval_slope).
SDF_DEVICE float forward_radius(const SDF_PRIVATE RayField& rf, const SDF_PRIVATE StepRates& r, float t, float a,
                                float slope) {
  float rate = r.s > 0.0f ? r.lip_h - slope : r.fwd_core;
  return safe_radius(a, r.inv_full, rate, rf.core_t1 - t, ray_field_in_core(rf, t));
}

SDF_DEVICE float backward_radius(const SDF_PRIVATE RayField& rf, const SDF_PRIVATE StepRates& r, float t, float a,
                                 float slope) {
  float rate = r.s > 0.0f ? r.lip_h + slope : r.back_core;
  return safe_radius(a, r.inv_full, rate, t - rf.core_t0, ray_field_in_core(rf, t));
}
