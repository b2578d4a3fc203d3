// Per-mesh ray visibility and holdout through whole renders, in triangles
// mode (Embree's filter functions) and in sdf mode (the user-geometry
// callbacks, shell pieces included). The scenes make the expectations exact:
// a black blocker adds nothing to any path it ends, so wherever it must not
// matter the image equals the render without it, bit for bit, and where its
// shadow falls a sunlit floor (one bounce, black sky) is exactly 0.
#include <gtest/gtest.h>

#include <cmath>

#include "host/render.h"
#include "scene_builder.h"

namespace {

using testscene::add_quad;
using testscene::diffuse;

struct Case {
  sdf::RenderMode mode;
  DisplacementParams disp;
  const char* name;
};

std::vector<Case> cases() {
  return {{sdf::RenderMode::Triangles, make_displacement(SDF_OP_SINXYZ, 0.0f, 40.0f, 1, 2.0f, 0.5f, -1.0f, 0),
           "triangles"},
          // Displaced meshes with a tiny amplitude: the fast path's shell pieces.
          {sdf::RenderMode::Sdf, make_displacement(SDF_OP_SINXYZ, 1e-4f, 3.0f, 1, 2.0f, 0.5f, -1.0f, 0), "sdf"}};
}

// A floor y = 0 (10 x 10), a black 2 x 2 blocker at y = 1 over the centre,
// the sun straight down, the camera above looking down through the blocker.
sdf::Scene floor_scene(bool with_blocker, bool blocker_camera, bool blocker_shadow, bool blocker_holdout,
                       bool displaced) {
  sdf::Scene s;
  add_quad(s, make_f3(-5.0f, 0.0f, 5.0f), make_f3(10.0f, 0.0f, 0.0f), make_f3(0.0f, 0.0f, -10.0f), diffuse(0.8f));
  if (with_blocker) {
    int b = add_quad(s, make_f3(-1.0f, 1.0f, 1.0f), make_f3(2.0f, 0.0f, 0.0f), make_f3(0.0f, 0.0f, -2.0f),
                     diffuse(0.0f));
    s.meshes[size_t(b)].visible_camera = blocker_camera;
    s.meshes[size_t(b)].visible_shadow = blocker_shadow;
    s.meshes[size_t(b)].holdout = blocker_holdout;
  }
  for (sdf::Mesh& m : s.meshes) m.displaced = displaced;
  testscene::sun_from_above(s, 3.0f);
  return s;
}

sdf::RenderSettings settings(sdf::RenderMode mode) {
  sdf::RenderSettings rs;
  rs.width = rs.height = 48;
  rs.spp = 2;
  rs.bounces = 1;
  rs.mode = mode;
  rs.transparent_background = true;
  return rs;
}

// Pixel (x, y) sees floor point (X, Z) with X = (x + 0.5 - 24) / 24 * 4 tan 30, Z likewise (up = -z).
bool under_blocker(int x, int y) {
  double t = 4.0 * std::tan(3.14159265358979 / 6.0);
  double X = (x + 0.5 - 24.0) / 24.0 * t, Z = (y + 0.5 - 24.0) / 24.0 * t;
  return std::fabs(X) < 0.9 && std::fabs(Z) < 0.9;
}
// The camera's distance to the blocker plane y = 1 through pixel (x, y)'s centre.
float blocker_depth(int x, int y) {
  double t = 4.0 * std::tan(3.14159265358979 / 6.0);
  double X = (x + 0.5 - 24.0) / 24.0 * t, Z = (y + 0.5 - 24.0) / 24.0 * t;
  return float(0.75 * std::sqrt(X * X + Z * Z + 16.0));
}
bool clear_of_blocker(int x, int y) {
  double t = 4.0 * std::tan(3.14159265358979 / 6.0);
  double X = (x + 0.5 - 24.0) / 24.0 * t, Z = (y + 0.5 - 24.0) / 24.0 * t;
  // Beyond the blocker's image from the camera (x 1 * 4/3) and its shadow.
  return std::fabs(X) > 1.45 || std::fabs(Z) > 1.45;
}

TEST(Visibility, HiddenFromCameraStillCastsItsShadow) {
  for (const Case& c : cases()) {
    bool displaced = c.mode == sdf::RenderMode::Sdf;
    sdf::Image bare = sdf::render(floor_scene(false, true, true, false, displaced), settings(c.mode), c.disp);
    sdf::Image hidden = sdf::render(floor_scene(true, false, true, false, displaced), settings(c.mode), c.disp);
    size_t shadowed = 0;
    for (int y = 0; y < 48; ++y)
      for (int x = 0; x < 48; ++x) {
        size_t i = size_t(y) * 48 + x;
        // The camera sees the floor through the blocker everywhere.
        ASSERT_NEAR(hidden.depth[i], bare.depth[i], 1e-3f * bare.depth[i]) << c.name << " pixel " << x << "," << y;
        ASSERT_EQ(hidden.color[i * 4 + 3], 1.0f);
        if (under_blocker(x, y)) {
          // Straight under the blocker the sun is blocked and the bounce sees black.
          EXPECT_EQ(hidden.color[i * 4 + 0], 0.0f) << c.name << " pixel " << x << "," << y;
          EXPECT_GT(bare.color[i * 4 + 0], 0.1f);
          shadowed++;
        } else if (clear_of_blocker(x, y)) {
          ASSERT_EQ(hidden.color[i * 4 + 0], bare.color[i * 4 + 0]) << c.name << " pixel " << x << "," << y;
        }
      }
    EXPECT_GT(shadowed, 100u) << c.name;
  }
}

TEST(Visibility, NoShadowMeshIsSeenButCastsNone) {
  for (const Case& c : cases()) {
    bool displaced = c.mode == sdf::RenderMode::Sdf;
    sdf::Image bare = sdf::render(floor_scene(false, true, true, false, displaced), settings(c.mode), c.disp);
    sdf::Image img = sdf::render(floor_scene(true, true, false, false, displaced), settings(c.mode), c.disp);
    size_t blocker_pixels = 0;
    for (int y = 0; y < 48; ++y)
      for (int x = 0; x < 48; ++x) {
        size_t i = size_t(y) * 48 + x;
        if (under_blocker(x, y)) {
          // The camera sees the blocker.
          EXPECT_NEAR(img.depth[i], blocker_depth(x, y), 0.02f) << c.name;
          blocker_pixels++;
        } else if (clear_of_blocker(x, y)) {
          // The floor around it is lit as without it (its shadow would fall under it, hidden).
          ASSERT_EQ(img.color[i * 4 + 0], bare.color[i * 4 + 0]) << c.name << " pixel " << x << "," << y;
        }
      }
    EXPECT_GT(blocker_pixels, 100u);
    // Seen from the side, the floor under the blocker is lit: a low camera sees under it.
    sdf::Scene side_bare = floor_scene(false, true, true, false, displaced);
    sdf::Scene side = floor_scene(true, true, false, false, displaced);
    sdf::Camera cam = testscene::camera(make_f3(0.0f, 0.5f, 4.0f), make_f3(0.0f), make_f3(0, 1, 0), 40.0f);
    side_bare.camera = cam;
    side.camera = cam;
    sdf::Image a = sdf::render(side_bare, settings(c.mode), c.disp), b = sdf::render(side, settings(c.mode), c.disp);
    // The centre pixel's ray passes under the blocker (y 0.5 -> 0 over z 4 -> 0) to the floor at the origin.
    size_t centre = size_t(24) * 48 + 24;
    EXPECT_NEAR(b.depth[centre], a.depth[centre], 1e-3f * a.depth[centre]);
    EXPECT_EQ(b.color[centre * 4], a.color[centre * 4]) << c.name << ": the floor under a no-shadow mesh is lit";
    EXPECT_GT(a.color[centre * 4], 0.1f);
  }
}

TEST(Visibility, HoldoutIsAHoleInTheFilm) {
  for (const Case& c : cases()) {
    bool displaced = c.mode == sdf::RenderMode::Sdf;
    sdf::Image img = sdf::render(floor_scene(true, true, true, true, displaced), settings(c.mode), c.disp);
    size_t holes = 0;
    for (int y = 0; y < 48; ++y)
      for (int x = 0; x < 48; ++x) {
        size_t i = size_t(y) * 48 + x;
        if (under_blocker(x, y)) {
          EXPECT_EQ(img.color[i * 4 + 0], 0.0f);
          EXPECT_EQ(img.color[i * 4 + 3], 0.0f) << c.name << ": alpha 0 in the hole";
          EXPECT_NEAR(img.depth[i], blocker_depth(x, y), 0.02f) << "its passes are written";
          holes++;
        } else if (clear_of_blocker(x, y)) {
          EXPECT_EQ(img.color[i * 4 + 3], 1.0f);
          EXPECT_GT(img.color[i * 4 + 0], 0.1f) << c.name << ": the floor around is lit";
        }
      }
    EXPECT_GT(holes, 100u);
  }
}

}  // namespace
