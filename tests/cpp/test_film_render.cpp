// Whole renders for the camera and film features, with analytic
// expectations: an edge in focus is sharp and out of focus is blurred by the
// thin lens's circle of confusion, exposure scales radiance by 2^stops
// exactly, and the primary passes (position, shading normal, emission, pass
// indices, mist) hold the values the scene's geometry predicts.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "host/render.h"
#include "scene/gltf_loader.h"
#include "scene_builder.h"

namespace {

using testscene::add_quad;
using testscene::diffuse;

DisplacementParams no_displacement() { return make_displacement(SDF_OP_SINXYZ, 0.0f, 40.0f, 1, 2.0f, 0.5f, -1.0f, 0); }

// An emissive half-plane x < 0 at z = 0 (radiance 1), nothing for x > 0,
// seen from (0, 0, 5): the image is 1 left of the centre column, 0 right.
sdf::Scene edge_scene(float aperture, float focus) {
  sdf::Scene s;
  add_quad(s, make_f3(-4.0f, -4.0f, 0.0f), make_f3(4.0f, 0.0f, 0.0f), make_f3(0.0f, 8.0f, 0.0f),
           diffuse(0.0f, make_f3(1.0f)));
  testscene::black_environment(s);
  sdf::Camera c = testscene::camera(make_f3(0.0f, 0.0f, 5.0f), make_f3(0.0f), make_f3(0.0f, 1.0f, 0.0f), 40.0f);
  c.aperture_radius = aperture;
  c.focus_distance = focus;
  s.camera = c;
  return s;
}

// Standard deviation (pixels) of the edge's line spread: the differences of
// the row-averaged edge profile, weighted by themselves.
double edge_sigma(const sdf::Image& img) {
  std::vector<double> profile(size_t(img.width), 0.0);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) profile[size_t(x)] += img.color[(size_t(y) * img.width + x) * 4] / img.height;
  double sum = 0.0, mean = 0.0, m2 = 0.0;
  for (int x = 0; x + 1 < img.width; ++x) {
    double d = profile[size_t(x)] - profile[size_t(x + 1)];
    sum += d;
    mean += d * (x + 1.0);
  }
  mean /= sum;
  for (int x = 0; x + 1 < img.width; ++x) {
    double d = profile[size_t(x)] - profile[size_t(x + 1)];
    m2 += d * (x + 1.0 - mean) * (x + 1.0 - mean);
  }
  EXPECT_NEAR(sum, 1.0, 0.02) << "the profile runs from 1 to 0";
  return std::sqrt(m2 / sum);
}

TEST(FilmRender, ThinLensBlursAnEdgeByItsCircleOfConfusion) {
  sdf::RenderSettings s;
  s.width = s.height = 100;
  s.spp = 64;
  s.bounces = 0;
  s.mode = sdf::RenderMode::Triangles;
  const float aperture = 0.1f, z = 5.0f;
  double sharp = edge_sigma(sdf::render(edge_scene(aperture, z), s, no_displacement()));
  double pinhole = edge_sigma(sdf::render(edge_scene(0.0f, z), s, no_displacement()));
  const float focus = 2.5f;
  double blurred = edge_sigma(sdf::render(edge_scene(aperture, focus), s, no_displacement()));
  // A point at depth z seen through lens point L focused at F lands
  // L (1/F - 1/z) away in film units (tan of the angle): a disk of that
  // radius, R pixels. Its line spread has variance R^2 / 4; the pixel's box
  // and the differencing add 1/12 each.
  double pixel = 2.0 * std::tan(20.0 * 3.14159265358979 / 180.0) / s.height;
  double R = aperture * (1.0 / focus - 1.0 / z) / pixel;
  double expected = std::sqrt(R * R / 4.0 + 1.0 / 6.0);
  std::printf("[ measured ] edge sigma: pinhole %.3f, in focus %.3f, out of focus %.3f (expected %.3f, R %.2f px)\n",
              pinhole, sharp, blurred, expected, R);
  EXPECT_LT(sharp, 0.6) << "in focus: as sharp as the pixel";
  EXPECT_NEAR(sharp, pinhole, 0.05);
  EXPECT_NEAR(blurred, expected, 0.08 * expected);
}

sdf::RenderSettings small_settings() {
  sdf::RenderSettings s;
  s.width = 96;
  s.height = 72;
  s.spp = 2;
  s.bounces = 2;
  return s;
}

TEST(FilmRender, ExposurePlusOneDoublesRadianceExactly) {
  sdf::Scene scene = sdf::load_gltf(std::string(SDF_MODELS_DIR) + "/suzanne.glb");
  sdf::RenderSettings s = small_settings();
  DisplacementParams d = make_displacement(SDF_OP_SINXYZ, 0.01f, 20.0f, 1, 2.0f, 0.5f, -1.0f, 0);
  sdf::Image base = sdf::render(scene, s, d);
  s.exposure = 1.0f;
  sdf::Image brighter = sdf::render(scene, s, d);
  s.exposure = -2.0f;
  sdf::Image darker = sdf::render(scene, s, d);
  size_t lit = 0;
  for (size_t i = 0; i < base.color.size(); ++i) {
    if (i % 4 == 3) {
      EXPECT_EQ(brighter.color[i], base.color[i]) << "alpha is not exposed";
      continue;
    }
    ASSERT_EQ(brighter.color[i], 2.0f * base.color[i]) << "value " << i;
    ASSERT_EQ(darker.color[i], 0.25f * base.color[i]) << "value " << i;
    lit += base.color[i] > 0.0f;
  }
  EXPECT_GT(lit, base.color.size() / 4);
  EXPECT_EQ(brighter.depth, base.depth) << "the passes other than radiance do not change";
}

// A camera looking down -z at quads at known depths: position, normals,
// indices, emission and mist of each pixel follow from which quad it sees.
TEST(FilmRender, PrimaryPassesHoldTheHitsValues) {
  sdf::Scene s;
  sdf::Material near_m = diffuse(0.5f, make_f3(0.25f, 0.5f, 2.0f));
  near_m.pass_index = 7;
  sdf::Material far_m = diffuse(0.5f);
  far_m.pass_index = 3;
  // Left half: a quad at z = -4 (distance 6 from the camera at z = 2); right half: z = -12 (distance 14).
  int left = add_quad(s, make_f3(-20.0f, -20.0f, -4.0f), make_f3(20.0f, 0.0f, 0.0f), make_f3(0.0f, 40.0f, 0.0f), near_m);
  int right = add_quad(s, make_f3(0.0f, -40.0f, -12.0f), make_f3(40.0f, 0.0f, 0.0f), make_f3(0.0f, 80.0f, 0.0f), far_m);
  s.meshes[size_t(left)].pass_index = 11;
  s.meshes[size_t(right)].pass_index = 0;  // the default
  testscene::black_environment(s);
  sdf::Camera c = testscene::camera(make_f3(0.0f, 0.0f, 2.0f), make_f3(0.0f, 0.0f, -1.0f), make_f3(0, 1, 0), 30.0f);
  c.projection = sdf::Projection::Orthographic;  // every ray's distance is its plane's
  c.ortho_scale = 8.0f;
  s.camera = c;
  sdf::RenderSettings rs = small_settings();
  rs.mode = sdf::RenderMode::Triangles;
  rs.mist_start = 4.0f;
  rs.mist_depth = 4.0f;
  rs.mist_falloff = sdf::MistFalloff::Linear;
  sdf::Image img = sdf::render(s, rs, no_displacement());
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      if (x == img.width / 2 - 1 || x == img.width / 2) continue;  // the seam
      size_t i = size_t(y) * img.width + x;
      bool near = x < img.width / 2;
      EXPECT_NEAR(img.position[i * 3 + 2], near ? -4.0f : -12.0f, 1e-5f);
      // The position lies on the camera ray through the pixel's first sample.
      EXPECT_NEAR(img.depth[i], near ? 6.0f : 14.0f, 1e-4f);
      EXPECT_NEAR(img.shading_normal[i * 3 + 2], 1.0f, 1e-6f) << "facing the camera";
      EXPECT_EQ(img.object_index[i], near ? 11 : 0);
      EXPECT_EQ(img.material_index[i], near ? 7 : 3);
      // Mist: (6 - 4) / 4 = 0.5 on the near quad, saturated on the far one.
      EXPECT_NEAR(img.mist[i], near ? 0.5f : 1.0f, 1e-6f);
      // Emission seen directly: the near material's, nothing on the far one.
      EXPECT_NEAR(img.emission[i * 3 + 0], near ? 0.25f : 0.0f, 1e-6f);
      EXPECT_NEAR(img.emission[i * 3 + 2], near ? 2.0f : 0.0f, 1e-6f);
    }
}

TEST(FilmRender, PassesWhereNothingIsHit) {
  sdf::Scene s;
  add_quad(s, make_f3(-1.0f, -1.0f, -50.0f), make_f3(0.1f, 0.0f, 0.0f), make_f3(0.0f, 0.1f, 0.0f), diffuse(0.5f));
  testscene::black_environment(s);
  s.camera = testscene::camera(make_f3(0.0f), make_f3(0.0f, 0.0f, 1.0f), make_f3(0, 1, 0), 30.0f);  // looking away
  sdf::RenderSettings rs = small_settings();
  sdf::Image img = sdf::render(s, rs, no_displacement());
  for (size_t i = 0; i < img.mist.size(); ++i) {
    ASSERT_EQ(img.mist[i], 1.0f);
    ASSERT_EQ(img.object_index[i], 0);
    ASSERT_EQ(img.material_index[i], 0);
    ASSERT_EQ(img.position[i * 3], 0.0f);
    ASSERT_EQ(img.emission[i * 3], 0.0f);
  }
}

}  // namespace
