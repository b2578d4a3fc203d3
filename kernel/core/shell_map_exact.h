// The shell map without tetrahedra. A point of a prism's shell is
// x = P(w) + d N(w): P and N the base triangle's vertices and vertex normals,
// both linear in the weights w. This is the definition (surface_prism.h);
// the tetrahedra's affine maps are exact only at their corners, off inside
// by up to about (T / 4) |N_a - N_c| sideways in a shell T thick. That moves
// the point the height is read at, and tilts normals by |grad d| times it
// (4.9 deg mean against a vertex-displaced reference at 1.2 % amplitude).
//
// So the search brackets a root in the affine map (straight lines in texture
// space: simple, certified bounds), and the root is then moved to the exact
// surface: the ray distance and base point by Newton on ray(t) = P(w) +
// height(w) N(w), from the affine guess. Normals and base points at a hit
// are the exact map's too: (w, d) from the hit point by Newton on the map
// (bilinear in w and d: two or three steps).
#pragma once
#include "surface_prism.h"

// The base triangle in a b c order, relative to c: x = c + e_a w_a + e_b w_b
// + d (n_c + dn_a w_a + dn_b w_b), w_c = 1 - w_a - w_b.
struct ShellFrame {
  float3 c, e_a, e_b;
  float3 n_c, dn_a, dn_b;
};

SDF_DEVICE float3 prism_vertex_normal(const SDF_GLOBAL SurfacePrism& pr, const SDF_GLOBAL PackedPrimitive& prim,
                                      int k) {
  if (!prim_has_normals(prim)) return prim_face_normal(prim);
  uint32_t enc[3] = {prim.n0, prim.n1, prim.n2};
  return decode_octahedral(enc[prism_prim_vertex(pr, k)]);
}

SDF_DEVICE ShellFrame make_shell_frame(const SDF_GLOBAL SurfacePrism& pr, const SDF_GLOBAL PackedPrimitive& prim) {
  ShellFrame f;
  f.c = prism_base_vertex(pr, prim, 2);
  f.e_a = prism_base_vertex(pr, prim, 0) - f.c;
  f.e_b = prism_base_vertex(pr, prim, 1) - f.c;
  f.n_c = prism_vertex_normal(pr, prim, 2);
  f.dn_a = prism_vertex_normal(pr, prim, 0) - f.n_c;
  f.dn_b = prism_vertex_normal(pr, prim, 1) - f.n_c;
  return f;
}

// A point in shell coordinates with the map's partial derivatives there:
// j_a = dx/dw_a and j_b = dx/dw_b at fixed d, n = dx/dd = N(w).
struct ShellPoint {
  float wa, wb, d;
  float3 j_a, j_b, n;
};

SDF_DEVICE void shell_derivatives(const SDF_PRIVATE ShellFrame& f, SDF_PRIVATE ShellPoint& q) {
  q.j_a = f.e_a + f.dn_a * q.d;
  q.j_b = f.e_b + f.dn_b * q.d;
  q.n = f.n_c + f.dn_a * q.wa + f.dn_b * q.wb;
}

// x less the map's point at q (q's derivatives current).
SDF_DEVICE float3 shell_residual(const SDF_PRIVATE ShellFrame& f, const SDF_PRIVATE ShellPoint& q, float3 x) {
  return (x - f.c) - (f.e_a * q.wa + f.e_b * q.wb + q.n * q.d);
}

// [a b c] v = r by Cramer's rule. False: singular (a degenerate frame).
SDF_DEVICE bool solve_columns(float3 a, float3 b, float3 c, float3 r, SDF_PRIVATE float3& v) {
  float3 bc = cross(b, c);
  float det = dot(a, bc);
  float scale = length(a) * length(b) * length(c);
  if (!(fabsf(det) > 1e-6f * scale)) return false;
  float inv = 1.0f / det;
  v = make_f3(dot(r, bc) * inv, dot(a, cross(r, c)) * inv, dot(a, cross(b, r)) * inv);
  return true;
}

// Inverts the map at x by Newton from the guess in q. False: no convergence
// (q is left at the last iterate).
SDF_DEVICE bool invert_shell_map(const SDF_PRIVATE ShellFrame& f, float3 x, SDF_PRIVATE ShellPoint& q) {
  float size = max_f(max_component(abs(f.e_a)), max_component(abs(f.e_b)));
  for (int it = 0; it < 6; ++it) {
    shell_derivatives(f, q);
    float3 step;
    if (!solve_columns(q.j_a, q.j_b, q.n, shell_residual(f, q, x), step)) return false;
    q.wa += step.x;
    q.wb += step.y;
    q.d += step.z;
    if (!(fabsf(q.wa) < 1e6f && fabsf(q.wb) < 1e6f)) return false;  // NaN or runaway
    if (fabsf(step.x) + fabsf(step.y) < 1e-6f && fabsf(step.z) < 1e-6f * size) {
      shell_derivatives(f, q);
      return true;
    }
  }
  shell_derivatives(f, q);
  return false;
}

// The exact shell point at x, starting from the tetrahedra's affine coords
// (w_a, w_b, w_c, s). False: the affine coords are all there is.
SDF_DEVICE bool exact_shell_point(const SDF_PRIVATE SurfaceShell& sh, const SDF_PRIVATE ShellFrame& f,
                                  float3 x, float4 affine, SDF_PRIVATE ShellPoint& q) {
  q.wa = affine.x;
  q.wb = affine.y;
  q.d = sh.layer_lo + affine.w * (sh.layer_hi - sh.layer_lo);
  return invert_shell_map(f, x, q);
}

// The height and its slopes by w_a and w_b (w_c = 1 - w_a - w_b) at q.
SDF_DEVICE float shell_point_height(const SDF_PRIVATE SurfaceShell& sh, const SDF_GLOBAL SurfacePrism& pr,
                                    const SDF_GLOBAL PackedPrimitive& prim, const SDF_PRIVATE ShellPoint& q,
                                    SDF_PRIVATE float& h_a, SDF_PRIVATE float& h_b) {
  float dd_dw[3];
  float h = prism_height(sh, pr, prim, q.wa, q.wb, 1.0f - q.wa - q.wb, dd_dw);
  h_a = dd_dw[0] - dd_dw[2];
  h_b = dd_dw[1] - dd_dw[2];
  return h;
}

// How far (ray distance) the exact root may lie from the affine one: the
// triangle's size plus the shell's thickness.
SDF_DEVICE float exact_root_reach(const SDF_PRIVATE SurfaceShell& sh, const SDF_PRIVATE ShellFrame& f, Ray ray) {
  float size = max_f(max_component(abs(f.e_a)), max_component(abs(f.e_b)));
  return (size + (sh.layer_hi - sh.layer_lo)) / max_f(length(ray.dir), 1e-30f);
}

// Moves a root t found in the affine map (coords `affine` there) to the
// exact surface: Newton on ray(t) = X(w) = P(w) + height(w) N(w) in (w_a,
// w_b, t), the surface's tangents X_a = e_a + height dn_a + h_a N (and b)
// and -dir the columns. False: it did not converge within exact_root_reach
// of t; t is then left as it was. True: wa, wb are the base weights there.
SDF_DEVICE bool refine_to_exact_surface(const SDF_PRIVATE SurfaceShell& sh, const SDF_GLOBAL SurfacePrism& pr,
                                        const SDF_GLOBAL PackedPrimitive& prim, Ray ray, float4 affine,
                                        float precision, SDF_PRIVATE float& t, SDF_PRIVATE float& wa,
                                        SDF_PRIVATE float& wb) {
  ShellFrame f = make_shell_frame(pr, prim);
  float reach = exact_root_reach(sh, f, ray);
  ShellPoint q;
  q.wa = affine.x;
  q.wb = affine.y;
  float t_new = t;
  for (int it = 0; it < 8; ++it) {
    float h_a, h_b;
    q.d = 0.0f;
    q.d = shell_point_height(sh, pr, prim, q, h_a, h_b);
    shell_derivatives(f, q);
    float3 x_a = q.j_a + q.n * h_a, x_b = q.j_b + q.n * h_b;
    float3 miss = ray_at(ray, t_new) - f.c - (f.e_a * q.wa + f.e_b * q.wb + q.n * q.d);
    float3 step;
    if (!solve_columns(x_a, x_b, -ray.dir, miss, step)) return false;
    q.wa += step.x;
    q.wb += step.y;
    t_new += step.z;
    if (!(fabsf(t_new - t) <= reach)) return false;  // NaN too
    if (fabsf(step.z) <= precision) {
      t = t_new;
      wa = q.wa;
      wb = q.wb;
      return true;
    }
  }
  return false;
}

// The exact surface's normal at q (on the surface, d = height): the cross
// product of X_a = j_a + h_a n and X_b = j_b + h_b n, X(w) = P + height N,
// turned to larger layers (grad g . N = 1 > 0).
SDF_DEVICE float3 exact_surface_normal(const SDF_PRIVATE ShellPoint& q, float h_a, float h_b) {
  float3 n = cross(q.j_a + q.n * h_a, q.j_b + q.n * h_b);
  if (!(dot(n, n) > 1e-30f)) return make_f3(0.0f);
  n = normalize(n);
  return dot(n, q.n) >= 0.0f ? n : -n;
}
