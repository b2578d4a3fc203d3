// The known-h bound lets the fast path skip pieces without evaluating h
// (shell_piece.h, piece_may_hold_zero): an interval it declares free of
// zeros must have F > 0 everywhere, checked by dense sampling of the owner
// triangle's exact field. Halving the Lipschitz term in the bound fails it.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/field.h"
#include "core/shell_piece.h"

namespace {

struct OpCase {
  const char* name;
  int op;
  float scale, freq;
};

// Amplitudes and frequencies of the benchmark's large case on a unit-sized
// mesh (scale * freq about 1.5 for sinxyz), and the noise operators.
const OpCase kOps[] = {{"sinxyz", SDF_OP_SINXYZ, 0.05f, 30.0f},
                       {"fbm", SDF_OP_FBM, 0.05f, 8.0f},
                       {"ridged", SDF_OP_RIDGED, 0.05f, 8.0f},
                       {"cells", SDF_OP_CELLS, 0.05f, 8.0f}};

PackedPrimitive random_triangle(std::mt19937& rng) {
  std::uniform_real_distribution<float> u(-0.3f, 0.3f);
  PackedPrimitive p{};
  float* v[3] = {p.v0, p.v1, p.v2};
  for (float* x : v)
    for (int k = 0; k < 3; ++k) x[k] = u(rng);
  return p;
}

TEST(KnownHBound, NeverSkipsAZero) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f), u01(0.0f, 1.0f);
  const float abs_eps = 1e-6f;
  for (const OpCase& c : kOps) {
    DisplacementParams d = make_displacement(c.op, c.scale, c.freq, 4, 2.0f, 0.5f, -1.0f, 3);
    float lip_h = d.lipschitz;
    int skipped = 0, wrong = 0, tried = 0;
    for (int i = 0; i < 4000; ++i) {
      PackedPrimitive prim = random_triangle(rng);
      float3 n = prim_face_normal(prim);
      float w = dot(n, prim_v0(prim));
      // Aimed at a point of the triangle; the interval just before it (where
      // the zeros are, so that a loose bound shows) or, every other time,
      // farther out; h known a little before it, as an earlier piece's march
      // leaves it.
      float a = u01(rng), b = u01(rng) * (1.0f - a);
      float3 target = prim_v0(prim) + (prim_v1(prim) - prim_v0(prim)) * a + (prim_v2(prim) - prim_v0(prim)) * b;
      float3 origin = target + normalize(make_f3(u(rng), u(rng), u(rng))) * 2.0f;
      Ray ray = make_ray(origin, normalize(target - origin), 0.0f, 10.0f);
      float t0 = 2.0f - (i % 2 == 0 ? 0.3f : 1.0f) * u01(rng), t1 = t0 + 0.15f * u01(rng);
      RayHSample known;
      known.t = t0 - 0.1f * u01(rng);
      known.h = displacement_eval(d, ray_at(ray, known.t));
      known.valid = 1;
      tried++;
      if (piece_may_hold_zero(ray, n, w, d.offset, lip_h, known, abs_eps, t0, t1)) continue;
      skipped++;
      for (int k = 0; k <= 2000; ++k) {
        float t = t0 + (t1 - t0) * float(k) / 2000.0f;
        if (field_eval(SDF_DE_TRIANGLE, prim, d, ray_at(ray, t)) <= 0.0f) {
          wrong++;
          break;
        }
      }
    }
    EXPECT_EQ(wrong, 0) << c.name;
    EXPECT_GT(skipped, tried / 40) << c.name << ": the bound should clear many intervals";
    std::printf("  %-7s %d intervals, %d cleared by the bound, %d of them wrongly\n", c.name, tried, skipped, wrong);
  }
}

}  // namespace
