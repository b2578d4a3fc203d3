// Shadow acne: a ray spawned at a hit re-hitting the surface it leaves.
//
// The scene is a 4x4 plane lit only by a sun 3 degrees above its horizon,
// with a black background and one bounce: a pixel's radiance is exactly the
// sun's contribution through its shadow ray. Nothing occludes the plane (and
// the displaced plane's slope 2 pi A f ~ 0.049 stays below tan 3 deg = 0.052,
// so it cannot shadow itself), so analytically every visible pixel is lit:
// a black one is acne. The positive control renders with no spawn offset
// (ray_offset_scale 0) and requires the measure to SEE acne there; the
// default offset must show none.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "host/render.h"

namespace {

constexpr float kSunElevationDeg = 3.0f;

sdf::Scene grazing_plane(float height = 0.0f) {
  sdf::Scene scene;
  sdf::Mesh m;
  const float y = height;
  m.positions = {make_f3(-2, y, -2), make_f3(2, y, -2), make_f3(2, y, 2), make_f3(-2, y, 2)};
  m.indices = {0, 2, 1, 0, 3, 2};  // facing +y
  scene.meshes.push_back(m);
  sdf::Light sun;
  sun.type = sdf::LightType::Sun;
  const float elev = kSunElevationDeg * 3.14159265f / 180.0f;
  sun.direction = make_f3(-std::cos(elev), -std::sin(elev), 0.0f);
  sun.intensity = 20.0f;
  scene.lights.push_back(sun);
  sdf::Camera cam;
  cam.position = make_f3(0.0f, y + 3.0f, 0.01f);
  cam.look_at = make_f3(0.0f, y, 0.0f);
  cam.fov_y_deg = 50.0f;
  scene.camera = cam;
  return scene;
}

sdf::RenderSettings settings(sdf::RenderMode mode, float ray_offset_scale) {
  sdf::RenderSettings s;
  s.width = s.height = 48;
  s.spp = 1;
  s.bounces = 1;  // the bounce ray can only reach the black background
  s.threads = 2;
  s.mode = mode;
  s.ray_offset_scale = ray_offset_scale;
  return s;
}

struct Acne {
  size_t visible = 0, shadowed = 0;
  double fraction() const { return visible ? double(shadowed) / double(visible) : 0.0; }
};

// Pixels that see the plane and got no light: their shadow ray was blocked.
Acne measure(const sdf::Image& img) {
  Acne a;
  for (size_t i = 0; i < img.prim_id.size(); ++i) {
    if (img.prim_id[i] < 0) continue;
    ++a.visible;
    a.shadowed += img.color[4 * i] + img.color[4 * i + 1] + img.color[4 * i + 2] <= 0.0f;
  }
  return a;
}

Acne acne(const sdf::Scene& scene, sdf::RenderMode mode, float offset_scale, const DisplacementParams& d) {
  const Acne a = measure(sdf::render(scene, settings(mode, offset_scale), d));
  EXPECT_GT(a.visible, size_t(48 * 48 / 2)) << "the plane should fill most of the image";
  return a;
}

DisplacementParams flat() { return make_displacement(SDF_OP_SINXYZ, 0.0f, 8.0f, 1, 2.0f, 0.5f, -1.0f, 0); }
DisplacementParams gentle(int op) {
  // Max slope ~0.049 for sinxyz (2 pi A f); fbm at this A and f is gentler.
  return make_displacement(op, 0.002f, op == SDF_OP_SINXYZ ? 3.9f : 0.6f, 3, 2.0f, 0.5f, -1.0f, 0);
}

std::string label(const Acne& a) {
  return std::to_string(a.shadowed) + " of " + std::to_string(a.visible) + " visible pixels shadowed";
}

struct Case {
  const char* name;
  float height;  // of the plane: 0, or off the origin where positions have coarser float spacing
  sdf::RenderMode mode;
  DisplacementParams disp;
  // The positive control's floor (measured ~0.2 for both), or < 0 where no
  // offset need not mean acne: a marched hit lies on the outer side of the
  // surface, so whether a ray leaving it finds it again depends on the
  // marcher's refinement (displaced planes: ~0.02 before commit 499950d, 0 after).
  double min_acne_without_offset;
};

std::vector<Case> cases() {
  return {{"triangles", 0.0f, sdf::RenderMode::Triangles, flat(), 0.05},
          {"flat sdf", 0.0f, sdf::RenderMode::Sdf, flat(), 0.05},
          {"sinxyz", 37.0f, sdf::RenderMode::Sdf, gentle(SDF_OP_SINXYZ), -1.0},
          {"fbm", 37.0f, sdf::RenderMode::Sdf, gentle(SDF_OP_FBM), -1.0}};
}

// Positive control: with no spawn offset, shadow rays re-hit the plane they
// leave (the hit point lies on either side of it by rounding), so the
// measure does detect acne when there is some, on native triangles and on
// the flat marched plane.
TEST(Acne, DetectedWithoutRayOffset) {
  for (const Case& c : cases()) {
    if (c.min_acne_without_offset < 0.0) continue;
    const Acne a = acne(grazing_plane(c.height), c.mode, 0.0f, c.disp);
    EXPECT_GT(a.fraction(), c.min_acne_without_offset) << c.name << ": " << label(a);
  }
}

// The default offset: no shadowed pixel in any of the same scenes, and the
// image's mean brightness matches one rendered with an 8x larger offset
// (the comparison; a too-small offset would darken the default).
TEST(Acne, NoneWithDefaultRayOffset) {
  for (const Case& c : cases()) {
    const sdf::Scene scene = grazing_plane(c.height);
    const sdf::Image base = sdf::render(scene, settings(c.mode, 1.0f), c.disp);
    const sdf::Image wide = sdf::render(scene, settings(c.mode, 8.0f), c.disp);
    const Acne a = measure(base);
    EXPECT_GT(a.visible, size_t(48 * 48 / 2)) << c.name;
    EXPECT_EQ(a.shadowed, 0u) << c.name << ": " << label(a);
    double sum_base = 0.0, sum_wide = 0.0;
    for (size_t i = 0; i < base.color.size(); ++i) {
      if (i % 4 == 3) continue;  // alpha
      sum_base += base.color[i];
      sum_wide += wide.color[i];
    }
    ASSERT_GT(sum_wide, 0.0) << c.name;
    EXPECT_NEAR(sum_base / sum_wide, 1.0, 0.01) << c.name;
  }
}

}  // namespace
