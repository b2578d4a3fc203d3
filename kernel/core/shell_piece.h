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
#pragma once
#include "marcher.h"
#include "region.h"

#define SDF_PIECE_FACE 0
#define SDF_PIECE_EDGE 1
#define SDF_PIECE_VERTEX 2

// planes[first_plane] is the piece's slab: slab_lo <= dot(n, p) - c <= slab_hi.
// The others (nx, ny, nz, c) are half-spaces dot(n, p) <= c. Tall pieces are
// cut into layers along the slab, which share their planes: a layer's box is
// much tighter than the whole piece's for faces seen obliquely.
struct ShellPiece {
  uint32_t owner;        // packed primitive whose field is marched
  uint32_t first_plane;  // slab plane, then the half-spaces
  uint32_t plane_count;  // including the slab plane
  uint32_t kind;         // SDF_PIECE_*
  float slab_lo, slab_hi;
};

// Clips [t0, t1] to the convex polytope; false when nothing is left.
SDF_DEVICE bool clip_ray_planes(Ray ray, const SDF_GLOBAL float4* planes, uint32_t count, SDF_PRIVATE float& t0,
                                SDF_PRIVATE float& t1) {
  for (uint32_t i = 0; i < count; ++i) {
    float4 pl = planes[i];
    if (!clip_ray_halfspace(ray, make_f3(pl.x, pl.y, pl.z), pl.w, t0, t1)) return false;
  }
  return true;
}

SDF_DEVICE MarchResult intersect_shell_piece(int de_kind, const DisplacementParams& d, const MarchSettings& ms,
                                             const SDF_GLOBAL PackedPrimitive* prims,
                                             const SDF_GLOBAL ShellPiece& piece, const SDF_GLOBAL float4* planes,
                                             Ray ray) {
  MarchResult miss;
  miss.hit = false;
  miss.t = ray.tmax;
  miss.t_err = 0.0f;
  miss.steps = 0;
  float t0 = ray.tmin, t1 = ray.tmax;
  float4 slab = planes[piece.first_plane];
  float3 axis = make_f3(slab.x, slab.y, slab.z);
  if (!clip_ray_halfspace(ray, axis, slab.w + piece.slab_hi, t0, t1)) return miss;
  if (!clip_ray_halfspace(ray, -axis, -(slab.w + piece.slab_lo), t0, t1)) return miss;
  if (!clip_ray_planes(ray, planes + piece.first_plane + 1, piece.plane_count - 1, t0, t1)) return miss;
  MarchResult r = march_primitive(de_kind, prims[piece.owner], d, ray, t0, t1, ms);
  if (r.hit && !(r.t > ray.tmin && r.t < ray.tmax)) r.hit = false;
  return r;
}
