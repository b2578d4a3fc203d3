// Render-level tests that march: the Depth pass of displaced and offset
// renders through the public render() API against the brute-force root
// finder (brute_force_surface.h) on a deterministic subset of pixels, on
// the very camera rays the render traced (marched_depth_check.h). With the
// marcher broken (always missing, skipping zeros, stopping short) these fail;
// the closed-form bare triangle is not used by any of them.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "marched_depth_check.h"
#include "scene/displacement_names.h"
#include "scene/gltf_loader.h"

namespace {

using bruteforce::check_depths;
using bruteforce::DepthCheck;
using bruteforce::UnionField;

constexpr int kPixels = 300;

sdf::RenderSettings settings() {
  sdf::RenderSettings s;
  s.width = 160;
  s.height = 120;
  s.spp = 1;
  s.bounces = 0;
  return s;
}

// Suzanne (968 triangles) seen from the automatic three-quarter view, at
// 0.55 of its distance, so the head fills about half the frame: the pixel
// subset gets both hits and misses, silhouettes included.
sdf::Scene suzanne() {
  sdf::Scene scene = sdf::load_gltf(std::string(SDF_MODELS_DIR) + "/suzanne.glb");
  sdf::RenderSettings s = settings();
  sdf::Camera cam = sdf::auto_camera(scene.bounds(), float(s.width) / float(s.height));
  cam.position = cam.look_at + (cam.position - cam.look_at) * 0.55f;
  scene.camera = cam;
  return scene;
}

// Renders `scene` with d and checks kPixels of its Depth pass. Demands:
// every sure hit hit, every sure miss missed, every depth in its band, at
// least 98% at the first zero itself (the rest: a first dip shallower than
// the marcher's tolerance, skipped legitimately), and at most 5% of the
// pixels unjudged (rays through such shallow dips or grazing tangents).
DepthCheck render_and_check(const sdf::Scene& scene, const sdf::RenderSettings& s, const DisplacementParams& d,
                            const char* what) {
  sdf::Image img = sdf::render(scene, s, d);
  sdf::PackedScene packed = sdf::pack_scene(scene, sdf::PackOptions{});
  UnionField field(bruteforce::displaced_prims(packed), d, bruteforce::grid_step(d, packed.bounds.diagonal()));
  DepthCheck c = check_depths(img, field, bruteforce::render_camera(scene, packed, s), s, kPixels);
  std::printf("  %-24s %s (%ld field evaluations)\n", what, c.summary().c_str(), c.evaluations);
  EXPECT_GT(img.stats.march_steps, 0u) << what << ": the render did not march";
  EXPECT_GE(c.sure_hits, kPixels / 5) << what;
  EXPECT_GE(c.sure_misses, kPixels / 5) << what;
  EXPECT_LE(c.unjudged, kPixels / 20) << what;
  EXPECT_EQ(c.missed_hits, 0) << what;
  EXPECT_EQ(c.false_hits, 0) << what;
  EXPECT_EQ(c.out_of_band, 0) << what;
  EXPECT_GE(double(c.at_first_zero), 0.98 * double(c.sure_hits)) << what;
  return c;
}

// The brute force itself against a closed form: F = DE - r of one triangle
// (z = 0) is the triangle rounded by r, so a ray straight down at height 5
// meets it at 5 - r over the face and at 5 - sqrt(r^2 - q^2) at distance q < r
// outside an edge; at q > r it misses.
TEST(BruteForceSurface, FindsTheRoundedTriangleInClosedForm) {
  PackedPrimitive p{};
  float v[3][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  for (int k = 0; k < 3; ++k) {
    p.v0[k] = v[0][k];
    p.v1[k] = v[1][k];
    p.v2[k] = v[2][k];
  }
  const float r = 0.05f;
  DisplacementParams d = make_displacement(SDF_OP_NONE, 0.0f, 1.0f, 1, 2.0f, 0.5f, r, 0);
  UnionField field({p}, d, bruteforce::grid_step(d, 1.5f));
  float3 down = make_f3(0.0f, 0.0f, -1.0f);
  bruteforce::Root face = field.first_root(make_f3(0.25f, 0.25f, 5.0f), down, 0.0f, 10.0f);
  ASSERT_TRUE(face.hit);
  EXPECT_NEAR(face.t, 5.0f - r, 1e-5f);
  for (float q : {0.0f, 0.02f, 0.04f, 0.049f}) {
    bruteforce::Root edge = field.first_root(make_f3(0.5f, -q, 5.0f), down, 0.0f, 10.0f);  // beyond edge y = 0
    ASSERT_TRUE(edge.hit) << q;
    EXPECT_NEAR(edge.t, 5.0f - std::sqrt(r * r - q * q), 2e-5f) << q;
  }
  EXPECT_FALSE(field.first_root(make_f3(0.5f, -0.051f, 5.0f), down, 0.0f, 10.0f).hit);
  // A grazing ray along the face at height r - 1e-3 passes inside the shell.
  bruteforce::Root graze = field.first_root(make_f3(-1.0f, 0.25f, r - 1e-3f), make_f3(1, 0, 0), 0.0f, 10.0f);
  ASSERT_TRUE(graze.hit);
  EXPECT_NEAR(graze.t, 1.0f - std::sqrt(r * r - (r - 1e-3f) * (r - 1e-3f)), 1e-4f);
}

// The culling (bounding spheres per ray) keeps F: at each first zero found
// on Suzanne's camera rays, F over every prim is zero there to 1e-6 of the
// scene size.
TEST(BruteForceSurface, CullingKeepsTheUnionField) {
  sdf::Scene scene = suzanne();
  sdf::RenderSettings s = settings();
  sdf::PackedScene packed = sdf::pack_scene(scene, sdf::PackOptions{});
  float diag = packed.bounds.diagonal();
  DisplacementParams d = make_displacement(SDF_OP_SINXYZ, 0.01f * diag, 2.0f * SDF_PI / (0.05f * diag), 1, 2.0f,
                                           0.5f, -1.0f, 0);
  UnionField field(bruteforce::displaced_prims(packed), d, bruteforce::grid_step(d, diag));
  sdf::Camera cam = bruteforce::render_camera(scene, packed, s);
  int hits = 0;
  for (int k = 0; k < 60; ++k) {
    int x, y;
    bruteforce::sample_pixel(k, s.width, s.height, x, y);
    Ray ray = bruteforce::primary_ray(cam, s, x, y);
    bruteforce::Root root = field.first_root(ray.origin, ray.dir, ray.tmin, 1e30f);
    if (!root.hit) continue;
    hits++;
    float f = field.eval(ray.origin + ray.dir * root.t);
    EXPECT_GE(f, -1e-6f * diag) << "pixel " << x << ", " << y;
    EXPECT_LE(f, 4e-6f * diag * field.lipschitz()) << "pixel " << x << ", " << y;
  }
  EXPECT_GE(hits, 15);
}

class MarchedRender : public ::testing::TestWithParam<int> {};

// Displacement of about a hundredth of the model's size, wavelength a
// twentieth: bumps a few pixels wide at 160x120, as the benchmark's.
TEST_P(MarchedRender, DisplacedDepthMatchesBruteForce) {
  int op = GetParam();
  sdf::Scene scene = suzanne();
  float diag = scene.bounds().diagonal();
  float wavelength = 0.05f * diag;
  float freq = op == SDF_OP_SINXYZ ? 2.0f * SDF_PI / wavelength : 1.0f / wavelength;
  DisplacementParams d = make_displacement(op, 0.01f * diag, freq, 4, 2.0f, 0.5f, -1.0f, 7);
  render_and_check(scene, settings(), d, sdf::displacement_op_name(op));
}

INSTANTIATE_TEST_SUITE_P(Ops, MarchedRender,
                         ::testing::Values(int(SDF_OP_SINXYZ), int(SDF_OP_FBM), int(SDF_OP_CELLS),
                                           int(SDF_OP_RIDGED)),
                         [](const ::testing::TestParamInfo<int>& info) {
                           return std::string(sdf::displacement_op_name(info.param));
                         });

// No operator, a tiny shell offset (r = 0.2% of the diagonal): not the bare
// triangle's closed form, so both strategies march the rounded triangles.
TEST(MarchedRender, TinyOffsetDepthMatchesBruteForce) {
  sdf::Scene scene = suzanne();
  float diag = scene.bounds().diagonal();
  DisplacementParams d = make_displacement(SDF_OP_NONE, 0.0f, 1.0f, 1, 2.0f, 0.5f, 0.002f * diag, 0);
  sdf::RenderSettings s = settings();
  render_and_check(scene, s, d, "offset, fast");
  s.strategy = sdf::Strategy::Reference;
  render_and_check(scene, s, d, "offset, reference");
}

// A box filter of width 2 and another seed move the jittered camera rays:
// the check follows the renderer's own rays, not pixel centres.
TEST(MarchedRender, FollowsTheJitteredCameraRays) {
  sdf::Scene scene = suzanne();
  float diag = scene.bounds().diagonal();
  DisplacementParams d = make_displacement(SDF_OP_SINXYZ, 0.01f * diag, 2.0f * SDF_PI / (0.05f * diag), 1, 2.0f,
                                           0.5f, -1.0f, 0);
  sdf::RenderSettings s = settings();
  s.filter_width = 2.0f;
  s.seed = 11;
  render_and_check(scene, s, d, "sinxyz, box 2 px");
}

}  // namespace
