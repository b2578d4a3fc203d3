// RenderSession: build once, render many. Renders equal render() bit for
// bit, a camera override equals a scene with that camera, update_shading
// equals a fresh render of the changed scene, previews and kept partial
// renders equal renders of their sample counts, and a build of a million
// triangles stops within a second of a cancel.
#include <gtest/gtest.h>

#include <chrono>
#include <cstring>

#include "host/render.h"
#include "scene/gltf_loader.h"
#include "scene/mesh_ops.h"
#include "session/render_session.h"
#include "surface_brute_force.h"

namespace {

using Clock = std::chrono::steady_clock;

sdf::Scene suzanne() { return sdf::load_gltf(std::string(SDF_MODELS_DIR) + "/suzanne.glb"); }

sdf::RenderSettings settings() {
  sdf::RenderSettings s;
  s.width = 48;
  s.height = 36;
  s.spp = 2;
  s.bounces = 2;
  return s;
}

DisplacementParams fbm() { return make_displacement(SDF_OP_FBM, 0.02f, 6.0f, 3, 2.0f, 0.5f, -1.0f, 0); }

template <class T>
bool same(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

void expect_same_image(const sdf::Image& a, const sdf::Image& b) {
  EXPECT_TRUE(same(a.color, b.color));
  EXPECT_TRUE(same(a.depth, b.depth));
  EXPECT_TRUE(same(a.normal, b.normal));
  EXPECT_TRUE(same(a.albedo, b.albedo));
  EXPECT_TRUE(same(a.prim_id, b.prim_id));
}

TEST(RenderSession, RendersEqualRenderForEachFrameSettings) {
  sdf::Scene scene = suzanne();
  sdf::RenderSettings s = settings();
  sdf::RenderSession session(scene, s, fbm());
  EXPECT_GT(session.prim_count(), 0u);
  expect_same_image(session.render(s), sdf::render(scene, s, fbm()));
  // Per-frame fields change without a rebuild.
  sdf::RenderSettings t = s;
  t.width = 40;
  t.height = 40;
  t.spp = 3;
  t.seed = 9;
  t.transparent_background = true;
  expect_same_image(session.render(t), sdf::render(scene, t, fbm()));
  // Build fields must match.
  t.max_edge = 0.5f;
  try {
    session.render(t);
    FAIL() << "max_edge change accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("max_edge"), std::string::npos) << e.what();
  }
}

TEST(RenderSession, CameraOverrideEqualsASceneWithThatCamera) {
  sdf::Scene scene = suzanne();
  sdf::RenderSettings s = settings();
  sdf::Camera cam;
  cam.position = make_f3(2.0f, 1.0f, 3.0f);
  cam.look_at = make_f3(0.0f);
  cam.fov_y_deg = 35.0f;
  sdf::RenderSession session(scene, s, fbm());
  sdf::Image over = session.render(s, {}, &cam);
  sdf::Scene with = scene;
  with.camera = cam;
  expect_same_image(over, sdf::render(with, s, fbm()));
  EXPECT_FALSE(same(over.depth, session.render(s).depth)) << "the override changed nothing";
}

TEST(RenderSession, UpdateShadingEqualsAFreshRenderOfTheChangedScene) {
  sdf::Scene scene = suzanne();
  ASSERT_FALSE(scene.materials.empty());
  sdf::RenderSettings s = settings();
  sdf::RenderSession session(scene, s, fbm());
  sdf::Image before = session.render(s);
  sdf::Scene changed = scene;
  for (sdf::Material& m : changed.materials) {
    m.base_color = make_f3(0.9f, 0.2f, 0.1f);
    m.roughness = 0.2f;
    m.metallic = 0.5f;
  }
  sdf::Light sun;
  sun.type = sdf::LightType::Sun;
  sun.direction = normalize(make_f3(-0.3f, -1.0f, -0.2f));
  sun.intensity = 3.0f;
  changed.lights = {sun};
  session.update_shading(changed);
  sdf::Image after = session.render(s);
  expect_same_image(after, sdf::render(changed, s, fbm()));
  EXPECT_FALSE(same(after.color, before.color));
  EXPECT_TRUE(same(after.depth, before.depth));

  sdf::Scene moved = scene;
  moved.meshes[0].positions[0].x += 1e-3f;
  try {
    session.update_shading(moved);
    FAIL() << "moved vertex accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("geometry changed"), std::string::npos) << e.what();
  }
  sdf::Scene fewer = scene;
  fewer.meshes[0].indices.resize(fewer.meshes[0].indices.size() - 3);
  EXPECT_THROW(session.update_shading(fewer), std::invalid_argument);
}

// Under a height map the prisms read the packing's UVs through the accel:
// update_shading keeps that buffer (ASan sees a read of the freed one), and
// a scene whose UVs differ there is changed geometry. In world space UVs
// are shading only.
TEST(RenderSession, UpdateShadingKeepsTheUVsAHeightMapIsReadAt) {
  sdf::Scene scene = sdf::load_gltf(std::string(SDF_MODELS_DIR) + "/spot.glb");
  ASSERT_FALSE(scene.meshes[0].uvs.empty());
  sdf::RenderSettings s = settings();
  s.surface.space = sdf::DisplaceSpace::Surface;
  s.surface.height_map = surface_brute::map_texture();
  s.surface.scale = 0.05f;
  const DisplacementParams none = make_displacement_none();
  sdf::RenderSession session(scene, s, none);
  ASSERT_FALSE(session.geometry().surface.maps.empty());
  ASSERT_FALSE(session.geometry().surface.prisms.empty());
  sdf::Scene changed = scene;
  for (sdf::Material& m : changed.materials) m.base_color = make_f3(0.9f, 0.3f, 0.1f);
  if (changed.materials.empty()) changed.materials.push_back(sdf::Material{});
  // The reference first: its packing must not be what refills a freed buffer.
  const sdf::Image reference = sdf::render(changed, s, none);
  session.update_shading(changed);
  expect_same_image(session.render(s), reference);

  sdf::Scene other_uvs = changed;
  other_uvs.meshes[0].uvs[0].x += 0.25f;
  try {
    session.update_shading(other_uvs);
    FAIL() << "other UVs under a height map accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("the UVs differ"), std::string::npos) << e.what();
  }
  expect_same_image(session.render(s), reference);  // the refused update changed nothing

  sdf::RenderSettings world = settings();
  sdf::RenderSession world_session(scene, world, fbm());
  EXPECT_NO_THROW(world_session.update_shading(other_uvs));
}

TEST(RenderSession, PreviewsEqualRendersOfTheirSampleCounts) {
  sdf::Scene scene = suzanne();
  sdf::RenderSettings s = settings();
  s.width = 160;  // passes long enough for the 50 ms poll to see several
  s.height = 120;
  s.spp = 6;
  sdf::RenderCallbacks cb;
  cb.preview_interval = 0.0;  // after every pass but the last
  std::vector<sdf::Image> previews;
  cb.preview = [&](const sdf::Image& img) { previews.push_back(img); };
  sdf::RenderSession session(scene, s, fbm());
  sdf::Image final_img = session.render(s, cb);
  ASSERT_FALSE(previews.empty());
  int last = 0;
  for (const sdf::Image& p : previews) {
    int n = p.stats.samples_done;
    EXPECT_GT(n, last) << "sample counts must increase";
    EXPECT_LT(n, s.spp);
    last = n;
    sdf::RenderSettings k = s;
    k.spp = n;
    sdf::Image ref = session.render(k);
    EXPECT_TRUE(same(p.color, ref.color)) << "preview at " << n << " spp";
    EXPECT_TRUE(same(p.depth, ref.depth));
  }
  EXPECT_EQ(final_img.stats.samples_done, s.spp);
}

TEST(RenderSession, KeptPartialRenderEqualsItsSampleCounts) {
  sdf::Scene scene = suzanne();
  sdf::RenderSettings s = settings();
  s.spp = 4096;
  sdf::RenderSession session(scene, s, fbm());
  sdf::RenderCallbacks cb;
  cb.keep_partial = true;
  cb.progress = [](float f, sdf::RenderPhase) { return f < 0.002f; };
  sdf::Image part = session.render(s, cb);
  EXPECT_TRUE(part.stats.cancelled);
  int m = part.stats.samples_done;
  ASSERT_GT(m, 0);
  ASSERT_LT(m, s.spp);
  // Cancelled between tiles: each pixel has m or m + 1 samples and equals
  // the render of that many, bit for bit.
  sdf::RenderSettings k = s;
  k.spp = m;
  sdf::Image at_m = session.render(k);
  k.spp = m + 1;
  sdf::Image at_m1 = session.render(k);
  size_t n = size_t(s.width) * size_t(s.height), eq_m = 0, bad = 0;
  for (size_t i = 0; i < n; ++i) {
    bool a = std::memcmp(&part.color[i * 4], &at_m.color[i * 4], 16) == 0;
    bool b = std::memcmp(&part.color[i * 4], &at_m1.color[i * 4], 16) == 0;
    eq_m += a;
    bad += !(a || b);
  }
  EXPECT_GT(eq_m, 0u);
  EXPECT_EQ(bad, 0u);
  // Without keep_partial a cancel throws.
  cb.keep_partial = false;
  EXPECT_THROW(session.render(s, cb), sdf::Cancelled);
}

// A million triangles: Suzanne (968) flat-subdivided 5 times (991k).
TEST(RenderSession, BuildOfAMillionTrianglesStopsWithinASecondOfACancel) {
  sdf::Scene scene = suzanne();
  for (sdf::Mesh& m : scene.meshes) m = sdf::subdivide_flat(m, 5);
  ASSERT_GT(scene.triangle_count(), 900000u) << scene.triangle_count();
  sdf::RenderSettings s = settings();
  // The eager build: a lazy one leaves the pieces and most of the BVH to the
  // render (its BVH phase is over in milliseconds).
  s.lazy_build = false;
  // 0.2 s into the build (packing or shell pieces), then 0.2 s into the
  // shell pieces and into the BVH build (timed from their first report).
  struct Case {
    const char* name;
    bool any_phase;
    sdf::RenderPhase target;
  };
  for (Case c : {Case{"0.2 s into the build", true, sdf::RenderPhase::Packing},
                 Case{"0.2 s into shell_pieces", false, sdf::RenderPhase::ShellPieces},
                 Case{"0.2 s into bvh", false, sdf::RenderPhase::Bvh}}) {
    Clock::time_point phase_start = Clock::now(), requested{};
    bool started = c.any_phase, asked = false;
    sdf::RenderPhase phase_at_request = sdf::RenderPhase::Packing;
    sdf::RenderCallbacks cb;
    cb.progress = [&](float, sdf::RenderPhase p) {
      if (!c.any_phase && p != c.target) return true;
      if (!started) {
        started = true;
        phase_start = Clock::now();
      }
      if (Clock::now() - phase_start < std::chrono::milliseconds(200)) return true;
      EXPECT_FALSE(asked) << "progress called again after cancelling";
      requested = Clock::now();
      phase_at_request = p;
      asked = true;
      return false;
    };
    EXPECT_THROW(sdf::RenderSession(scene, s, fbm(), cb), sdf::Cancelled) << c.name;
    ASSERT_TRUE(asked) << c.name << ": never reached";
    double latency = std::chrono::duration<double>(Clock::now() - requested).count();
    std::printf("cancel %s (in %s): stopped %.3f s after the request\n", c.name, sdf::phase_name(phase_at_request),
                latency);
    EXPECT_LT(latency, 1.0) << c.name;
  }
  // Still usable: a render right after works.
  sdf::Image img = sdf::render(suzanne(), s, fbm());
  EXPECT_EQ(img.stats.samples_done, s.spp);
}

}  // namespace
