// Instances against the same scene realized: every instance's mesh moved to
// world space here, in double, by the test's own matrix code (not the
// renderer's transforms), then rendered by both devices. The instanced
// render must see the same surface (depth, normals) and the same image,
// while packing the mesh once.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "host/render.h"
#include "scene/gltf_loader.h"
#include "scene/instances.h"
#include "scene_builder.h"
#include "session/render_session.h"

namespace {

using sdf::DeviceKind;

// Row-major 3x4 from a 3x3 linear part and a translation.
sdf::Instance make_instance(uint32_t mesh, const double l[9], float3 t) {
  sdf::Instance inst;
  inst.mesh = mesh;
  const double tr[3] = {t.x, t.y, t.z};
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) inst.transform[4 * r + c] = float(l[3 * r + c]);
    inst.transform[4 * r + 3] = float(tr[r]);
  }
  return inst;
}

void rotation_y(double deg, double out[9]) {
  const double a = deg * 3.14159265358979323846 / 180.0, c = std::cos(a), s = std::sin(a);
  const double m[9] = {c, 0, s, 0, 1, 0, -s, 0, c};
  for (int i = 0; i < 9; ++i) out[i] = m[i];
}

void mul3(const double a[9], const double b[9], double out[9]) {
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      double s = 0.0;
      for (int k = 0; k < 3; ++k) s += a[3 * r + k] * b[3 * k + c];
      out[3 * r + c] = s;
    }
}

// The reference: the mesh moved by the instance's matrix in double; normals
// by the cofactor matrix (the inverse transpose up to a positive factor
// times the determinant's sign), tangents as vectors; a mirror reverses the
// winding and the bitangent sign.
sdf::Mesh moved(const sdf::Mesh& mesh, const sdf::Instance& inst) {
  const float* m = inst.transform;
  auto at = [&](int r, int c) { return double(m[4 * r + c]); };
  const double det = at(0, 0) * (at(1, 1) * at(2, 2) - at(1, 2) * at(2, 1)) -
                     at(0, 1) * (at(1, 0) * at(2, 2) - at(1, 2) * at(2, 0)) +
                     at(0, 2) * (at(1, 0) * at(2, 1) - at(1, 1) * at(2, 0));
  double cof[9];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      int r1 = (r + 1) % 3, r2 = (r + 2) % 3, c1 = (c + 1) % 3, c2 = (c + 2) % 3;
      cof[3 * r + c] = at(r1, c1) * at(r2, c2) - at(r1, c2) * at(r2, c1);
    }
  sdf::Mesh out = mesh;
  for (float3& p : out.positions) {
    const double v[3] = {p.x, p.y, p.z};
    double w[3];
    for (int r = 0; r < 3; ++r) w[r] = at(r, 0) * v[0] + at(r, 1) * v[1] + at(r, 2) * v[2] + at(r, 3);
    p = make_f3(float(w[0]), float(w[1]), float(w[2]));
  }
  for (float3& n : out.normals) {
    double w[3];
    for (int r = 0; r < 3; ++r) w[r] = (cof[3 * r] * n.x + cof[3 * r + 1] * n.y + cof[3 * r + 2] * n.z) * (det < 0 ? -1 : 1);
    const double l = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    n = make_f3(float(w[0] / l), float(w[1] / l), float(w[2] / l));
  }
  for (float4& t : out.tangents) {
    double w[3];
    for (int r = 0; r < 3; ++r) w[r] = at(r, 0) * t.x + at(r, 1) * t.y + at(r, 2) * t.z;
    const double l = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
    t = make_f4(float(w[0] / l), float(w[1] / l), float(w[2] / l), det < 0 ? -t.w : t.w);
  }
  if (det < 0)
    for (size_t i = 0; i + 2 < out.indices.size(); i += 3) std::swap(out.indices[i + 1], out.indices[i + 2]);
  return out;
}

// The same scene with every instance a world-space mesh of its own.
sdf::Scene realized(const sdf::Scene& scene) {
  sdf::Scene out = scene;
  out.meshes.clear();
  out.instances.clear();
  std::vector<uint8_t> instanced(scene.meshes.size(), 0u);
  for (const sdf::Instance& inst : scene.instances) instanced[inst.mesh] = 1u;
  for (size_t i = 0; i < scene.meshes.size(); ++i)
    if (!instanced[i]) out.meshes.push_back(scene.meshes[i]);
  for (const sdf::Instance& inst : scene.instances) out.meshes.push_back(moved(scene.meshes[inst.mesh], inst));
  return out;
}

// A model four times over a floor: scaled, turned, squashed and mirrored
// (rigid: turned and mirrored only, for the displacements whose units are
// object units).
sdf::Scene instanced_scene(bool rigid, const char* model = "suzanne") {
  sdf::Scene s = sdf::load_gltf(std::string(SDF_MODELS_DIR) + "/" + model + ".glb");
  EXPECT_EQ(s.meshes.size(), 1u);
  s.meshes.resize(1);
  testscene::add_quad(s, make_f3(-60.0f, -1.2f, -60.0f), make_f3(0.0f, 0.0f, 120.0f), make_f3(120.0f, 0.0f, 0.0f),
                      testscene::diffuse(0.5f));
  const double identity[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  double turn[9], squash_turn[9], mirror[9];
  rotation_y(40.0, turn);
  const double squash[9] = {1.3, 0, 0, 0, 0.7, 0, 0, 0.25, 1.0};  // with a shear
  mul3(turn, squash, squash_turn);
  const double flip[9] = {-1, 0, 0, 0, 1, 0, 0, 0, 1};
  mul3(flip, turn, mirror);
  const double scaled[9] = {0.8, 0, 0, 0, 0.8, 0, 0, 0, 0.8};
  s.instances.push_back(make_instance(0, rigid ? identity : scaled, make_f3(-2.4f, 0.0f, 0.0f)));
  s.instances.push_back(make_instance(0, turn, make_f3(0.0f, 0.0f, 0.3f)));
  s.instances.push_back(make_instance(0, rigid ? turn : squash_turn, make_f3(2.4f, 0.2f, 0.0f)));
  s.instances.push_back(make_instance(0, mirror, make_f3(0.0f, 0.4f, -2.6f)));
  sdf::Light sun;
  sun.type = sdf::LightType::Sun;
  sun.direction = normalize(make_f3(0.3f, -1.0f, -0.4f));
  sun.intensity = 3.0f;
  s.lights.push_back(sun);
  testscene::black_environment(s);
  s.environment.color = make_f3(0.2f);
  s.camera = testscene::camera(make_f3(0.5f, 6.0f, 6.5f), make_f3(0.0f, -0.5f, -0.8f), make_f3(0.0f, 1.0f, 0.0f), 50.0f);
  return s;
}

struct Comparison {
  size_t pixels = 0, coverage_differs = 0, depth_differs = 0, normal_differs = 0;
  double mean_abs_color = 0.0, mean_color = 0.0;
};

// depth_tol: relative; normal_dot: the least cosine between the normals.
Comparison compare(const sdf::Image& a, const sdf::Image& b, float depth_tol = 1e-3f, float normal_dot = 0.999f) {
  Comparison c;
  c.pixels = size_t(a.width) * size_t(a.height);
  double diff = 0.0, sum = 0.0;
  for (size_t i = 0; i < c.pixels; ++i) {
    bool ha = std::isfinite(a.depth[i]), hb = std::isfinite(b.depth[i]);
    if (ha != hb) {
      ++c.coverage_differs;
    } else if (ha) {
      if (std::fabs(a.depth[i] - b.depth[i]) > depth_tol * b.depth[i]) ++c.depth_differs;
      float d = a.normal[3 * i] * b.normal[3 * i] + a.normal[3 * i + 1] * b.normal[3 * i + 1] +
                a.normal[3 * i + 2] * b.normal[3 * i + 2];
      if (!(d > normal_dot)) ++c.normal_differs;
    }
    for (int k = 0; k < 3; ++k) {
      diff += std::fabs(a.color[4 * i + k] - b.color[4 * i + k]);
      sum += b.color[4 * i + k];
    }
  }
  c.mean_abs_color = diff / double(3 * c.pixels);
  c.mean_color = sum / double(3 * c.pixels);
  return c;
}

sdf::RenderSettings small_settings(DeviceKind device, sdf::RenderMode mode) {
  sdf::RenderSettings rs;
  rs.width = 96;
  rs.height = 64;
  rs.spp = 4;
  rs.device = device;
  rs.mode = mode;
  return rs;
}

void expect_same(const sdf::Image& inst, const sdf::Image& real) {
  Comparison c = compare(inst, real);
  // Rays meet the instances in object space: round-off may move a
  // silhouette pixel or a grazing hit, nothing more.
  EXPECT_LE(c.coverage_differs, c.pixels / 500) << "pixels hit by one render only";
  EXPECT_LE(c.depth_differs, c.pixels / 500) << "pixels whose depth differs by more than 0.1 %";
  EXPECT_LE(c.normal_differs, c.pixels / 200) << "pixels whose normal differs by more than 2.5 degrees";
  EXPECT_LT(c.mean_abs_color, 0.02 * c.mean_color) << "mean |colour difference| against a mean colour of "
                                                    << c.mean_color;
  size_t covered = 0;
  for (float d : real.depth) covered += std::isfinite(d) ? 1u : 0u;
  EXPECT_EQ(covered, c.pixels) << "the floor fills the view";
}

class InstancesOn : public ::testing::TestWithParam<DeviceKind> {};

TEST_P(InstancesOn, TrianglesEqualTheRealizedScene) {
  sdf::Scene scene = instanced_scene(false);
  sdf::RenderSettings rs = small_settings(GetParam(), sdf::RenderMode::Triangles);
  sdf::RenderSession inst(scene, rs, make_displacement_none());
  sdf::RenderSession real(realized(scene), rs, make_displacement_none());
  EXPECT_EQ(inst.prim_count() + 3 * scene.meshes[0].triangle_count(), real.prim_count()) << "the mesh packed once";
  expect_same(inst.render(rs), real.render(rs));
}

// Surface space: the prisms are built once, in object space, and the height
// map's displacement moves with each instance.
TEST_P(InstancesOn, SurfaceDisplacementEqualsTheRealizedScene) {
  sdf::Scene scene = instanced_scene(true, "spot");  // its own UVs (planar ones fold over a closed mesh)
  sdf::RenderSettings rs = small_settings(GetParam(), sdf::RenderMode::Sdf);
  auto map = std::make_shared<sdf::Texture>();
  map->name = "ripples";
  map->width = map->height = 64;
  map->channels = 1;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x)
      map->pixels.push_back(0.5f + 0.5f * std::sin(0.6f * float(x)) * std::cos(0.4f * float(y)));
  rs.surface.space = sdf::DisplaceSpace::Surface;
  rs.surface.height_map = map;
  rs.surface.scale = 0.08f;
  sdf::RenderSession inst(scene, rs, make_displacement_none());
  sdf::RenderSession real(realized(scene), rs, make_displacement_none());
  EXPECT_LT(inst.prim_count(), real.prim_count()) << "the mesh packed once";
  EXPECT_GT(inst.geometry().surface.prisms.size(), 0u);
  expect_same(inst.render(rs), real.render(rs));
}

// World-space displacement differs at every place: the instances are built
// one by one (realized), and still render as the realized scene.
TEST_P(InstancesOn, WorldSpaceDisplacementIsRealized) {
  sdf::Scene scene = instanced_scene(false);
  sdf::RenderSettings rs = small_settings(GetParam(), sdf::RenderMode::Sdf);
  DisplacementParams d = make_displacement(SDF_OP_SINXYZ, 0.03f, 9.0f, 1, 2.0f, 0.5f, -1.0f, 0);
  sdf::RenderSession inst(scene, rs, d);
  sdf::RenderSession real(realized(scene), rs, d);
  EXPECT_EQ(inst.prim_count(), real.prim_count()) << "realized: every instance packed";
  EXPECT_TRUE(inst.packed().instances.empty());
  expect_same(inst.render(rs), real.render(rs));
}

INSTANTIATE_TEST_SUITE_P(Devices, InstancesOn, ::testing::Values(DeviceKind::Embree, DeviceKind::Portable),
                         [](const ::testing::TestParamInfo<DeviceKind>& i) {
                           return std::string(i.param == DeviceKind::Embree ? "Embree" : "Portable");
                         });

// A thousand instances pack the mesh once: prims and pieces of one mesh,
// the table and the top level on top.
TEST(Instances, AThousandInstancesPackOneMesh) {
  sdf::Scene scene = instanced_scene(false);
  const sdf::Instance first = scene.instances[0];
  scene.instances.clear();
  for (int i = 0; i < 1000; ++i) {
    sdf::Instance inst = first;
    inst.transform[3] = float(i % 40) * 2.5f - 50.0f;
    inst.transform[11] = -float(i / 40) * 2.5f;
    scene.instances.push_back(inst);
  }
  sdf::RenderSettings rs = small_settings(DeviceKind::Embree, sdf::RenderMode::Triangles);
  sdf::RenderSession session(scene, rs, make_displacement_none());
  EXPECT_EQ(session.prim_count(), scene.meshes[0].triangle_count() + 2);
  EXPECT_EQ(session.packed().instances.size(), 1000u);
  EXPECT_EQ(scene.triangle_count(), 1000 * scene.meshes[0].triangle_count() + 2);
}

// Copies that would not fit are refused before any is made, naming the
// count, the bytes and the mesh; instances that share a build cost nothing.
// The bytes are counted here from the mesh's arrays.
TEST(Instances, CopiesOverTheMemoryLimitAreRefused) {
  sdf::Scene scene = instanced_scene(false);
  scene.meshes[scene.instances[0].mesh].name = "rock";
  size_t all = 0;
  for (const sdf::Instance& inst : scene.instances) {
    const sdf::Mesh& m = scene.meshes[inst.mesh];
    all += m.positions.size() * 12 + m.normals.size() * 12 + m.uvs.size() * 8 + m.tangents.size() * 16 +
           m.indices.size() * 4 + m.material_ids.size() * 4;
  }
  ASSERT_GT(all, 0u);
  const std::vector<uint8_t> none(scene.meshes.size(), 0u), every(scene.meshes.size(), 1u);
  EXPECT_NO_THROW(sdf::realized_copies_fit(scene.meshes, scene.instances, none, double(all)));
  try {
    sdf::realized_copies_fit(scene.meshes, scene.instances, none, double(all - 1));
    FAIL() << "copies one byte over the limit were accepted";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("realizing " + std::to_string(scene.instances.size()) + " instances as copies"),
              std::string::npos)
        << what;
    EXPECT_NE(what.find("mesh 'rock' has"), std::string::npos) << what;
    EXPECT_NE(what.find("surface-space displacement"), std::string::npos) << what;
  }
  EXPECT_NO_THROW(sdf::realized_copies_fit(scene.meshes, scene.instances, every, 1.0));
}

TEST(Instances, BadTablesAreNamed) {
  sdf::Scene scene = instanced_scene(false);
  sdf::RenderSettings rs = small_settings(DeviceKind::Embree, sdf::RenderMode::Triangles);
  scene.instances[2].mesh = 7;
  try {
    sdf::RenderSession s(scene, rs, make_displacement_none());
    FAIL() << "a missing mesh was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("instance 2 names mesh 7"), std::string::npos) << e.what();
  }
  scene = instanced_scene(false);
  for (int c = 0; c < 3; ++c) scene.instances[1].transform[4 + c] = 2.0f * scene.instances[1].transform[c];
  try {
    sdf::RenderSession s(scene, rs, make_displacement_none());
    FAIL() << "a singular transform was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("instance 1"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("not invertible"), std::string::npos) << e.what();
  }
}

}  // namespace
