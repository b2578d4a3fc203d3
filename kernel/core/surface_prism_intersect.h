// Ray against one surface prism (surface_prism.h): the first root of
// g = layer displacement - height along the ray, tetrahedron by tetrahedron,
// and the normals at a hit.
#pragma once
#include "lanes.h"
#include "shell_map_exact.h"
#include "surface_hit.h"

#define SDF_SURFACE_STACK 48
#define SDF_SURFACE_MAX_VISITS 4096

// The ray inside one tetrahedron: coords(l) = base + (l - l0) slope, coords
// being (w_a, w_b, w_c, s), for l in [l0, l1]. Anchored at the entry point:
// betas taken from the ray's origin are differences of large terms (a thin
// shell's rows are long), which cost the texture coordinates 1e-4 texel.
struct PrismSegment {
  float4 base, slope;
  float l0, l1;
};

SDF_DEVICE float4 segment_coords(const SDF_PRIVATE PrismSegment& seg, float l) {
  float dl = l - seg.l0;
  return make_f4(seg.base.x + dl * seg.slope.x, seg.base.y + dl * seg.slope.y, seg.base.z + dl * seg.slope.z,
                 seg.base.w + dl * seg.slope.w);
}

SDF_DEVICE float shell_layer(const SDF_PRIVATE SurfaceShell& sh, float s) {
  return sh.layer_lo + s * (sh.layer_hi - sh.layer_lo);
}

// Where a ray meets a prism's frame: the ray distance of its point nearest
// a0 and that point less a0. Coordinates are taken there, not at the ray's
// origin: g_s is long in a thin shell, and g_s . (origin - a0) would lose
// the layer to float round-off. a0 is shared by the three tetrahedra.
struct PrismAnchor {
  float t;
  float3 r;
};

SDF_DEVICE PrismAnchor make_prism_anchor(const SDF_GLOBAL SurfacePrism& pr, Ray ray) {
  PrismAnchor an;
  float3 a0 = make_f3(pr.a0[0], pr.a0[1], pr.a0[2]);
  an.t = dot(a0 - ray.origin, ray.dir);
  an.r = ray_at(ray, an.t) - a0;
  return an;
}

// The ray's intervals in the prism's three tetrahedra at once, lane k for
// tetrahedron k (lane 3 repeats 2, unused): most prism calls miss every
// tetrahedron, and one at a time, with a branch per face, they were 570
// instructions a call. Each lane does what clipping its tetrahedron alone
// would (clip_linear_lanes on each of tet_betas' weights, in order): the
// same intervals, the images pixel for pixel.
struct PrismTetSpans {
  lanes_f t0, t1;      // inside the tetrahedron (grown by the slack) and its layers; empty: t0 > t1
  lanes_f da, db, ds;  // slopes of w_a, w_b and s along the ray
};

// Narrows [t0, t1] lane-wise to where b0 + (l - anchor) b1 >= lo, that
// interval grown by `grow` along the ray; a lane with b1 = 0 is inside
// everywhere or nowhere. Empty: t0 > t1 (or NaN).
SDF_DEVICE void clip_linear_lanes(lanes_f b0, lanes_f b1, lanes_f lo, float grow, float anchor,
                                  SDF_PRIVATE lanes_f& t0, SDF_PRIVATE lanes_f& t1) {
  const lanes_f big = lanes_splat(SDF_FLT_MAX), zero = lanes_splat(0.0f);
  // A face the ray runs along: inside everywhere or nowhere.
  lanes_i parallel = lanes_less(lanes_abs(b1), lanes_splat(1e-30f));
  lanes_f l = lanes_splat(anchor) + (lo - b0) / lanes_select(parallel, lanes_splat(1.0f), b1);
  lanes_i enters = lanes_greater(b1, zero);
  t0 = lanes_max(t0, lanes_select(parallel, lanes_select(lanes_less(b0, lo), big, -big),
                                  lanes_select(enters, l - grow, -big)));
  t1 = lanes_min(t1, lanes_select(parallel, big, lanes_select(enters, big, l + grow)));
}

// Clips the ray to each tetrahedron, grown by `slack` (world units, along
// the ray) so that neighbours overlap by a hair instead of leaving float
// gaps, and to the prism's layers [d_lo, d_hi].
SDF_DEVICE PrismTetSpans prism_tet_spans(const SDF_PRIVATE SurfaceShell& sh,
                                         const SDF_GLOBAL SurfacePrism& pr, Ray ray, PrismAnchor an,
                                         float slack, bool thin_shell) {
  // The gradients as lanes: g[i] holds component i of g_a, g_b, g_s (xyz) of each tetrahedron.
  lanes_f g[9];
  for (int i = 0; i < 9; ++i)
    for (int k = 0; k < 4; ++k) g[i][k] = pr.grad[k < 3 ? k : 2][i];
  const lanes_f ra = g[0] * an.r.x + g[1] * an.r.y + g[2] * an.r.z;
  const lanes_f rb = g[3] * an.r.x + g[4] * an.r.y + g[5] * an.r.z;
  const lanes_f rs = g[6] * an.r.x + g[7] * an.r.y + g[8] * an.r.z;
  PrismTetSpans sp;
  sp.da = g[0] * ray.dir.x + g[1] * ray.dir.y + g[2] * ray.dir.z;
  sp.db = g[3] * ray.dir.x + g[4] * ray.dir.y + g[5] * ray.dir.z;
  sp.ds = g[6] * ray.dir.x + g[7] * ray.dir.y + g[8] * ray.dir.z;
  const lanes_f big = lanes_splat(SDF_FLT_MAX), zero = lanes_splat(0.0f), one = lanes_splat(1.0f);
  // A flat tetrahedron (g_s = 0) holds nothing.
  const lanes_i valid = lanes_greater(g[6] * g[6] + g[7] * g[7] + g[8] * g[8], zero);
  sp.t0 = lanes_select(valid, lanes_splat(ray.tmin), big);
  sp.t1 = lanes_splat(ray.tmax);
  // coords (w_a, w_b, w_c, s) at the anchor, and their slopes.
  const lanes_f wa = one + ra, wb = rb, wc = -(ra + rb), ws = rs;
  const lanes_f sa = sp.da, sb = sp.db, sc = -(sp.da + sp.db), ss = sp.ds;
  // In a shell not much thicker than the slack, the faces that bound one
  // base weight through s (w_c - s and s, say) are slivers, and a slack
  // along the ray reaches far past them: the prism would spill onto its
  // neighbours (by slack / thickness of the triangle). That weight (w_c, w_b,
  // w_a for tetrahedra 0, 1, 2) is then clipped on its own first, `slack`
  // world units past the triangle's edge (|g|_1 >= |g|_2: a little more).
  lanes_i lane0 = lanes_less(zero, zero), lane1 = lane0;  // masks of lanes 0 and 1
  lane0[0] = -1;
  lane1[1] = -1;
  if (thin_shell) {
    const lanes_f gx = lanes_select(lane0, -(g[0] + g[3]), lanes_select(lane1, g[3], g[0]));
    const lanes_f gy = lanes_select(lane0, -(g[1] + g[4]), lanes_select(lane1, g[4], g[1]));
    const lanes_f gz = lanes_select(lane0, -(g[2] + g[5]), lanes_select(lane1, g[5], g[2]));
    const lanes_f l1 = lanes_abs(gx) + lanes_abs(gy) + lanes_abs(gz);
    clip_linear_lanes(lanes_select(lane0, wc, lanes_select(lane1, wb, wa)),
                      lanes_select(lane0, sc, lanes_select(lane1, sb, sa)), -slack * l1, 0.0f, an.t, sp.t0,
                      sp.t1);
  }
  // The corners' barycentric weights (tet_betas), at the anchor and as
  // slopes: (a0 b0 c0 c1): w_a, w_b, w_c - s, s; (a0 b0 b1 c1): w_a,
  // w_b + w_c - s, s - w_c, w_c; (a0 a1 b1 c1): 1 - s, s - w_b - w_c, w_b, w_c.
  clip_linear_lanes(lanes_select(lane0 | lane1, wa, one - ws), lanes_select(lane0 | lane1, sa, zero - ss),
                    zero, slack, an.t, sp.t0, sp.t1);
  clip_linear_lanes(lanes_select(lane0, wb, lanes_select(lane1, wb + wc - ws, ws - wb - wc)),
                    lanes_select(lane0, sb, lanes_select(lane1, sb + sc - ss, ss - sb - sc)), zero, slack,
                    an.t, sp.t0, sp.t1);
  clip_linear_lanes(lanes_select(lane0, wc - ws, lanes_select(lane1, ws - wc, wb)),
                    lanes_select(lane0, sc - ss, lanes_select(lane1, ss - sc, sb)), zero, slack, an.t, sp.t0,
                    sp.t1);
  clip_linear_lanes(lanes_select(lane0, ws, wc), lanes_select(lane0, ss, sc), zero, slack, an.t, sp.t0,
                    sp.t1);
  // The prism's own layers: s in [s(d_lo), s(d_hi)].
  float span = sh.layer_hi - sh.layer_lo;
  float s_lo = (pr.d_lo - sh.layer_lo) / span, s_hi = (pr.d_hi - sh.layer_lo) / span;
  // (The upper bound as -s >= -s_hi: the same crossing, (s_hi - s) / slope.)
  clip_linear_lanes(ws, ss, lanes_splat(s_lo), slack, an.t, sp.t0, sp.t1);
  clip_linear_lanes(-ws, -ss, lanes_splat(-s_hi), slack, an.t, sp.t0, sp.t1);
  return sp;
}

// Tetrahedron tet's segment, its interval cut at t1. False: empty.
SDF_DEVICE bool prism_segment(const SDF_GLOBAL SurfacePrism& pr, const SDF_PRIVATE PrismTetSpans& sp, int tet,
                              Ray ray, float t1, SDF_PRIVATE PrismSegment& seg) {
  seg.l0 = sp.t0[tet];
  seg.l1 = min_f(sp.t1[tet], t1);
  if (!(seg.l0 <= seg.l1)) return false;
  float da = sp.da[tet], db = sp.db[tet];
  seg.slope = make_f4(da, db, -(da + db), sp.ds[tet]);
  seg.base = tet_point_coords(make_tet_frame(pr, tet), ray_at(ray, seg.l0));
  return true;
}

// Texel coordinates of the map at segment coords c.
SDF_DEVICE float2 segment_texel(const SDF_PRIVATE SurfaceShell& sh, const SDF_GLOBAL KernelHeightMap& m,
                                float4 c) {
  float2 uv = prism_uv(sh, c.x, c.y, c.z);
  return map_texel_coords(m, uv);
}

// Range of d over the part of a segment between texel coordinates xa and xb.
SDF_DEVICE void segment_map_range(const SDF_PRIVATE SurfaceShell& sh, const SDF_GLOBAL KernelHeightMap& m, float2 xa,
                                  float2 xb, SDF_PRIVATE float& lo, SDF_PRIVATE float& hi) {
  float h_lo, h_hi;
  height_range(sh.texels, sh.minmax, m, min_f(xa.x, xb.x), max_f(xa.x, xb.x), min_f(xa.y, xb.y), max_f(xa.y, xb.y),
               2, h_lo, h_hi);
  displacement_range(m, h_lo, h_hi, lo, hi);
}

// Range of the procedural d over the part of the segment between coords ca
// and cb: the operator's range over their points' box.
SDF_DEVICE void segment_procedural_range(const SDF_PRIVATE SurfaceShell& sh, const SDF_GLOBAL SurfacePrism& pr,
                                         const SDF_GLOBAL PackedPrimitive& prim, float4 ca, float4 cb,
                                         SDF_PRIVATE float& lo, SDF_PRIVATE float& hi) {
  float3 a = prism_base_vertex(pr, prim, 0), b = prism_base_vertex(pr, prim, 1), c = prism_base_vertex(pr, prim, 2);
  float3 pa = a * ca.x + b * ca.y + c * ca.z, pb = a * cb.x + b * cb.y + c * cb.z;
  DisplacementParams op = sh.op;
  displacement_range_with(op, sh.octaves, min(pa, pb), max(pa, pb), lo, hi);
}

// g = layer - height at segment coords c.
SDF_DEVICE float segment_g(const SDF_PRIVATE SurfaceShell& sh, const SDF_GLOBAL SurfacePrism& pr,
                           const SDF_GLOBAL PackedPrimitive& prim, float4 c) {
  float unused[3];
  return shell_layer(sh, c.w) - prism_height(sh, pr, prim, c.x, c.y, c.z, unused);
}

// Smallest root in [0, 1] of c0 + c1 x + c2 x^2, or -1. Roots up to 1e-5
// outside count, clamped: a root on a cell border is the float neighbour of
// both cells' ends and must not fall between them.
SDF_DEVICE float first_quadratic_root(float c0, float c1, float c2) {
  const float lo_end = -1e-5f, hi_end = 1.0f + 1e-5f;
  float mag = fabsf(c0) + fabsf(c1);
  if (fabsf(c2) <= 1e-7f * mag) {
    if (c1 != 0.0f) {
      float x = -c0 / c1;
      if (x >= lo_end && x <= hi_end) return clamp(x, 0.0f, 1.0f);
    } else if (c0 == 0.0f) {
      return 0.0f;
    }
    return -1.0f;
  }
  float disc = c1 * c1 - 4.0f * c2 * c0;
  if (disc < 0.0f) return -1.0f;
  float q = -0.5f * (c1 + (c1 >= 0.0f ? sqrtf(disc) : -sqrtf(disc)));
  float r1 = q / c2, r2 = q != 0.0f ? c0 / q : r1;
  float lo = min_f(r1, r2), hi = max_f(r1, r2);
  if (lo >= lo_end && lo <= hi_end) return clamp(lo, 0.0f, 1.0f);
  if (hi >= lo_end && hi <= hi_end) return clamp(hi, 0.0f, 1.0f);
  return -1.0f;
}

// Inside one bilinear cell of the map: g between texel coordinates xa and xb
// (layers ta and tb) is a quadratic in the fraction x of the way. Its first
// root x in [0, 1], or -1.
SDF_DEVICE float cell_root_fraction(const SDF_PRIVATE SurfaceShell& sh, const SDF_GLOBAL KernelHeightMap& m, float2 xa,
                                    float2 xb, float ta, float tb) {
  float ci = floorf(0.5f * (xa.x + xb.x)), cj = floorf(0.5f * (xa.y + xb.y));
  HeightCell c = height_cell(sh.texels, m, int32_t(ci), int32_t(cj));
  // The bilinear height lies between the cell's corners: a layer range
  // apart from theirs has no root (most cells a walk visits), and needs no
  // quadratic. The slack covers end points a float off the cell (texel
  // coordinates up to the map's width) and the root window's 1e-5.
  float d_lo, d_hi;
  displacement_range(m, min_f(min_f(c.h00, c.h10), min_f(c.h01, c.h11)),
                     max_f(max_f(c.h00, c.h10), max_f(c.h01, c.h11)), d_lo, d_hi);
  const float slack = 1e-6f * (fabsf(sh.layer_lo) + fabsf(sh.layer_hi)) + 1e-3f * (d_hi - d_lo) +
                      1e-4f * fabsf(tb - ta);
  if (max_f(ta, tb) < d_lo - slack || min_f(ta, tb) > d_hi + slack) return -1.0f;
  float p = xa.x - ci, q = xb.x - xa.x, r = xa.y - cj, s = xb.y - xa.y;
  float A = c.h10 - c.h00, B = c.h01 - c.h00, C = c.h00 - c.h10 - c.h01 + c.h11;
  float k0 = c.h00 + A * p + B * r + C * p * r - m.midlevel, k1 = A * q + B * s + C * (p * s + q * r), k2 = C * q * s;
  return first_quadratic_root(ta - m.scale * k0, (tb - ta) - m.scale * k1, -m.scale * k2);
}

// The same on the segment's [la, lb]: its first root there, or -1.
SDF_DEVICE float cell_root(const SDF_PRIVATE SurfaceShell& sh, const SDF_GLOBAL SurfacePrism& pr,
                           const SDF_PRIVATE PrismSegment& seg, float la, float lb) {
  const SDF_GLOBAL KernelHeightMap& m = sh.maps[pr.map];
  float4 ca = segment_coords(seg, la), cb = segment_coords(seg, lb);
  float x = cell_root_fraction(sh, m, segment_texel(sh, m, ca), segment_texel(sh, m, cb),
                               shell_layer(sh, ca.w), shell_layer(sh, cb.w));
  return x < 0.0f ? -1.0f : la + x * (lb - la);
}

// The first root on [la, lb] where the sub-segment crosses few cells: the
// cells in order along it (split where x or y crosses an integer), each
// solved as its quadratic. -1: none; -2: more than SDF_SURFACE_WALK_CELLS
// cells (the caller halves it instead).
#define SDF_SURFACE_WALK_CELLS 8
SDF_DEVICE float walk_cells_root(const SDF_PRIVATE SurfaceShell& sh, const SDF_GLOBAL SurfacePrism& pr, float la,
                                 float lb, float2 xa, float2 xb, float ta, float tb) {
  float ia = floorf(xa.x), ib = floorf(xb.x), ja = floorf(xa.y), jb = floorf(xb.y);
  int nx = int(fabsf(ib - ia)), ny = int(fabsf(jb - ja));
  if (nx + ny + 1 > SDF_SURFACE_WALK_CELLS) return -2.0f;
  // Fractions of [la, lb] where a cell border is crossed, sorted.
  float cut[SDF_SURFACE_WALK_CELLS + 1];
  int n = 0;
  for (int k = 1; k <= nx; ++k) {
    float border = xb.x > xa.x ? ia + float(k) : ia - float(k - 1);
    cut[n++] = (border - xa.x) / (xb.x - xa.x);
  }
  for (int k = 1; k <= ny; ++k) {
    float border = xb.y > xa.y ? ja + float(k) : ja - float(k - 1);
    cut[n++] = (border - xa.y) / (xb.y - xa.y);
  }
  for (int i = 1; i < n; ++i)
    for (int j = i; j > 0 && cut[j] < cut[j - 1]; --j) {
      float tmp = cut[j];
      cut[j] = cut[j - 1];
      cut[j - 1] = tmp;
    }
  cut[n++] = 1.0f;
  // Texel coordinates and layers are affine along the segment: each cell's
  // ends are interpolated, not mapped anew.
  const SDF_GLOBAL KernelHeightMap& m = sh.maps[pr.map];
  float f0 = 0.0f;
  for (int i = 0; i < n; ++i) {
    float f1 = clamp(cut[i], f0, 1.0f);
    if (f1 > f0 || i == n - 1) {
      float2 x0 = xa + (xb - xa) * f0, x1 = xa + (xb - xa) * f1;
      float x = cell_root_fraction(sh, m, x0, x1, ta + f0 * (tb - ta), ta + f1 * (tb - ta));
      if (x >= 0.0f) return la + (f0 + x * (f1 - f0)) * (lb - la);
    }
    f0 = f1;
  }
  return -1.0f;
}

// First root of g on the segment within [seg.l0, min(seg.l1, tmax)]: a depth-
// first search, near half first, pruning sub-segments whose layer range and
// height range are apart. tol: the world length below which a procedural
// sub-segment is resolved by the sign of g at its ends. evals: bound tests.
SDF_DEVICE float segment_first_root(const SDF_PRIVATE SurfaceShell& sh, const SDF_GLOBAL SurfacePrism& pr,
                                    const SDF_GLOBAL PackedPrimitive& prim, const SDF_PRIVATE PrismSegment& seg,
                                    float tmax, float tol, SDF_PRIVATE int& evals) {
  float stack_a[SDF_SURFACE_STACK], stack_b[SDF_SURFACE_STACK];
  int sp = 0;
  stack_a[0] = seg.l0;
  stack_b[0] = min_f(seg.l1, tmax);
  sp = 1;
  bool has_map = pr.map != SDF_SURFACE_NO_MAP;
  float slack = 1e-6f * (fabsf(sh.layer_lo) + fabsf(sh.layer_hi));
  int visits = 0;
  while (sp > 0 && visits < SDF_SURFACE_MAX_VISITS) {
    --sp;
    ++visits;
    float la = stack_a[sp], lb = stack_b[sp];
    float4 ca = segment_coords(seg, la), cb = segment_coords(seg, lb);
    float ta = shell_layer(sh, ca.w), tb = shell_layer(sh, cb.w);
    float d_lo, d_hi;
    float2 xa = make_f2(0.0f, 0.0f), xb = xa;
    if (has_map) {
      const SDF_GLOBAL KernelHeightMap& m = sh.maps[pr.map];
      xa = segment_texel(sh, m, ca);
      xb = segment_texel(sh, m, cb);
      segment_map_range(sh, m, xa, xb, d_lo, d_hi);
    } else {
      segment_procedural_range(sh, pr, prim, ca, cb, d_lo, d_hi);
    }
    ++evals;
    if (max_f(ta, tb) < d_lo - slack || min_f(ta, tb) > d_hi + slack) continue;
    bool deepest = sp + 2 > SDF_SURFACE_STACK;
    if (has_map) {
      // A few bilinear cells: solved one by one. A sub-segment too short to
      // halve in float takes its middle cell's quadratic.
      if (deepest || lb - la <= 1e-6f * max_f(fabsf(la), fabsf(lb))) {
        float t = cell_root(sh, pr, seg, la, lb);
        if (t >= la && t <= lb) return t;
        continue;
      }
      float t = walk_cells_root(sh, pr, la, lb, xa, xb, ta, tb);
      if (t >= la) return t;
      if (t == -1.0f) continue;
    } else if (deepest || lb - la <= tol) {
      float ga = segment_g(sh, pr, prim, ca), gb = segment_g(sh, pr, prim, cb);
      evals += 2;
      if ((ga <= 0.0f) != (gb <= 0.0f) || ga == 0.0f) {
        float x = ga == gb ? 0.0f : ga / (ga - gb);
        return la + clamp(x, 0.0f, 1.0f) * (lb - la);
      }
      continue;
    }
    float mid = 0.5f * (la + lb);
    // Far half first: the near half is popped next.
    stack_a[sp] = mid;
    stack_b[sp] = lb;
    stack_a[sp + 1] = la;
    stack_b[sp + 1] = mid;
    sp += 2;
  }
  return -1.0f;
}

// The prism's first surface point on the ray in (tmin, tmax): tetrahedron by
// tetrahedron, the first root of the affine map moved to the exact surface
// (shell_map_exact.h). A root that moves behind tmin (the affine surface
// over the exact one, just past a point the ray left) is stepped past and
// the search goes on; one that does not converge stays where the affine
// map put it. hint: at a hit, the exact point's base weights (prim
// SDF_NO_HINT where it was not found).
SDF_DEVICE MarchResult intersect_surface_prism(SurfaceShell sh, const SDF_GLOBAL SurfacePrism& pr,
                                               const SDF_GLOBAL PackedPrimitive& prim, Ray ray,
                                               const SDF_PRIVATE MarchSettings& ms,
                                               SDF_PRIVATE HitHint& hint) {
  MarchResult r = march_miss(ray.tmax);
  float best = ray.tmax;
  PrismAnchor an = make_prism_anchor(pr, ray);
  const float slack = 4.0f * ms.abs_eps;
  // Thicker than this, a spill stays under 1/256 of a triangle: not worth
  // the extra clip (5-13 % of a height-map render).
  const bool thin_shell = sh.layer_hi - sh.layer_lo < 256.0f * slack;
  float reach = -1.0f;  // exact_root_reach, once a root needs it
  bool uvs_loaded = false;
  const PrismTetSpans spans = prism_tet_spans(sh, pr, ray, an, slack, thin_shell);
  for (int tet = 0; tet < 3; ++tet) {
    PrismSegment seg;
    if (!prism_segment(pr, spans, tet, ray, best, seg)) continue;
    if (!uvs_loaded) load_prism_uvs(sh.prim_uvs, pr, sh.uv);  // the first segment needs them
    uvs_loaded = true;
    float tol = march_tolerance(ray, ms, seg.l0);
    for (int tries = 0; tries < 4 && seg.l0 <= seg.l1; ++tries) {
      float t = segment_first_root(sh, pr, prim, seg, best, tol, r.steps);
      if (t < 0.0f) break;
      float t_exact = t, wa = 0.0f, wb = 0.0f;
      bool exact = false;
      // Occlusion needs only to know a root is in (tmin, tmax): one farther
      // than the reach from both ends is.
      if (ms.any_hit != 0 && reach < 0.0f) reach = exact_root_reach(sh, make_shell_frame(pr, prim), ray);
      bool decided = ms.any_hit != 0 && t - ray.tmin > reach && ray.tmax - t > reach;
      if (!decided) {
        exact =
            refine_to_exact_surface(sh, pr, prim, ray, segment_coords(seg, t), ms.abs_eps, t_exact, wa, wb);
        r.steps += 1;
      }
      if (t_exact > ray.tmin && t_exact < best) {
        best = t_exact;
        r.hit = true;
        r.t = t_exact;
        // A base point more than the triangle's size outside it is the
        // extrapolated map's (rare, on folded shells): finish_hit locates
        // the hit point itself there, as it did before the hint.
        const float wc = 1.0f - wa - wb;
        const bool on_triangle = min_f(min_f(wa, wb), wc) >= -1.0f && max_f(max_f(wa, wb), wc) <= 2.0f;
        hint.prim = exact && on_triangle ? pr.prim : SDF_NO_HINT;
        hint.wa = wa;
        hint.wb = wb;
        break;
      }
      if (t_exact >= best) break;
      // Behind tmin: search on past this root.
      float past = t + max_f(2.0f * ms.abs_eps, 1e-6f * fabsf(t));
      seg.base = segment_coords(seg, past);
      seg.l0 = past;
    }
    if (r.hit && ms.any_hit != 0) break;
  }
  return r;
}

// --- at a hit -------------------------------------------------------------------

// Where p lies in the prism: the tetrahedron that holds it best, its frame,
// and the coords (w_a, w_b, w_c, s).
SDF_DEVICE TetFrame locate_in_prism(const SDF_GLOBAL SurfacePrism& pr, float3 p, SDF_PRIVATE float4& coords) {
  TetFrame best = make_tet_frame(pr, 0);
  float best_inside = -SDF_FLT_MAX;
  coords = make_f4(1.0f / 3.0f, 1.0f / 3.0f, 1.0f / 3.0f, 0.5f);
  for (int tet = 0; tet < 3; ++tet) {
    TetFrame f = make_tet_frame(pr, tet);
    if (!f.valid) continue;
    float4 c = tet_point_coords(f, p);
    float beta[4];
    tet_betas(tet, c, 1.0f, beta);
    float inside = min_f(min_f(beta[0], beta[1]), min_f(beta[2], beta[3]));
    if (inside > best_inside) {
      best_inside = inside;
      best = f;
      coords = c;
    }
  }
  return best;
}

// The exact shell point at p (shell_map_exact.h), from the tetrahedron
// holding it. False: the map did not invert there; q then holds the affine
// coords.
SDF_DEVICE bool locate_exact(const SDF_PRIVATE SurfaceShell& sh, const SDF_GLOBAL SurfacePrism& pr,
                             const SDF_PRIVATE ShellFrame& f, float3 p, SDF_PRIVATE ShellPoint& q) {
  float4 c;
  locate_in_prism(pr, p, c);
  if (exact_shell_point(sh, f, p, c, q)) return true;
  q.wa = c.x;
  q.wb = c.y;
  q.d = shell_layer(sh, c.w);
  return false;
}

// Geometric normal at a surface point p: the exact surface's, pointing out
// of it (to larger layers); where the map does not invert, the gradient of
// g in the tetrahedron. Also the smooth shading normal: the interpolated
// vertex normal tilted by the height's gradient over the base triangle (the
// displaced surface's normal without the base's facets), on the geometric
// normal's side; and the base point's weights in the prim's vertex order.
// A hint for this prim (the intersection's exact point) saves locating p.
SDF_DEVICE float3 surface_prism_normals(const SDF_PRIVATE SurfaceShell& sh, const SDF_GLOBAL SurfacePrism& pr,
                                        const SDF_GLOBAL PackedPrimitive& prim, float3 p, HitHint hint,
                                        SDF_PRIVATE float3& shading, SDF_PRIVATE float3& base_w) {
  const ShellFrame f = make_shell_frame(pr, prim);
  ShellPoint q;
  const bool hinted = hint.prim == pr.prim;
  bool exact = hinted;
  if (hinted) {
    q.wa = hint.wa;
    q.wb = hint.wb;
  } else {
    exact = locate_exact(sh, pr, f, p, q);
  }
  float w_prim[3] = {0.0f, 0.0f, 0.0f};
  w_prim[prism_prim_vertex(pr, 0)] = q.wa;
  w_prim[prism_prim_vertex(pr, 1)] = q.wb;
  w_prim[prism_prim_vertex(pr, 2)] = 1.0f - q.wa - q.wb;
  base_w = make_f3(w_prim[0], w_prim[1], w_prim[2]);
  float dd_dw[3];
  const float wa = q.wa, wb = q.wb, wc = 1.0f - q.wa - q.wb;
  float height = prism_height(sh, pr, prim, wa, wb, wc, dd_dw);
  if (hinted) {  // the point on the surface: d = height there
    q.d = height;
    shell_derivatives(f, q);
  }
  float3 face = prim_face_normal(prim);
  float3 ng = face;
  if (exact) ng = exact_surface_normal(q, dd_dw[0] - dd_dw[2], dd_dw[1] - dd_dw[2]);
  if (!exact || dot(ng, ng) == 0.0f) {
    float4 c;
    TetFrame tet = locate_in_prism(pr, p, c);
    float3 grad_w[3], grad_s;
    tet_gradients(tet, grad_w, grad_s);
    float3 g = grad_s * (sh.layer_hi - sh.layer_lo);
    for (int k = 0; k < 3; ++k) g -= grad_w[k] * dd_dw[k];
    ng = dot(g, g) > 1e-30f ? normalize(g) : face;
  }
  // Base-triangle gradients of the weights, in a b c order, from the
  // frame's edges e_a = a - c and e_b = b - c.
  float3 n2 = cross(f.e_a, f.e_b);
  float area2 = dot(n2, n2);
  float3 ns = face;
  if (area2 > 0.0f) {
    float3 gb[3] = {cross(n2, -f.e_b) / area2, cross(n2, f.e_a) / area2, cross(n2, f.e_b - f.e_a) / area2};
    float3 n_interp = f.n_c + f.dn_a * wa + f.dn_b * wb;  // N(w)
    float3 tilt = n_interp * (1.0f / max_f(length(n_interp), 1e-20f));
    for (int k = 0; k < 3; ++k) tilt -= gb[k] * dd_dw[k];
    if (dot(tilt, tilt) > 1e-30f) ns = normalize(tilt);
  }
  shading = dot(ns, ng) > 0.0f ? ns : ng;
  return ng;
}
