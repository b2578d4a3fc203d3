// Area-light spread (Blender's soft-box grid): the factor keeps the emitted
// power (its cosine-weighted integral over the hemisphere is pi for every
// spread), NEE and rays that cross the light apply the same factor, and a
// render under a small light brightens on the axis by the closed form.
#include <gtest/gtest.h>

#include <cmath>

#include "core/lights.h"
#include "host/kernel_data_builder.h"
#include "host/render.h"
#include "scene_builder.h"

namespace {

constexpr double kPi = 3.14159265358979323846;

sdf::Light area_light(float spread) {
  sdf::Light l;
  l.type = sdf::LightType::Area;
  l.position = make_f3(0.0f, 2.0f, 0.0f);
  l.direction = make_f3(0.0f, -1.0f, 0.0f);
  l.u_axis = make_f3(0.01f, 0.0f, 0.0f);
  l.v_axis = make_f3(0.0f, 0.0f, 0.01f);
  l.intensity = 4.0f;
  l.spread = spread;
  return l;
}

// Cycles' factor: max(tan h - tan theta, 0) / (tan h - h), h = spread / 2.
double expected_factor(double spread, double theta) {
  double h = 0.5 * spread;
  return std::max(std::tan(h) - std::tan(theta), 0.0) / (std::tan(h) - h);
}

TEST(AreaSpread, FactorKeepsThePower) {
  for (float spread : {0.02f, 0.1f, 0.5f, 1.0f, 2.0f, 3.0f}) {
    KernelLight kl;
    ASSERT_TRUE(sdf::convert_light(area_light(spread), kl));
    // Integral over the hemisphere of factor * cos: 2 pi * int factor(theta) cos sin dtheta.
    const int n = 400000;
    double h = 0.5 * double(spread), top = std::min(h * 1.0001, kPi / 2), sum = 0.0;
    for (int i = 0; i < n; ++i) {
      double t = (i + 0.5) / n * top;
      sum += double(area_light_spread(kl, float(std::cos(t)))) * std::cos(t) * std::sin(t);
    }
    double integral = 2.0 * kPi * sum * top / n;
    EXPECT_NEAR(integral, kPi, 2e-3 * kPi) << "spread " << spread;
  }
  KernelLight lambert;
  ASSERT_TRUE(sdf::convert_light(area_light(float(kPi)), lambert));
  EXPECT_EQ(lambert.spread_norm, 0.0f) << "spread pi is the plain emitter";
  EXPECT_EQ(area_light_spread(lambert, 0.3f), 1.0f);
}

TEST(AreaSpread, SamplingAndHitsApplyTheSameFactor) {
  KernelLight wide, narrow;
  ASSERT_TRUE(sdf::convert_light(area_light(float(kPi)), wide));
  ASSERT_TRUE(sdf::convert_light(area_light(1.2f), narrow));
  for (double theta : {0.0, 0.2, 0.4, 0.55, 0.7}) {
    // A shading point at angle theta below the light's centre, 1.5 away.
    float3 p = make_f3(float(1.5 * std::sin(theta)), float(2.0 - 1.5 * std::cos(theta)), 0.0f);
    LightSample a, b;
    float2 u = make_f2(0.5f, 0.5f);  // the centre of the rectangle
    ASSERT_TRUE(sample_area_light(wide, p, u, a));
    bool ok = sample_area_light(narrow, p, u, b);
    double f = expected_factor(1.2, theta);
    if (f == 0.0) {
      EXPECT_TRUE(!ok || b.weight.x == 0.0f);
      continue;
    }
    ASSERT_TRUE(ok);
    EXPECT_NEAR(b.weight.x / a.weight.x, f, 1e-4 * f + 1e-6) << "theta " << theta;
    EXPECT_EQ(b.pdf, a.pdf) << "the sampling density does not change";
    // A ray from p through the light's centre sees the same factor.
    Ray r = make_ray(p, a.wi, 0.0f, SDF_FLT_MAX);
    float t, cos_l;
    ASSERT_TRUE(area_light_intersect(narrow, r, SDF_FLT_MAX, t, cos_l));
    EXPECT_NEAR(area_light_spread(narrow, cos_l), f, 1e-4 * f + 1e-6);
  }
}

// A small light 2 above a floor, the camera looking straight down past it:
// the floor under it brightens by tan h / (tan h - h).
TEST(AreaSpread, RenderBrightensOnTheAxis) {
  auto render_with = [](float spread) {
    sdf::Scene s;
    testscene::add_quad(s, make_f3(-3.0f, 0.0f, 3.0f), make_f3(6.0f, 0.0f, 0.0f), make_f3(0.0f, 0.0f, -6.0f),
                        testscene::diffuse(0.8f));
    s.lights.push_back(area_light(spread));
    testscene::black_environment(s);
    s.camera = testscene::camera(make_f3(0.0f, 1.0f, 0.0f), make_f3(0.0f), make_f3(0, 0, -1), 2.0f);
    sdf::RenderSettings rs;
    rs.width = rs.height = 8;
    rs.spp = 16;
    rs.bounces = 1;
    rs.mode = sdf::RenderMode::Triangles;
    return sdf::render(s, rs, make_displacement(SDF_OP_SINXYZ, 0.0f, 40.0f, 1, 2.0f, 0.5f, -1.0f, 0));
  };
  sdf::Image lambert = render_with(float(kPi)), focused = render_with(0.6f);
  double a = 0.0, b = 0.0;
  for (size_t i = 0; i < lambert.color.size(); i += 4) {
    a += lambert.color[i];
    b += focused.color[i];
  }
  double h = 0.3;
  // The floor seen is within 0.018 of the axis and the light 0.014 across, 2 away:
  // tan theta stays below 0.016 over the pairs of points, 0.008 on average.
  double expected = std::tan(h) / (std::tan(h) - h), spread_in_view = 0.012 / (std::tan(h) - h);
  std::printf("[ measured ] on-axis brightening %.4f, expected %.4f (+- %.4f)\n", b / a, expected, spread_in_view);
  EXPECT_GT(a, 0.0);
  EXPECT_NEAR(b / a, expected, spread_in_view);
}

}  // namespace
