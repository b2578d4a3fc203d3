#include "scene/shell_pieces.h"

#include "core/bounds.h"
#include "core/shell_params.h"
#include "scene/piece_topology.h"
#include "scene/piece_writer.h"
#include "scene/scene.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <memory>
#include <mutex>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace sdf {
namespace {

using shell_detail::EdgeWedge;
using shell_detail::kLayers;
using shell_detail::PieceWriter;

// ShellPiece::kind for a piece of `kind` whose feature is the owner's vertex
// or edge `local`; slivers get no core (their distance is not the plane's).
uint32_t piece_kind(uint32_t kind, uint32_t local, bool planar) {
  return kind | (local << SDF_PIECE_LOCAL_SHIFT) | (planar ? 0u : SDF_PIECE_NO_CORE);
}

// Face pieces: the right prism over the triangle, one half per side, each
// band cut as a piece of its own; merged into one where that pays.
void add_face_pieces(const PieceTopology& t, size_t tri, uint32_t owner, float rho, bool planar, PieceWriter& w) {
  const uint32_t c0 = uint32_t(tri * 3);
  float3 a = t.corner_pos(c0), b = t.corner_pos(c0 + 1), c = t.corner_pos(c0 + 2);
  float3 n = t.triangle_normal(tri);
  const float3 v[3] = {a, b, c};
  for (int side = 0; side < 2; ++side) {
    float3 axis = n * (side == 0 ? 1.0f : -1.0f);
    for (int e = 0; e < 3; ++e) {
      float3 p = v[e], q = v[(e + 1) % 3];
      float3 m = normalize(cross(q - p, n));  // outward, in the triangle's plane
      w.plane(m, p);
    }
    w.finish_layers(owner, piece_kind(SDF_PIECE_FACE, 0, planar), axis, v, 3, &axis, 1, rho);
  }
  w.merge_back_side();
}

// Edge piece: points whose closest point is inside edge (a, b): directions
// u perpendicular to the edge with u.w_k <= 0 for every incident triangle.
// wedge: where the arc is under 120 degrees, the sector that bounds the
// piece (PieceWriter::merge_edge_into_face).
void add_edge_piece(float3 a, float3 b, const std::vector<float3>& inward, uint32_t owner, uint32_t kind,
                    float rho, PieceWriter& w, EdgeWedge& wedge) {
  wedge.valid = false;
  float3 e = normalize(b - a);
  float3 x, y;
  make_basis(e, x, y);
  // The allowed directions form an arc of the circle perpendicular to e: the
  // intersection of one half-circle per incident triangle. Its end points
  // are among the directions perpendicular to some w_k.
  thread_local std::vector<float> angles;  // reused: no allocation per edge
  angles.clear();
  for (const float3& wk : inward) {
    float phi = std::atan2(dot(wk, y), dot(wk, x));
    for (float cand : {phi + 0.5f * SDF_PI, phi - 0.5f * SDF_PI}) {
      float3 u = x * std::cos(cand) + y * std::sin(cand);
      bool ok = true;
      for (const float3& wm : inward) ok = ok && dot(u, wm) <= 1e-6f;
      if (ok) angles.push_back(cand);
    }
  }
  if (angles.size() < 2) return;  // empty: the edge is concave on both sides
  float3 u1 = x * std::cos(angles[0]) + y * std::sin(angles[0]);
  float3 u2 = u1;
  float best = -2.0f;
  for (float ang : angles) {
    float3 u = x * std::cos(ang) + y * std::sin(ang);
    float c = dot(u, u1);
    if (c < 1.0f - 1e-6f && (best < -1.5f || c < best)) {  // the end point farthest from u1
      best = c;
      u2 = u;
    }
  }
  if (best < -1.5f) return;  // a single direction: measure zero
  bool half_circle = best < -1.0f + 1e-6f;
  float3 m = normalize(u1 + u2);
  if (half_circle) {
    // Either an open edge or a fin (faces folded onto each other): the arc
    // is the half circle away from the faces. Or a flat edge: two opposite
    // points, measure zero, left to the face pieces.
    float3 wsum = make_f3(0.0f);
    for (const float3& wk : inward) wsum += wk;
    if (!(length(wsum) > 1e-3f)) return;
    m = normalize(-wsum);
    for (const float3& wk : inward)
      if (!(dot(m, wk) < -1e-3f)) return;
  }
  w.plane(e * -1.0f, a);  // between the planes perpendicular to the edge at a and b
  w.plane(e, b);
  for (const float3& wk : inward) w.plane(wk, a);
  // Every allowed direction has u.m <= 1: the slab 0 <= m.(p - a) <= rho
  // holds the wedge cut at rho when the arc is under 180 degrees.
  if (!half_circle && dot(u1, m) > 0.5f) {
    // Arc under 120 degrees: the triangle of tangents bounds the sector.
    const float3 ends[2] = {a, b}, tangents[2] = {u1, u2};
    w.finish_layers(owner, kind, m, ends, 2, tangents, 2, rho);
    wedge = EdgeWedge{a, b, u1, u2, m, true};
    return;
  }
  float3 side = cross(e, m);
  w.plane(side, dot(side, a) + rho);
  w.plane(-side, dot(-side, a) + rho);
  for (float3 end : {a, b})
    for (float sx : {-1.0f, 1.0f})
      for (float sm : {-1.0f, 1.0f}) w.point(end + side * (sx * rho) + m * (sm * rho));
  w.finish(owner, kind, m, a, -rho, rho);
}

// Vertex piece: directions u with u.e_k <= 0 for every incident edge.
void add_vertex_piece(float3 v, const std::vector<float3>& edges, uint32_t owner, uint32_t kind, float rho,
                      PieceWriter& w) {
  thread_local std::vector<float3> rays;  // reused: no allocation per vertex
  rays.clear();
  for (size_t k = 0; k < edges.size(); ++k)
    for (size_t l = k + 1; l < edges.size(); ++l) {
      float3 c = cross(edges[k], edges[l]);
      if (!(dot(c, c) > 1e-20f)) continue;
      c = normalize(c);
      for (float3 u : {c, -c}) {
        bool ok = true;
        for (const float3& em : edges) ok = ok && dot(u, em) <= 1e-6f;
        if (ok) rays.push_back(u);
      }
    }
  if (rays.empty()) return;  // the cone is {0}: a saddle or concave vertex
  float3 sum = make_f3(0.0f);
  for (const float3& r : rays) sum += r;
  bool pointed = length(sum) > 1e-3f * float(rays.size());
  float3 m = pointed ? normalize(sum) : make_f3(0.0f);
  float min_cos = 1.0f;
  bool has_opposite = false;
  for (const float3& r : rays) {
    if (pointed) min_cos = std::min(min_cos, dot(r, m));
    for (const float3& s : rays) has_opposite = has_opposite || dot(r, s) < -1.0f + 1e-6f;
  }
  if (has_opposite) {
    // The cone holds the line along n = rays[0], so every edge is
    // perpendicular to n and the cone is that line times the 2D cone of
    // directions w in the edges' plane with w.e_k <= 0. That 2D cone is {0}
    // (a flat vertex, measure zero) when the edges leave no angular gap of
    // 180 degrees or more; otherwise (a corner of an open or folded sheet)
    // the piece has volume and falls back to the ball.
    float3 n = rays[0], bx, by;
    make_basis(n, bx, by);
    thread_local std::vector<float> angles;
    angles.clear();
    for (const float3& e : edges) angles.push_back(std::atan2(dot(e, by), dot(e, bx)));
    std::sort(angles.begin(), angles.end());
    float max_gap = angles.front() + 2.0f * SDF_PI - angles.back();
    for (size_t k = 1; k < angles.size(); ++k) max_gap = std::max(max_gap, angles[k] - angles[k - 1]);
    if (max_gap < SDF_PI - 1e-5f) return;
    pointed = false;
  }
  for (const float3& e : edges) w.plane(normalize(e), v);
  if (pointed && min_cos > 0.5f) {
    w.finish_layers(owner, kind, m, &v, 1, rays.data(), uint32_t(rays.size()), rho);
    return;
  }
  const float3 axes[3] = {make_f3(1, 0, 0), make_f3(0, 1, 0), make_f3(0, 0, 1)};
  for (int k = 1; k < 3; ++k) {
    w.plane(axes[k], dot(axes[k], v) + rho);
    w.plane(-axes[k], -dot(axes[k], v) + rho);
  }
  w.point(v - make_f3(rho));
  w.point(v + make_f3(rho));
  w.finish(owner, kind, axes[0], v, -rho, rho);
}

// Moves `from`'s pieces after `to`'s, in order: their indices into the
// shared planes shift by what is there.
void append_pieces(ShellPieces& to, ShellPieces&& from) {
  const uint32_t plane0 = uint32_t(to.planes.size());
  for (ShellPiece p : from.pieces) {
    p.more_planes += plane0;
    to.pieces.push_back(p);
  }
  to.bounds.insert(to.bounds.end(), from.bounds.begin(), from.bounds.end());
  to.planes.insert(to.planes.end(), from.planes.begin(), from.planes.end());
  from = ShellPieces{};
}

}  // namespace

// What every region's build reads: the welded topology, which triangles are
// planar (both made on the first build: welded), the triangles' order, the
// reach and the writers' settings.
struct ShellPieceRegions::State {
  const std::vector<PackedPrimitive>* prims = nullptr;
  std::vector<uint32_t> prim_ids, spatial_order;
  std::once_flag weld_once;
  std::atomic<bool> welded{false};
  PieceTopology topology;
  std::vector<uint8_t> planar_tri;
  DisplacementParams d;
  float margin = 0.0f, rho = 0.0f;
  bool compact = false;

  bool planar(uint32_t tri) const { return planar_tri[tri] != 0u; }
  // A feature belongs to the first triangle that has it (its owner and its
  // piece kind come from that corner).
  // faces: the owner's face pieces, first .. first + count; the edge's
  // wedge goes into one of them where that pays.
  void add_edge(uint32_t corner, PieceWriter& w, size_t first_face, size_t face_count) const {
    const PieceTopology& t = topology;
    const uint32_t k = t.edge_of_corner[corner];
    const uint32_t lo = t.edge_verts[k * 2], hi = t.edge_verts[k * 2 + 1];
    const float3 dir = normalize(t.verts[hi] - t.verts[lo]);
    thread_local std::vector<float3> inward;  // reused: no allocation per edge
    inward.clear();
    for (uint32_t i = t.edge_start[k]; i < t.edge_start[k + 1]; ++i) {
      // In the triangle's plane, perpendicular to the edge, towards the
      // triangle's third vertex.
      const uint32_t c = t.edge_corners[i], tri = c / 3, e = c % 3;
      float3 in = normalize(cross(t.triangle_normal(tri), dir));
      if (dot(in, t.corner_pos(tri * 3 + (e + 2) % 3) - t.verts[lo]) < 0.0f) in = -in;
      inward.push_back(in);
    }
    const uint32_t tri = corner / 3;
    EdgeWedge wedge;
    const size_t before = w.piece_count();
    add_edge_piece(t.verts[lo], t.verts[hi], inward, prim_ids[tri],
                   piece_kind(SDF_PIECE_EDGE, corner % 3, planar(tri)), rho, w, wedge);
    // Two faces: the other one's inward direction is the wedge's far side
    // (the owner's corner comes first among the edge's corners).
    if (!wedge.valid || inward.size() != 2 || w.piece_count() != before + 1) return;
    const float3 v[3] = {t.corner_pos(tri * 3), t.corner_pos(tri * 3 + 1), t.corner_pos(tri * 3 + 2)};
    w.merge_edge_into_face(first_face, face_count, corner % 3, wedge, inward[1], v);
    if (w.piece_count() == before + 1) w.cap_edge((*prims)[prim_ids[tri]], wedge);
  }
  void add_vertex(uint32_t corner, PieceWriter& w) const {
    const PieceTopology& t = topology;
    const uint32_t v = t.tri_verts[corner], tri = corner / 3;
    thread_local std::vector<float3> edges;
    edges.clear();
    for (uint32_t i = t.vertex_edge_start[v]; i < t.vertex_edge_start[v + 1]; ++i) {
      const uint32_t k = t.vertex_edges[i], other = t.edge_verts[k * 2] == v ? t.edge_verts[k * 2 + 1] : t.edge_verts[k * 2];
      edges.push_back(t.verts[other] - t.verts[v]);
    }
    add_vertex_piece(t.verts[v], edges, prim_ids[tri], piece_kind(SDF_PIECE_VERTEX, corner % 3, planar(tri)), rho, w);
  }
  // Triangle i along the space-filling curve, with its face pieces and the
  // edges and vertices it owns: a ray meets pieces that are neighbours in
  // space, and built feature by feature (all faces, then edges, then
  // vertices) they lay far apart in memory, each rejected piece a cache miss.
  void add_triangle(size_t i, PieceWriter& w) const {
    const PieceTopology& t = topology;
    const uint32_t tri = spatial_order[i];
    const size_t first_face = w.piece_count();
    add_face_pieces(t, tri, prim_ids[tri], rho, planar(tri), w);
    const size_t face_count = w.piece_count() - first_face;
    for (uint32_t e = 0; e < 3; ++e)
      if (t.corner_owns_edge(tri * 3 + e)) add_edge(tri * 3 + e, w, first_face, face_count);
    for (uint32_t e = 0; e < 3; ++e)
      if (t.vertex_corner[t.tri_verts[tri * 3 + e]] == tri * 3 + e) add_vertex(tri * 3 + e, w);
    w.finish_faces(first_face, face_count, *prims);
  }
};

ShellPieceRegions::ShellPieceRegions(const std::vector<PackedPrimitive>& prims, const std::vector<uint32_t>& prim_ids,
                                     const DisplacementParams& d, float margin, const BuildMonitor* monitor,
                                     bool compact)
    : s_(std::make_unique<State>()) {
  State& s = *s_;
  s.prims = &prims;
  s.prim_ids = prim_ids;
  s.spatial_order = spatial_order_of(prims, prim_ids);
  throw_if_cancelled(monitor);
  s.d = d;
  s.margin = margin;
  s.rho = make_shell_params(d).reach;
  s.compact = compact;
}

bool ShellPieceRegions::welded() const { return s_->welded.load(std::memory_order_acquire); }

void ShellPieceRegions::weld(const BuildMonitor* monitor) const {
  State& s = *s_;
  // A cancel throws out of call_once, which leaves it for the next call.
  std::call_once(s.weld_once, [&] {
    s.topology = make_piece_topology(*s.prims, s.prim_ids, monitor);
    const PieceTopology& t = s.topology;
    const size_t tris = t.triangle_count();
    s.planar_tri.resize(tris);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, tris, 4096), [&](const tbb::blocked_range<size_t>& r) {
      for (size_t tri = r.begin(); tri != r.end(); ++tri)
        s.planar_tri[tri] = triangle_is_planar(t.corner_pos(uint32_t(tri * 3)), t.corner_pos(uint32_t(tri * 3 + 1)),
                                               t.corner_pos(uint32_t(tri * 3 + 2)))
                                ? 1u
                                : 0u;
    });
    s.welded.store(true, std::memory_order_release);
  });
}

ShellPieceRegions::~ShellPieceRegions() = default;

size_t ShellPieceRegions::region_count() const {
  return (s_->prim_ids.size() + kRegionTriangles - 1) / kRegionTriangles;
}

// Region r's triangles along the space-filling curve: [first, end).
void ShellPieceRegions::triangles_of(size_t r, size_t& first, size_t& end) const {
  first = r * kRegionTriangles;
  end = std::min(s_->prim_ids.size(), first + kRegionTriangles);
}

void ShellPieceRegions::region_prims(size_t r, std::vector<uint32_t>& prims) const {
  size_t first, end;
  triangles_of(r, first, end);
  prims.clear();
  for (size_t i = first; i < end; ++i) prims.push_back(s_->prim_ids[s_->spatial_order[i]]);
}

void ShellPieceRegions::region_box(size_t r, float box[6]) const {
  Bounds b;
  size_t first, end;
  triangles_of(r, first, end);
  Bounds fields;  // of the triangles' own fields' zeros (the coarse tier's boxes)
  for (size_t i = first; i < end; ++i) {
    const PackedPrimitive& p = (*s_->prims)[s_->prim_ids[s_->spatial_order[i]]];
    for (uint32_t e = 0; e < 3; ++e) b.grow(prim_vertex(p, e));
    float3 lo, hi;
    primitive_bounds(SDF_DE_TRIANGLE, p, s_->d, lo, hi);
    fields.grow(lo);
    fields.grow(hi);
  }
  // A piece reports hits inside its slab and planes only, and those lie
  // within 2 rho of its feature (a vertex, edge or face of these triangles)
  // in every axis: rho along a face's normal, rho / cos with cos > 0.5 for a
  // cone or wedge, rho for the boxed ones. So the region finds in this box
  // every hit its pieces can report, even those the marcher's tolerance
  // accepts just off the surface. The margins and 1% absorb round-off. It
  // holds the triangles' own boxes too, which the coarse tier traces.
  const float grow = 1.01f * (2.0f * s_->rho + 3.0f * s_->margin) + 1e-6f * max_component(abs(b.hi - b.lo));
  const float3 lo = min(b.lo - make_f3(grow), fields.lo), hi = max(b.hi + make_f3(grow), fields.hi);
  const float out[6] = {lo.x, lo.y, lo.z, hi.x, hi.y, hi.z};
  std::copy(out, out + 6, box);
}

ShellPieces ShellPieceRegions::build_region(size_t r, const BuildMonitor* monitor) const {
  weld(monitor);
  constexpr size_t kPoll = 16, kPart = 256;
  size_t first, end;
  triangles_of(r, first, end);
  // In parts on oneTBB's threads, appended in order: a region built on a
  // ray's visit keeps every core busy, not only the tracing thread's.
  std::vector<ShellPieces> parts((end - first + kPart - 1) / kPart);
  tbb::parallel_for(size_t(0), parts.size(), [&](size_t j) {
    PieceWriter w(parts[j], s_->d, s_->margin, s_->compact);
    for (size_t i = first + j * kPart, part_end = std::min(end, first + (j + 1) * kPart); i < part_end; ++i) {
      // A region of the noises' pieces can take seconds (under ASan): a
      // cancel is seen within a few triangles, not at the region's end.
      if (i % kPoll == 0 && build_cancelled(monitor)) return;  // the caller throws
      s_->add_triangle(i, w);
    }
  });
  ShellPieces out = std::move(parts[0]);
  for (size_t j = 1; j < parts.size(); ++j) append_pieces(out, std::move(parts[j]));
  return out;
}

ShellPieces ShellPieceRegions::build_all(const BuildMonitor* monitor) const {
  weld(monitor);
  const PieceTopology& t = s_->topology;
  ShellPieces out;
  // At most two pieces per face and one per edge and vertex (kLayers = 1):
  // reserved, the arrays never grow by copying themselves.
  static_assert(kLayers == 1, "reserve kLayers pieces per feature");
  const size_t most_pieces = 2 * t.triangle_count() + t.edge_count() + t.verts.size();
  out.pieces.reserve(most_pieces);
  out.bounds.reserve(most_pieces * 6);
  // Regions go in batches, each appended before the next is written: all of
  // them at once held every piece twice (at a million triangles, 200 MB more
  // peak memory).
  constexpr size_t kBatch = 64;
  const size_t regions = region_count();
  for (size_t first = 0; first < regions; first += kBatch) {
    const size_t count = std::min(kBatch, regions - first);
    std::vector<ShellPieces> parts(count);
    tbb::parallel_for(size_t(0), count, [&](size_t j) {
      if (build_cancelled(monitor)) return;  // thrown below
      parts[j] = build_region(first + j, monitor);
    });
    throw_if_cancelled(monitor);
    for (ShellPieces& part : parts) append_pieces(out, std::move(part));
  }
  return out;
}

size_t ShellPieceRegions::bytes() const {
  const PieceTopology& t = s_->topology;
  auto sz = [](const auto& v) { return v.size() * sizeof(v[0]); };
  const size_t always = sz(s_->prim_ids) + sz(s_->spatial_order);
  if (!welded()) return always;  // the topology may be being written
  return always + sz(t.verts) + sz(t.tri_verts) + sz(t.edge_verts) + sz(t.edge_start) + sz(t.edge_corners) +
         sz(t.edge_of_corner) + sz(t.vertex_corner) + sz(t.vertex_edge_start) + sz(t.vertex_edges) +
         sz(s_->planar_tri);
}

ShellPieces build_shell_pieces(const std::vector<PackedPrimitive>& prims, const std::vector<uint32_t>& prim_ids,
                               const DisplacementParams& d, float margin, const BuildMonitor* monitor,
                               bool compact) {
  return ShellPieceRegions(prims, prim_ids, d, margin, monitor, compact).build_all(monitor);
}

}  // namespace sdf
