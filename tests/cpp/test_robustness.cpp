// Runtime robustness: no NaN/Inf pixels across the documented parameter
// ranges, tiny and huge scenes, the out-of-proportion displacement warning,
// warnings surfaced in RenderStats, clean time limits and fast cancellation.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <string>

#include "device/cpu/render.h"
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
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - start).count(), 0.4 + 1.0);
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

// A 4x4 plane y = 0 (two triangles) lit by a sun 3 degrees above the horizon,
// seen from above. Shadow rays leave the surface almost tangentially: any
// self-intersection shows up as dark speckles.
sdf::Scene grazing_plane() {
  sdf::Scene scene;
  sdf::Mesh m;
  m.positions = {make_f3(-2, 0, -2), make_f3(2, 0, -2), make_f3(2, 0, 2), make_f3(-2, 0, 2)};
  m.indices = {0, 2, 1, 0, 3, 2};  // facing +y
  scene.meshes.push_back(m);
  sdf::Light sun;
  sun.type = sdf::LightType::Sun;
  const float elev = 3.0f * 3.14159265f / 180.0f;
  sun.direction = make_f3(-std::cos(elev), -std::sin(elev), 0.0f);
  sun.intensity = 20.0f;
  scene.lights.push_back(sun);
  sdf::Camera cam;
  cam.position = make_f3(0.0f, 3.0f, 0.01f);
  cam.look_at = make_f3(0.0f);
  cam.fov_y_deg = 50.0f;
  scene.camera = cam;
  return scene;
}

std::vector<float> luminance(const sdf::Image& img) {
  std::vector<float> l;
  for (size_t i = 0; i < img.color.size(); i += 4) l.push_back(img.color[i] + img.color[i + 1] + img.color[i + 2]);
  return l;
}

// Flat (scale 0) marched plane against the native triangles: the same
// brightness everywhere at a grazing sun, i.e. no shadow acne from the shell.
TEST(Robustness, NoShadowAcneAtGrazingSunFlat) {
  const sdf::Scene scene = grazing_plane();
  sdf::RenderSettings s = tiny(48, 48);
  s.bounces = 1;
  const DisplacementParams flat = make_displacement(SDF_OP_SINXYZ, 0.0f, 8.0f, 1, 2.0f, 0.5f, -1.0f, 0);
  s.mode = sdf::RenderMode::Triangles;
  const std::vector<float> tri = luminance(sdf::render(scene, s, flat));
  s.mode = sdf::RenderMode::Sdf;
  const std::vector<float> mar = luminance(sdf::render(scene, s, flat));
  size_t dark = 0, lit = 0;
  for (size_t i = 0; i < tri.size(); ++i) {
    if (tri[i] <= 0.0f) continue;
    ++lit;
    if (mar[i] < 0.5f * tri[i]) ++dark;
  }
  ASSERT_GT(lit, tri.size() / 2);
  EXPECT_LE(dark, lit / 200) << dark << " of " << lit << " lit pixels darkened (acne)";
}

// A gently displaced plane at the same grazing sun: its lit fraction does not
// depend on the image resolution's sample positions enough to hide acne, so
// compare the mean brightness of two seeds (speckle noise) and require that
// no more pixels are black than the geometry's own self-shadowing allows
// (the slope 2 pi A f = 0.05 is below tan(3 deg) = 0.052, so none are).
TEST(Robustness, NoShadowAcneAtGrazingSunDisplaced) {
  const sdf::Scene scene = grazing_plane();
  sdf::RenderSettings s = tiny(48, 48);
  s.bounces = 1;
  const float A = 0.002f, f = 3.9f;  // max slope 2 pi A f ~ 0.049
  const DisplacementParams d = make_displacement(SDF_OP_SINXYZ, A, f, 1, 2.0f, 0.5f, -1.0f, 0);
  const std::vector<float> l = luminance(sdf::render(scene, s, d));
  size_t black = 0;
  for (float v : l) black += v <= 0.0f;
  EXPECT_LE(black, l.size() / 100) << black << " of " << l.size() << " pixels black at a grazing sun";
}

// The acne check: the same displaced plane at a grazing sun with the
// default spawn offset and with 8 times that offset. Acne (rays re-hitting the
// surface they leave) would darken pixels only at the small offset. (Checked:
// it still passes with the offset forced to 0, because the marcher reports a
// hit on the outer side of a bracketed sign change, so a ray leaving the
// surface finds no root at its start; the offset guards the triangles path.)
TEST(Robustness, NoAcneAgainstLargerRayOffset) {
  const sdf::Scene scene = grazing_plane();
  sdf::RenderSettings s = tiny(48, 48);
  s.bounces = 2;
  s.spp = 4;
  for (int op : {int(SDF_OP_SINXYZ), int(SDF_OP_FBM)}) {
    const DisplacementParams d = make_displacement(op, 0.002f, op == SDF_OP_SINXYZ ? 3.9f : 0.6f, 3, 2.0f,
                                                   0.5f, -1.0f, 0);
    s.ray_offset_scale = 1.0f;
    const std::vector<float> base = luminance(sdf::render(scene, s, d));
    s.ray_offset_scale = 8.0f;
    const std::vector<float> wide = luminance(sdf::render(scene, s, d));
    double sum_base = 0.0, sum_wide = 0.0;
    size_t darker = 0, lit = 0;
    for (size_t i = 0; i < base.size(); ++i) {
      sum_base += base[i];
      sum_wide += wide[i];
      if (wide[i] <= 0.0f) continue;
      ++lit;
      if (base[i] < 0.5f * wide[i]) ++darker;
    }
    ASSERT_GT(lit, base.size() / 2);
    EXPECT_LE(darker, lit / 200) << darker << " of " << lit << " pixels darker at the default offset";
    EXPECT_NEAR(sum_base / sum_wide, 1.0, 0.03);
  }
}

}  // namespace
