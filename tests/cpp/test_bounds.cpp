// Tests for kernel/core/bounds.h: every box from primitive_bounds (and the
// tighter primitive_bounds_tight) holds its primitive's whole zero set. Points
// are sampled in a box three times larger and on the box faces just outside;
// outside the box F_i(p) = DE_i(p) - r + h(p) must be > 0. Triangles of
// different sizes and coordinate magnitudes (1e-3 .. 1e3), every DE kind and
// every operator (amplitude and frequency relative to the triangle size).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "core/bounds.h"

namespace {

float3 rand3(std::mt19937& rng, float lo, float hi) {
  std::uniform_real_distribution<float> U(lo, hi);
  return make_f3(U(rng), U(rng), U(rng));
}

PackedPrimitive make_prim(float3 a, float3 b, float3 c) {
  PackedPrimitive p = {};
  p.v0[0] = a.x, p.v0[1] = a.y, p.v0[2] = a.z;
  p.v1[0] = b.x, p.v1[1] = b.y, p.v1[2] = b.z;
  p.v2[0] = c.x, p.v2[1] = c.y, p.v2[2] = c.z;
  p.flags = SDF_PRIM_DISPLACED;
  return p;
}

float field(int kind, const PackedPrimitive& t, const DisplacementParams& d, float3 p) {
  return de_eval(kind, prim_v0(t), prim_v1(t), prim_v2(t), p) - d.offset + displacement_eval(d, p);
}

bool outside(float3 p, float3 lo, float3 hi) {
  return p.x < lo.x || p.y < lo.y || p.z < lo.z || p.x > hi.x || p.y > hi.y || p.z > hi.z;
}

// Operator settings relative to the triangle size L: amplitudes from 1% to
// 100% of L, features from L / 20 to 4 L; plus an explicit offset r > H.
DisplacementParams params_for(int op, int variant, float L) {
  float scale = (variant == 0 ? 0.01f : (variant == 1 ? 0.2f : 1.0f)) * L;
  float feature = (variant == 0 ? 0.05f : (variant == 1 ? 0.5f : 4.0f)) * L;
  float freq = op == SDF_OP_SINXYZ ? 1.5707963f / feature : 1.0f / feature;
  float offset = variant == 1 ? 1.5f * scale : -1.0f;
  return make_displacement(op, scale, freq, 1 + 2 * variant, 2.0f, 0.5f, offset, 11u + variant);
}

struct Stats {
  long checked = 0, zeros_seen = 0;
  double worst_reach = 0.0;  // farthest sampled zero beyond the base box / growth g
};

// Samples around one box; asserts F > 0 outside it. Returns false on failure.
bool check_box(int kind, const PackedPrimitive& t, const DisplacementParams& d, float3 lo, float3 hi,
               std::mt19937& rng, Stats& st, const char* what) {
  float3 c = (lo + hi) * 0.5f, e = (hi - lo) * 0.5f;
  float3 blo, bhi;
  de_base_bounds(kind, prim_v0(t), prim_v1(t), prim_v2(t), blo, bhi);
  float g = d.offset + d.bound;
  std::uniform_int_distribution<int> face(0, 5);
  for (int k = 0; k < 1500; ++k) {
    float3 p;
    if (k % 3 == 0) {
      // A point on a face of the box, moved one float step outwards: where the
      // surface comes closest to the box (h = -H there) and rounding matters.
      p = c + e * rand3(rng, -1.0f, 1.0f);
      int f = face(rng);
      float* comp = f / 2 == 0 ? &p.x : (f / 2 == 1 ? &p.y : &p.z);
      float bound =
          f / 2 == 0 ? (f & 1 ? hi.x : lo.x) : (f / 2 == 1 ? (f & 1 ? hi.y : lo.y) : (f & 1 ? hi.z : lo.z));
      *comp = std::nextafter(bound, (f & 1) ? SDF_FLT_MAX : -SDF_FLT_MAX);
    } else {
      p = c + e * rand3(rng, -3.0f, 3.0f);
    }
    float F = field(kind, t, d, p);
    if (outside(p, lo, hi)) {
      ++st.checked;
      if (!(F > 0.0f)) {
        ADD_FAILURE() << what << ": F = " << F << " <= 0 outside the box at " << p.x << " " << p.y << " "
                      << p.z << " (box " << lo.x << " " << lo.y << " " << lo.z << " / " << hi.x << " " << hi.y
                      << " " << hi.z << ")";
        return false;
      }
    } else if (F <= 0.0f && g > 0.0f) {
      ++st.zeros_seen;
      float3 q = max(max(blo - p, p - bhi), make_f3(0.0f));
      st.worst_reach = std::max(st.worst_reach, double(max_component(q)) / g);
    }
  }
  return true;
}

}  // namespace

TEST(Bounds, BoxesHoldTheZeroSet) {
  std::mt19937 rng(4242);
  std::uniform_real_distribution<float> U(0.0f, 1.0f);
  const float sizes[] = {1e-3f, 0.05f, 1.0f, 30.0f, 1e3f};
  const float magnitudes[] = {0.0f, 1e-3f, 1.0f, 1e2f, 1e3f};
  Stats loose, tight;
  double tight_volume_ratio = 0.0;
  long boxes = 0;
  for (int kind = 0; kind < SDF_DE_COUNT; ++kind)
    for (int op = 0; op < SDF_OP_COUNT; ++op)
      for (int variant = 0; variant < 3; ++variant)
        for (float L : sizes)
          for (float M : magnitudes) {
            if (L > 10.0f * M + 1.0f && M > 0.0f) continue;  // keep size <= magnitude (or near the origin)
            float3 o = rand3(rng, -1.0f, 1.0f) * M;
            float3 a = o + rand3(rng, -L, L) * 0.5f, b = o + rand3(rng, -L, L) * 0.5f,
                   c = o + rand3(rng, -L, L) * 0.5f;
            if (variant == 2) c = a + (b - a) * U(rng);  // a degenerate (collinear) triangle too
            PackedPrimitive t = make_prim(a, b, c);
            DisplacementParams d = params_for(op, variant, L);
            SCOPED_TRACE(testing::Message() << "kind " << kind << " op " << op << " variant " << variant
                                            << " L " << L << " M " << M);
            float3 lo, hi, tlo, thi;
            primitive_bounds(kind, t, d, lo, hi);
            primitive_bounds_tight(kind, t, d, tlo, thi);
            ASSERT_TRUE(check_box(kind, t, d, lo, hi, rng, loose, "primitive_bounds"));
            ASSERT_TRUE(check_box(kind, t, d, tlo, thi, rng, tight, "primitive_bounds_tight"));
            // The tight box lies inside the loose one.
            ASSERT_FALSE(tlo.x < lo.x || tlo.y < lo.y || tlo.z < lo.z || thi.x > hi.x || thi.y > hi.y ||
                         thi.z > hi.z);
            float3 e = hi - lo, te = thi - tlo;
            tight_volume_ratio += double(te.x) * te.y * te.z / (double(e.x) * e.y * e.z);
            ++boxes;
          }
  std::printf(
      "[bounds] loose: %ld outside points checked, %ld zeros sampled inside, farthest zero reaches %.3f of r "
      "+ H\n",
      loose.checked, loose.zeros_seen, loose.worst_reach);
  std::printf("[bounds] tight: %ld outside points checked; mean volume tight / loose = %.3f over %ld boxes\n",
              tight.checked, tight_volume_ratio / boxes, boxes);
  EXPECT_GT(loose.zeros_seen, 1000);
  EXPECT_GT(loose.worst_reach, 0.5);  // the growth is not grossly oversized
}

// The growth is exactly r + H plus a rounding margin of ~1e-5 of the
// coordinates' magnitude: the box is neither smaller than the proof needs nor
// much larger.
TEST(Bounds, GrowthIsOffsetPlusAmplitude) {
  float3 a = make_f3(100.0f, 200.0f, 300.0f), b = make_f3(101.0f, 200.0f, 300.0f),
         c = make_f3(100.0f, 201.0f, 300.5f);
  PackedPrimitive t = make_prim(a, b, c);
  DisplacementParams d = make_displacement(SDF_OP_FBM, 0.25f, 2.0f, 4, 2.0f, 0.5f, 0.5f, 3u);
  float3 lo, hi;
  primitive_bounds(SDF_DE_TRIANGLE, t, d, lo, hi);
  float g = 0.5f + 0.25f;
  EXPECT_GE(100.0f - lo.x, g);
  EXPECT_GE(hi.z - 300.5f, g);
  EXPECT_LE(100.0f - lo.x, g + 1.1e-5f * 302.0f);
  EXPECT_LE(hi.z - 300.5f, g + 1.1e-5f * 302.0f);
  // offset < 0 in a hand-filled struct still means r = H.
  DisplacementParams raw = d;
  raw.offset = -1.0f;
  primitive_bounds(SDF_DE_TRIANGLE, t, raw, lo, hi);
  EXPECT_GE(100.0f - lo.x, 0.5f);
  // No displacement: the base box plus the rounding margin only.
  DisplacementParams none = make_displacement_none();
  primitive_bounds(SDF_DE_SPHERE, t, none, lo, hi);
  float3 blo, bhi;
  de_base_bounds(SDF_DE_SPHERE, a, b, c, blo, bhi);
  EXPECT_LE(blo.x - lo.x, 1e-5f * 302.0f);
  EXPECT_GE(blo.x - lo.x, 0.0f);
}

// Tight boxes shrink where h is one-sided over the box: sinxyz on a small
// triangle near the origin has h ~ s f^3 x y z ~ 0, so r - hmin ~ r = H
// instead of 2H.
TEST(Bounds, TightBoxUsesTheLocalRange) {
  float3 a = make_f3(0.0f, 0.0f, 0.0f), b = make_f3(0.01f, 0.0f, 0.0f), c = make_f3(0.0f, 0.01f, 0.0f);
  PackedPrimitive t = make_prim(a, b, c);
  DisplacementParams d = make_displacement(SDF_OP_SINXYZ, 0.01f, 1.0f, 1, 2.0f, 0.5f, -1.0f, 0u);
  float3 lo, hi, tlo, thi;
  primitive_bounds(SDF_DE_TRIANGLE, t, d, lo, hi);
  primitive_bounds_tight(SDF_DE_TRIANGLE, t, d, tlo, thi);
  EXPECT_NEAR(-lo.z, 0.02f, 1e-5f);
  EXPECT_NEAR(-tlo.z, 0.01f, 1e-5f);
}
