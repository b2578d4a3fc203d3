// How one shell piece is written (scene/shell_pieces.cpp): its planes, its
// box and the height band where it can hold a zero. Internal to the piece
// build; a header so that the region-by-region build shares it.
#pragma once
#include <algorithm>
#include <cmath>
#include <vector>

#include "core/displacement.h"
#include "core/shell_piece.h"
#include "scene/piece_range.h"
#include "scene/scene.h"
#include "scene/shell_pieces.h"

namespace sdf {
namespace shell_detail {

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

// An edge piece's sector: the points a + x (b - a) + u l / u.m, x in [0, 1],
// u between u1 and u2, l its band's heights along m.
struct EdgeWedge {
  float3 a, b, u1, u2, m;
  bool valid;
};

// How much a face's band may grow (as a fraction of it) to take an edge's
// wedge in (merge_edge_into_face): the grown band is marched over the whole
// face. callgrind, one thread, 80x60, bunny sinxyz large against no merging:
// -3.0 % instructions at 0, -4.9 % at 0.25 and 1; Suzanne 0, +0.7 %, +3.3 %.
constexpr float kWedgeBandGrowth = 0.25f;

// An edge piece keeps its cap only where the cap cuts its box's surface to
// under this fraction.
constexpr float kCapMinShrink = 0.95f;

// Accumulates one piece: its slab, its planes and the box of what it holds.
class PieceWriter {
  // A face piece's open edge, until finish_faces: the edge's own plane and
  // the corners of its wedge (whose hull the wedge is).
  struct OpenEdge {
    size_t face;
    float4 own_plane;
    float3 wedge[8];
  };

 public:
  // d must outlive the writer.
  PieceWriter(ShellPieces& out, const DisplacementParams& d, float margin, bool compact)
      : out_(out),
        d_(d),
        octaves_(make_octave_table(d)),
        margin_(margin),
        feature_freq_(feature_freq(d)),
        compact_(compact),
        caps_(d.op == SDF_OP_SINXYZ && displacement_curvature_of(d) > 0.0f) {}
  size_t piece_count() const { return out_.pieces.size(); }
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

  // Folds the last piece, edge `e` of the owner's triangle v (its wedge
  // w), into one of the owner's one-sided face pieces first .. first +
  // count, on the side the wedge leans to: the face's plane at e gives way
  // to the wedge's far plane (through e, normal far, the other face's inward
  // direction) and the face's band grows to the wedge's heights, where the
  // joined box has less surface than the two (as merge_back_side). Only
  // where that face piece holds the whole wedge and keeps its own prism,
  // and its band grows by at most kWedgeBandGrowth.
  void merge_edge_into_face(size_t first, size_t count, uint32_t e, const EdgeWedge& w, float3 far,
                            const float3* v) {
    const size_t edge = out_.pieces.size() - 1;
    const ShellPiece ep = out_.pieces[edge];
    const float e_lo = ep.slab_lo + margin_, e_hi = ep.slab_hi - margin_;
    float3 q[8];
    const int nq = 8;
    wedge_corners(w, e_lo, e_hi, q);
    const float4 far_plane = make_f4(far.x, far.y, far.z, dot(far, w.a) + margin_);
    for (size_t f = first; f < first + count; ++f) {
      ShellPiece& fp = out_.pieces[f];
      const PieceSide face = piece_side(fp, 0);
      const float3 axis = face.n;
      if (piece_is_two_sided(fp) || (fp.kind & SDF_PIECE_OPEN_EDGE) != 0u || !(dot(axis, w.m) > 0.0f))
        continue;
      const float face_lo = face.lo + margin_, face_hi = face.hi - margin_;
      float lo = face_lo, hi = face_hi;
      bool holds = true;
      for (int i = 0; i < nq && holds; ++i) {
        for (uint32_t j = 0; j < 3; ++j) {
          const float4 pl = fp.planes[1 + j];
          if (j != e && dot(make_f3(pl.x, pl.y, pl.z), q[i]) > pl.w) holds = false;
        }
        const float height = dot(axis, q[i]) - face.w;
        lo = std::min(lo, height);
        hi = std::max(hi, height);
      }
      // The face's own prism (band corners) on the inner side of the far plane.
      for (int k = 0; k < 3 && holds; ++k)
        for (float l : {face_lo, face_hi})
          if (dot(far, v[k] + axis * l) > far_plane.w - 0.5f * margin_) holds = false;
      if (!holds) return;
      if ((face_lo - lo) + (hi - face_hi) > kWedgeBandGrowth * (face_hi - face_lo)) return;
      Bounds prism;
      for (int k = 0; k < 3; ++k)
        for (float l : {lo, hi}) prism.grow(v[k] + axis * l);
      float joined[6];
      const float* fb = &out_.bounds[f * 6];
      const float* eb = &out_.bounds[edge * 6];
      for (int a = 0; a < 3; ++a) {
        joined[a] = std::min((&prism.lo.x)[a] - margin_, eb[a]);
        joined[a + 3] = std::max((&prism.hi.x)[a] + margin_, eb[a + 3]);
      }
      if (box_surface(joined) >= box_surface(fb) + box_surface(eb)) return;
      const uint32_t local_bits = SDF_PIECE_LOCAL_MASK << SDF_PIECE_LOCAL_SHIFT;
      fp.kind = (fp.kind & ~local_bits) | (e << SDF_PIECE_LOCAL_SHIFT) | SDF_PIECE_OPEN_EDGE;
      // The edge's own plane goes to the shared array with the face's cap,
      // once the triangle's pieces are done (finish_faces).
      OpenEdge open{f, fp.planes[1 + e], {}};
      std::copy(q, q + 8, open.wedge);
      open_edges_.push_back(open);
      fp.planes[1 + e] = far_plane;
      out_.planes.resize(ep.more_planes);  // the edge piece's planes were the last
      fp.slab_lo = lo - margin_;
      fp.slab_hi = hi + margin_;
      std::copy(joined, joined + 6, &out_.bounds[f * 6]);
      out_.pieces.pop_back();
      out_.bounds.resize(out_.bounds.size() - 6);
      return;
    }
  }

  // Writes what the face pieces first .. first + count of one triangle keep
  // in the shared array, once its edges have been folded in: an open edge's
  // own plane, then the cap (piece_cap_clip) where h has a curvature bound.
  void finish_faces(size_t first, size_t count, const std::vector<PackedPrimitive>& prims) {
    for (size_t f = first; f < first + count; ++f) {
      ShellPiece& fp = out_.pieces[f];
      fp.more_planes = uint32_t(out_.planes.size());
      const OpenEdge* open = nullptr;
      for (const OpenEdge& o : open_edges_)
        if (o.face == f) open = &o;
      if (open) out_.planes.push_back(open->own_plane);
      if (caps_ && !piece_is_two_sided(fp) && (fp.kind & SDF_PIECE_NO_CORE) == 0u)
        write_face_cap(f, prims[fp.owner], open);
    }
    open_edges_.clear();
  }

  // The last piece, edge wedge w's (not folded into a face), gets a cap on
  // the side of its owner's plane the wedge leans to, where h has a
  // curvature bound; its box is cut to the wedge's hull below the cap.
  void cap_edge(const PackedPrimitive& prim, const EdgeWedge& w) {
    const size_t f = out_.pieces.size() - 1;
    const ShellPiece& ep = out_.pieces[f];
    if (!caps_ || (ep.kind & SDF_PIECE_NO_CORE) != 0u) return;
    float3 n = prim_face_normal(prim);
    if (dot(n, w.m) < 0.0f) n = -n;
    float3 hull[8];
    wedge_corners(w, ep.slab_lo + margin_, ep.slab_hi - margin_, hull);
    write_cap(f, prim, n, dot(n, prim_v0(prim)), hull, 8, kWedgeEdges, 12, nullptr, true);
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

  // Corners as merge_edge_into_face lists them: 4 apex + 2 u + l.
  static constexpr int kWedgeEdges[12][2] = {{0, 4}, {1, 5}, {2, 6}, {3, 7}, {0, 2}, {1, 3},
                                             {4, 6}, {5, 7}, {0, 1}, {2, 3}, {4, 5}, {6, 7}};
  // Prism corners 2i, 2i + 1: vertex i at the band's bottom, top.
  static constexpr int kPrismEdges[9][2] = {{0, 1}, {2, 3}, {4, 5}, {0, 2}, {2, 4},
                                            {4, 0}, {1, 3}, {3, 5}, {5, 1}};

  static void wedge_corners(const EdgeWedge& w, float lo, float hi, float3* q) {
    int nq = 0;
    for (float3 apex : {w.a, w.b})
      for (float3 u : {w.u1, w.u2})
        for (float l : {lo, hi}) q[nq++] = apex + u * (l / dot(u, w.m));
  }

  // Face piece f's cap: its side of the owner's plane; the hull its zeros
  // lie in is its prism, and its open edge's wedge.
  void write_face_cap(size_t f, const PackedPrimitive& prim, const OpenEdge* open) {
    const ShellPiece& fp = out_.pieces[f];
    const PieceSide side = piece_side(fp, 0);
    float3 hull[6];
    const float3 v[3] = {prim_v0(prim), prim_v1(prim), prim_v2(prim)};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 2; ++j) {
        const float l = j == 0 ? fp.slab_lo + margin_ : fp.slab_hi - margin_;
        hull[i * 2 + j] = v[i] + side.n * (l - (dot(side.n, v[i]) - side.w));
      }
    write_cap(f, prim, side.n, side.w, hull, 6, kPrismEdges, 9, open ? open->wedge : nullptr, false);
  }

  // Piece f's cap (piece_cap_clip) on side (n, w) of its owner's plane,
  // about c = piece_cap_center, in double (sinxyz's h and gradient: caps_)
  // from the float c the march computes. W0 carries the margin, the float error of h and of dot(n + a,
  // p) at these magnitudes, and k (2 R delta + delta^2) for a c the device
  // computes up to delta = 1e-6 |c| away (other rounding or contraction), R
  // the box's diagonal. Then the box: the zeros lie in the hull (corners q,
  // edges e; and a second hull, a face's open wedge) on the inner side of the
  // cap's plane taken at the farthest corner from c, so the box becomes that
  // cut hull's where smaller. A cut polytope's box is that of its corners
  // inside and of its edges' crossings of the plane.
  void write_cap(size_t f, const PackedPrimitive& prim, float3 n, float w, const float3* q, int corners,
                 const int (*edges)[2], int edge_count, const float3* wedge, bool drop_unless_shrunk) {
    ShellPiece& fp = out_.pieces[f];
    const float3 cf = piece_cap_center(prim, fp);
    const double c[3] = {cf.x, cf.y, cf.z}, s = d_.scale, fr = d_.freq;
    double sn[3], cs[3];
    for (int i = 0; i < 3; ++i) {
      sn[i] = std::sin(fr * c[i]);
      cs[i] = std::cos(fr * c[i]);
    }
    const double h = s * sn[0] * sn[1] * sn[2];
    const double a[3] = {s * fr * cs[0] * sn[1] * sn[2], s * fr * sn[0] * cs[1] * sn[2],
                         s * fr * sn[0] * sn[1] * cs[2]};
    float* box = &out_.bounds[f * 6];
    double mag = 0.0, diag2 = 0.0;
    for (int i = 0; i < 3; ++i) {
      mag = std::max({mag, std::fabs(double(box[i])), std::fabs(double(box[i + 3]))});
      diag2 += (double(box[i + 3]) - box[i]) * (double(box[i + 3]) - box[i]);
    }
    const double lip = std::fabs(s * fr), delta = 1e-6 * mag, k = 0.5 * double(displacement_curvature_of(d_));
    const double slack = margin_ + 3.0 * std::fabs(s) * (1e-7 + 6e-8 * std::fabs(fr) * mag) +
                         4e-7 * (1.0 + lip) * mag + k * (2.0 * std::sqrt(diag2) * delta + delta * delta);
    const double w0 = double(w) + double(d_.offset) - h + a[0] * c[0] + a[1] * c[1] + a[2] * c[2] + slack;
    const float3 m = make_f3(float(double(n.x) + a[0]), float(double(n.y) + a[1]), float(double(n.z) + a[2]));
    out_.planes.push_back(make_f4(m.x, m.y, m.z, float(w0 + 1e-6 * std::fabs(w0))));
    fp.kind |= SDF_PIECE_CAP;
    double r = 0.0;
    for (int i = 0; i < corners; ++i) r = std::max(r, double(length(q[i] - cf)));
    if (wedge)
      for (int i = 0; i < 8; ++i) r = std::max(r, double(length(wedge[i] - cf)));
    r += 2.0 * margin_;
    const double wmax = w0 + k * r * r;
    Bounds cut;
    auto clip = [&](const float3* p, int count, const int(*e)[2], int e_count) {
      for (int i = 0; i < count; ++i)
        if (double(dot(m, p[i])) <= wmax) cut.grow(p[i]);
      for (int i = 0; i < e_count; ++i) {
        const float3 p0 = p[e[i][0]], p1 = p[e[i][1]];
        const double b0 = double(dot(m, p0)) - wmax, b1 = double(dot(m, p1)) - wmax;
        if ((b0 <= 0.0) != (b1 <= 0.0)) cut.grow(p0 + (p1 - p0) * float(b0 / (b0 - b1)));
      }
    };
    clip(q, corners, edges, edge_count);
    if (wedge) clip(wedge, 8, kWedgeEdges, 12);
    if (cut.empty()) return;
    float cut_box[6];
    for (int i = 0; i < 3; ++i) {  // never past the box it had
      cut_box[i] = std::max(box[i], (&cut.lo.x)[i] - margin_);
      cut_box[i + 3] = std::min(box[i + 3], (&cut.hi.x)[i] + margin_);
    }
    if (drop_unless_shrunk && !(box_surface(cut_box) < kCapMinShrink * box_surface(box))) {
      out_.planes.pop_back();
      fp.kind &= ~SDF_PIECE_CAP;
      return;
    }
    std::copy(cut_box, cut_box + 6, box);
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
  std::vector<OpenEdge> open_edges_;
  // Whether pieces get caps: h has a curvature bound, and write_cap
  // evaluates it (sinxyz only).
  bool caps_;
  Bounds box_;
};

}  // namespace shell_detail
}  // namespace sdf
