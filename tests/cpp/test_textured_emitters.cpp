// A textured emitter lights the scene by its texture, whichever way a path
// finds it. The same scene is rendered twice in texture mode "hit": once with
// the emitter in the light-sampling list (triangles mode: next-event
// estimation at sampled points, MIS with BSDF rays), once with it left out
// (a displaced prim in sdf mode, with no displacement: only BSDF rays find
// it, and they read the texture at their hit). Both estimators are unbiased,
// so the floor they light must come out the same. The texture's two bright
// texels hold both triangles' centroids, where the packed emission (and so
// the sampling pdf) is read: emission taken from there would light the floor
// about 1.4 times too much through the sampled half.
#include <gtest/gtest.h>

#include <vector>

#include "host/render.h"
#include "scene/texture.h"
#include "scene_builder.h"

namespace {

sdf::Scene emitter_over_floor(bool emitter_light_sampled) {
  sdf::Scene s;
  // Bright texels (1, 0) and (0, 1); the triangles' centroid UVs are (2/3, 1/3) and (1/3, 2/3).
  const std::vector<uint8_t> px = {0, 0, 0, 255, 255, 255, 255, 255, 255, 255, 255, 255, 0, 0, 0, 255};
  s.textures.push_back(sdf::texture_from_pixels("emission", 2, 2, 4, 8, px.data(), px.size(), false));
  sdf::Material light = testscene::diffuse(0.0f, make_f3(2.0f));
  light.emissive_texture = 0;
  // Facing down at y = 0.5 over the floor (emission is two-sided anyway).
  int e = testscene::add_quad(s, make_f3(-1.0f, 0.5f, -1.0f), make_f3(0.0f, 0.0f, 2.0f), make_f3(2.0f, 0.0f, 0.0f),
                              light);
  s.meshes[size_t(e)].uvs = {make_f2(0, 0), make_f2(1, 0), make_f2(1, 1), make_f2(0, 1)};
  s.meshes[size_t(e)].visible_camera = false;  // the camera sees the floor through it
  s.meshes[size_t(e)].displaced = !emitter_light_sampled;
  testscene::add_quad(s, make_f3(-1.0f, 0.0f, 1.0f), make_f3(2.0f, 0.0f, 0.0f), make_f3(0.0f, 0.0f, -2.0f),
                      testscene::diffuse(0.8f));
  testscene::black_environment(s);
  s.camera = testscene::camera(make_f3(0.0f, 4.0f, 0.0f), make_f3(0.0f), make_f3(0.0f, 0.0f, -1.0f), 40.0f);
  s.camera->projection = sdf::Projection::Orthographic;
  s.camera->ortho_scale = 1.6f;  // the floor's middle, away from the emitter's edges
  return s;
}

double mean_radiance(const sdf::Image& img) {
  double sum = 0.0;
  for (size_t i = 0; i < img.color.size(); i += 4) sum += img.color[i] + img.color[i + 1] + img.color[i + 2];
  return sum / double(img.color.size() / 4 * 3);
}

TEST(TexturedEmitters, LightSamplingReadsTheTextureAtTheSampledPoint) {
  sdf::RenderSettings rs;
  rs.width = rs.height = 24;
  rs.spp = 96;
  rs.bounces = 1;
  rs.texture_mode = sdf::TextureMode::Hit;
  rs.default_light = sdf::DefaultLight::Off;
  const DisplacementParams none = make_displacement(SDF_OP_SINXYZ, 0.0f, 1.0f, 1, 2.0f, 0.5f, -1.0f, 0);
  rs.mode = sdf::RenderMode::Triangles;
  const sdf::Image sampled = sdf::render(emitter_over_floor(true), rs, none);
  rs.mode = sdf::RenderMode::Sdf;
  const sdf::Image bsdf_only = sdf::render(emitter_over_floor(false), rs, none);
  const double a = mean_radiance(sampled), b = mean_radiance(bsdf_only);
  std::printf("  floor radiance: light-sampled %.4f, BSDF rays only %.4f (ratio %.3f)\n", a, b, a / b);
  ASSERT_GT(b, 0.05);
  EXPECT_NEAR(a / b, 1.0, 0.03);
}

}  // namespace
