// The property the fast path's exactness rests on (core/shell_piece.h): every
// zero of the union field min_i F_i lies inside a shell piece whose owner
// triangle is a closest one there (its field equals the union's). Zeros are
// found by bisection of the brute-force union field along random segments
// leaving the mesh, so the check is independent of the pieces and the
// marcher; it fails when a piece is cut too short (the height band of
// build_shell_pieces 5% short at the top leaves 8-9 of ~600 points out).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/field.h"
#include "scene/gltf_loader.h"
#include "scene/packing.h"
#include "scene/shell_pieces.h"

namespace {

float union_field(const std::vector<PackedPrimitive>& prims, const DisplacementParams& d, float3 p) {
  float best = SDF_FLT_MAX;
  for (const PackedPrimitive& prim : prims) best = std::min(best, field_eval(SDF_DE_TRIANGLE, prim, d, p));
  return best;
}

// Whether a piece's cap (core/shell_piece.h) lets p be a zero: the march's
// own clip, on the segment [p, p].
bool cap_admits(const ShellPiece& piece, const std::vector<float4>& more, const PackedPrimitive& prim,
                const DisplacementParams& d, float3 p) {
  if ((piece.kind & SDF_PIECE_CAP) == 0u) return true;
  float t0 = 0.0f, t1 = 0.0f;
  const float3 n = make_f3(piece.planes[0].x, piece.planes[0].y, piece.planes[0].z);
  return piece_cap_clip(make_ray(p, n, 0.0f, 1.0f), piece, more.data(), piece_cap_center(prim, piece),
                        0.5f * displacement_curvature_of(d), t0, t1);
}

bool in_box(const float* box, float3 p) {
  return p.x >= box[0] && p.y >= box[1] && p.z >= box[2] && p.x <= box[3] && p.y <= box[4] && p.z <= box[5];
}

// inset > 0: at least that far inside its slab and half-spaces.
bool piece_holds(const ShellPiece& piece, const std::vector<float4>& more, float3 p, float inset = 0.0f) {
  float4 slab = piece.planes[0];
  float s = slab.x * p.x + slab.y * p.y + slab.z * p.z - slab.w;
  bool two_sided = (piece.kind & SDF_PIECE_TWO_SIDED) != 0u;  // also -s in the back's band
  if (!(s >= piece.slab_lo + inset && s <= piece.slab_hi - inset) &&
      !(two_sided && -s >= piece.back_lo + inset && -s <= piece.back_hi - inset))
    return false;
  for (uint32_t i = 1; i < piece.plane_count; ++i) {
    float4 pl = piece_plane(piece, more.data(), i);
    if (pl.x * p.x + pl.y * p.y + pl.z * p.z > pl.w - inset) return false;
  }
  return true;
}

// Where a capped piece's box must hold its owner's zeros: an edge piece's
// wedge, inside by twice the margin (the margins are the neighbours'); a
// face piece, over its triangle (a joined face's zeros past its hull, in
// its margins, are not all in its box even uncut).
bool box_must_hold(const ShellPiece& piece, const std::vector<float4>& more, const PackedPrimitive& prim,
                   float margin, float3 p) {
  if ((piece.kind & SDF_PIECE_KIND_MASK) == SDF_PIECE_EDGE) return piece_holds(piece, more, p, 2.0f * margin);
  const float3 v0 = prim_v0(prim), v1 = prim_v1(prim), v2 = prim_v2(prim), n = cross(v1 - v0, v2 - v0);
  return dot(cross(v1 - v0, p - v0), n) >= 0.0f && dot(cross(v2 - v1, p - v1), n) >= 0.0f &&
         dot(cross(v0 - v2, p - v2), n) >= 0.0f;
}

// Suzanne's packed triangles, all marched, and its bounding-box diagonal.
struct Mesh {
  std::vector<PackedPrimitive> prims;
  std::vector<uint32_t> ids;
  float diag;
};

Mesh load_suzanne() {
  sdf::PackedScene packed =
      sdf::pack_scene(sdf::load_gltf(std::string(SDF_MODELS_DIR) + "/suzanne.glb"), sdf::PackOptions{});
  Mesh m{packed.prims, std::vector<uint32_t>(packed.prims.size()), packed.bounds.diagonal()};
  for (uint32_t i = 0; i < m.ids.size(); ++i) m.ids[i] = i;
  return m;
}

struct OpCase {
  const char* name;
  int op;
  float amplitude;          // fraction of the bounding-box diagonal
  float wavelength = 0.05f;  // fraction of the diagonal
  bool compact = false;      // every face one two-sided piece
};

TEST(ShellPieces, EveryZeroLiesInAPieceOfAClosestTriangle) {
  const auto [prims, ids, diag] = load_suzanne();
  float margin = 4.0f * 1e-6f * diag;
  std::mt19937 rng(21);
  std::uniform_real_distribution<float> u01(0.0f, 1.0f), u(-1.0f, 1.0f);
  size_t open_edge_pieces = 0;
  for (OpCase c : {OpCase{"sinxyz small", SDF_OP_SINXYZ, 0.003f}, OpCase{"sinxyz large", SDF_OP_SINXYZ, 0.012f},
                   OpCase{"fbm large", SDF_OP_FBM, 0.012f}, OpCase{"sinxyz long", SDF_OP_SINXYZ, 0.012f, 0.25f},
                   OpCase{"compact", SDF_OP_SINXYZ, 0.012f, 0.05f, true}}) {
    float wavelength = c.wavelength * diag;
    float freq = c.op == SDF_OP_SINXYZ ? 2.0f * SDF_PI / wavelength : 1.0f / wavelength;
    DisplacementParams d = make_displacement(c.op, c.amplitude * diag, freq, 4, 2.0f, 0.5f, -1.0f, 0);
    sdf::ShellPieces pieces = sdf::build_shell_pieces(prims, ids, d, margin, nullptr, c.compact);
    float rho = d.offset + d.bound;
    int zeros = 0, uncovered = 0;
    for (int walk = 0; walk < 1000; ++walk) {
      // From a random point of a random triangle along a random direction,
      // out to rho: the union field goes from <= 0 (h - r on the mesh) to > 0
      // or stays <= 0; bisect where it changes sign.
      const PackedPrimitive& prim = prims[size_t(u01(rng) * float(prims.size())) % prims.size()];
      float a = u01(rng), b = u01(rng) * (1.0f - a);
      float3 q = prim_v0(prim) + (prim_v1(prim) - prim_v0(prim)) * a + (prim_v2(prim) - prim_v0(prim)) * b;
      float3 dir = normalize(make_f3(u(rng), u(rng), u(rng)));
      float s0 = 0.0f, s1 = 1.5f * rho;
      float f0 = union_field(prims, d, q), f1 = union_field(prims, d, q + dir * s1);
      if (!(f0 <= 0.0f && f1 > 0.0f)) continue;
      for (int k = 0; k < 28; ++k) {
        float sm = 0.5f * (s0 + s1), fm = union_field(prims, d, q + dir * sm);
        if (fm <= 0.0f) s0 = sm;
        else s1 = sm;
      }
      float3 x = q + dir * (0.5f * (s0 + s1));
      float fx = union_field(prims, d, x);
      zeros++;
      bool covered = false;
      for (const ShellPiece& piece : pieces.pieces) {
        if (!piece_holds(piece, pieces.planes, x) ||
            !cap_admits(piece, pieces.planes, prims[piece.owner], d, x) ||
            !in_box(&pieces.bounds[size_t(&piece - pieces.pieces.data()) * 6], x))
          continue;
        if (field_eval(SDF_DE_TRIANGLE, prims[piece.owner], d, x) <= fx + 1e-5f * diag) {
          covered = true;
          break;
        }
      }
      uncovered += !covered;
    }
    EXPECT_GT(zeros, 300) << c.name;
    EXPECT_EQ(uncovered, 0) << c.name;
    size_t open_edges = 0;  // face pieces that hold an edge's wedge too
    for (const ShellPiece& piece : pieces.pieces) open_edges += (piece.kind & SDF_PIECE_OPEN_EDGE) != 0u;
    open_edge_pieces += open_edges;
    std::printf(
        "  %-12s %zu pieces (%zu with an edge's wedge), %d surface points, %d outside every piece of a "
        "closest triangle\n",
        c.name, pieces.pieces.size(), open_edges, zeros, uncovered);
  }
  EXPECT_GT(open_edge_pieces, 200u);  // the wedges joined to faces are checked too
}

// The height band each face piece is cut to (zero_band: heights r - h for h
// over the piece) holds every zero of its owner's field in the piece: along
// the normal from a point of the face, the distance to the owner is the
// height t, so F(t) = t - r + h changes sign only at heights inside
// [slab_lo, slab_hi] (the back: -n and [back_lo, back_hi]). Many more zeros
// per piece than the walk above; it fails when zero_band bounds h over too
// little of a piece (cells of its grid dropped while the piece still reaches
// them).
TEST(ShellPieces, FacePieceBandsHoldTheirOwnersZeros) {
  const auto [prims, ids, diag] = load_suzanne();
  float margin = 4.0f * 1e-6f * diag;
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u01(0.0f, 1.0f);
  for (OpCase c : {OpCase{"sinxyz small", SDF_OP_SINXYZ, 0.003f}, OpCase{"sinxyz large", SDF_OP_SINXYZ, 0.012f},
                   OpCase{"fbm large", SDF_OP_FBM, 0.012f}, OpCase{"ridged large", SDF_OP_RIDGED, 0.012f},
                   OpCase{"cells large", SDF_OP_CELLS, 0.012f},
                   // Long waves: a third of the boxes fall under kGridMinPhase and take
                   // their own range (halving those boxes leaves 1546 zeros out).
                   OpCase{"sinxyz long", SDF_OP_SINXYZ, 0.012f, 0.25f},
                   OpCase{"compact", SDF_OP_SINXYZ, 0.012f, 0.05f, true}}) {
    float wavelength = c.wavelength * diag;
    float freq = c.op == SDF_OP_SINXYZ ? 2.0f * SDF_PI / wavelength : 1.0f / wavelength;
    DisplacementParams d = make_displacement(c.op, c.amplitude * diag, freq, 4, 2.0f, 0.5f, -1.0f, 0);
    sdf::ShellPieces pieces = sdf::build_shell_pieces(prims, ids, d, margin, nullptr, c.compact);
    if (c.compact) {  // one piece per face: every face piece two-sided
      for (const ShellPiece& piece : pieces.pieces) {
        if ((piece.kind & SDF_PIECE_KIND_MASK) == SDF_PIECE_FACE) {
          ASSERT_NE(piece.kind & SDF_PIECE_TWO_SIDED, 0u);
        }
      }
    }
    float rho = d.offset + d.bound, tol = 1e-5f * diag;
    const int samples = 96;
    int zeros = 0, outside = 0;
    for (const ShellPiece& piece : pieces.pieces) {
      if ((piece.kind & SDF_PIECE_KIND_MASK) != SDF_PIECE_FACE || (piece.kind & SDF_PIECE_NO_CORE) != 0u) continue;
      const PackedPrimitive& prim = prims[piece.owner];
      const float3 front = make_f3(piece.planes[0].x, piece.planes[0].y, piece.planes[0].z);
      for (int column = 0; column < 32; ++column) {
        // Even columns up the front's normal, odd ones up a two-sided piece's back.
        const bool back = column % 2 == 1 && (piece.kind & SDF_PIECE_TWO_SIDED) != 0u;
        const float3 n = back ? -front : front;
        const float band_lo = back ? piece.back_lo : piece.slab_lo, band_hi = back ? piece.back_hi : piece.slab_hi;
        float a = u01(rng), b = u01(rng);
        if (a + b > 1.0f) {
          a = 1.0f - a;
          b = 1.0f - b;
        }
        float3 q = prim_v0(prim) + (prim_v1(prim) - prim_v0(prim)) * a + (prim_v2(prim) - prim_v0(prim)) * b;
        auto field = [&](float t) { return t - d.offset + displacement_eval(d, q + n * t); };
        float t_prev = 0.0f, f_prev = field(0.0f);
        for (int k = 1; k <= samples; ++k) {
          float t = rho * float(k) / float(samples), f = field(t);
          if ((f_prev <= 0.0f) != (f <= 0.0f)) {
            float lo = t_prev, hi = t;
            for (int it = 0; it < 30; ++it) {
              float mid = 0.5f * (lo + hi);
              if ((field(mid) <= 0.0f) == (f_prev <= 0.0f)) lo = mid;
              else hi = mid;
            }
            float height = 0.5f * (lo + hi);
            zeros++;
            outside += height < band_lo - tol || height > band_hi + tol;
          }
          t_prev = t;
          f_prev = f;
        }
      }
    }
    EXPECT_GT(zeros, 20000) << c.name;
    EXPECT_EQ(outside, 0) << c.name;
    std::printf("  %-12s %d zeros of face pieces' owners, %d outside their band\n", c.name, zeros, outside);
  }
}

// A piece's cap (sinxyz: face pieces and the edge wedges not folded into a
// face) admits every zero of its owner's field in the piece, and the
// piece's box, cut to the cap, holds them (box_must_hold): the owner's full
// field (triangle distance, so the open edges' wedges and the margins too)
// bisected on random chords of the box grown by half its size each way, each
// zero inside the piece tested with the march's clip and against the box. It
// fails with the cap's curvature term halved (zeros refused) and with the
// box cut without it (zeros outside the box); the cap must also cut away a
// real part of the pieces, or the test would pass on a cap that never acts.
TEST(ShellPieces, CapsAdmitTheirOwnersZeros) {
  const auto [prims, ids, diag] = load_suzanne();
  float margin = 4.0f * 1e-6f * diag;
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u01(0.0f, 1.0f);
  // Thin bands make two-sided face pieces, which get no cap (small: a few);
  // short waves curve too much for a cap to cut (steep: about 1 %).
  struct CapCase {
    OpCase c;
    size_t min_capped;
    int min_zeros;
    double min_cut;
  };
  for (auto [c, min_capped, min_zeros, min_cut] :
       {CapCase{{"sinxyz small", SDF_OP_SINXYZ, 0.003f}, 5, 20, 0.0},
        CapCase{{"sinxyz large", SDF_OP_SINXYZ, 0.012f}, 300, 1000, 0.2},
        CapCase{{"sinxyz long", SDF_OP_SINXYZ, 0.012f, 0.25f}, 500, 3000, 0.3},
        CapCase{{"sinxyz steep", SDF_OP_SINXYZ, 0.02f, 0.02f}, 500, 5000, 0.0}}) {
    const float freq = 2.0f * SDF_PI / (c.wavelength * diag);
    DisplacementParams d = make_displacement(c.op, c.amplitude * diag, freq, 4, 2.0f, 0.5f, -1.0f, 0);
    sdf::ShellPieces pieces = sdf::build_shell_pieces(prims, ids, d, margin, nullptr, c.compact);
    size_t capped = 0, capped_edges = 0, sampled = 0, cut_off = 0;
    int zeros = 0, refused = 0, outside_box = 0;
    for (size_t i = 0; i < pieces.pieces.size(); ++i) {
      const ShellPiece& piece = pieces.pieces[i];
      if ((piece.kind & SDF_PIECE_CAP) == 0u) continue;
      capped++;
      capped_edges += (piece.kind & SDF_PIECE_KIND_MASK) == SDF_PIECE_EDGE;
      const PackedPrimitive& prim = prims[piece.owner];
      const float* box = &pieces.bounds[i * 6];
      auto around = [&](float x, int a) { return box[a] + (2.0f * x - 0.5f) * (box[a + 3] - box[a]); };
      auto field = [&](float3 p) { return field_eval(SDF_DE_TRIANGLE, prim, d, p); };
      for (int chord = 0; chord < 64; ++chord) {
        const float3 p0 = make_f3(around(u01(rng), 0), around(u01(rng), 1), around(u01(rng), 2));
        const float3 p1 = make_f3(around(u01(rng), 0), around(u01(rng), 1), around(u01(rng), 2));
        const int steps = 64;
        float f_prev = field(p0);
        for (int k = 1; k <= steps; ++k) {
          const float3 p = p0 + (p1 - p0) * (float(k) / float(steps));
          const float f = field(p);
          if (piece_holds(piece, pieces.planes, p)) {
            sampled++;
            cut_off += !cap_admits(piece, pieces.planes, prim, d, p);
          }
          if ((f_prev <= 0.0f) != (f <= 0.0f)) {
            float lo = float(k - 1) / float(steps), hi = float(k) / float(steps);
            for (int it = 0; it < 30; ++it) {
              const float mid = 0.5f * (lo + hi);
              if ((field(p0 + (p1 - p0) * mid) <= 0.0f) == (f_prev <= 0.0f))
                lo = mid;
              else
                hi = mid;
            }
            const float3 x = p0 + (p1 - p0) * (0.5f * (lo + hi));
            if (piece_holds(piece, pieces.planes, x)) {
              zeros++;
              refused += !cap_admits(piece, pieces.planes, prim, d, x);
              outside_box += box_must_hold(piece, pieces.planes, prim, margin, x) && !in_box(box, x);
            }
          }
          f_prev = f;
        }
      }
    }
    const double cut = double(cut_off) / double(std::max<size_t>(sampled, 1));
    std::printf(
        "  %-12s %zu capped pieces (%zu edges), %d zeros in them, %d refused, %d outside the box; the caps "
        "cut off "
        "%.0f %% of their points\n",
        c.name, capped, capped_edges, zeros, refused, outside_box, 100.0 * cut);
    EXPECT_GE(capped, min_capped) << c.name;
    EXPECT_GE(zeros, min_zeros) << c.name;
    EXPECT_EQ(refused, 0) << c.name;
    EXPECT_EQ(outside_box, 0) << c.name;
    EXPECT_GE(cut, min_cut) << c.name;
  }
}

}  // namespace
