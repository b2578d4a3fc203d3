// A shell piece's first test (clip_ray_piece: all its inline planes in one
// pass of lanes, the slab's in lane 0) against the scalar clips it stands
// for, plane by plane: clip_ray_slab for the slab, clip_ray_halfspace for
// each half-space, and for the core each half-space moved in by the shrink.
// The lanes multiply by 1 / dot(n, dir) where clip_ray_halfspace divides,
// and move a crossing in by shrink / dot(n, dir) where the scalar clip moves
// the plane: each end of a span agrees to a few ulps of the scene's scale
// in distance along the normal of the plane that set it (in t, that over
// |dot(n, dir)|), far inside the pieces' margins.
#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <random>

#include "core/shell_piece.h"
#include "scene/gltf_loader.h"
#include "scene/packing.h"
#include "scene/shell_pieces.h"

namespace {

// A span end and the |dot(n, dir)| of the plane that set it (1: the ray's own end).
struct SpanEnd {
  float t, rate = 1.0f;
};

struct ScalarSpan {
  bool meets = false;
  SpanEnd t0, t1, c0, c1;
};

// clip_ray_halfspace, noting which end it moved and the plane's rate.
bool clip_noting(Ray ray, float4 pl, float shift, SpanEnd& t0, SpanEnd& t1) {
  const float3 n = make_f3(pl.x, pl.y, pl.z);
  const float a = t0.t, b = t1.t, rate = std::fabs(dot(n, ray.dir));
  const bool meets = clip_ray_halfspace(ray, n, pl.w - shift, t0.t, t1.t);
  if (t0.t != a) t0.rate = rate;
  if (t1.t != b) t1.rate = rate;
  return meets;
}

ScalarSpan scalar_piece_span(Ray ray, const ShellPiece& piece, const std::vector<float4>& more,
                             float shrink) {
  ScalarSpan r;
  r.t0.t = ray.tmin;
  r.t1.t = ray.tmax;
  const float4 s = piece.planes[0];
  const float3 n = make_f3(s.x, s.y, s.z);
  const float lo = (piece.kind & SDF_PIECE_TWO_SIDED) != 0u ? -piece.back_hi : piece.slab_lo;
  if (!clip_ray_slab(ray, n, s.w + lo, s.w + piece.slab_hi, r.t0.t, r.t1.t)) return r;
  const float slab_rate = std::fabs(dot(n, ray.dir));
  if (r.t0.t != ray.tmin) r.t0.rate = slab_rate;
  if (r.t1.t != ray.tmax) r.t1.rate = slab_rate;
  r.c0 = r.t0;
  r.c1 = r.t1;
  for (uint32_t i = 1; i < piece.plane_count; ++i)
    if (!clip_noting(ray, piece_plane(piece, more.data(), i), 0.0f, r.t0, r.t1)) return r;
  for (uint32_t i = 1; i < piece.plane_count; ++i) {
    if (!clip_noting(ray, piece_plane(piece, more.data(), i), shrink, r.c0, r.c1)) {
      r.c0.t = 1.0f;  // empty (the lanes report it as -+FLT_MAX bounds)
      r.c1.t = 0.0f;
      break;
    }
  }
  r.meets = true;
  return r;
}

float end_tolerance(const SpanEnd& e, float scale) {
  return 16.0f * FLT_EPSILON * scale / std::max(e.rate, 1e-6f);
}

// meets differs only where the span is empty to within that tolerance.
void expect_same_span(const ScalarSpan& want, bool meets, const PieceSpan& got, float scale,
                      const char* what) {
  const float tol0 = end_tolerance(want.t0, scale), tol1 = end_tolerance(want.t1, scale);
  if (meets != want.meets) {
    EXPECT_LE(std::fabs(want.t1.t - want.t0.t), tol0 + tol1) << what << ": meets " << meets;
    return;
  }
  if (!meets) return;
  EXPECT_NEAR(got.t0, want.t0.t, tol0) << what;
  EXPECT_NEAR(got.t1, want.t1.t, tol1) << what;
  const float ctol0 = end_tolerance(want.c0, scale), ctol1 = end_tolerance(want.c1, scale);
  if (want.c0.t > want.c1.t + ctol0 + ctol1) {
    EXPECT_GT(got.c0, got.c1 - ctol0 - ctol1) << what << ": the core should be empty";
  } else if (want.c0.t <= want.c1.t - ctol0 - ctol1) {
    EXPECT_NEAR(got.c0, want.c0.t, ctol0) << what;
    EXPECT_NEAR(got.c1, want.c1.t, ctol1) << what;
  }
}

TEST(PieceClip, OnePassMatchesTheScalarClipsOnEveryKindOfPiece) {
  sdf::PackedScene packed =
      sdf::pack_scene(sdf::load_gltf(std::string(SDF_MODELS_DIR) + "/suzanne.glb"), sdf::PackOptions{});
  std::vector<uint32_t> ids(packed.prims.size());
  for (uint32_t i = 0; i < ids.size(); ++i) ids[i] = i;
  const float diag = packed.bounds.diagonal();
  MarchSettings ms{};
  ms.abs_eps = 1e-6f * diag;
  const float shrink = 2.0f * shell_piece_margin(ms);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u01(0.0f, 1.0f);
  for (bool compact : {false, true}) {
    DisplacementParams d = make_displacement(SDF_OP_SINXYZ, 0.012f * diag, 2.0f * SDF_PI / (0.05f * diag), 4,
                                             2.0f, 0.5f, -1.0f, 0);
    sdf::ShellPieces pieces =
        sdf::build_shell_pieces(packed.prims, ids, d, 4.0f * ms.abs_eps, nullptr, compact);
    size_t met = 0, cored = 0, by_planes[8] = {};
    for (size_t i = 0; i < pieces.pieces.size(); i += 3) {
      const ShellPiece& piece = pieces.pieces[i];
      by_planes[std::min<uint32_t>(piece.plane_count, 7u)]++;
      const float* box = &pieces.bounds[i * 6];
      auto around = [&](int a) { return box[a] + (3.0f * u01(rng) - 1.0f) * (box[a + 3] - box[a]); };
      for (int k = 0; k < 8; ++k) {
        const float3 a = make_f3(around(0), around(1), around(2)),
                     b = make_f3(around(0), around(1), around(2));
        if (!(length(b - a) > 0.0f)) continue;
        // Every fourth ray axis-aligned, so that some planes are parallel to it.
        float3 dir = normalize(b - a);
        if (k % 4 == 3) dir = make_f3(0.0f, 0.0f, dir.z < 0.0f ? -1.0f : 1.0f);
        const Ray ray = make_ray(a - dir * diag, dir, 0.0f, 3.0f * diag);
        const ScalarSpan want = scalar_piece_span(ray, piece, pieces.planes, shrink);
        PieceSpan got;
        const bool meets = clip_ray_piece(ray, piece, pieces.planes.data(), ms, got);
        expect_same_span(want, meets, got, diag, compact ? "compact" : "pieces");
        met += meets;
        cored += meets && want.c0.t <= want.c1.t;
      }
    }
    std::printf("  %s: %zu pieces by plane count 1..7+:", compact ? "compact" : "pieces",
                pieces.pieces.size());
    for (int c = 1; c < 8; ++c) std::printf(" %zu", by_planes[c]);
    std::printf("; %zu rays met one, %zu with a core\n", met, cored);
    EXPECT_GT(met, 500u);
    EXPECT_GT(cored, 200u);
  }
}

// Inline rows past a piece's last plane hold no half-space, whatever they
// hold: a face piece cut down to its slab and one plane, with planes that
// would cut everything left in the unused rows.
TEST(PieceClip, RowsPastTheLastPlaneAreIgnored) {
  ShellPiece piece{};
  piece.planes[0] = make_f4(0.0f, 0.0f, 1.0f, 0.0f);  // slab -1 <= z <= 1
  piece.slab_lo = -1.0f;
  piece.slab_hi = 1.0f;
  piece.planes[1] = make_f4(1.0f, 0.0f, 0.0f, 2.0f);  // x <= 2
  piece.planes[2] = make_f4(0.0f, 1.0f, 0.0f, -100.0f);
  piece.planes[3] = make_f4(0.0f, -1.0f, 0.0f, -100.0f);
  piece.plane_count = 2;
  piece.kind = SDF_PIECE_FACE;
  std::vector<float4> more;
  MarchSettings ms{};
  ms.abs_eps = 1e-3f;
  const float shrink = 2.0f * shell_piece_margin(ms);
  for (float3 dir :
       {make_f3(1.0f, 0.0f, 0.0f), normalize(make_f3(1.0f, 0.2f, 0.5f)), make_f3(0.0f, 0.0f, 1.0f)}) {
    const Ray ray = make_ray(make_f3(-5.0f, 0.0f, -0.5f) - dir * 2.0f, dir, 0.0f, 100.0f);
    const ScalarSpan want = scalar_piece_span(ray, piece, more, shrink);
    ASSERT_TRUE(want.meets);
    PieceSpan got;
    const bool meets = clip_ray_piece(ray, piece, more.data(), ms, got);
    expect_same_span(want, meets, got, 1.0f, "two planes");
  }
  // With all four planes the same ray misses: the rows are read when they count.
  piece.plane_count = 4;
  PieceSpan got;
  EXPECT_FALSE(clip_ray_piece(make_ray(make_f3(-7.0f, 0.0f, -0.5f), make_f3(1.0f, 0.0f, 0.0f), 0.0f, 100.0f),
                              piece, more.data(), ms, got));
}

}  // namespace
