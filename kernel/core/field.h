// The displaced field of one primitive, F_i(p) = DE_i(p) - r + h(p), and the
// normals derived from it. The surface is the first zero of min_i F_i.
#pragma once
#include "displacement.h"
#include "distance.h"
#include "primitive.h"

SDF_DEVICE float field_eval(int de_kind, const SDF_GLOBAL PackedPrimitive& prim,
                            const SDF_PRIVATE DisplacementParams& d, float3 p) {
  float de = de_eval(de_kind, prim_v0(prim), prim_v1(prim), prim_v2(prim), p);
  return de - d.offset + displacement_eval(d, p);
}

// p's closest point of the prim's triangle.
SDF_DEVICE TriangleClosest prim_closest_point(const SDF_GLOBAL PackedPrimitive& prim, float3 p) {
  return triangle_closest_point(p, prim_v0(prim), prim_v1(prim), prim_v2(prim));
}

// Geometric normal at a surface point: the field's gradient. Where it
// vanishes (r = 0 and h = 0 on the triangle itself) the face normal serves.
// grad_h: the displacement's part of it, which the shading normal needs too
// (evaluating it twice was an eighth of an fbm render). closest: p's
// closest point of the prim's triangle (triangle_closest_point), which the
// hit's base point and shading normal take too: found once.
SDF_DEVICE float3 field_normal(int de_kind, const SDF_GLOBAL PackedPrimitive& prim,
                               const SDF_PRIVATE DisplacementParams& d, float3 p,
                               const SDF_PRIVATE TriangleClosest& closest, SDF_PRIVATE float3& grad_h) {
  float3 g_de;
  if (de_kind == SDF_DE_TRIANGLE)
    g_de = de_triangle_grad(p, prim_v0(prim), prim_v1(prim), prim_v2(prim), closest);
  else
    de_eval_grad(de_kind, prim_v0(prim), prim_v1(prim), prim_v2(prim), p, g_de);
  displacement_eval_grad(d, p, grad_h);
  float3 g = g_de + grad_h;
  float len2 = dot(g, g);
  if (!(len2 > 1e-12f)) return prim_face_normal(prim);
  return g * (1.0f / sqrtf(len2));
}

// Smooth shading: the interpolated vertex normal at the closest point of the
// base triangle stands in for grad DE, then the displacement gradient tilts
// it, so low-poly meshes do not look faceted while the displacement shows.
// grad_h: grad h at p, from field_normal; c: p's closest point of the
// triangle, as there.
SDF_DEVICE float3 field_shading_normal(int de_kind, const SDF_GLOBAL PackedPrimitive& prim, float3 p,
                                       const SDF_PRIVATE TriangleClosest& c, float3 geometric_normal,
                                       float3 grad_h) {
  if (de_kind != SDF_DE_TRIANGLE || !prim_has_normals(prim)) return geometric_normal;
  float3 n = decode_octahedral(prim.n0) * c.wa + decode_octahedral(prim.n1) * c.wb +
             decode_octahedral(prim.n2) * c.wc;
  float len2 = dot(n, n);
  if (!(len2 > 1e-12f)) return geometric_normal;
  n = n * (1.0f / sqrtf(len2));
  // Which side of the shell: the side grad DE points to.
  float3 side = p - c.point;
  float side_dot = dot(side, n);
  if (side_dot == 0.0f) side_dot = dot(geometric_normal, n);
  if (side_dot < 0.0f) n = -n;
  float3 ns = normalize(n + grad_h);
  // Keep the shading normal on the geometric normal's side.
  return dot(ns, geometric_normal) > 0.0f ? ns : geometric_normal;
}
