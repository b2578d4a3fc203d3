// The fast path's regions: the shell around a mesh cut into pieces by the
// kind of mesh feature (face, edge, vertex) that is closest to its points.
//
// Why it is exact. The union field is min_i F_i = DE_mesh(p) - r + h(p).
// Every point p within rho = r + H of the mesh has a closest mesh point q,
// in the interior of a face, on an edge or at a vertex, and p - q lies in the
// normal cone of that feature's triangles: +-n for a face; directions
// u perpendicular to the edge with u.w_k <= 0 for each incident triangle's
// inward direction w_k for an edge; u.e_k <= 0 for each incident edge e_k
// for a vertex. Each feature gets one piece (a convex polytope holding that
// cone cut at rho, grown by a margin) marched with the field of one triangle
// that contains the feature (its owner), whose distance there is DE_mesh.
// Elsewhere F_owner >= min_i F_i, so no piece can report a zero before the
// union's first zero, and the piece holding the first zero finds it there.
// Pieces barely overlap, so a ray marches each point of the shell about once
// instead of once per triangle whose box holds it.
//
// Inside a piece's cone the owner's distance is the distance to the feature
// itself: for a face the plane, for an edge (a, b) with p between the planes
// perpendicular to it at a and b and (p - a).w <= 0 for the owner's inward
// direction w, every point x of the owner has (p - q).(x - q) <= 0 with q the
// projection of p onto the edge, so |p - x| >= |p - q|; for a vertex v with
// (p - v).e <= 0 for the owner's two edges e at v, likewise |p - x| >= |p - v|.
#pragma once
#include "lanes.h"
#include "marcher.h"
#include "region.h"
#include "shell_params.h"

#define SDF_PIECE_FACE 0
#define SDF_PIECE_EDGE 1
#define SDF_PIECE_VERTEX 2
// ShellPiece::kind = SDF_PIECE_* | local << SDF_PIECE_LOCAL_SHIFT | flags.
#define SDF_PIECE_KIND_MASK 3u
#define SDF_PIECE_LOCAL_SHIFT 2  // owner's vertex k, or its edge (v_k, v_k+1)
#define SDF_PIECE_LOCAL_MASK 3u
#define SDF_PIECE_NO_CORE 16u    // owner too thin for a trusted plane: full DE everywhere
#define SDF_PIECE_TWO_SIDED 32u  // a face piece holding its face's back too (back_lo, back_hi)
// A one-sided face piece holding the wedge of its owner's edge `local` too
// (the edge piece it replaces): plane 1 + local is the wedge's far plane, and
// the edge's own plane, which bounds only the face's core, is
// more[more_planes], past plane_count. Exact: the owner holds that edge, so
// its field is the union's in the wedge; elsewhere it is never below it.
#define SDF_PIECE_OPEN_EDGE 64u
// A one-sided face or edge piece with a cap (piece_cap_clip): one more
// plane's worth in the shared array, past its other planes there.
#define SDF_PIECE_CAP 128u

// Plane 0 (nx, ny, nz, c) is the piece's slab: slab_lo <= dot(n, p) - c <= slab_hi.
// A two-sided face piece also holds back_lo <= c - dot(n, p) <= back_hi, the
// prism's other half: one piece, one box and one BVH entry instead of two,
// where that box is no larger than the two (always under compact_shell).
// The other planes are half-spaces dot(n, p) <= c, each pushed out by the
// margin. The first SDF_PIECE_INLINE_PLANES live in the piece, so that a
// face piece (slab and three edge planes), most of the pieces, is read in
// one go; the rest are more[more_planes ...] in a shared array.
#define SDF_PIECE_INLINE_PLANES 4
// Aligned to 32 bytes, so that its 96 touch two cache lines, never three.
struct alignas(32) ShellPiece {
  float4 planes[SDF_PIECE_INLINE_PLANES];
  uint32_t owner;        // packed primitive whose field is marched
  uint32_t more_planes;  // index of plane SDF_PIECE_INLINE_PLANES in the shared array
  uint32_t plane_count;  // including the slab plane
  uint32_t kind;         // see above
  float slab_lo, slab_hi;
  float back_lo, back_hi;  // SDF_PIECE_TWO_SIDED only
};

// One side of a piece's slab: the plane (n, w) turned towards it, heights
// lo <= dot(n, p) - w <= hi. Side 1 is a two-sided face piece's back.
struct PieceSide {
  float3 n;
  float w, lo, hi;
};

SDF_DEVICE bool piece_is_two_sided(const SDF_GLOBAL ShellPiece& piece) {
  return (piece.kind & SDF_PIECE_TWO_SIDED) != 0u;
}

SDF_DEVICE PieceSide piece_side(const SDF_GLOBAL ShellPiece& piece, int side) {
  float4 s = piece.planes[0];
  PieceSide r;
  float sign = side == 0 ? 1.0f : -1.0f;
  r.n = make_f3(s.x * sign, s.y * sign, s.z * sign);
  r.w = s.w * sign;
  r.lo = side == 0 ? piece.slab_lo : piece.back_lo;
  r.hi = side == 0 ? piece.slab_hi : piece.back_hi;
  return r;
}

// Where plane i of the piece is: inline, or in the shared array.
SDF_DEVICE const SDF_GLOBAL float4* piece_plane_at(const SDF_GLOBAL ShellPiece& piece,
                                                   const SDF_GLOBAL float4* more, uint32_t i) {
  return i < SDF_PIECE_INLINE_PLANES ? piece.planes + i
                                     : more + (piece.more_planes + i - SDF_PIECE_INLINE_PLANES);
}

SDF_DEVICE float4 piece_plane(const SDF_GLOBAL ShellPiece& piece, const SDF_GLOBAL float4* more, uint32_t i) {
  return *piece_plane_at(piece, more, i);
}

// How far every piece is grown beyond its cone, so neighbours overlap by
// more than float round-off.
SDF_DEVICE float shell_piece_margin(const SDF_PRIVATE MarchSettings& ms) { return 4.0f * ms.abs_eps; }

// Where the ray crosses four planes, rows of (n, w) read and transposed:
// four planes per step, without a branch per plane.
struct PlaneCrossings {
  lanes_f at;        // dot(n, origin)
  lanes_f t;         // the crossing of dot(n, p) = w; a parallel ray: -+FLT_MAX, inside everywhere or nowhere
  lanes_f dist;      // w - at: >= 0 where the origin is inside
  lanes_f inv;       // 1 / dot(n, dir) (1 where parallel)
  lanes_i parallel;  // |dot(n, dir)| < 1e-30
  lanes_i exits;     // the ray leaves the half-space at t (or is parallel)
};

SDF_DEVICE PlaneCrossings plane_row_crossings(Ray ray, const SDF_GLOBAL float* r0, const SDF_GLOBAL float* r1,
                                              const SDF_GLOBAL float* r2, const SDF_GLOBAL float* r3) {
  lanes_f nx, ny, nz, w;
  lanes_transpose(r0, r1, r2, r3, nx, ny, nz, w);
  const lanes_f big = lanes_splat(SDF_FLT_MAX), zero = lanes_splat(0.0f);
  PlaneCrossings c;
  lanes_f denom = nx * ray.dir.x + ny * ray.dir.y + nz * ray.dir.z;
  c.at = nx * ray.origin.x + ny * ray.origin.y + nz * ray.origin.z;
  c.dist = w - c.at;
  c.parallel = lanes_less(lanes_abs(denom), lanes_splat(1e-30f));
  c.inv = 1.0f / lanes_select(c.parallel, lanes_splat(1.0f), denom);
  c.t = lanes_select(c.parallel, lanes_select(lanes_less(c.dist, zero), -big, big), c.dist * c.inv);
  c.exits = c.parallel | lanes_greater(denom, zero);
  return c;
}

// Planes i0 .. i0 + 3 of the piece, i0 >= SDF_PIECE_INLINE_PLANES (spare
// lanes repeat the last plane).
SDF_DEVICE PlaneCrossings piece_plane_crossings(Ray ray, const SDF_GLOBAL ShellPiece& piece,
                                                const SDF_GLOBAL float4* more, uint32_t i0) {
  const uint32_t last = piece.plane_count - 1u;
  const SDF_GLOBAL float* row[4];
  for (uint32_t j = 0; j < 4u; ++j)
    row[j] = (const SDF_GLOBAL float*)piece_plane_at(piece, more, i0 + j < last ? i0 + j : last);
  return plane_row_crossings(ray, row[0], row[1], row[2], row[3]);
}

// A piece's cap, for operators whose second derivative along a line is
// bounded by 2 k (displacement_curvature_of): about the point c of
// piece_cap_center, with a = grad h(c), h(p) >= h(c) + a.(p - c) - k |p -
// c|^2. A zero has DE = r - h, and the owner's distance is never below the
// height z = n.p - w over its plane (either side n), so every zero has
//   (n + a).p <= W0 + k |p - c|^2,  W0 = w + r - h(c) + a.c.
// On a segment |p - c| is largest at an end, so the zeros on [t0, t1] lie
// where the segment is on the inner side of that plane (W0 carries the
// margin, so touches within it too). more[piece_cap_index] = (n + a, W0),
// n the owner's normal on the piece's side. About a third of the marched
// one-sided face calls of bunny and Suzanne sinxyz large lay wholly beyond
// it (a scratch count).
SDF_DEVICE uint32_t piece_cap_index(const SDF_GLOBAL ShellPiece& piece) {
  const uint32_t more =
      piece.plane_count > SDF_PIECE_INLINE_PLANES ? piece.plane_count - SDF_PIECE_INLINE_PLANES : 0u;
  return piece.more_planes + more + ((piece.kind & SDF_PIECE_OPEN_EDGE) != 0u ? 1u : 0u);
}

// A face piece's band over its owner's centroid, an edge piece's over its
// edge's midpoint, at the middle height.
SDF_DEVICE float3 piece_cap_center(const SDF_GLOBAL PackedPrimitive& prim,
                                   const SDF_GLOBAL ShellPiece& piece) {
  const float4 s = piece.planes[0];
  float3 base;
  if ((piece.kind & SDF_PIECE_KIND_MASK) == SDF_PIECE_EDGE) {
    const uint32_t k = (piece.kind >> SDF_PIECE_LOCAL_SHIFT) & SDF_PIECE_LOCAL_MASK;
    base = (prim_vertex(prim, k) + prim_vertex(prim, (k + 1u) % 3u)) * 0.5f;
  } else {
    base = (prim_v0(prim) + prim_v1(prim) + prim_v2(prim)) * (1.0f / 3.0f);
  }
  return base + make_f3(s.x, s.y, s.z) * (0.5f * (piece.slab_lo + piece.slab_hi));
}

// Narrows [t0, t1] to the side of the cap's plane that can hold a zero;
// false: none left. k: half of displacement_curvature_of.
SDF_DEVICE bool piece_cap_clip(Ray ray, const SDF_GLOBAL ShellPiece& piece, const SDF_GLOBAL float4* more,
                               float3 c, float k, SDF_PRIVATE float& t0, SDF_PRIVATE float& t1) {
  const float4 aw = more[piece_cap_index(piece)];
  const float3 m = make_f3(aw.x, aw.y, aw.z);
  const float3 p0 = ray_at(ray, t0), p1 = ray_at(ray, t1);
  const float w = aw.w + k * max_f(dot(p0 - c, p0 - c), dot(p1 - c, p1 - c));
  const float f0 = dot(m, p0) - w, f1 = dot(m, p1) - w;
  if (f0 > 0.0f && f1 > 0.0f) return false;
  if (f0 > 0.0f)
    t0 = t0 + (t1 - t0) * (f0 / (f0 - f1));
  else if (f1 > 0.0f)
    t1 = t0 + (t1 - t0) * (f0 / (f0 - f1));
  return true;
}

// Where the ray crosses the group's planes moved in by `shrink`.
SDF_DEVICE lanes_f core_crossings(const SDF_PRIVATE PlaneCrossings& c, float shrink) {
  const lanes_f big = lanes_splat(SDF_FLT_MAX);
  return lanes_select(c.parallel, lanes_select(lanes_less(c.dist, lanes_splat(shrink)), -big, big),
                      c.t - shrink * c.inv);
}

// The ray in a piece within [tmin, tmax]: [t0, t1] inside its slab and
// half-spaces, [c0, c1] inside them moved in by the core's shrink.
struct PieceSpan {
  float t0, t1, c0, c1;
};

// Whether the ray meets the piece; span: where (unset when not). Most calls
// end here (63 % on the bunny sinxyz large); the others' march takes the
// span from here instead of clipping again. The inline planes (the slab's
// in lane 0, and all a face piece has) are crossed in one pass; the core's
// crossings are formed only where the ray meets the piece. The slab's lane
// does clip_ray_slab's float operations; a half-space's lane multiplies by
// 1 / dot(n, dir) where clip_ray_halfspace divides (test_piece_clip.cpp).
SDF_DEVICE_INLINE bool clip_ray_piece(Ray ray, const SDF_GLOBAL ShellPiece& piece,
                                      const SDF_GLOBAL float4* more, const SDF_PRIVATE MarchSettings& ms,
                                      SDF_PRIVATE PieceSpan& span) {
  const lanes_f big = lanes_splat(SDF_FLT_MAX);
  const SDF_GLOBAL float* rows = (const SDF_GLOBAL float*)piece.planes;
  const PlaneCrossings first = plane_row_crossings(ray, rows, rows + 4, rows + 8, rows + 12);
  // The slab (both sides of a two-sided piece: heights [-back_hi, slab_hi]).
  const float w0 = piece.planes[0].w, at0 = first.at[0];
  const float lo = w0 + (piece_is_two_sided(piece) ? -piece.back_hi : piece.slab_lo), hi = w0 + piece.slab_hi;
  float t0 = ray.tmin, t1 = ray.tmax;
  if (first.parallel[0] != 0) {
    if (!(at0 >= lo && at0 <= hi)) return false;
  } else {
    const float ta = (lo - at0) * first.inv[0], tb = (hi - at0) * first.inv[0];
    t0 = max_f(t0, min_f(ta, tb));
    t1 = min_f(t1, max_f(ta, tb));
  }
  const float slab_t0 = t0, slab_t1 = t1;
  // Lanes that hold no half-space: the slab's, and rows past the last plane.
  lanes_i none = lanes_less(big, big);  // all false
  none[0] = -1;
  if (piece.plane_count < 4u) {
    none[1] = piece.plane_count > 1u ? 0 : -1;
    none[2] = piece.plane_count > 2u ? 0 : -1;
    none[3] = -1;
  }
  const lanes_i no_entry = first.exits | none;  // lanes that bound only the span's end
  lanes_f in = lanes_select(no_entry, -big, first.t);
  lanes_f out = lanes_select(none, big, lanes_select(first.exits, first.t, big));
  for (uint32_t i0 = SDF_PIECE_INLINE_PLANES; i0 < piece.plane_count; i0 += 4u) {
    PlaneCrossings c = piece_plane_crossings(ray, piece, more, i0);
    out = lanes_min(out, lanes_select(c.exits, c.t, big));
    in = lanes_max(in, lanes_select(c.exits, -big, c.t));
  }
  t1 = min_f(t1, lanes_hmin(out));
  t0 = max_f(t0, lanes_hmax(in));
  if (!(t0 <= t1)) return false;
  const float shrink = 2.0f * shell_piece_margin(ms);
  lanes_f tc = core_crossings(first, shrink);
  lanes_f core_in = lanes_select(no_entry, -big, tc);
  lanes_f core_out = lanes_select(none, big, lanes_select(first.exits, tc, big));
  for (uint32_t i0 = SDF_PIECE_INLINE_PLANES; i0 < piece.plane_count; i0 += 4u) {
    PlaneCrossings c = piece_plane_crossings(ray, piece, more, i0);
    tc = core_crossings(c, shrink);
    core_out = lanes_min(core_out, lanes_select(c.exits, tc, big));
    core_in = lanes_max(core_in, lanes_select(c.exits, -big, tc));
  }
  span.t0 = t0;
  span.t1 = t1;
  span.c1 = min_f(slab_t1, lanes_hmin(core_out));
  span.c0 = max_f(slab_t0, lanes_hmax(core_in));
  return true;
}

// The owner's field on this ray, with the piece's feature distance inside
// its core: the ray interval inside every half-space by a margin, where the
// owner's closest point is on the feature (shell_piece proof above: the
// half-spaces are the feature's normal cone).
SDF_DEVICE RayField shell_piece_ray_field(int de_kind, const SDF_PRIVATE DisplacementParams& d,
                                          const SDF_GLOBAL PackedPrimitive& prim,
                                          const SDF_GLOBAL ShellPiece& piece, const SDF_GLOBAL float4* more,
                                          const SDF_PRIVATE PieceSide& side, float margin, Ray ray, float c0,
                                          float c1) {
  RayField rf = make_ray_field(de_kind, &prim, d);
  uint32_t kind = piece.kind & SDF_PIECE_KIND_MASK;
  if (de_kind != SDF_DE_TRIANGLE || (piece.kind & SDF_PIECE_NO_CORE) != 0u) return rf;
  uint32_t k = (piece.kind >> SDF_PIECE_LOCAL_SHIFT) & SDF_PIECE_LOCAL_MASK;
  if (kind == SDF_PIECE_FACE) {
    // The side's plane is the face's plane, its normal towards that side.
    rf.feature = SDF_FEATURE_FACE;
    rf.edge_planes = piece.planes + 1;  // a face piece's planes are all inline
    rf.edge_margin = margin;
    rf.axis = side.n;
    rf.w = side.w;
    if ((piece.kind & SDF_PIECE_OPEN_EDGE) != 0u) {
      // The face's core stays inside the open edge's own plane too (moved in
      // as clip_ray_piece moves the others).
      rf.open_edge = int(k);
      rf.open_plane = more[piece.more_planes];
      float3 n = make_f3(rf.open_plane.x, rf.open_plane.y, rf.open_plane.z);
      if (!clip_ray_halfspace(ray, n, rf.open_plane.w - 2.0f * margin, c0, c1)) return rf;
    }
    if (!clip_ray_halfspace(ray, -rf.axis, -(rf.w + margin), c0, c1)) return rf;
    rf.slope_lo = rf.slope_hi = dot(rf.axis, ray.dir);
  } else if (kind == SDF_PIECE_EDGE) {
    rf.feature = SDF_FEATURE_EDGE;
    rf.point = prim_vertex(prim, k);
    rf.axis = normalize(prim_vertex(prim, (k + 1u) % 3u) - rf.point);
    float along = dot(rf.axis, ray.dir);
    rf.slope_hi = sqrtf(fmaxf(1.0f - along * along, 0.0f));
    rf.slope_lo = -rf.slope_hi;
  } else {
    rf.feature = SDF_FEATURE_VERTEX;
    rf.point = prim_vertex(prim, k);
  }
  rf.core_t0 = c0;
  rf.core_t1 = c1;
  return rf;
}

// One value of h on the ray, left by an earlier piece's march. h is a
// function of position alone, so |h(t) - known.h| <= Lip(h) |t - known.t| on
// the whole ray, whichever piece measured it. A ray crossing the shell above
// the surface meets one piece after another; this lets most of them go
// without a single evaluation of h.
struct RayHSample {
  float t, h;
  int valid;
};

// A piece's field on [t0, t1] against that bound: the owner's distance is at
// least its distance to its own plane, and so at least dot(n, p) - w for
// either orientation (n, w) of that plane; so
//   F(t) >= b(t) = dot(n, p(t)) - w - r + known.h - Lip(h) |t - known.t|,
// concave in t, hence positive on the interval when positive at both ends
// (required to clear abs_eps, more than its float round-off). False: no zero
// on [t0, t1]. (Starting the march where b first reaches zero saved another
// 5% of the steps but moved the march's sample grid, and a grazing sliver of
// ridged large was then missed: not done.)
SDF_DEVICE bool piece_may_hold_zero(Ray ray, float3 n, float w, float offset, float lip_h,
                                    const SDF_PRIVATE RayHSample& known, float abs_eps, float t0, float t1) {
  float dn = dot(n, ray.dir);
  float mid = dot(n, ray.origin) + dn * 0.5f * (t0 + t1) - w;
  if (mid < 0.0f) {  // the orientation that is positive mid-interval
    n = -n;
    w = -w;
    dn = -dn;
  }
  float base = dot(n, ray.origin) - w - offset + known.h - abs_eps;
  float b0 = base + dn * t0 - lip_h * fabsf(t0 - known.t);
  float b1 = base + dn * t1 - lip_h * fabsf(t1 - known.t);
  return !(b0 > 0.0f && b1 > 0.0f);
}

// The march over one side of a piece: [t0, t1] on the ray inside it, [c0,
// c1] inside its core.
SDF_DEVICE MarchResult march_piece_side(int de_kind, const SDF_PRIVATE DisplacementParams& d,
                                        const SDF_GLOBAL OctaveTable* octaves,
                                        const SDF_PRIVATE MarchSettings& ms,
                                        const SDF_GLOBAL PackedPrimitive& prim,
                                        const SDF_GLOBAL ShellPiece& piece, const SDF_GLOBAL float4* more,
                                        const SDF_PRIVATE PieceSide& side, float margin, Ray ray, float t0,
                                        float t1, float c0, float c1, SDF_PRIVATE RayHSample& known) {
  if ((piece.kind & SDF_PIECE_CAP) != 0u && !piece_cap_clip(ray, piece, more, piece_cap_center(prim, piece),
                                                            0.5f * displacement_curvature_of(d), t0, t1))
    return march_miss(ray.tmax);
  if (known.valid && (piece.kind & SDF_PIECE_NO_CORE) == 0u) {
    // The owner's plane: a face piece's slab plane, else from its vertices.
    float3 n = side.n;
    float w = side.w;
    if ((piece.kind & SDF_PIECE_KIND_MASK) != SDF_PIECE_FACE) {
      n = prim_face_normal(prim);
      w = dot(n, prim_v0(prim));
    }
    ShellParams shell = make_shell_params(d);
    if (!piece_may_hold_zero(ray, n, w, shell.offset, shell.lip_h, known, ms.abs_eps, t0, t1))
      return march_miss(ray.tmax);
  }
  RayField rf = shell_piece_ray_field(de_kind, d, prim, piece, more, side, margin, ray, c0, c1);
  rf.octaves = octaves;
  MarchResult r = march_ray_field(rf, ray, t0, t1, ms);
  known.t = r.h_t;
  known.h = r.h;
  known.valid = 1;
  if (r.hit && !(r.t > ray.tmin && r.t < ray.tmax)) r.hit = false;
  return r;
}

// A piece's march on the span clip_ray_piece found. A two-sided piece's
// sides are marched in the ray's order, as two pieces would be: the far one
// only up to a hit on the near one (the sides overlap by the margin at the
// face).
SDF_DEVICE MarchResult march_shell_piece(int de_kind, const SDF_PRIVATE DisplacementParams& d,
                                         const SDF_GLOBAL OctaveTable* octaves,
                                         const SDF_PRIVATE MarchSettings& ms,
                                         const SDF_GLOBAL PackedPrimitive* prims,
                                         const SDF_GLOBAL ShellPiece& piece, const SDF_GLOBAL float4* more,
                                         Ray ray, PieceSpan span, SDF_PRIVATE RayHSample& known) {
  MarchResult miss = march_miss(ray.tmax);
  const float margin = shell_piece_margin(ms);
  const float t0 = span.t0, t1 = span.t1, c0 = span.c0, c1 = span.c1;
  const SDF_GLOBAL PackedPrimitive& prim = prims[piece.owner];
  PieceSide front = piece_side(piece, 0);
  if (!piece_is_two_sided(piece))
    return march_piece_side(de_kind, d, octaves, ms, prim, piece, more, front, margin, ray, t0, t1, c0, c1,
                            known);
  // The front first where the ray runs against its normal (towards the face).
  const int first = dot(front.n, ray.dir) < 0.0f ? 0 : 1;
  MarchResult best = miss;
  for (int k = 0; k < 2; ++k) {
    PieceSide side = piece_side(piece, first ^ k);
    float s0 = t0, s1 = min_f(t1, ray.tmax);
    if (!clip_ray_slab(ray, side.n, side.w + side.lo, side.w + side.hi, s0, s1)) continue;
    MarchResult r = march_piece_side(de_kind, d, octaves, ms, prim, piece, more, side, margin, ray, s0, s1,
                                     max_f(c0, s0), min_f(c1, s1), known);
    int steps = best.steps + r.steps;
    if (r.hit) {
      best = r;
      ray.tmax = r.t;
      if (ms.any_hit) {
        best.steps = steps;
        return best;
      }
    }
    best.steps = steps;
  }
  return best;
}

// The piece's first zero on the ray.
SDF_DEVICE MarchResult intersect_shell_piece(int de_kind, const SDF_PRIVATE DisplacementParams& d,
                                             const SDF_GLOBAL OctaveTable* octaves,
                                             const SDF_PRIVATE MarchSettings& ms,
                                             const SDF_GLOBAL PackedPrimitive* prims,
                                             const SDF_GLOBAL ShellPiece& piece,
                                             const SDF_GLOBAL float4* more, Ray ray,
                                             SDF_PRIVATE RayHSample& known) {
  PieceSpan span;
  if (!clip_ray_piece(ray, piece, more, ms, span)) return march_miss(ray.tmax);
  return march_shell_piece(de_kind, d, octaves, ms, prims, piece, more, ray, span, known);
}
