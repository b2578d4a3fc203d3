// Integrator and light-sampling tests against analytic results, with a
// test-side tracer over analytic shapes (no Embree, no scene loading):
// white furnaces, the closed-sphere geometric series, punctual, area,
// emissive-triangle and environment lighting (each MIS strategy pair
// against an independent quadrature), environment-map sampling, and
// bit-exact determinism.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <initializer_list>
#include <string>
#include <vector>

#include "core/integrator.h"
#include "host/kernel_data_builder.h"

namespace {

using sdf::build_emitter_cdf;
using sdf::build_env_cdf;
using sdf::convert_light;
using sdf::KernelDataStorage;
using sdf::Light;
using sdf::LightType;

constexpr double kPi = 3.14159265358979323846;

// --- a tracer over spheres, planes and the prims' own triangles -------------------

struct Shape {
  enum Kind { Sphere, Plane, Triangle } kind;
  float3 a;  // sphere centre / plane point
  float3 n;  // plane normal
  float r;   // sphere radius
  uint32_t prim;
};

struct TestTracer {
  std::vector<Shape> shapes;
  const PackedPrimitive* prims = nullptr;
  mutable std::vector<Ray> log;  // every intersect() ray, to recover the primary hit
  mutable bool logging = false;

  bool hit_shape(const Shape& s, const Ray& ray, float tmax, float& t, float3& ng) const {
    if (s.kind == Shape::Sphere) {
      float3 oc = ray.origin - s.a;
      float b = dot(oc, ray.dir), c = dot(oc, oc) - s.r * s.r;
      float disc = b * b - c;
      if (disc < 0.0f) return false;
      float sq = std::sqrt(disc);
      for (float cand : {-b - sq, -b + sq})
        if (cand > ray.tmin && cand < tmax) {
          t = cand;
          ng = normalize(ray.origin + ray.dir * t - s.a);
          return true;
        }
      return false;
    }
    if (s.kind == Shape::Plane) {
      float d = dot(ray.dir, s.n);
      if (std::fabs(d) < 1e-12f) return false;
      float cand = dot(s.a - ray.origin, s.n) / d;
      if (!(cand > ray.tmin && cand < tmax)) return false;
      t = cand;
      ng = s.n;
      return true;
    }
    const PackedPrimitive& p = prims[s.prim];  // Moeller-Trumbore
    float3 v0 = prim_v0(p), e1 = prim_v1(p) - v0, e2 = prim_v2(p) - v0;
    float3 pv = cross(ray.dir, e2);
    float det = dot(e1, pv);
    if (std::fabs(det) < 1e-12f) return false;
    float3 tv = ray.origin - v0;
    float u = dot(tv, pv) / det;
    if (u < 0.0f || u > 1.0f) return false;
    float3 qv = cross(tv, e1);
    float v = dot(ray.dir, qv) / det;
    if (v < 0.0f || u + v > 1.0f) return false;
    float cand = dot(e2, qv) / det;
    if (!(cand > ray.tmin && cand < tmax)) return false;
    t = cand;
    ng = prim_face_normal(p);
    return true;
  }

  bool intersect(Ray ray, SurfaceHit& hit) const {
    if (logging) log.push_back(ray);
    bool found = false;
    float tmax = ray.tmax;
    for (const Shape& s : shapes) {
      float t;
      float3 ng;
      if (hit_shape(s, ray, tmax, t, ng)) {
        found = true;
        tmax = t;
        hit.t = t;
        hit.prim = s.prim;
        hit.ng = ng;
      }
    }
    if (found) hit.eps = 1e-5f + 4e-7f * max_component(abs(ray.origin + ray.dir * hit.t));
    return found;
  }
  bool occluded(Ray ray) const {
    for (const Shape& s : shapes) {
      float t;
      float3 ng;
      if (hit_shape(s, ray, ray.tmax, t, ng)) return true;
    }
    return false;
  }
  float3 shading_normal(SurfaceHit hit, float3) const { return hit.ng; }
};

PackedPrimitive make_prim(float3 base, float rough, float metal, float3 emission = make_f3(0.0f),
                          float3 v0 = make_f3(0.0f), float3 v1 = make_f3(1.0f, 0.0f, 0.0f),
                          float3 v2 = make_f3(0.0f, 0.0f, 1.0f)) {
  PackedPrimitive p{};
  for (int i = 0; i < 3; ++i) {
    p.v0[i] = (&v0.x)[i];
    p.v1[i] = (&v1.x)[i];
    p.v2[i] = (&v2.x)[i];
  }
  p.base_color = encode_color_srgb8(base);
  p.rough_metal = float_to_unorm16(rough) | (float_to_unorm16(metal) << 16);
  p.emission = encode_rgb9e5(emission);
  return p;
}

// A KernelData with no lights, a constant environment and the given camera.
KernelData make_kd(const std::vector<PackedPrimitive>& prims, const KernelCamera& cam, int w, int h,
                   int bounces, float3 env = make_f3(0.0f)) {
  KernelData kd{};
  kd.prims = prims.data();
  kd.prim_count = uint32_t(prims.size());
  kd.env.color[0] = env.x;
  kd.env.color[1] = env.y;
  kd.env.color[2] = env.z;
  kd.env.strength = 1.0f;
  kd.camera = cam;
  kd.bounces = bounces;
  kd.width = w;
  kd.height = h;
  kd.seed = 1;
  kd.scene_scale = 4.0f;
  return kd;
}

struct Stats {
  double mean = 0, stderr_ = 0;
  bool finite = true;
};

// Mean of f(sample) over all pixels and samples, with its standard error.
Stats run(const KernelData& kd, const TestTracer& tr, int spp,
          const std::function<double(const PathSample&)>& f) {
  double s = 0, s2 = 0;
  long n = 0;
  Stats st;
  for (int y = 0; y < kd.height; ++y)
    for (int x = 0; x < kd.width; ++x)
      for (int i = 0; i < spp; ++i) {
        PathSample ps = integrate_sample(kd, tr, x, y, i);
        if (!std::isfinite(ps.radiance.x) || !std::isfinite(ps.radiance.y) || !std::isfinite(ps.radiance.z))
          st.finite = false;
        double v = f(ps);
        s += v;
        s2 += v * v;
        ++n;
      }
  st.mean = s / n;
  st.stderr_ = std::sqrt(std::max(0.0, s2 / n - st.mean * st.mean) / n);
  return st;
}

double red(const PathSample& p) { return p.radiance.x; }

std::string label(const char* what, double v) {
  char buf[96];
  if (v < 0) return what;
  std::snprintf(buf, sizeof(buf), "%s %g", what, v);
  return buf;
}

// One line per comparison in the test log: measured, expected, standard error.
void report(const char* what, double measured, double expected, double se) {
  std::printf("[ measured ] %-44s %.5f  expected %.5f  (se %.5f)\n", what, measured, expected, se);
}

KernelCamera look(float3 from, float3 to, float fov_deg, int w, int h) {
  return make_kernel_camera(from, to, make_f3(0.0f, 1.0f, 0.0f), float(fov_deg * kPi / 180.0), w, h, 0.0f,
                            0.0f, 1e-4f, SDF_FLT_MAX);
}

}  // namespace

// --- furnaces -------------------------------------------------------------------

// A white (lossless) sphere in a uniform environment is invisible: every
// pixel converges to the environment, whatever the roughness.
TEST(IntegratorFurnace, WhiteSphereInUniformEnvironment) {
  for (float rough : {0.0f, 0.5f, 1.0f}) {
    std::vector<PackedPrimitive> prims = {make_prim(make_f3(1.0f), rough, 0.0f)};
    TestTracer tr;
    tr.shapes = {{Shape::Sphere, make_f3(0.0f), make_f3(0.0f), 1.0f, 0}};
    KernelData kd =
        make_kd(prims, look(make_f3(0, 0, 4), make_f3(0.0f), 30.0f, 24, 24), 24, 24, 8, make_f3(1.0f));
    int hits = 0;
    Stats st = run(kd, tr, 64, [&](const PathSample& p) {
      hits += p.alpha > 0.0f;
      return p.radiance.x;
    });
    EXPECT_TRUE(st.finite);
    EXPECT_GT(hits, 24 * 24 * 64 / 2);  // the sphere fills most of the frame
    report(label("white furnace, roughness", rough).c_str(), st.mean, 1.0, st.stderr_);
    EXPECT_NEAR(st.mean, 1.0, 4.0 * st.stderr_ + 3e-3) << "roughness " << rough;
  }
}

// Albedo a < 1 seen from outside (one bounce, then the environment): each
// sample's expectation is the BSDF's albedo at the hit's view angle, white
// coat E(mu) plus a (1 - E(mu)) diffuse, averaged over the recorded hits.
TEST(IntegratorFurnace, GreySphereReturnsItsAlbedo) {
  const float a_enc = 0.5f;
  std::vector<PackedPrimitive> prims = {make_prim(make_f3(a_enc), 0.7f, 0.0f)};
  float a = prim_base_color(prims[0]).x;  // what the 8-bit sRGB encoding kept
  TestTracer tr;
  tr.shapes = {{Shape::Sphere, make_f3(0.0f), make_f3(0.0f), 1.0f, 0}};
  tr.prims = prims.data();
  KernelData kd =
      make_kd(prims, look(make_f3(0, 0, 4), make_f3(0.0f), 20.0f, 16, 16), 16, 16, 4, make_f3(1.0f));
  BsdfParams bp = make_bsdf_params(make_f3(a), prim_roughness(prims[0]), 0.0f);
  double sum = 0, expect = 0, s2 = 0;
  long n = 0;
  tr.logging = true;
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x)
      for (int i = 0; i < 256; ++i) {
        tr.log.clear();
        PathSample ps = integrate_sample(kd, tr, x, y, i);
        if (ps.prim < 0) continue;
        float mu = dot(ps.normal, -tr.log[0].dir);
        float e = coat_albedo(mu, bp.alpha);
        expect += e + a * (1.0f - e);
        sum += ps.radiance.x;
        s2 += double(ps.radiance.x) * ps.radiance.x;
        ++n;
      }
  ASSERT_GT(n, 1000);
  double m = sum / n, se = std::sqrt((s2 / n - m * m) / n);
  EXPECT_NEAR(m, expect / n, 4.0 * se + 3e-3);
  EXPECT_LT(m, 0.75);  // clearly not the white furnace
}

// Inside a closed emissive sphere of a lossless material, each bounce
// returns all the energy: L = E (N + 1) for N bounces, through Russian
// roulette (which starts after 3).
TEST(IntegratorFurnace, ClosedWhiteSphereCountsBounces) {
  const float e = 0.25f;
  for (int bounces : {0, 1, 5, 9}) {
    std::vector<PackedPrimitive> prims = {make_prim(make_f3(1.0f), 1.0f, 0.0f, make_f3(e))};
    TestTracer tr;
    tr.shapes = {{Shape::Sphere, make_f3(0.0f), make_f3(0.0f), 1.0f, 0}};
    KernelData kd =
        make_kd(prims, look(make_f3(0.3f, -0.2f, 0.1f), make_f3(1, 0, 0), 60.0f, 8, 8), 8, 8, bounces);
    Stats st = run(kd, tr, 512, red);
    EXPECT_TRUE(st.finite);
    report(label("closed white sphere, bounces", bounces).c_str(), st.mean, e * (bounces + 1), st.stderr_);
    EXPECT_NEAR(st.mean, e * (bounces + 1), 4.0 * st.stderr_ + 4e-3 * e * (bounces + 1))
        << bounces << " bounces";
  }
}

// The geometric series: a mirror-like metal sphere of reflectance a seen from
// its centre reflects every ray straight back at normal incidence, where
// Schlick's F = F0 = a, so L = E (1 + a + ... + a^N).
TEST(IntegratorFurnace, ClosedMirrorSphereIsGeometricSeries) {
  const float e = 1.0f;
  std::vector<PackedPrimitive> prims = {make_prim(make_f3(0.6f), 0.0f, 1.0f, make_f3(e))};
  float a = prim_base_color(prims[0]).x;
  TestTracer tr;
  tr.shapes = {{Shape::Sphere, make_f3(0.0f), make_f3(0.0f), 1.0f, 0}};
  for (int bounces : {2, 8, 24}) {
    KernelData kd = make_kd(prims, look(make_f3(0.0f), make_f3(0, 0, -1), 10.0f, 4, 4), 4, 4, bounces);
    Stats st = run(kd, tr, 2048, red);
    double expected = e * (1.0 - std::pow(double(a), bounces + 1)) / (1.0 - a);
    report(label("closed mirror sphere series, bounces", bounces).c_str(), st.mean, expected, st.stderr_);
    EXPECT_NEAR(st.mean, expected, 4.0 * st.stderr_ + 2e-3 * expected) << bounces << " bounces";
  }
}

// --- analytic lights on a plane ---------------------------------------------------

namespace {

// A plane y = 0 (prim 0) seen straight at the origin through a tiny field of
// view, so every sample hits within 1e-4 of it.
struct PlaneScene {
  std::vector<PackedPrimitive> prims;
  TestTracer tr;
  float3 eye = make_f3(0.0f, 1.5f, 2.0f);
  PlaneScene(float rough, float metal) {
    prims.push_back(make_prim(make_f3(0.7f, 0.5f, 0.3f), rough, metal));
    tr.shapes = {{Shape::Plane, make_f3(0.0f), make_f3(0, 1, 0), 0.0f, 0}};
  }
  KernelData kd(int bounces) {
    tr.prims = prims.data();
    return make_kd(prims, look(eye, make_f3(0.0f), 0.01f, 2, 2), 2, 2, bounces);
  }
  BsdfParams bsdf() const {
    return make_bsdf_params(prim_base_color(prims[0]), prim_roughness(prims[0]), prim_metallic(prims[0]));
  }
  float3 wo() const { return normalize(eye); }
};

// Expected radiance at the origin from radiance L(wi) over the upper
// hemisphere: quadrature of bsdf_eval * L, uniform in (cos theta, phi).
double reflect_quadrature(const BsdfParams& b, float3 wo, int nt, int np,
                          const std::function<double(float3)>& L) {
  double sum = 0;
  for (int i = 0; i < nt; ++i)
    for (int j = 0; j < np; ++j) {
      double z = (i + 0.5) / nt, phi = 2 * kPi * (j + 0.5) / np, s = std::sqrt(1 - z * z);
      float3 wi = make_f3(float(s * std::cos(phi)), float(z), float(s * std::sin(phi)));
      double l = L(wi);
      if (l != 0.0) sum += bsdf_eval(b, make_f3(0, 1, 0), wo, wi).x * l;
    }
  return sum * (1.0 / nt) * (2 * kPi / np);
}

}  // namespace

// Point, spot and sun: NEE only, deterministic: L = f cos * I / d^2 (spot:
// times the glTF falloff; sun: f cos * E). Exact up to float rounding.
TEST(IntegratorLights, PunctualLightsMatchClosedForm) {
  PlaneScene sc(0.6f, 0.0f);
  KernelData kd = sc.kd(1);
  BsdfParams b = sc.bsdf();
  float3 n = make_f3(0, 1, 0);

  std::vector<Light> lights(3);
  lights[0].type = LightType::Point;
  lights[0].position = make_f3(0.5f, 2.0f, -0.3f);
  lights[0].intensity = 10.0f;
  lights[1].type = LightType::Spot;
  lights[1].position = make_f3(-1.0f, 2.0f, 0.0f);
  lights[1].direction = normalize(make_f3(0.8f, -1.0f, 0.0f));
  lights[1].intensity = 7.0f;
  lights[1].inner_cone = 0.0f;
  lights[1].outer_cone = 0.6f;
  lights[2].type = LightType::Sun;
  lights[2].direction = normalize(make_f3(0.3f, -1.0f, 0.4f));
  lights[2].intensity = 3.0f;
  for (const Light& l : lights) {
    KernelLight kl;
    ASSERT_TRUE(convert_light(l, kl));
    kd.lights = &kl;
    kd.light_count = 1;
    float3 wi = l.type == LightType::Sun ? -l.direction : normalize(l.position);
    double d2 = dot2(l.position);
    double expected = bsdf_eval(b, n, sc.wo(), wi).x * l.intensity;
    if (l.type != LightType::Sun) expected /= d2;
    if (l.type == LightType::Spot) {
      double cd = dot(l.direction, -wi), c0 = std::cos(l.outer_cone), c1 = std::cos(l.inner_cone);
      double t = std::clamp((cd - c0) / (c1 - c0), 0.0, 1.0);
      ASSERT_GT(t, 0.2);
      ASSERT_LT(t, 0.9);  // the test point is in the falloff ramp
      expected *= t * t;
    }
    Stats st = run(kd, sc.tr, 16, red);
    report(label("punctual light, type", int(l.type)).c_str(), st.mean, expected, st.stderr_);
    EXPECT_NEAR(st.mean, expected, 2e-3 * expected) << "light type " << int(l.type);
  }
}

namespace {

Light test_area_light() {
  Light l;
  l.type = LightType::Area;
  l.position = make_f3(0.0f, 1.0f, -0.5f);
  l.direction = make_f3(0, -1, 0);
  l.u_axis = make_f3(0.6f, 0.0f, 0.0f);
  l.v_axis = make_f3(0.0f, 0.0f, 0.4f);
  l.intensity = 2.0f;
  return l;
}

// Radiance reflected at the origin from a rectangle light facing it:
// quadrature of f cos * L * cos_l / d^2 over the light's area.
double area_light_expected(const BsdfParams& b, float3 wo, const Light& l) {
  double sum = 0;
  const int m = 400;
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j) {
      float3 q = l.position + l.u_axis * (2 * (i + 0.5f) / m - 1) + l.v_axis * (2 * (j + 0.5f) / m - 1);
      float d2 = dot2(q);
      float3 wi = q / std::sqrt(d2);
      sum += bsdf_eval(b, make_f3(0, 1, 0), wo, wi).x * l.intensity * wi.y / d2;
    }
  return sum * 4.0 * length(cross(l.u_axis, l.v_axis)) / (double(m) * m);
}

}  // namespace

// An area light (both strategies, MIS) against quadrature over the rectangle.
TEST(IntegratorLights, AreaLightMatchesQuadrature) {
  for (float rough : {0.25f, 0.8f}) {
    PlaneScene sc(rough, 0.3f);
    KernelData kd = sc.kd(1);
    Light l = test_area_light();
    KernelLight kl;
    ASSERT_TRUE(convert_light(l, kl));
    kd.lights = &kl;
    kd.light_count = 1;
    double expected = area_light_expected(sc.bsdf(), sc.wo(), l);
    Stats st = run(kd, sc.tr, 20000, red);
    EXPECT_TRUE(st.finite);
    report(label("area light, roughness", rough).c_str(), st.mean, expected, st.stderr_);
    EXPECT_NEAR(st.mean, expected, 4.0 * st.stderr_ + 2e-3 * expected) << "roughness " << rough;
  }
}

// Two emissive triangles forming the same rectangle: emitter NEE + BSDF hits.
TEST(IntegratorLights, EmissiveTrianglesMatchQuadrature) {
  PlaneScene sc(0.4f, 0.0f);
  float3 le = make_f3(2.0f);
  float3 c00 = make_f3(-0.6f, 1.0f, -0.9f), c10 = make_f3(0.6f, 1.0f, -0.9f),
         c01 = make_f3(-0.6f, 1.0f, -0.1f), c11 = make_f3(0.6f, 1.0f, -0.1f);
  sc.prims.push_back(make_prim(make_f3(0.0f), 1.0f, 0.0f, le, c00, c10, c11));
  sc.prims.push_back(make_prim(make_f3(0.0f), 1.0f, 0.0f, le, c00, c11, c01));
  sc.tr.shapes.push_back({Shape::Triangle, make_f3(0.0f), make_f3(0.0f), 0.0f, 1});
  sc.tr.shapes.push_back({Shape::Triangle, make_f3(0.0f), make_f3(0.0f), 0.0f, 2});
  KernelData kd = sc.kd(1);
  KernelDataStorage storage;
  float total =
      build_emitter_cdf(sc.prims, {1, 2}, SDF_PRIM_DISPLACED, storage.emissive, storage.emissive_cdf);
  ASSERT_EQ(storage.emissive.size(), 2u);
  kd.emitters = {storage.emissive.data(), storage.emissive_cdf.data(), 2u, total, SDF_PRIM_DISPLACED};
  BsdfParams b = sc.bsdf();
  double expected = 0;
  const int m = 400;
  float l = prim_emission(sc.prims[1]).x;
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j) {
      float3 q = make_f3(-0.6f + 1.2f * (i + 0.5f) / m, 1.0f, -0.9f + 0.8f * (j + 0.5f) / m);
      float d2 = dot2(q);
      float3 wi = q / std::sqrt(d2);
      expected += bsdf_eval(b, make_f3(0, 1, 0), sc.wo(), wi).x * l * wi.y / d2;
    }
  expected *= 1.2 * 0.8 / (double(m) * m);
  Stats st = run(kd, sc.tr, 20000, red);
  report(label("emissive triangles, NEE+BSDF", -1).c_str(), st.mean, expected, st.stderr_);
  EXPECT_NEAR(st.mean, expected, 4.0 * st.stderr_ + 2e-3 * expected);
  // BSDF rays alone (no NEE list) converge to the same value, noisier.
  kd.emitters = KernelEmitters{};
  Stats bsdf_only = run(kd, sc.tr, 40000, red);
  report(label("emissive triangles, BSDF only", -1).c_str(), bsdf_only.mean, expected, bsdf_only.stderr_);
  EXPECT_NEAR(bsdf_only.mean, expected, 4.0 * bsdf_only.stderr_ + 2e-3 * expected);
  EXPECT_GT(bsdf_only.stderr_, st.stderr_);
}

// --- environment map --------------------------------------------------------------

namespace {

// A 32 x 16 map: dim blue-ish sky, a bright patch, black below the horizon.
struct EnvMap {
  int w = 32, h = 16;
  std::vector<float> rgb, marginal, conditional;
  float inv_mean = 0;
  EnvMap() {
    rgb.assign(size_t(w) * h * 3, 0.0f);
    for (int y = 0; y < h / 2; ++y)
      for (int x = 0; x < w; ++x) {
        float* p = &rgb[(size_t(y) * w + x) * 3];
        bool sun = (x == 20 || x == 21) && y == 3;
        p[0] = sun ? 40.0f : 0.2f + 0.02f * x;
        p[1] = sun ? 38.0f : 0.3f;
        p[2] = sun ? 30.0f : 0.5f + 0.01f * y;
      }
    inv_mean = build_env_cdf(rgb, w, h, marginal, conditional);
  }
  KernelEnvironment env() const {
    KernelEnvironment e{};
    e.strength = 1.0f;
    e.pixels = rgb.data();
    e.marginal = marginal.data();
    e.conditional = conditional.data();
    e.width = w;
    e.height = h;
    e.inv_mean_weight = inv_mean;
    e.sampled = 1;
    return e;
  }
  // Exact integral over the sphere of L.x weighted by g(theta range): sum over texels.
  double integral_red() const {
    double s = 0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        s += rgb[(size_t(y) * w + x) * 3] * (2 * kPi / w) *
             (std::cos(kPi * y / h) - std::cos(kPi * (y + 1) / h));
    return s;
  }
};

}  // namespace

TEST(EnvironmentSampling, MappingRoundTripsAndIsYUp) {
  float3 d = env_uv_to_direction(make_f2(0.5f, 0.5f));
  EXPECT_NEAR(d.z, -1.0f, 1e-6f);                                         // u = 0.5 looks down -z
  EXPECT_NEAR(env_uv_to_direction(make_f2(0.3f, 0.0f)).y, 1.0f, 1e-6f);   // v = 0: zenith
  EXPECT_NEAR(env_uv_to_direction(make_f2(0.75f, 0.5f)).x, 1.0f, 1e-6f);  // u grows towards +x
  RngState rng = rng_init(3, 0, 0);
  for (int i = 0; i < 1000; ++i) {
    float3 v = sample_uniform_sphere(rng_next_float2(rng));
    float3 back = env_uv_to_direction(env_direction_to_uv(v));
    EXPECT_NEAR(length(back - v), 0.0f, 1e-5f);
  }
}

// env_pdf is a density over the sphere: quadrature in (theta, phi) on a grid
// that does not line up with the texels (so it checks the direction mapping
// and the Jacobian, not the CDF bookkeeping again).
TEST(EnvironmentSampling, PdfIntegratesToOne) {
  EnvMap m;
  KernelEnvironment env = m.env();
  double total = 0;
  const int nt = 1999, np = 2001;
  for (int i = 0; i < nt; ++i)
    for (int j = 0; j < np; ++j) {
      double theta = kPi * (i + 0.5) / nt, phi = 2 * kPi * (j + 0.5) / np, s = std::sin(theta);
      total +=
          env_pdf(env, make_f3(float(s * std::cos(phi)), float(std::cos(theta)), float(s * std::sin(phi)))) *
          s;
    }
  total *= (kPi / nt) * (2 * kPi / np);
  EXPECT_NEAR(total, 1.0, 1e-3);
}

// Samples land in texels in proportion to the pdf's mass there, the
// returned pdf equals env_pdf, and E[L / pdf] is the map's exact integral.
TEST(EnvironmentSampling, SamplesFollowPdfAndEstimateIntegral) {
  EnvMap m;
  KernelEnvironment env = m.env();
  RngState rng = rng_init(8, 0, 0);
  const int n = 200000;
  double est = 0;
  std::vector<int> counts(size_t(m.w) * m.h, 0);
  for (int i = 0; i < n; ++i) {
    LightSample ls;
    ASSERT_TRUE(env_sample(env, rng_next_float2(rng), ls));
    // Away from texel edges, the pdf MIS evaluates for a direction is the sampler's.
    float2 uv = env_direction_to_uv(ls.wi);
    float fx = uv.x * m.w - std::floor(uv.x * m.w), fy = uv.y * m.h - std::floor(uv.y * m.h);
    if (fx > 1e-3f && fx < 0.999f && fy > 1e-3f && fy < 0.999f) {
      ASSERT_NEAR(ls.pdf, env_pdf(env, ls.wi), 1e-3f * ls.pdf);
    }
    est += ls.weight.x;
    counts[size_t(env_texel_index(env, env_direction_to_uv(ls.wi)))]++;
  }
  EXPECT_NEAR(est / n, m.integral_red(), 2e-3 * m.integral_red());
  double total_w = 0;
  for (int i = 0; i < m.w * m.h; ++i) total_w += env_texel_weight(m.rgb.data(), m.w, m.h, i);
  for (int i = 0; i < m.w * m.h; ++i) {
    double p = env_texel_weight(m.rgb.data(), m.w, m.h, i) / total_w;
    if (p == 0) {
      EXPECT_EQ(counts[size_t(i)], 0);
    } else {
      EXPECT_NEAR(counts[size_t(i)], n * p, 5 * std::sqrt(n * p) + 2) << "texel " << i;
    }
  }
}

// A plane under the map with bounces = 1: NEE on the map and BSDF rays, MIS-
// combined, against quadrature over the upper hemisphere.
TEST(EnvironmentSampling, LitPlaneMatchesQuadrature) {
  EnvMap m;
  for (float rough : {0.2f, 0.9f}) {
    PlaneScene sc(rough, 0.0f);
    KernelData kd = sc.kd(1);
    kd.env = m.env();
    KernelEnvironment env = kd.env;
    double expected = reflect_quadrature(sc.bsdf(), sc.wo(), 1500, 3000,
                                         [&](float3 wi) { return double(env_eval(env, wi).x); });
    Stats st = run(kd, sc.tr, 10000, red);
    report(label("environment map plane, roughness", rough).c_str(), st.mean, expected, st.stderr_);
    EXPECT_NEAR(st.mean, expected, 4.0 * st.stderr_ + 3e-3 * expected) << "roughness " << rough;
  }
}

// Point + area light + environment map at once: NEE picks one of three
// sources per vertex (selection probability 1/3 in both the estimate and the
// MIS weights), and the result is the sum of the single-source expectations.
TEST(IntegratorLights, AllSourcesTogetherAddUp) {
  EnvMap m;
  PlaneScene sc(0.5f, 0.0f);
  KernelData kd = sc.kd(1);
  kd.env = m.env();
  Light pt;
  pt.type = LightType::Point;
  pt.position = make_f3(0.5f, 2.0f, -0.3f);
  pt.intensity = 10.0f;
  Light ar = test_area_light();
  std::vector<KernelLight> kls(2);
  ASSERT_TRUE(convert_light(pt, kls[0]));
  ASSERT_TRUE(convert_light(ar, kls[1]));
  kd.lights = kls.data();
  kd.light_count = 2;
  ASSERT_EQ(nee_source_count(kd), 3u);
  BsdfParams b = sc.bsdf();
  KernelEnvironment env = kd.env;
  double expected =
      bsdf_eval(b, make_f3(0, 1, 0), sc.wo(), normalize(pt.position)).x * pt.intensity / dot2(pt.position) +
      area_light_expected(b, sc.wo(), ar) +
      reflect_quadrature(b, sc.wo(), 1500, 3000, [&](float3 wi) { return double(env_eval(env, wi).x); });
  Stats st = run(kd, sc.tr, 20000, red);
  report(label("point + area + environment", -1).c_str(), st.mean, expected, st.stderr_);
  EXPECT_NEAR(st.mean, expected, 4.0 * st.stderr_ + 3e-3 * expected);
}

// --- light sampling against closed forms --------------------------------------------

// Irradiance on a surface facing up at the origin: E[weight * cos].
TEST(LightSampling, IrradianceMatchesClosedForms) {
  auto irradiance = [](const KernelLight& l, int n) {
    RngState rng = rng_init(6, 0, 0);
    double s = 0;
    for (int i = 0; i < n; ++i) {
      LightSample ls;
      if (light_sample(l, make_f3(0.0f), rng_next_float2(rng), ls))
        s += ls.weight.x * std::max(0.0f, ls.wi.y);
    }
    return s / n;
  };
  // A sphere light of radius r straight above: exactly I / d^2 (its power does not depend on r).
  Light pt;
  pt.type = LightType::Point;
  pt.position = make_f3(0.0f, 2.0f, 0.0f);
  pt.intensity = 5.0f;
  pt.radius = 0.5f;
  KernelLight kl;
  ASSERT_TRUE(convert_light(pt, kl));
  EXPECT_NEAR(irradiance(kl, 100000), 5.0 / 4.0, 2e-3);
  // A sun of angular radius a at the zenith: E exactly.
  Light sun;
  sun.type = LightType::Sun;
  sun.intensity = 3.0f;
  sun.radius = 0.3f;
  ASSERT_TRUE(convert_light(sun, kl));
  EXPECT_NEAR(irradiance(kl, 100000), 3.0, 3e-3);
  // A rectangle parallel to the surface, centred above: pi L times the
  // differential-area-to-rectangle form factor (four corner rectangles).
  Light ar;
  ar.type = LightType::Area;
  ar.position = make_f3(0.0f, 1.0f, 0.0f);
  ar.direction = make_f3(0, -1, 0);
  ar.u_axis = make_f3(0.7f, 0.0f, 0.0f);
  ar.v_axis = make_f3(0.0f, 0.0f, 0.4f);
  ar.intensity = 1.5f;
  ASSERT_TRUE(convert_light(ar, kl));
  double A = 0.7, B = 0.4;
  double ff = 4.0 / (2 * kPi) *
              (A / std::sqrt(1 + A * A) * std::atan(B / std::sqrt(1 + A * A)) +
               B / std::sqrt(1 + B * B) * std::atan(A / std::sqrt(1 + B * B)));
  EXPECT_NEAR(irradiance(kl, 400000), kPi * 1.5 * ff, 4e-3 * kPi * 1.5 * ff);
  // From behind, an area light gives nothing (one-sided).
  ar.direction = make_f3(0, 1, 0);
  ASSERT_TRUE(convert_light(ar, kl));
  EXPECT_EQ(irradiance(kl, 1000), 0.0);
}

// The emitter pdf the integrator evaluates at BSDF hits equals the pdf the
// sampler returned for the same point.
TEST(LightSampling, EmitterPdfMatchesSampler) {
  std::vector<PackedPrimitive> prims = {make_prim(make_f3(0.0f), 1.0f, 0.0f, make_f3(1.0f),
                                                  make_f3(-1, 2, -1), make_f3(1, 2, -1), make_f3(0, 2, 1)),
                                        make_prim(make_f3(0.0f), 1.0f, 0.0f, make_f3(4.0f, 1.0f, 0.5f),
                                                  make_f3(2, 1, 0), make_f3(3, 1, 0), make_f3(2, 1, 2))};
  std::vector<uint32_t> list;
  std::vector<float> cdf;
  float total = build_emitter_cdf(prims, {0, 1}, 0u, list, cdf);
  KernelEmitters e{list.data(), cdf.data(), uint32_t(list.size()), total, 0u};
  RngState rng = rng_init(2, 2, 2);
  float3 p = make_f3(0.2f, 0.0f, 0.1f);
  int picked[2] = {0, 0};
  for (int i = 0; i < 20000; ++i) {
    LightSample ls;
    if (!emitter_sample(e, prims.data(), p, rng_next_float(rng), rng_next_float2(rng), ls)) continue;
    // Which prim was sampled? Prim 0 lies in the plane y = 2, prim 1 in y = 1.
    int which = std::fabs(ls.wi.y * ls.dist - 2.0f) < 1e-3f ? 0 : 1;
    picked[which]++;
    float pdf = emitter_pdf(e, prims[size_t(which)], ls.dist, ls.wi);
    ASSERT_NEAR(pdf, ls.pdf, 1e-3f * ls.pdf);
  }
  double w0 = emitter_weight(prims[0]), w1 = emitter_weight(prims[1]);
  EXPECT_NEAR(picked[0] / 20000.0, w0 / (w0 + w1), 0.01);
  // Displaced prims stay out of the list when excluded.
  prims[1].flags = SDF_PRIM_DISPLACED;
  build_emitter_cdf(prims, {0, 1}, SDF_PRIM_DISPLACED, list, cdf);
  EXPECT_EQ(list.size(), 1u);
}

// --- determinism ----------------------------------------------------------------

TEST(IntegratorDeterminism, SameSampleIsBitIdentical) {
  PlaneScene sc(0.5f, 0.2f);
  sc.tr.shapes.push_back({Shape::Sphere, make_f3(0.3f, 0.3f, 0.0f), make_f3(0.0f), 0.3f, 0});
  KernelData kd = sc.kd(6);
  EnvMap m;
  kd.env = m.env();
  kd.camera = look(make_f3(0, 1.5f, 2), make_f3(0.0f), 50.0f, 8, 8);
  kd.width = kd.height = 8;
  std::vector<PathSample> first;
  for (int i = 0; i < 64; ++i) first.push_back(integrate_sample(kd, sc.tr, i % 8, i / 8, i));
  bool any_differs = false;
  for (int i = 63; i >= 0; --i) {  // reverse order: no hidden state between calls
    PathSample again = integrate_sample(kd, sc.tr, i % 8, i / 8, i);
    EXPECT_EQ(std::memcmp(&again.radiance, &first[size_t(i)].radiance, sizeof(float3)), 0) << i;
    EXPECT_EQ(std::memcmp(&again.depth, &first[size_t(i)].depth, sizeof(float)), 0) << i;
    EXPECT_EQ(again.prim, first[size_t(i)].prim);
    PathSample other = integrate_sample(kd, sc.tr, i % 8, i / 8, i + 1);
    if (std::memcmp(&other.radiance, &first[size_t(i)].radiance, sizeof(float3)) != 0) any_differs = true;
  }
  EXPECT_TRUE(any_differs);
  kd.seed = 2;
  PathSample reseeded = integrate_sample(kd, sc.tr, 3, 3, 27);
  EXPECT_NE(std::memcmp(&reseeded.radiance, &first[27].radiance, sizeof(float3)), 0);
}

// Primary-hit AOVs, and the miss conventions.
TEST(IntegratorDeterminism, AovsFollowConventions) {
  PlaneScene sc(0.5f, 0.0f);
  KernelData kd = sc.kd(2);
  kd.env.color[0] = kd.env.color[1] = kd.env.color[2] = 0.5f;
  PathSample hit = integrate_sample(kd, sc.tr, 0, 0, 0);
  EXPECT_EQ(hit.alpha, 1.0f);
  EXPECT_EQ(hit.prim, 0);
  EXPECT_NEAR(hit.depth, length(sc.eye), 1e-3f);
  EXPECT_NEAR(hit.normal.y, 1.0f, 1e-6f);
  EXPECT_NEAR(hit.albedo.x, prim_base_color(sc.prims[0]).x, 1e-6f);
  kd.camera = look(sc.eye, sc.eye + make_f3(0, 1, 0), 10.0f, 2, 2);  // look up at the sky
  PathSample miss = integrate_sample(kd, sc.tr, 0, 0, 0);
  EXPECT_EQ(miss.alpha, 0.0f);
  EXPECT_EQ(miss.prim, -1);
  EXPECT_TRUE(std::isinf(miss.depth));
  EXPECT_FLOAT_EQ(miss.radiance.y, 0.5f);  // the background is still in the radiance
  // Seen from below, the plane's normal AOV faces the camera.
  kd.camera = look(make_f3(0, -1, 1), make_f3(0.0f), 1.0f, 2, 2);
  EXPECT_NEAR(integrate_sample(kd, sc.tr, 0, 0, 0).normal.y, -1.0f, 1e-6f);
}

// The camera: row 0 at the top, the cone spread is the pixel angle.
TEST(KernelCameraRays, RowZeroIsTopAndConeIsPixelSized) {
  KernelCamera c = look(make_f3(0.0f), make_f3(0, 0, -1), 90.0f, 200, 100);
  Ray top = camera_generate_ray(c, 100, 0, 200, 100, make_f2(0.5f, 0.5f));
  Ray bottom = camera_generate_ray(c, 100, 99, 200, 100, make_f2(0.5f, 0.5f));
  Ray right = camera_generate_ray(c, 199, 50, 200, 100, make_f2(0.5f, 0.5f));
  EXPECT_GT(top.dir.y, 0.7f * -top.dir.z);
  EXPECT_LT(bottom.dir.y, -0.7f * -bottom.dir.z);
  EXPECT_NEAR(right.dir.x / -right.dir.z, 2.0f * 0.995f, 1e-3f);  // aspect 2 at tan(45) = 1
  EXPECT_FLOAT_EQ(top.cone_spread, 2.0f / 100.0f);
  EXPECT_EQ(top.cone_width, 0.0f);
  EXPECT_FLOAT_EQ(top.tmin, 1e-4f);
  // A lens shift of 0.5 image heights moves the centre ray up by half the film height.
  c.shift_y = 0.5f;
  Ray shifted = camera_generate_ray(c, 100, 50, 200, 100, make_f2(0.0f, 0.0f));
  EXPECT_NEAR(shifted.dir.y / -shifted.dir.z, 1.0f, 1e-5f);
}
