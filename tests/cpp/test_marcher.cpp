// The marcher's first hit against a brute-force root finder (dense sampling
// of F along the whole box interval plus bisection), on random rays at
// single displaced triangles, for every operator and both strategies.
#include <gtest/gtest.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <cmath>
#include <random>

#include "core/primitive_intersect.h"
#include "host/kernel_geometry.h"
#include "session/device_factory.h"

namespace {

struct Case {
  const char* name;
  int op;
  float scale, freq, offset;
};

PackedPrimitive make_prim(float3 a, float3 b, float3 c) {
  PackedPrimitive p{};
  float3 v[3] = {a, b, c};
  for (int k = 0; k < 3; ++k) {
    p.v0[k] = (&v[0].x)[k];
    p.v1[k] = (&v[1].x)[k];
    p.v2[k] = (&v[2].x)[k];
  }
  p.flags = SDF_PRIM_DISPLACED;
  return p;
}

// The brute force: F sampled every `step` over [t_begin, t_end], the first
// sign change bisected to full float precision. Knows nothing of prisms, the
// marcher's Lipschitz constants or tolerances; it only skips stretches where
// the triangle distance alone (exact, 1-Lipschitz) exceeds r + H, where
// F > 0 whatever h is (|h| <= H is tested on its own in test_displacement).
double brute_first_root(const PackedPrimitive& prim, const DisplacementParams& d, Ray ray, double t_begin,
                        double t_end, double step) {
  auto f = [&](double t) { return double(field_eval(SDF_DE_TRIANGLE, prim, d, ray_at(ray, float(t)))); };
  auto gap = [&](double t) {
    return double(ud_triangle(ray_at(ray, float(t)), prim_v0(prim), prim_v1(prim), prim_v2(prim))) -
           double(d.offset + d.bound);
  };
  double ta = t_begin, fa = f(t_begin);
  for (double tb = t_begin + step; ta < t_end;) {
    double g = gap(tb);
    if (g > step) {
      tb += g;
      ta = tb;
      fa = f(ta);
      tb += step;
      continue;
    }
    double fb = f(tb);
    if ((fa > 0.0) != (fb > 0.0)) {
      for (int i = 0; i < 60; ++i) {
        double tm = 0.5 * (ta + tb);
        double fm = f(tm);
        if ((fm > 0.0) == (fa > 0.0)) {
          ta = tm;
          fa = fm;
        } else {
          tb = tm;
        }
      }
      return ta;
    }
    ta = tb;
    fa = fb;
    tb += step;
  }
  return -1.0;
}

bool sign_change_near(const PackedPrimitive& prim, const DisplacementParams& d, Ray ray, float t, float w) {
  float f0 = field_eval(SDF_DE_TRIANGLE, prim, d, ray_at(ray, t - w));
  float f1 = field_eval(SDF_DE_TRIANGLE, prim, d, ray_at(ray, t + w));
  return (f0 > 0.0f) != (f1 > 0.0f) || f0 == 0.0f || f1 == 0.0f;
}

struct Tally {
  std::atomic<int> misses{0}, false_hits{0}, brute_missed{0}, touches{0}, bad_dt{0};
  double worst_dt = 0.0;
};

IntersectParams make_params(const DisplacementParams& d, int strategy) {
  IntersectParams ip;
  ip.de_kind = SDF_DE_TRIANGLE;
  ip.strategy = strategy;
  ip.disp = d;
  ip.march.step_rate = make_shell_params(d).step_rate;
  ip.march.abs_eps = 1e-6f;
  ip.march.cone_fraction = 0.5f;
  ip.march.relax = strategy == SDF_STRATEGY_FAST ? 1.6f : 1.0f;
  ip.march.max_steps = 100000;
  ip.march.any_hit = 0;
  return ip;
}

// Compares one marcher answer with the brute force's first root tb (< 0: none).
void compare(const PackedPrimitive& prim, const DisplacementParams& d, Ray ray, MarchResult m, double tb,
             Tally& tally, double& dt_out) {
  if (m.hit && (tb < 0.0 || m.t < tb - 1e-4)) {
    // An earlier root than the sampling found: real (a sliver thinner than
    // the sampling step) or false.
    if (sign_change_near(prim, d, ray, m.t, 1e-5f)) tally.brute_missed++;
    else if (std::fabs(field_eval(SDF_DE_TRIANGLE, prim, d, ray_at(ray, m.t))) <= 1e-5f) tally.touches++;
    else tally.false_hits++;
    return;
  }
  if (tb >= 0.0 && !m.hit) {
    tally.misses++;
    return;
  }
  if (m.hit) {
    dt_out = std::fabs(double(m.t) - tb);
    if (dt_out > 1e-4) tally.bad_dt++;
  }
}

void check_operator(const Case& c, int rays, uint32_t seed) {
  DisplacementParams d = make_displacement(c.op, c.scale, c.freq, 4, 2.0f, 0.5f, c.offset, 7);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  const int kTriangles = 20;
  const int strategies[2] = {SDF_STRATEGY_FAST, SDF_STRATEGY_REFERENCE};
  Tally tally[2];
  std::atomic<int> hits{0};
  for (int tri = 0; tri < kTriangles; ++tri) {
    // Triangles of size about 1, random shape and orientation.
    PackedPrimitive prim = make_prim(make_f3(u(rng), u(rng), u(rng)), make_f3(u(rng), u(rng), u(rng)),
                                     make_f3(u(rng), u(rng), u(rng)));
    float3 centroid = (prim_v0(prim) + prim_v1(prim) + prim_v2(prim)) / 3.0f;
    std::vector<Ray> ray_list;
    for (int i = 0; i < rays / kTriangles; ++i) {
      float3 origin = centroid + normalize(make_f3(u(rng), u(rng), u(rng))) * 3.0f;
      float w0 = 0.5f + 0.5f * u(rng), w1 = 0.5f + 0.5f * u(rng);
      if (w0 + w1 > 1.0f) {
        w0 = 1.0f - w0;
        w1 = 1.0f - w1;
      }
      float3 target = prim_v0(prim) + (prim_v1(prim) - prim_v0(prim)) * w0 +
                      (prim_v2(prim) - prim_v0(prim)) * w1 + make_f3(u(rng), u(rng), u(rng)) * 0.1f;
      ray_list.push_back(make_ray(origin, normalize(target - origin), 0.0f, 100.0f));
    }
    std::vector<double> dts[2] = {std::vector<double>(ray_list.size(), 0.0),
                                  std::vector<double>(ray_list.size(), 0.0)};
    tbb::parallel_for(size_t(0), ray_list.size(), [&](size_t i) {
      Ray ray = ray_list[i];
      // Sampling interval: the triangle's bounds grown by twice r + H (wider
      // than any zero can reach), clipped with a plain slab test.
      double t_begin = 0.0, t_end = 6.0;
      float grow = 2.0f * (d.offset + d.bound);
      float3 lo = min(min(prim_v0(prim), prim_v1(prim)), prim_v2(prim)) - make_f3(grow);
      float3 hi = max(max(prim_v0(prim), prim_v1(prim)), prim_v2(prim)) + make_f3(grow);
      for (int k = 0; k < 3; ++k) {
        double o = (&ray.origin.x)[k], dir = (&ray.dir.x)[k];
        double a = ((&lo.x)[k] - o) / dir, b = ((&hi.x)[k] - o) / dir;
        t_begin = std::max(t_begin, std::min(a, b));
        t_end = std::min(t_end, std::max(a, b));
      }
      double tb = t_begin < t_end ? brute_first_root(prim, d, ray, t_begin, t_end, 1e-3) : -1.0;
      if (tb >= 0.0) hits++;
      for (int s = 0; s < 2; ++s) {
        MarchResult m = intersect_displaced_primitive(make_params(d, strategies[s]), prim, ray);
        compare(prim, d, ray, m, tb, tally[s], dts[s][i]);
      }
    });
    for (int s = 0; s < 2; ++s)
      for (double v : dts[s]) tally[s].worst_dt = std::max(tally[s].worst_dt, v);
  }
  int total = (rays / kTriangles) * kTriangles;
  EXPECT_GT(hits.load(), total / 4) << c.name << ": too few rays hit to mean anything";
  for (int s = 0; s < 2; ++s) {
    const char* strategy = s == 0 ? "fast" : "reference";
    EXPECT_EQ(tally[s].misses.load(), 0) << c.name << " " << strategy;
    EXPECT_EQ(tally[s].false_hits.load(), 0) << c.name << " " << strategy;
    EXPECT_EQ(tally[s].bad_dt.load(), 0) << c.name << " " << strategy << " worst |dt| " << tally[s].worst_dt;
    EXPECT_LE(tally[s].brute_missed.load(), total / 1000) << c.name << " " << strategy;
    // Grazing rays that touch the surface within the root precision.
    EXPECT_LE(tally[s].touches.load(), total / 1000) << c.name << " " << strategy;
    std::printf("  %-7s %-9s: %d rays, %d hit, worst |dt| %.2e, sampling stepped over %d thin roots, %d touches\n",
                c.name, strategy, total, hits.load(), tally[s].worst_dt, tally[s].brute_missed.load(),
                tally[s].touches.load());
  }
}

const Case kCases[] = {
    {"none", SDF_OP_NONE, 0.0f, 1.0f, 0.05f},        {"sinxyz", SDF_OP_SINXYZ, 0.05f, 12.0f, -1.0f},
    {"fbm", SDF_OP_FBM, 0.05f, 4.0f, -1.0f},         {"cells", SDF_OP_CELLS, 0.05f, 4.0f, -1.0f},
    {"ridged", SDF_OP_RIDGED, 0.05f, 4.0f, -1.0f},
};

}  // namespace

// 20,000 rays per operator, 100,000 in all, each checked for the fast and
// the reference strategy.
TEST(Marcher, MatchesBruteForce) {
  for (const Case& c : kCases) check_operator(c, 20000, 1234);
}

TEST(Marcher, BareTriangleClosedForm) {
  // r = 0 and h = 0: the surface is the triangle; the closed form must hit it.
  DisplacementParams d = make_displacement(SDF_OP_NONE, 0.0f, 1.0f, 1, 2.0f, 0.5f, -1.0f, 0);
  PackedPrimitive prim = make_prim(make_f3(0, 0, 0), make_f3(1, 0, 0), make_f3(0, 1, 0));
  IntersectParams ip{SDF_DE_TRIANGLE, SDF_STRATEGY_FAST, d, {1.0f, 1e-6f, 0.5f, 1.6f, 1000, 0}};
  MarchResult m = intersect_displaced_primitive(ip, prim, make_ray(make_f3(0.2f, 0.2f, 2.0f), make_f3(0, 0, -1), 0.0f, 10.0f));
  ASSERT_TRUE(m.hit);
  EXPECT_NEAR(m.t, 2.0f, 1e-6f);
  MarchResult miss =
      intersect_displaced_primitive(ip, prim, make_ray(make_f3(0.8f, 0.8f, 2.0f), make_f3(0, 0, -1), 0.0f, 10.0f));
  EXPECT_FALSE(miss.hit);
}

TEST(Marcher, NeverBeyondClosestHit) {
  DisplacementParams d = make_displacement(SDF_OP_SINXYZ, 0.05f, 12.0f, 1, 2.0f, 0.5f, -1.0f, 0);
  PackedPrimitive prim = make_prim(make_f3(-1, -1, 0), make_f3(1, -1, 0), make_f3(0, 1, 0));
  IntersectParams ip{
      SDF_DE_TRIANGLE, SDF_STRATEGY_FAST, d, {make_shell_params(d).step_rate, 1e-6f, 0.5f, 1.6f, 100000, 0}};
  Ray ray = make_ray(make_f3(0.0f, 0.0f, 2.0f), make_f3(0, 0, -1), 0.0f, 10.0f);
  MarchResult first = intersect_displaced_primitive(ip, prim, ray);
  ASSERT_TRUE(first.hit);
  ray.tmax = first.t * 0.99f;
  EXPECT_FALSE(intersect_displaced_primitive(ip, prim, ray).hit);
}

// The fast path as the renderer runs it (shell pieces of a one-triangle
// mesh: face, open-edge and corner pieces) against the brute force, on the
// Embree device and on the portable one (the GPU backends' traversal).
void fast_path_matches_brute_force(sdf::DeviceKind device, bool compact_shell) {
  std::mt19937 rng(99);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (const Case& c : kCases) {
    DisplacementParams d = make_displacement(c.op, c.scale, c.freq, 4, 2.0f, 0.5f, c.offset, 7);
    int misses = 0, wrong = 0, hits = 0, total = 0;
    for (int tri = 0; tri < 4; ++tri) {
      sdf::Scene scene;
      sdf::Mesh mesh;
      for (int k = 0; k < 3; ++k) mesh.positions.push_back(make_f3(u(rng), u(rng), u(rng)));
      mesh.indices = {0, 1, 2};
      scene.meshes.push_back(mesh);
      sdf::PackedScene packed = sdf::pack_scene(scene, sdf::PackOptions{});
      IntersectParams ip = make_params(d, SDF_STRATEGY_FAST);
      sdf::KernelGeometry geometry =
          sdf::build_kernel_geometry(packed, sdf::RenderMode::Sdf, ip, nullptr, nullptr, nullptr, compact_shell);
      std::unique_ptr<sdf::Device> dev = sdf::make_device(device, packed, geometry);
      const PackedPrimitive& prim = packed.prims[0];
      float3 centroid = (prim_v0(prim) + prim_v1(prim) + prim_v2(prim)) / 3.0f;
      std::vector<Ray> rays;
      for (int i = 0; i < 5000; ++i) {
        float3 origin = centroid + normalize(make_f3(u(rng), u(rng), u(rng))) * 3.0f;
        float3 target = centroid + make_f3(u(rng), u(rng), u(rng)) * 0.8f;
        rays.push_back(make_ray(origin, normalize(target - origin), 0.0f, 100.0f));
      }
      std::vector<SurfaceHit> found_hits(rays.size());
      std::vector<uint8_t> found_flags(rays.size());
      sdf::TraceCounters counters;
      dev->intersect(rays.data(), rays.size(), found_hits.data(), found_flags.data(), counters);
      std::atomic<int> m{0}, w{0}, h{0};
      tbb::parallel_for(size_t(0), rays.size(), [&](size_t i) {
        const SurfaceHit& hit = found_hits[i];
        bool found = found_flags[i] != 0;
        double tb = brute_first_root(prim, d, rays[i], 0.0, 6.0, 1e-3);
        if (tb >= 0.0) h++;
        if (tb >= 0.0 && !found) m++;
        else if (found && (tb < 0.0 || std::fabs(double(hit.t) - tb) > 1e-4) &&
                 !sign_change_near(prim, d, rays[i], hit.t, 1e-5f))
          w++;
      });
      misses += m;
      wrong += w;
      hits += h;
      total += int(rays.size());
    }
    EXPECT_EQ(misses, 0) << c.name;
    EXPECT_LE(wrong, total / 1000) << c.name;
    EXPECT_GT(hits, total / 10) << c.name;
    std::printf("  %-7s fast path (%s%s): %d rays, %d hit, %d missed, %d off the brute-force root\n", c.name,
                sdf::device_name(device), compact_shell ? ", compact shell" : "", total, hits, misses, wrong);
  }
}

TEST(Marcher, FastPathThroughEmbreeMatchesBruteForce) {
  fast_path_matches_brute_force(sdf::DeviceKind::Embree, false);
}
TEST(Marcher, FastPathThroughPortableBvhMatchesBruteForce) {
  fast_path_matches_brute_force(sdf::DeviceKind::Portable, false);
}
// Every face one two-sided piece (RenderSettings::compact_shell): its sides
// marched in the ray's order.
TEST(Marcher, CompactShellThroughEmbreeMatchesBruteForce) {
  fast_path_matches_brute_force(sdf::DeviceKind::Embree, true);
}
TEST(Marcher, CompactShellThroughPortableBvhMatchesBruteForce) {
  fast_path_matches_brute_force(sdf::DeviceKind::Portable, true);
}
