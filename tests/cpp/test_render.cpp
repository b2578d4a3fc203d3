// Whole-renderer checks on a real model: sdf mode with scale 0 against
// native triangles, thread-count determinism, cancellation, time limit.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstring>

#include "host/render.h"
#include "scene/gltf_loader.h"

namespace {

sdf::Scene suzanne() { return sdf::load_gltf(std::string(SDF_MODELS_DIR) + "/suzanne.glb"); }

sdf::RenderSettings small_settings() {
  sdf::RenderSettings s;
  s.width = 160;
  s.height = 120;
  s.spp = 1;
  s.bounces = 1;
  return s;
}

TEST(Render, ScaleZeroMatchesTriangles) {
  sdf::Scene scene = suzanne();
  sdf::RenderSettings s = small_settings();
  DisplacementParams none = make_displacement(SDF_OP_SINXYZ, 0.0f, 40.0f, 1, 2.0f, 0.5f, -1.0f, 0);
  s.mode = sdf::RenderMode::Triangles;
  sdf::Image tri = sdf::render(scene, s, none);
  s.mode = sdf::RenderMode::Sdf;
  sdf::Image sdf_img = sdf::render(scene, s, none);
  size_t n = tri.depth.size(), agree = 0, hit_pixels = 0, normal_agree = 0;
  for (size_t i = 0; i < n; ++i) {
    float a = tri.depth[i], b = sdf_img.depth[i];
    bool both_miss = std::isinf(a) && std::isinf(b);
    bool close = std::isfinite(a) && std::isfinite(b) && std::fabs(a - b) <= 1e-3f * a;
    if (both_miss || close) agree++;
    if (std::isfinite(a) && std::isfinite(b)) {
      hit_pixels++;
      // The marched geometric normal equals the face normal (Embree's, via the triangles render).
      float d = 0.0f;
      for (int k = 0; k < 3; ++k) d += tri.normal[i * 3 + k] * sdf_img.normal[i * 3 + k];
      if (d > 0.9999f) normal_agree++;
    }
  }
  EXPECT_GT(hit_pixels, n / 10) << "the model should cover part of the image";
  EXPECT_GE(double(agree), 0.999 * double(n));
  EXPECT_GE(double(normal_agree), 0.999 * double(hit_pixels));
}

TEST(Render, BitIdenticalAcrossThreadCounts) {
  sdf::Scene scene = suzanne();
  sdf::RenderSettings s = small_settings();
  s.spp = 2;
  s.bounces = 3;
  DisplacementParams d = make_displacement(SDF_OP_FBM, 0.02f, 6.0f, 3, 2.0f, 0.5f, -1.0f, 0);
  s.threads = 1;
  sdf::Image one = sdf::render(scene, s, d);
  s.threads = 2;
  sdf::Image two = sdf::render(scene, s, d);
  ASSERT_EQ(one.color.size(), two.color.size());
  EXPECT_EQ(0, std::memcmp(one.color.data(), two.color.data(), one.color.size() * sizeof(float)));
  EXPECT_EQ(0, std::memcmp(one.depth.data(), two.depth.data(), one.depth.size() * sizeof(float)));
}

TEST(Render, CancelFromProgress) {
  sdf::Scene scene = suzanne();
  sdf::RenderSettings s = small_settings();
  s.width = 640;
  s.height = 480;
  s.spp = 64;
  DisplacementParams d = make_displacement(SDF_OP_SINXYZ, 0.02f, 20.0f, 1, 2.0f, 0.5f, -1.0f, 0);
  auto start = std::chrono::steady_clock::now();
  int calls = 0;
  EXPECT_THROW(sdf::render(scene, s, d, [&](float) { return ++calls < 3; }), sdf::Cancelled);
  double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(calls, 3);
  EXPECT_LT(seconds, 5.0);
}

TEST(Render, TimeLimitKeepsFinishedSamples) {
  sdf::Scene scene = suzanne();
  sdf::RenderSettings s = small_settings();
  s.spp = 60000;
  s.time_limit = 0.5;
  DisplacementParams d = make_displacement(SDF_OP_NONE, 0.0f, 1.0f, 1, 2.0f, 0.5f, -1.0f, 0);
  sdf::Image img = sdf::render(scene, s, d);
  EXPECT_TRUE(img.stats.time_limited);
  EXPECT_LT(img.stats.seconds, 3.0);
  for (float v : img.color) ASSERT_TRUE(std::isfinite(v));
}

TEST(Render, RejectsBadSettings) {
  sdf::Scene scene = suzanne();
  sdf::RenderSettings s = small_settings();
  s.spp = 0;
  DisplacementParams d = make_displacement(SDF_OP_NONE, 0.0f, 1.0f, 1, 2.0f, 0.5f, -1.0f, 0);
  try {
    sdf::render(scene, s, d);
    FAIL() << "spp = 0 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("spp"), std::string::npos) << e.what();
  }
}

}  // namespace
