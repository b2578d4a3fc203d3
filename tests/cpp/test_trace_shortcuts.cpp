// The two shortcuts that let the fast path skip work must never change the
// answer:
//   * the known-h bound (shell_piece.h, piece_may_hold_zero): a piece it
//     declares free of zeros has F > 0 on the whole interval, checked by
//     dense sampling of the owner's exact field;
//   * the base-mesh caps (embree_accel.cpp): closest hits from origins inside
//     the displaced solid (where a cap is crossed before any zero) are the
//     same with the caps as without them, and so is the occlusion of shadow
//     rays that leave an entered hit.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/shell_piece.h"
#include "device/cpu/embree_accel.h"
#include "scene/gltf_loader.h"
#include "scene/mesh_ops.h"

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

// Suzanne (an open mesh: no inside/outside to lean on), subdivided once,
// displaced by sinxyz at the benchmark's large amplitude.
struct SuzanneAccel {
  sdf::PackedScene packed;
  IntersectParams fast;
  float diagonal = 0.0f;
  SuzanneAccel() {
    sdf::Scene scene = sdf::load_gltf(std::string(SDF_MODELS_DIR) + "/suzanne.glb");
    for (sdf::Mesh& m : scene.meshes) m = sdf::subdivide_flat(m, 1);
    packed = sdf::pack_scene(scene, sdf::PackOptions{});
    diagonal = packed.bounds.diagonal();
    float wavelength = 0.05f * diagonal;
    DisplacementParams d =
        make_displacement(SDF_OP_SINXYZ, 0.012f * diagonal, 2.0f * SDF_PI / wavelength, 4, 2.0f, 0.5f, -1.0f, 0);
    fast.de_kind = SDF_DE_TRIANGLE;
    fast.strategy = SDF_STRATEGY_FAST;
    fast.disp = d;
    fast.march = sdf::default_march_settings(packed.bounds, d, SDF_STRATEGY_FAST);
  }
  Ray camera_ray(std::mt19937& rng) const {
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    float3 centre = (packed.bounds.lo + packed.bounds.hi) * 0.5f;
    float3 origin = centre + normalize(make_f3(u(rng), u(rng), u(rng))) * diagonal;
    float3 target = centre + make_f3(u(rng), u(rng), u(rng)) * (0.3f * diagonal);
    return make_ray(origin, normalize(target - origin), 0.0f, SDF_FLT_MAX);
  }
};

TEST(BaseMeshCaps, RaysFromInsideTheSolidAsWithoutCaps) {
  SuzanneAccel s;
  sdf::EmbreeAccel fast(s.packed, sdf::RenderMode::Sdf, s.fast);
  ASSERT_TRUE(fast.has_caps());
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  sdf::TraceCounters counters;
  int inside = 0, mismatched = 0;
  for (int i = 0; i < 3000; ++i) {
    SurfaceHit entry;
    Ray ray = s.camera_ray(rng);
    if (!fast.intersect(ray, entry, &counters) || !entry.entered) continue;
    // Just past the entry, inside the solid, in a random direction.
    float3 origin = ray_at(ray, entry.t) + ray.dir * (0.002f * s.diagonal);
    if (!(field_eval(SDF_DE_TRIANGLE, s.packed.prims[entry.prim], s.fast.disp, origin) < 0.0f)) continue;
    Ray inner = make_ray(origin, normalize(make_f3(u(rng), u(rng), u(rng))), 0.0f, SDF_FLT_MAX);
    inside++;
    SurfaceHit a, b;
    bool fa = fast.intersect(inner, a, &counters), fb = fast.intersect(inner, b, &counters, false);
    if (fa != fb || (fa && std::fabs(a.t - b.t) > 1e-3f * std::max(a.t, 1e-3f * s.diagonal))) mismatched++;
  }
  EXPECT_GT(inside, 300);
  EXPECT_GT(counters.cap_retraces, uint64_t(inside / 8)) << "most inner rays cross the base mesh first";
  EXPECT_LE(mismatched, inside / 500);
  std::printf("  %d rays from inside the solid, %llu traced again without caps, %d answered differently without\n",
              inside, (unsigned long long)counters.cap_retraces, mismatched);
}

TEST(BaseMeshCaps, ShadowRaysOccludeAsWithoutCaps) {
  SuzanneAccel s;
  sdf::EmbreeAccel fast(s.packed, sdf::RenderMode::Sdf, s.fast);
  std::mt19937 rng(12);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  sdf::TraceCounters counters;
  int shadow = 0, occluded = 0, differ = 0;
  for (int i = 0; i < 3000; ++i) {
    SurfaceHit hit;
    Ray ray = s.camera_ray(rng);
    if (!fast.intersect(ray, hit, &counters) || !hit.entered) continue;
    float3 ng = dot(hit.ng, ray.dir) > 0.0f ? -hit.ng : hit.ng;
    float3 dir = normalize(make_f3(u(rng), u(rng), u(rng)));
    if (dot(dir, ng) < 0.0f) dir = -dir;
    Ray leave = make_ray(ray_at(ray, hit.t) + ng * hit.eps, dir, 0.0f, s.diagonal);
    Ray with_caps = leave, without = leave;
    with_caps.starts_outside = 1;
    without.starts_outside = 0;
    bool a = fast.occluded(with_caps, &counters), b = fast.occluded(without, &counters);
    shadow++;
    occluded += b;
    differ += a != b;
  }
  EXPECT_GT(shadow, 500);
  EXPECT_GT(occluded, shadow / 10);
  EXPECT_LE(differ, shadow / 500);
  std::printf("  %d shadow rays, %d occluded, %d answered differently with the caps\n", shadow, occluded, differ);
}

}  // namespace
