#include "scene/shell_pieces.h"

#include "core/shell_params.h"
#include "scene/piece_range.h"
#include "scene/piece_topology.h"
#include "scene/scene.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace sdf {
namespace {

// Layers per tall piece (fixed: memory follows the amplitude only through
// merge_back_side).
// Measured with 3 (before the zero bands): calls per ray on the bunny fell
// from 26 to 18 but render time did not, while suzanne's calls and the BVH
// memory grew. With the bands, 2 layers: bunny sinxyz large calls -18%, the
// small cases +60% calls and slower, twice the memory. So 1.
constexpr int kLayers = 1;
// Cells per axis of the grid that zero_band bounds h over after its first
// pass (640x480 bunny, calls per ray; build times of Suzanne at 991k
// triangles). sinxyz's cells cost two interval products: 6 (large 12.9 ->
// 10.0, render -6% against 4's 11.1; build 8.8 -> 11.1 s). The noises' cost
// a displacement_range each: 2 then 3 (fbm large 13.1 -> 7.2; build 15 ->
// 21 s; 2 then 2: 8.3 calls, 18 s; 3 then 3: 24.7 s).
constexpr int kSinxyzSplit = 6;
constexpr int kNoiseSplit[2] = {2, 3};
// The grid only pays where h curves across the box: a box under 1 / f of
// sinxyz (in radians) or under one cell of the top noise octave gets the
// box's own range. Calls per ray on the bench (320x240) stayed the same
// (bunny fbm large 6.95, sinxyz large 9.82) while the build of Suzanne at
// 991k triangles with the small amplitude, whose boxes nearly all fall
// under it, went from 16.2 to 9.1 s (sinxyz) and 21.9 to 12.6 s (fbm). At 2
// the bunny's calls grew (sinxyz large +2 %, fbm large +4 %, fbm small
// +26 %). The large amplitude's tall boxes keep the
// grid: there (fbm, 991k) it costs 17 s of build and saves 30-45 % of the
// render's time.
constexpr float kGridMinPhase = 1.0f;

// Accumulates one piece: its slab, its planes and the box of what it holds.
class PieceWriter {
 public:
  PieceWriter(ShellPieces& out, const DisplacementParams& d, float margin, bool compact)
      : out_(out),
        d_(d),
        octaves_(make_octave_table(d)),
        margin_(margin),
        feature_freq_(feature_freq(d)),
        compact_(compact) {}
  // A writer into `out` with the settings of `like` (a parallel chunk's).
  PieceWriter(ShellPieces& out, const PieceWriter& like)
      : out_(out),
        d_(like.d_),
        octaves_(like.octaves_),
        margin_(like.margin_),
        feature_freq_(like.feature_freq_),
        compact_(like.compact_) {}
  void plane(float3 n, float3 through) { plane(n, dot(n, through)); }
  void plane(float3 n, float c) { planes_.push_back(make_f4(n.x, n.y, n.z, c + margin_)); }
  void point(float3 p) { box_.grow(p); }

  // One piece: slab lo <= axis.(p - origin) <= hi, its box from point().
  void finish(uint32_t owner, uint32_t kind, float3 axis, float3 origin, float lo, float hi) {
    flush_planes(axis, origin);
    push_piece(owner, kind, lo, hi, box_);
    box_ = Bounds();
  }

  // A cone or prism along axis over heights [0, rho], cut into kLayers: the
  // section at height l holds apex + ray * (l / ray.axis) for each apex and
  // ray, so a layer's box is the box of its two end sections. The heights
  // are then narrowed to where the piece can hold a zero (zero_band), here
  // while the cone is at hand: a pass over all pieces afterwards had to keep
  // every cone (at a million triangles, 160 MB more).
  void finish_layers(uint32_t owner, uint32_t kind, float3 axis, const float3* apexes, uint32_t apex_count,
                     const float3* rays, uint32_t ray_count, float rho) {
    flush_planes(axis, apexes[0]);
    const Layered cone{out_.pieces.size(), axis, apexes, apex_count, rays, ray_count};
    for (int j = 0; j < kLayers; ++j) {
      float l0 = rho * float(j) / float(kLayers), l1 = rho * float(j + 1) / float(kLayers);
      push_piece(owner, kind, l0, l1, section_box(cone, l0, l1));
    }
    box_ = Bounds();
    float lo = 0.0f, hi = rho;
    zero_band(cone, lo, hi);
    set_layers(cone, lo, hi);
  }

  // Folds the last piece, a face's back, into the one before it, the same
  // face's front (the same edge planes): its band and its box, where the
  // box of both has no more surface than the two boxes (rays meet a box
  // about in proportion to its surface), or always when compact. A tall
  // band around a small or tilted face stays two pieces: joined, its box
  // grew in every axis and the bunny's calls per ray with the large
  // amplitude rose by half.
  void merge_back_side() {
    static_assert(kLayers == 1, "a face's sides are its last two pieces");
    const size_t n = out_.pieces.size();
    float* fb = &out_.bounds[(n - 2) * 6];
    const float* bb = &out_.bounds[(n - 1) * 6];
    float both[6];
    for (int a = 0; a < 3; ++a) {
      both[a] = std::min(fb[a], bb[a]);
      both[a + 3] = std::max(fb[a + 3], bb[a + 3]);
    }
    if (!compact_ && box_surface(both) > box_surface(fb) + box_surface(bb)) return;
    ShellPiece& front = out_.pieces[n - 2];
    front.kind |= SDF_PIECE_TWO_SIDED;
    front.back_lo = out_.pieces[n - 1].slab_lo;
    front.back_hi = out_.pieces[n - 1].slab_hi;
    std::copy(both, both + 6, fb);
    out_.pieces.pop_back();
    out_.bounds.resize(out_.bounds.size() - 6);
  }

  // Moves another writer's pieces (written in parallel, from its own
  // ShellPieces) after this one's, in order: their indices into the shared
  // planes shift by what is here.
  void append(PieceWriter& o) {
    const size_t plane0 = out_.planes.size();
    for (ShellPiece p : o.out_.pieces) {
      p.more_planes += uint32_t(plane0);
      out_.pieces.push_back(p);
    }
    out_.bounds.insert(out_.bounds.end(), o.out_.bounds.begin(), o.out_.bounds.end());
    out_.planes.insert(out_.planes.end(), o.out_.planes.begin(), o.out_.planes.end());
    o.out_ = ShellPieces{};
  }

 private:
  // The piece's plane list: its slab plane, then the half-spaces.
  void flush_planes(float3 axis, float3 origin) {
    piece_planes_.assign(1, make_f4(axis.x, axis.y, axis.z, dot(axis, origin)));
    piece_planes_.insert(piece_planes_.end(), planes_.begin(), planes_.end());
    planes_.clear();
  }
  // The first planes go inline with the piece (one read for a face piece),
  // the rest to the shared array.
  void push_piece(uint32_t owner, uint32_t kind, float lo, float hi, const Bounds& b) {
    ShellPiece p{};
    p.owner = owner;
    p.kind = kind;
    p.plane_count = uint32_t(piece_planes_.size());
    p.more_planes = uint32_t(out_.planes.size());
    p.slab_lo = lo - margin_;
    p.slab_hi = hi + margin_;
    for (size_t i = 0; i < piece_planes_.size(); ++i) {
      if (i < SDF_PIECE_INLINE_PLANES) p.planes[i] = piece_planes_[i];
      else out_.planes.push_back(piece_planes_[i]);
    }
    out_.pieces.push_back(p);
    out_.bounds.resize(out_.bounds.size() + 6);
    write_bounds(out_.pieces.size() - 1, b);
  }

  // Half the surface of a box (lo xyz, hi xyz).
  static float box_surface(const float* b) {
    float x = b[3] - b[0], y = b[4] - b[1], z = b[5] - b[2];
    return x * y + y * z + z * x;
  }

  // Piece i's box: b grown by the margin.
  void write_bounds(size_t i, const Bounds& b) {
    float3 blo = b.lo - make_f3(margin_), bhi = b.hi + make_f3(margin_);
    float* o = &out_.bounds[i * 6];
    o[0] = blo.x;
    o[1] = blo.y;
    o[2] = blo.z;
    o[3] = bhi.x;
    o[4] = bhi.y;
    o[5] = bhi.z;
  }

  // A finish_layers() cone: its pieces first_piece .. + kLayers, its apexes
  // and its rays (the caller's, during finish_layers only).
  struct Layered {
    size_t first_piece;
    float3 axis;
    const float3* apex;
    uint32_t apexes;
    const float3* ray;
    uint32_t rays;
  };

  Bounds section_box(const Layered& c, float l0, float l1) const {
    Bounds b;
    const float3 *apex = c.apex, *ray = c.ray;
    for (uint32_t a = 0; a < c.apexes; ++a)
      for (uint32_t k = 0; k < c.rays; ++k)
        for (float l : {l0, l1}) b.grow(apex[a] + ray[k] * (l / dot(ray[k], c.axis)));
    return b;
  }

  // Rewrites the layers of cone c to cover heights [lo, hi].
  void set_layers(const Layered& c, float lo, float hi) {
    for (int j = 0; j < kLayers; ++j) {
      float l0 = lo + (hi - lo) * float(j) / float(kLayers), l1 = lo + (hi - lo) * float(j + 1) / float(kLayers);
      size_t i = c.first_piece + size_t(j);
      out_.pieces[i].slab_lo = l0 - margin_;
      out_.pieces[i].slab_hi = l1 + margin_;
      write_bounds(i, section_box(c, l0, l1));
    }
  }

  // Narrows [lo, hi] to the heights of the zeros the piece can hold. A zero
  // at distance D from the feature has D = r - h, with h inside
  // displacement_range over the piece's box (grown by the margin); its height
  // along axis is D times the cosine of its direction to axis, between the
  // rays' smallest cosine and 1. A smaller box gives a tighter range, so a few
  // passes. The pieces stay as many (up to merge_back_side); only their
  // boxes shrink where h varies little.
  void zero_band(const Layered& c, float& lo, float& hi) const {
    float min_cos = 1.0f;
    const float3* ray = c.ray;
    for (uint32_t k = 0; k < c.rays; ++k) min_cos = std::min(min_cos, dot(ray[k], c.axis));
    for (int pass = 0; pass < 3; ++pass) {
      float hmin, hmax;
      int m = pass == 0 ? 1 : (d_.op == SDF_OP_SINXYZ ? kSinxyzSplit : kNoiseSplit[pass - 1]);
      range_over_piece(c, lo, hi, m, hmin, hmax);
      float new_lo = std::max(lo, (d_.offset - hmax) * min_cos), new_hi = std::min(hi, d_.offset - hmin);
      if (!(new_lo <= new_hi)) return;  // float trouble: keep the last band, which is sound
      bool settled = new_lo - lo + hi - new_hi < 0.01f * (hi - lo);
      lo = new_lo;
      hi = new_hi;
      if (settled) return;
    }
  }

  // The range of h over the part of the piece's box (grown by the margin)
  // near the piece (range_near_piece), its slab cut to [lo, hi].
  void range_over_piece(const Layered& c, float lo, float hi, int m, float& hmin, float& hmax) const {
    Bounds b = section_box(c, lo, hi);
    if (length(b.hi - b.lo) * feature_freq_ < kGridMinPhase) m = 1;
    range_near_piece(d_, octaves_, out_.pieces[c.first_piece], out_.planes, lo - 2.0f * margin_, hi + 2.0f * margin_,
                     margin_, b.lo - make_f3(margin_), b.hi + make_f3(margin_), m, hmin, hmax);
  }

  // Radians per unit of sinxyz, cells per unit of cells and of the fractal
  // noises' top octave.
  static float feature_freq(const DisplacementParams& d) {
    if (d.op != SDF_OP_FBM && d.op != SDF_OP_RIDGED) return std::fabs(d.freq);
    return std::fabs(d.freq) * std::pow(std::max(std::fabs(d.lacunarity), 1.0f), float(displacement_octaves(d) - 1));
  }

  ShellPieces& out_;
  const DisplacementParams& d_;
  OctaveTable octaves_;
  float margin_;
  float feature_freq_;
  bool compact_;
  std::vector<float4> planes_, piece_planes_;
  Bounds box_;
};

// ShellPiece::kind for a piece of `kind` whose feature is the owner's vertex
// or edge `local`; slivers get no core (their distance is not the plane's).
uint32_t piece_kind(uint32_t kind, uint32_t local, bool planar) {
  return kind | (local << SDF_PIECE_LOCAL_SHIFT) | (planar ? 0u : SDF_PIECE_NO_CORE);
}

// Face pieces: the right prism over the triangle, one half per side, each
// band cut as a piece of its own; merged into one where that pays.
void add_face_pieces(const PieceTopology& t, size_t tri, float rho, bool planar, PieceWriter& w) {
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
    w.finish_layers(t.owners[tri], piece_kind(SDF_PIECE_FACE, 0, planar), axis, v, 3, &axis, 1, rho);
  }
  w.merge_back_side();
}

// Edge piece: points whose closest point is inside edge (a, b): directions
// u perpendicular to the edge with u.w_k <= 0 for every incident triangle.
void add_edge_piece(float3 a, float3 b, const std::vector<float3>& inward, uint32_t owner, uint32_t kind,
                    float rho, PieceWriter& w) {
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

// emit(i, writer) for i in [0, n), in parallel chunks with writers of their
// own (writer's settings), appended to `writer` in order: the same pieces, in
// the same order, as one serial loop.
template <class Emit>
void emit_in_parallel(PieceWriter& writer, size_t n, const BuildMonitor* monitor, const Emit& emit) {
  constexpr size_t kChunk = 4096, kPoll = 16;
  // Chunks go in batches, each appended before the next is written: all of
  // them at once held every piece twice (at a million triangles, 200 MB more
  // peak memory).
  constexpr size_t kBatch = 64;
  const size_t chunks = (n + kChunk - 1) / kChunk;
  for (size_t first = 0; first < chunks; first += kBatch) {
    const size_t count = std::min(kBatch, chunks - first);
    std::vector<std::unique_ptr<ShellPieces>> outs(count);
    std::vector<std::unique_ptr<PieceWriter>> writers(count);
    tbb::parallel_for(size_t(0), count, [&](size_t j) {
      if (build_cancelled(monitor)) return;  // the caller throws
      outs[j] = std::make_unique<ShellPieces>();
      writers[j] = std::make_unique<PieceWriter>(*outs[j], writer);
      const size_t c = first + j;
      for (size_t i = c * kChunk, end = std::min(n, (c + 1) * kChunk); i < end; ++i) {
        // A chunk of the noises' pieces can take seconds (under ASan): a
        // cancel is seen within a few triangles, not at the chunk's end.
        if (i % kPoll == 0 && build_cancelled(monitor)) return;  // the caller throws
        emit(i, *writers[j]);
      }
    });
    throw_if_cancelled(monitor);
    for (size_t j = 0; j < count; ++j) {
      writer.append(*writers[j]);
      writers[j].reset();
      outs[j].reset();
    }
  }
}

}  // namespace

ShellPieces build_shell_pieces(const std::vector<PackedPrimitive>& prims, const std::vector<uint32_t>& prim_ids,
                               const DisplacementParams& d, float margin, const BuildMonitor* monitor,
                               bool compact) {
  ShellPieces out;
  const PieceTopology t = make_piece_topology(prims, prim_ids, monitor);
  const size_t tris = t.triangle_count();
  // At most two pieces per face and one per edge and vertex (kLayers = 1):
  // reserved, the arrays never grow by copying themselves.
  static_assert(kLayers == 1, "reserve kLayers pieces per feature");
  const size_t most_pieces = 2 * tris + t.edge_count() + t.verts.size();
  out.pieces.reserve(most_pieces);
  out.bounds.reserve(most_pieces * 6);
  PieceWriter writer(out, d, margin, compact);
  const float rho = make_shell_params(d).reach;
  std::vector<uint8_t> planar_tri(tris);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, tris, 4096), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t tri = r.begin(); tri != r.end(); ++tri)
      planar_tri[tri] = triangle_is_planar(t.corner_pos(uint32_t(tri * 3)), t.corner_pos(uint32_t(tri * 3 + 1)),
                                           t.corner_pos(uint32_t(tri * 3 + 2)))
                            ? 1u
                            : 0u;
  });
  // A feature belongs to the first triangle that has it (its owner and its
  // piece kind come from that corner).
  auto add_edge = [&](uint32_t corner, PieceWriter& w) {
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
    add_edge_piece(t.verts[lo], t.verts[hi], inward, t.owners[tri],
                   piece_kind(SDF_PIECE_EDGE, corner % 3, planar_tri[tri] != 0u), rho, w);
  };
  auto add_vertex = [&](uint32_t corner, PieceWriter& w) {
    const uint32_t v = t.tri_verts[corner], tri = corner / 3;
    thread_local std::vector<float3> edges;
    edges.clear();
    for (uint32_t i = t.vertex_edge_start[v]; i < t.vertex_edge_start[v + 1]; ++i) {
      const uint32_t k = t.vertex_edges[i], other = t.edge_verts[k * 2] == v ? t.edge_verts[k * 2 + 1] : t.edge_verts[k * 2];
      edges.push_back(t.verts[other] - t.verts[v]);
    }
    add_vertex_piece(t.verts[v], edges, t.owners[tri], piece_kind(SDF_PIECE_VERTEX, corner % 3, planar_tri[tri] != 0u),
                     rho, w);
  };
  // Triangle by triangle along the space-filling curve, each with its face
  // pieces and the edges and vertices it owns: a ray meets pieces that are
  // neighbours in space, and built feature by feature (all faces, then
  // edges, then vertices) they lay far apart in memory, each rejected piece
  // a cache miss.
  emit_in_parallel(writer, tris, monitor, [&](size_t i, PieceWriter& w) {
    const uint32_t tri = t.spatial_order[i];
    add_face_pieces(t, tri, rho, planar_tri[tri] != 0u, w);
    for (uint32_t e = 0; e < 3; ++e)
      if (t.corner_owns_edge(tri * 3 + e)) add_edge(tri * 3 + e, w);
    for (uint32_t e = 0; e < 3; ++e)
      if (t.vertex_corner[t.tri_verts[tri * 3 + e]] == tri * 3 + e) add_vertex(tri * 3 + e, w);
  });
  return out;
}

}  // namespace sdf
