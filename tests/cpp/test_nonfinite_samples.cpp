// Non-finite samples are seen, counted and kept out of the pixels.
//
// integrate_sample returns NaN and Inf radiance as computed (it used to zero
// them, which hid NaN-producing code from every robustness test); the CPU
// render loop counts them into RenderStats::nonfinite_samples, warns, and
// never lets one reach a pixel.
//
// Two ways in: a KernelData the host would never build (a light whose
// emission is NaN) straight into integrate_sample with a test tracer; and,
// through the public render(), finite inputs whose product overflows (an
// environment colour and strength of 3e38 each: their product is +inf,
// kernel_data_builder accepts both), seen by every camera ray that misses.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/integrator.h"
#include "host/kernel_data_builder.h"
#include "host/render.h"
#include "marched_depth_check.h"
#include "scene_builder.h"

namespace {

const float kNan = std::numeric_limits<float>::quiet_NaN();

// The plane y = 0, facing +y, as prim 0; nothing else.
struct FloorTracer {
  bool intersect(Ray ray, SurfaceHit& hit) const {
    if (!(ray.dir.y < 0.0f)) return false;
    float t = -ray.origin.y / ray.dir.y;
    if (!(t > ray.tmin && t < ray.tmax)) return false;
    hit.t = t;
    hit.prim = 0;
    hit.ng = make_f3(0.0f, 1.0f, 0.0f);
    hit.eps = 1e-4f;
    return true;
  }
  bool occluded(Ray) const { return false; }
  float3 shading_normal(SurfaceHit hit, float3) const { return hit.ng; }
};

KernelData floor_kd(const std::vector<PackedPrimitive>& prims, const std::vector<KernelLight>& lights, int bounces) {
  KernelData kd{};
  kd.prims = prims.data();
  kd.prim_count = uint32_t(prims.size());
  kd.lights = lights.data();
  kd.light_count = uint32_t(lights.size());
  kd.env.strength = 1.0f;
  // Level at height 1: rows 0-3 look above the horizon, rows 4-7 below it.
  kd.camera = make_kernel_camera(make_f3(0.0f, 1.0f, 3.0f), make_f3(0.0f, 1.0f, 0.0f), make_f3(0.0f, 1.0f, 0.0f),
                                 0.8f, 8, 8, 0.0f, 0.0f, 1e-4f, SDF_FLT_MAX);
  kd.bounces = bounces;
  kd.width = kd.height = 8;
  kd.scene_scale = 4.0f;
  return kd;
}

PackedPrimitive grey_prim() {
  PackedPrimitive p{};
  p.base_color = encode_color_srgb8(make_f3(0.5f));
  p.rough_metal = float_to_unorm16(1.0f);
  return p;
}

// A unit point light one unit above the floor, as the kernel holds it.
KernelLight point_light_above_floor() {
  sdf::Light light;
  light.type = sdf::LightType::Point;
  light.position = make_f3(0.0f, 1.0f, 0.0f);
  KernelLight kl;
  bool converted = sdf::convert_light(light, kl);
  EXPECT_TRUE(converted);
  return kl;
}

// A point light whose emission is NaN: next-event estimation at the floor
// multiplies it into the sample, which must come out NaN, not 0.
TEST(NonFiniteSamples, NanLightReachesTheSample) {
  std::vector<PackedPrimitive> prims = {grey_prim()};
  std::vector<KernelLight> lights = {point_light_above_floor()};
  for (float& e : lights[0].emission) e = kNan;
  KernelData kd = floor_kd(prims, lights, 1);
  FloorTracer tracer;
  int nan_samples = 0, samples = 0;
  for (int y = 5; y < 8; ++y)  // these rows see the floor
    for (int x = 0; x < 8; ++x, ++samples) {
      PathSample ps = integrate_sample(kd, tracer, x, y, 0);
      ASSERT_TRUE(std::isfinite(ps.depth)) << x << ", " << y;
      if (std::isnan(ps.radiance.x)) nan_samples++;
    }
  EXPECT_EQ(nan_samples, samples);
}

// The same with the light finite: the control, every sample finite.
TEST(NonFiniteSamples, FiniteLightGivesFiniteSamples) {
  std::vector<PackedPrimitive> prims = {grey_prim()};
  std::vector<KernelLight> lights = {point_light_above_floor()};
  KernelData kd = floor_kd(prims, lights, 1);
  FloorTracer tracer;
  for (int y = 5; y < 8; ++y)
    for (int x = 0; x < 8; ++x) {
      PathSample ps = integrate_sample(kd, tracer, x, y, 0);
      EXPECT_TRUE(is_finite3(ps.radiance)) << x << ", " << y;
      EXPECT_GT(ps.radiance.x, 0.0f) << x << ", " << y;
    }
}

// A camera ray that misses sees the environment: a NaN one is the sample.
TEST(NonFiniteSamples, NanEnvironmentReachesTheSample) {
  std::vector<PackedPrimitive> prims = {grey_prim()};
  KernelData kd = floor_kd(prims, {}, 0);
  kd.env.color[0] = kd.env.color[1] = kd.env.color[2] = kNan;
  PathSample ps = integrate_sample(kd, FloorTracer{}, 4, 0, 0);  // the top row looks above the horizon
  EXPECT_FALSE(std::isfinite(ps.depth));
  EXPECT_TRUE(std::isnan(ps.radiance.y));
}

// An emissive quad over part of the view in an environment of radiance
// 3e38 * 3e38 = inf. Every camera ray that misses the quad is a non-finite
// sample: the count is exactly the misses, computed here from the render's
// own camera rays (marched_depth_check.h) against the quad in closed form;
// each pixel is the quad's radiance times its share of hitting samples (the
// discarded ones count as 0), and never NaN or Inf.
TEST(NonFiniteSamples, RenderCountsAndDiscardsThem) {
  sdf::Scene scene;
  const float3 o = make_f3(-1.0f, -1.0f, 0.0f), ea = make_f3(2.0f, 0.0f, 0.0f), eb = make_f3(0.0f, 1.7f, 0.0f);
  const float le = 0.5f;
  testscene::add_quad(scene, o, ea, eb, testscene::diffuse(0.5f, make_f3(le)));
  scene.environment.color = make_f3(3e38f);
  scene.environment.strength = 3e38f;
  scene.has_environment = true;
  scene.camera = testscene::camera(make_f3(0.3f, 0.2f, 3.0f), make_f3(0.1f, 0.0f, 0.0f), make_f3(0.0f, 1.0f, 0.0f),
                                   50.0f);
  sdf::RenderSettings s;
  s.width = 48;
  s.height = 32;
  s.spp = 3;
  s.bounces = 0;
  DisplacementParams none = make_displacement_none();
  sdf::Image img = sdf::render(scene, s, none);

  uint64_t misses = 0;
  size_t mixed = 0;
  for (int y = 0; y < s.height; ++y)
    for (int x = 0; x < s.width; ++x) {
      int hits = 0;
      for (int k = 0; k < s.spp; ++k) {
        Ray ray = bruteforce::primary_ray(*scene.camera, s, x, y, k);
        float t = (o.z - ray.origin.z) / ray.dir.z;  // the quad's plane z = 0
        float3 p = ray.origin + ray.dir * t;
        float u = (p.x - o.x) / ea.x, v = (p.y - o.y) / eb.y;
        bool hit = t > 0.0f && u >= 0.0f && u <= 1.0f && v >= 0.0f && v <= 1.0f;
        hits += hit;
        misses += !hit;
      }
      mixed += hits > 0 && hits < s.spp;
      size_t i = size_t(y) * size_t(s.width) + size_t(x);
      for (int c = 0; c < 4; ++c) ASSERT_TRUE(std::isfinite(img.color[i * 4 + c])) << x << ", " << y;
      EXPECT_NEAR(img.color[i * 4 + 0], le * float(hits) / float(s.spp), 1e-6f) << x << ", " << y;
    }
  const uint64_t samples = uint64_t(s.width) * uint64_t(s.height) * uint64_t(s.spp);
  EXPECT_GT(misses, samples / 4);  // about two thirds of the view is environment
  EXPECT_LT(misses, samples - samples / 4);
  EXPECT_GT(mixed, 0u);  // the quad's edges cross pixels
  EXPECT_EQ(img.stats.nonfinite_samples, misses);
  bool warned = false;
  for (const std::string& w : img.stats.warnings)
    warned = warned || w == std::to_string(misses) + " non-finite samples discarded";
  EXPECT_TRUE(warned);
}

// A finite environment: no count, no warning.
TEST(NonFiniteSamples, CleanRenderCountsNone) {
  sdf::Scene scene;
  testscene::add_quad(scene, make_f3(-1.0f, -1.0f, 0.0f), make_f3(2.0f, 0.0f, 0.0f), make_f3(0.0f, 2.0f, 0.0f),
                      testscene::diffuse(0.5f));
  scene.environment.color = make_f3(1.0f);
  scene.has_environment = true;
  scene.camera = testscene::camera(make_f3(0.0f, 0.0f, 3.0f), make_f3(0.0f), make_f3(0.0f, 1.0f, 0.0f), 60.0f);
  sdf::RenderSettings s;
  s.width = 32;
  s.height = 24;
  s.spp = 2;
  s.bounces = 2;
  sdf::Image img = sdf::render(scene, s, make_displacement_none());
  EXPECT_EQ(img.stats.nonfinite_samples, 0u);
  for (const std::string& w : img.stats.warnings) EXPECT_EQ(w.find("non-finite"), std::string::npos) << w;
}

}  // namespace
