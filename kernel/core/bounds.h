// Bounding boxes of displaced primitives: the axis-aligned box that goes into
// the BVH for primitive i must hold every zero of F_i(p) = DE_i(p) - r + h(p),
// or the ray never calls the intersection where the surface is.
//
// Proof (loose box). If F_i(p) <= 0 then DE_i(p) <= r - h(p) <= r + H. Every
// DE here is the exact (signed) distance to a closed set S_i (the triangle,
// the ball or the cube), and for a point outside S_i the distance to S_i is at
// least its distance to any box B holding S_i. So a point farther than g = r + H
// from B (in any axis: its distance to B is then > g) has DE_i > g, F_i > 0.
// The box B grown by g in every axis therefore holds the whole zero set.
//
// Float rounding: DE and h are evaluated in float, with absolute errors of a
// few ulps of the coordinates' magnitude (at |p| ~ 1e3 an ulp is 6e-5; the
// test measures DE within 1.2e-7 of edge + |p|). The box is grown by a
// further SDF_BOUNDS_REL_EPS times the largest coordinate magnitude (about 80
// ulps), which dominates those errors; without it the test finds F = 0 just
// outside the box.
//
// Proof (tight box, primitive_bounds_tight). Let B0 be the loose box, which
// holds every zero. Over B0, h >= hmin (displacement_range, conservative), so a
// zero p satisfies DE_i(p) <= r - h(p) <= r - hmin <= r + H, and the same
// argument with g = r - hmin gives a box B1 inside B0 holding every zero.
// Repeating it with the range over B1 is valid again, since the zeros lie in
// B1. It gains most where the range of h over the box is one-sided (sinxyz on
// a small triangle near its zero planes, low-frequency noise), never loses.
#pragma once
#include "distance.h"
#include "primitive.h"
#include "shell_params.h"

// Relative growth for the float rounding of DE and h (see above).
#define SDF_BOUNDS_REL_EPS 1.0e-5f

// Grows [lo, hi] by g >= 0 plus the rounding margin.
SDF_DEVICE void bounds_grow(float g, SDF_PRIVATE float3& lo, SDF_PRIVATE float3& hi) {
  g = fmaxf(g, 0.0f);
  float mag = fmaxf(max_component(abs(lo)), max_component(abs(hi))) + g;
  float e = g + mag * SDF_BOUNDS_REL_EPS + 1.0e-30f;
  lo = lo - make_f3(e);
  hi = hi + make_f3(e);
}

// Loose box from the triangle's vertices: base box grown by r + H.
SDF_DEVICE void triangle_displaced_bounds(int de_kind, float3 a, float3 b, float3 c,
                                          const SDF_PRIVATE DisplacementParams& d, SDF_PRIVATE float3& lo,
                                          SDF_PRIVATE float3& hi) {
  de_base_bounds(de_kind, a, b, c, lo, hi);
  bounds_grow(make_shell_params(d).reach, lo, hi);
}

// Tight box: the loose box, then `iterations` refinements with the range of h
// over the current box (iterations = 0 gives the loose box).
SDF_DEVICE void triangle_displaced_bounds_tight(int de_kind, float3 a, float3 b, float3 c,
                                                const SDF_PRIVATE DisplacementParams& d, int iterations,
                                                SDF_PRIVATE float3& lo, SDF_PRIVATE float3& hi) {
  triangle_displaced_bounds(de_kind, a, b, c, d, lo, hi);
  float r = make_shell_params(d).offset;
  for (int it = 0; it < iterations; ++it) {
    float hmin, hmax;
    displacement_range(d, lo, hi, hmin, hmax);
    float3 blo, bhi;
    de_base_bounds(de_kind, a, b, c, blo, bhi);
    bounds_grow(r - hmin, blo, bhi);
    // Each box holds every zero; their intersection does too.
    lo = max(lo, blo);
    hi = min(hi, bhi);
  }
}

SDF_DEVICE void primitive_bounds(int de_kind, const SDF_GLOBAL PackedPrimitive& prim,
                                 const SDF_PRIVATE DisplacementParams& d, SDF_PRIVATE float3& lo,
                                 SDF_PRIVATE float3& hi) {
  triangle_displaced_bounds(de_kind, prim_v0(prim), prim_v1(prim), prim_v2(prim), d, lo, hi);
}

// Tighter per-primitive box (two refinements); costs two range evaluations.
SDF_DEVICE void primitive_bounds_tight(int de_kind, const SDF_GLOBAL PackedPrimitive& prim,
                                       const SDF_PRIVATE DisplacementParams& d, SDF_PRIVATE float3& lo,
                                       SDF_PRIVATE float3& hi) {
  triangle_displaced_bounds_tight(de_kind, prim_v0(prim), prim_v1(prim), prim_v2(prim), d, 2, lo, hi);
}
