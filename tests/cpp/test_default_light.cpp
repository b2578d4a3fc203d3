// The default sun and sky (RenderSettings::default_light): emission alone no
// longer counts as a scene's lighting. Each render is checked against the
// same scene with the default lighting added by hand (scene.h's
// add_default_lighting) and default_light off: the two routes must give the
// same image bit for bit, so the setting adds exactly that light, no more.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "host/render.h"
#include "scene/gltf_loader.h"
#include "scene_builder.h"

namespace {

using testscene::add_quad;
using testscene::diffuse;

sdf::RenderSettings small_settings(sdf::DefaultLight light) {
  sdf::RenderSettings s;
  s.width = 48;
  s.height = 36;
  s.spp = 2;
  s.bounces = 2;
  s.mode = sdf::RenderMode::Triangles;
  s.default_light = light;
  return s;
}

// A glowing panel above a grey floor, nothing else: no lights, no environment.
sdf::Scene emission_only_scene() {
  sdf::Scene s;
  add_quad(s, make_f3(-2, 0, -2), make_f3(4, 0, 0), make_f3(0, 0, 4), diffuse(0.5f));
  add_quad(s, make_f3(-0.5f, 1.5f, -0.5f), make_f3(1, 0, 0), make_f3(0, 0, 1), diffuse(0.0f, make_f3(2.0f)));
  s.camera = testscene::camera(make_f3(0, 3, 5), make_f3(0, 0, 0), make_f3(0, 1, 0), 45.0f);
  return s;
}

sdf::Image render_scene(const sdf::Scene& scene, sdf::DefaultLight light) {
  return sdf::render(scene, small_settings(light), make_displacement_none());
}

void expect_same_image(const sdf::Image& a, const sdf::Image& b, const char* what) {
  ASSERT_EQ(a.color.size(), b.color.size());
  size_t differ = 0;
  for (size_t i = 0; i < a.color.size(); ++i) differ += a.color[i] != b.color[i];
  EXPECT_EQ(differ, 0u) << what;
}

double mean_luminance(const sdf::Image& img, bool hits_only) {
  double sum = 0.0;
  size_t n = 0;
  for (size_t i = 0; i < img.prim_id.size(); ++i) {
    if (hits_only && img.prim_id[i] < 0) continue;
    sum += 0.2126 * img.color[i * 4] + 0.7152 * img.color[i * 4 + 1] + 0.0722 * img.color[i * 4 + 2];
    n++;
  }
  return n > 0 ? sum / double(n) : 0.0;
}

TEST(DefaultLight, EmissionAloneGetsTheSunAndSky) {
  sdf::Scene scene = emission_only_scene();
  sdf::Scene by_hand = scene;
  sdf::add_default_lighting(by_hand);
  ASSERT_FALSE(by_hand.lights.empty());
  expect_same_image(render_scene(scene, sdf::DefaultLight::Auto), render_scene(by_hand, sdf::DefaultLight::Off),
                    "auto on an emission-only scene");
  // Off: the panel's own light only, so the floor is darker than with the sun.
  EXPECT_LT(mean_luminance(render_scene(scene, sdf::DefaultLight::Off), false),
            0.5 * mean_luminance(render_scene(scene, sdf::DefaultLight::Auto), false));
}

TEST(DefaultLight, OnAddsTheSunToALitScene) {
  sdf::Scene scene = emission_only_scene();
  sdf::Light point;
  point.type = sdf::LightType::Point;
  point.position = make_f3(1, 2, 1);
  point.intensity = 3.0f;
  scene.lights.push_back(point);
  // Auto leaves a scene with a light alone.
  expect_same_image(render_scene(scene, sdf::DefaultLight::Auto), render_scene(scene, sdf::DefaultLight::Off),
                    "auto with a light");
  sdf::Scene by_hand = scene;
  sdf::add_default_lighting(by_hand, true);
  ASSERT_EQ(by_hand.lights.size(), 2u);
  expect_same_image(render_scene(scene, sdf::DefaultLight::On), render_scene(by_hand, sdf::DefaultLight::Off),
                    "on with a light");
  // On keeps a scene's own environment and adds the sun only.
  testscene::black_environment(scene);
  sdf::Scene with_env = scene;
  sdf::add_default_lighting(with_env, true);
  EXPECT_EQ(with_env.environment.color.x, 0.0f);
  expect_same_image(render_scene(scene, sdf::DefaultLight::On), render_scene(with_env, sdf::DefaultLight::Off),
                    "on with an environment");
}

// The case: DamagedHelmet is emissive (its visor), has no lights and
// no environment, and rendered black. Lit now: the helmet's pixels are far
// brighter than its emission alone makes them.
TEST(DefaultLight, DamagedHelmetRendersLit) {
  sdf::Scene scene = sdf::load_gltf(std::string(SDF_MODELS_DIR) + "/damaged-helmet.glb");
  ASSERT_TRUE(scene.lights.empty());
  ASSERT_FALSE(scene.has_environment);
  sdf::RenderSettings s = small_settings(sdf::DefaultLight::Auto);
  s.width = s.height = 64;
  s.mode = sdf::RenderMode::Sdf;
  sdf::Image lit = sdf::render(scene, s, make_displacement_none());
  s.default_light = sdf::DefaultLight::Off;
  sdf::Image emission_only = sdf::render(scene, s, make_displacement_none());
  double a = mean_luminance(lit, true), b = mean_luminance(emission_only, true);
  std::printf("  helmet mean luminance: %.4f with the default light, %.4f emission only\n", a, b);
  EXPECT_GT(a, 0.05);
  EXPECT_GT(a, 5.0 * b);
}

}  // namespace
