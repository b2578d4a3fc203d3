// Runtime robustness: no NaN/Inf pixels across the documented parameter
// ranges, tiny and huge scenes, the out-of-proportion displacement warning,
// warnings surfaced in RenderStats, clean time limits and fast cancellation.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <string>

#include "host/render.h"
#include "scene/default_scene.h"

namespace {

using Clock = std::chrono::steady_clock;

sdf::Scene sphere_scene(float scale = 1.0f, int levels = 2) {
  sdf::Scene scene;
  sdf::Mesh m = sdf::make_default_model(levels);
  for (float3& p : m.positions) p = p * scale;
  scene.meshes.push_back(m);
  return scene;
}

sdf::RenderSettings tiny(int w = 16, int h = 16) {
  sdf::RenderSettings s;
  s.width = w;
  s.height = h;
  s.spp = 1;
  s.bounces = 2;
  s.threads = 2;
  return s;
}

bool has_warning(const sdf::Image& img, const std::string& part) {
  for (const std::string& w : img.stats.warnings)
    if (w.find(part) != std::string::npos) return true;
  return false;
}

void expect_finite(const sdf::Image& img, const std::string& label) {
  for (float v : img.color) ASSERT_TRUE(std::isfinite(v)) << label;
  for (float v : img.normal) ASSERT_TRUE(std::isfinite(v)) << label;
  for (float v : img.albedo) ASSERT_TRUE(std::isfinite(v)) << label;
  for (float v : img.depth) ASSERT_FALSE(std::isnan(v)) << label;
  // The integrator no longer zeroes NaN / Inf radiance: a NaN-producing BSDF
  // or light shows here, even though the loop keeps it out of the pixels.
  EXPECT_EQ(img.stats.nonfinite_samples, 0u) << label;
  EXPECT_FALSE(has_warning(img, "non-finite samples")) << label;
}

// Every operator at the edges of its documented ranges (displacement_check):
// no pixel, normal or albedo is NaN or Inf, and no sample had to be discarded.
TEST(Robustness, NoNonFinitePixelsAcrossParameterSweep) {
  const sdf::Scene scene = sphere_scene();
  struct P {
    float scale, freq;
    int octaves;
    float lac, gain, offset;
  };
  const P params[] = {{0.0f, 1.0f, 1, 2.0f, 0.5f, -1.0f},   {1e-6f, 1e6f, 1, 2.0f, 0.5f, -1.0f},
                      {0.05f, 10.0f, 16, 4.0f, 0.99f, 0.0f}, {0.3f, 1e-3f, 1, 1.0f, 0.01f, 0.0f},
                      {0.1f, 3.0f, 4, 2.0f, 0.5f, 2.0f},     {2.0f, 0.5f, 8, 2.5f, 0.6f, -1.0f}};
  for (int op = 0; op < SDF_OP_COUNT; ++op)
    for (const P& p : params)
      for (int de = 0; de < SDF_DE_COUNT; ++de) {
        // All estimators for one mid-range set; the triangle estimator for all
        // (time: the big-amplitude cases are slow to march).
        if (de != SDF_DE_TRIANGLE && &p != &params[4]) continue;
        sdf::RenderSettings s = tiny(8, 8);
        s.bounces = 1;
        s.de = de;
        const DisplacementParams d =
            make_displacement(op, p.scale, p.freq, p.octaves, p.lac, p.gain, p.offset, 7u);
        const std::string label = "op " + std::to_string(op) + " de " + std::to_string(de) + " scale " +
                                  std::to_string(p.scale) + " freq " + std::to_string(p.freq);
        sdf::Image img = sdf::render(scene, s, d);
        expect_finite(img, label);
      }
}

// Scenes from 1e-6 to 1e6 across render the same picture (the automatic
// camera, ray offsets and marcher tolerances scale with the scene).
TEST(Robustness, TinyAndHugeScenesRenderLikeUnitScene) {
  const DisplacementParams d = make_displacement(SDF_OP_NONE, 0.0f, 1.0f, 1, 2.0f, 0.5f, -1.0f, 0);
  auto coverage = [&](float scale) {
    sdf::Image img = sdf::render(sphere_scene(scale), tiny(32, 32), d);
    expect_finite(img, "scale " + std::to_string(scale));
    int hit = 0;
    for (int32_t id : img.prim_id) hit += id >= 0;
    double lum = 0.0;
    for (size_t i = 0; i < img.color.size(); i += 4) lum += img.color[i] + img.color[i + 1] + img.color[i + 2];
    return std::make_pair(hit, lum);
  };
  const auto unit = coverage(1.0f);
  ASSERT_GT(unit.first, 100);
  for (float scale : {1e-6f, 1e-3f, 1e3f, 1e6f}) {
    const auto c = coverage(scale);
    EXPECT_NEAR(c.first, unit.first, unit.first * 0.03) << "scale " << scale;
    EXPECT_NEAR(c.second, unit.second, unit.second * 0.1) << "scale " << scale;
  }
}

TEST(Robustness, DisplacementOutOfProportionWarns) {
  const sdf::Scene scene = sphere_scene();  // unit sphere: diagonal ~3.5
  sdf::Image big = sdf::render(scene, tiny(), make_displacement(SDF_OP_SINXYZ, 1.0f, 1.0f, 1, 2.0f, 0.5f, -1.0f, 0));
  EXPECT_TRUE(has_warning(big, "more than 10% of the scene's size"));
  sdf::Image ok = sdf::render(scene, tiny(), make_displacement(SDF_OP_SINXYZ, 0.02f, 5.0f, 1, 2.0f, 0.5f, -1.0f, 0));
  EXPECT_FALSE(has_warning(ok, "more than 10%"));
}

TEST(Robustness, BadTrianglesAreCountedInStatsWarnings) {
  sdf::Scene scene = sphere_scene();
  sdf::Mesh& m = scene.meshes[0];
  const uint32_t n = uint32_t(m.positions.size());
  m.positions.push_back(make_f3(std::numeric_limits<float>::quiet_NaN(), 0.0f, 0.0f));
  m.positions.push_back(make_f3(std::numeric_limits<float>::infinity(), 0.0f, 0.0f));
  for (uint32_t i : {n, 0u, 1u, n + 1, 1u, 2u, 0u, 0u, 1u}) m.indices.push_back(i);  // NaN, Inf, degenerate
  const DisplacementParams d = make_displacement(SDF_OP_SINXYZ, 0.02f, 5.0f, 1, 2.0f, 0.5f, -1.0f, 0);
  sdf::Image img = sdf::render(scene, tiny(), d);
  EXPECT_TRUE(has_warning(img, "3 degenerate or non-finite triangles dropped"));
  expect_finite(img, "with bad triangles");

  sdf::Scene nothing;
  nothing.meshes.push_back(sdf::Mesh{});
  nothing.meshes[0].positions = {make_f3(0.0f), make_f3(1.0f), make_f3(2.0f)};
  nothing.meshes[0].indices = {0, 1, 2};
  EXPECT_THROW(sdf::render(nothing, tiny(), d), std::invalid_argument);
}

TEST(Robustness, CancelTakesEffectWithinOneSecond) {
  const sdf::Scene scene = sphere_scene(1.0f, 4);
  sdf::RenderSettings s = tiny(320, 240);
  s.spp = 4096;
  const DisplacementParams d = make_displacement(SDF_OP_FBM, 0.1f, 4.0f, 8, 2.0f, 0.5f, -1.0f, 0);
  const auto start = Clock::now();
  Clock::time_point cancelled_at{};
  EXPECT_THROW(sdf::render(scene, s, d,
                           [&](float) {
                             if (Clock::now() - start < std::chrono::milliseconds(300)) return true;
                             if (cancelled_at == Clock::time_point{}) cancelled_at = Clock::now();
                             return false;
                           }),
               sdf::Cancelled);
  ASSERT_NE(cancelled_at, Clock::time_point{});
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - cancelled_at).count(), 1.0);
}

TEST(Robustness, TimeLimitStopsCleanlyWithFinishedSamples) {
  const sdf::Scene scene = sphere_scene(1.0f, 4);
  sdf::RenderSettings s = tiny(64, 64);
  s.spp = 65536;
  s.time_limit = 0.4;
  const DisplacementParams d = make_displacement(SDF_OP_FBM, 0.1f, 4.0f, 8, 2.0f, 0.5f, -1.0f, 0);
  const auto start = Clock::now();
  sdf::Image img = sdf::render(scene, s, d);
  // The limit counts sample passes only; the build (seconds under ASan) is not in it.
  const double passes = std::chrono::duration<double>(Clock::now() - start).count() - img.stats.build_seconds;
  EXPECT_LT(passes, 0.4 + 1.0);
  EXPECT_TRUE(img.stats.time_limited);
  EXPECT_LT(img.stats.samples_done, s.spp);
  expect_finite(img, "time limited");
}

TEST(Robustness, OutOfRangeParametersNameParameterValueAndRange) {
  const sdf::Scene scene = sphere_scene();
  const DisplacementParams ok = make_displacement(SDF_OP_NONE, 0.0f, 1.0f, 1, 2.0f, 0.5f, -1.0f, 0);
  auto message = [&](sdf::RenderSettings s, DisplacementParams d) {
    try {
      sdf::render(scene, s, d);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  sdf::RenderSettings s = tiny();
  s.time_limit = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(message(s, ok).find("time_limit = nan is out of range [0, "), 0u) << message(s, ok);
  s = tiny();
  s.bounces = 65;
  EXPECT_EQ(message(s, ok), "bounces = 65 is out of range [0, 64]");
  DisplacementParams d = make_displacement(SDF_OP_SINXYZ, 2e6f, 1.0f, 1, 2.0f, 0.5f, -1.0f, 0);
  EXPECT_NE(message(tiny(), d).find("displacement scale = 2e+06 is out of range: must be in [0, 1e6]"),
            std::string::npos)
      << message(tiny(), d);
  d = make_displacement(SDF_OP_SINXYZ, 0.1f, 1.0f, 1, 2.0f, 0.5f, 5e6f, 0);
  EXPECT_NE(message(tiny(), d).find("displacement offset = 5e+06"), std::string::npos) << message(tiny(), d);
}

}  // namespace

namespace {

// A scene whose every triangle is degenerate (collinear) or non-finite: the
// render is refused with the reason, not an empty image.
TEST(Robustness, SceneOfOnlyBadTrianglesIsRefusedWithTheReason) {
  sdf::Scene scene;
  sdf::Mesh m;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  m.positions = {make_f3(0, 0, 0), make_f3(1, 1, 1), make_f3(2, 2, 2), make_f3(nan, 0, 0)};
  m.indices = {0, 1, 2, 0, 1, 3};
  scene.meshes.push_back(m);
  try {
    sdf::render(scene, tiny(), make_displacement(SDF_OP_SINXYZ, 0.01f, 8.0f, 1, 2.0f, 0.5f, -1.0f, 0));
    ADD_FAILURE() << "rendered a scene with no valid triangle";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("all 2 triangles have non-finite vertices or zero area"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
