// glTF loading: the real test models (triangle counts from SOURCES.md, sane
// bounds), a hand-written file whose transforms, lights, camera and materials
// are worked out by hand below, and broken or missing files.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

#include "scene/gltf_loader.h"
#include "scene/instances.h"

using namespace sdf;
using json = nlohmann::json;

namespace {

std::string tmp_path(const std::string& name) {
  std::filesystem::create_directories(SDF_TEST_TMP);
  return std::string(SDF_TEST_TMP) + "/" + name;
}

void write_file(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
}

std::string base64(const std::string& in) {
  static const char* a = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < in.size(); i += 3) {
    uint32_t v = uint32_t(uint8_t(in[i])) << 16;
    if (i + 1 < in.size()) v |= uint32_t(uint8_t(in[i + 1])) << 8;
    if (i + 2 < in.size()) v |= uint32_t(uint8_t(in[i + 2]));
    out += a[(v >> 18) & 63];
    out += a[(v >> 12) & 63];
    out += i + 1 < in.size() ? a[(v >> 6) & 63] : '=';
    out += i + 2 < in.size() ? a[v & 63] : '=';
  }
  return out;
}

void expect_near3(float3 a, float3 b, float tol, const std::string& what) {
  EXPECT_NEAR(a.x, b.x, tol) << what;
  EXPECT_NEAR(a.y, b.y, tol) << what;
  EXPECT_NEAR(a.z, b.z, tol) << what;
}

// Expects load_gltf(path) to throw a SceneError naming the file.
SceneError expect_scene_error(const std::string& path) {
  try {
    load_gltf(path);
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    for (char c : std::string(e.what()))
      EXPECT_TRUE(c >= 0x20 && c < 0x7f) << "not one printable line: " << e.what();
    return e;
  }
  ADD_FAILURE() << "no SceneError for " << path;
  return SceneError("");
}

struct ModelInfo {
  const char* file;
  size_t triangles;
  float size[3];  // bounding box as in SOURCES.md
  float digit;    // the last digit's unit there (0.1 or 0.01)
};

// From /work/shared/data/models/SOURCES.md.
const ModelInfo kModels[] = {
    {"suzanne.glb", 968, {2.7f, 2.0f, 1.7f}, 0.1f},
    {"teapot.glb", 6320, {6.4f, 3.2f, 4.0f}, 0.1f},
    {"fandisk.glb", 12946, {4.8f, 5.2f, 2.7f}, 0.1f},
    {"cheburashka.glb", 13334, {0.9f, 0.8f, 0.3f}, 0.1f},
    {"spot.glb", 5856, {0.9f, 1.7f, 1.7f}, 0.1f},
    {"stanford-bunny.glb", 69451, {0.16f, 0.15f, 0.12f}, 0.01f},
};

}  // namespace

TEST(GltfLoader, LoadsEveryTestModel) {
  for (const ModelInfo& info : kModels) {
    SCOPED_TRACE(info.file);
    const Scene scene = load_gltf(std::string(SDF_MODELS_DIR) + "/" + info.file);
    EXPECT_EQ(scene.triangle_count(), info.triangles);
    const Bounds b = scene.bounds();
    ASSERT_FALSE(b.empty());
    const float size[3] = {b.hi.x - b.lo.x, b.hi.y - b.lo.y, b.hi.z - b.lo.z};
    for (int k = 0; k < 3; ++k)  // rounded in the table: half a unit of its last digit, plus 1 %
      EXPECT_NEAR(size[k], info.size[k], 0.5f * info.digit + 0.01f * info.size[k]) << "axis " << k;
    for (const Mesh& m : scene.meshes) {
      ASSERT_EQ(m.normals.size(), m.positions.size());  // the Blender exporter writes normals
      for (uint32_t i : m.indices) ASSERT_LT(i, m.positions.size());
      for (const float3& n : m.normals) ASSERT_NEAR(length(n), 1.0f, 1e-3f);
      EXPECT_TRUE(m.material_ids.empty() || m.material_ids.size() == m.triangle_count());
      for (int32_t id : m.material_ids) ASSERT_LT(size_t(id), scene.materials.size());
    }
  }
}

TEST(GltfLoader, SpotHasItsTexture) {
  const Scene scene = load_gltf(std::string(SDF_MODELS_DIR) + "/spot.glb");
  ASSERT_EQ(scene.meshes.size(), 1u);
  EXPECT_EQ(scene.meshes[0].uvs.size(), scene.meshes[0].positions.size());
  ASSERT_EQ(scene.materials.size(), 1u);
  const Material& m = scene.materials[0];
  EXPECT_NEAR(m.roughness, 0.5f, 1e-6f);
  EXPECT_NEAR(m.metallic, 0.0f, 1e-6f);
  ASSERT_GE(m.base_color_texture, 0);
  const Texture& t = scene.textures[size_t(m.base_color_texture)];
  EXPECT_GT(t.width, 0);
  EXPECT_GT(t.height, 0);
  ASSERT_EQ(t.pixels.size(), size_t(t.width) * size_t(t.height) * size_t(t.channels));
  for (float v : t.pixels) ASSERT_TRUE(v >= 0.0f && v <= 1.0f);
}

// A small glTF with a transformed hierarchy. Parent node: T(1,2,3) Ry(90 deg)
// S(2); Ry(90) maps (x, y, z) to (z, y, -x).
TEST(GltfLoader, HandWrittenSceneTransformsLightsCameraMaterials) {
  std::string bin;
  auto put_f = [&](std::initializer_list<float> v) {
    for (float f : v) bin.append(reinterpret_cast<const char*>(&f), 4);
  };
  put_f({0, 0, 0, 1, 0, 0, 0, 1, 0});  // positions, offset 0
  put_f({0, 0, 1, 0, 0, 1, 0, 0, 1});  // normals, offset 36
  bin +=
      std::string("\x00\x00\x00\x00\xff\x00\x00\x00\x00\xff\x00\x00", 12);  // ubyte UVs, stride 4, offset 72
  bin += std::string("\x00\x01\x02\x00", 4);                                // ubyte indices, offset 84
  const double s = std::sqrt(0.5);
  json j = {
      {"asset", {{"version", "2.0"}}},
      {"extensionsUsed", {"KHR_lights_punctual", "KHR_materials_emissive_strength"}},
      {"buffers",
       {{{"byteLength", bin.size()}, {"uri", "data:application/octet-stream;base64," + base64(bin)}}}},
      {"bufferViews",
       {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 72}},
        {{"buffer", 0}, {"byteOffset", 72}, {"byteLength", 12}, {"byteStride", 4}},
        {{"buffer", 0}, {"byteOffset", 84}, {"byteLength", 3}}}},
      {"accessors",
       {{{"bufferView", 0}, {"componentType", 5126}, {"count", 3}, {"type", "VEC3"}},
        {{"bufferView", 0}, {"byteOffset", 36}, {"componentType", 5126}, {"count", 3}, {"type", "VEC3"}},
        {{"bufferView", 1}, {"componentType", 5121}, {"normalized", true}, {"count", 3}, {"type", "VEC2"}},
        {{"bufferView", 2}, {"componentType", 5121}, {"count", 3}, {"type", "SCALAR"}}}},
      {"materials",
       {{{"name", "glow"},
         {"pbrMetallicRoughness",
          {{"baseColorFactor", {0.5, 0.25, 1.0, 1.0}}, {"metallicFactor", 0.3}, {"roughnessFactor", 0.6}}},
         {"emissiveFactor", {1.0, 0.5, 0.0}},
         {"extensions", {{"KHR_materials_emissive_strength", {{"emissiveStrength", 4.0}}}}}}}},
      {"meshes",
       {{{"primitives",
          {{{"attributes", {{"POSITION", 0}, {"NORMAL", 1}, {"TEXCOORD_0", 2}}},
            {"indices", 3},
            {"material", 0}}}}},
        {{"primitives",
          {{{"attributes", {{"POSITION", 0}}}},                    // non-indexed, no normals
           {{"attributes", {{"POSITION", 0}}}, {"mode", 0}}}}}}},  // POINTS
      {"cameras", {{{"type", "perspective"}, {"perspective", {{"yfov", 0.5}, {"znear", 0.01}}}}}},
      {"extensions",
       {{"KHR_lights_punctual",
         {{"lights",
           {{{"type", "directional"}, {"intensity", 3.0}},
            {{"type", "spot"},
             {"color", {1.0, 0.5, 0.25}},
             {"intensity", 7.0},
             {"spot", {{"innerConeAngle", 0.2}, {"outerConeAngle", 0.4}}}}}}}}}},
      {"nodes",
       {{{"translation", {1, 2, 3}},
         {"rotation", {0, s, 0, s}},
         {"scale", {2, 2, 2}},
         {"children", {1, 2, 3}}},
        {{"mesh", 0}, {"matrix", {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 1, 1}}},  // T(0,0,1)
        {{"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}}},
        {{"camera", 0}},
        {{"mesh", 1}},
        {{"translation", {0, 5, 0}},
         {"rotation", {-s, 0, 0, s}},  // Rx(-90): -Z -> -Y
         {"extensions", {{"KHR_lights_punctual", {{"light", 1}}}}}},
        {{"mesh", 0}, {"scale", {-1, 1, 1}}}}},  // mirrored: winding must flip
      {"scenes", {{{"nodes", {0, 4, 5, 6}}}}},
      {"scene", 0}};
  const std::string path = tmp_path("hand.gltf");
  write_file(path, j.dump());
  const Scene loaded = load_gltf(path);
  // Mesh 0 is named by two nodes: stored once, in its own space, drawn by
  // two instances (the nodes' world matrices); mesh 1 is moved to world space.
  ASSERT_EQ(loaded.meshes.size(), 2u);
  ASSERT_EQ(loaded.instances.size(), 2u);
  EXPECT_EQ(loaded.instances[0].mesh, loaded.instances[1].mesh);
  EXPECT_EQ(loaded.triangle_count(), 3u);
  // Realized, the instances become the meshes the hand-worked values are for:
  // mesh 1 first, then one mesh per instance in node order.
  Scene scene = loaded;
  realize_instances(scene, [](const Mesh&) { return false; });
  ASSERT_EQ(scene.meshes.size(), 3u);
  std::swap(scene.meshes[0], scene.meshes[1]);
  const Mesh& a = scene.meshes[0];
  ASSERT_EQ(a.triangle_count(), 1u);
  // Local p -> +(0,0,1) -> x2 -> Ry(90) -> +(1,2,3), worked out by hand.
  expect_near3(a.positions[0], make_f3(3, 2, 3), 1e-5f, "v0");
  expect_near3(a.positions[1], make_f3(3, 2, 1), 1e-5f, "v1");
  expect_near3(a.positions[2], make_f3(3, 4, 3), 1e-5f, "v2");
  for (const float3& n : a.normals) expect_near3(n, make_f3(1, 0, 0), 1e-5f, "normal");
  ASSERT_EQ(a.uvs.size(), 3u);
  EXPECT_NEAR(a.uvs[1].x, 1.0f, 1e-6f);
  EXPECT_NEAR(a.uvs[2].y, 1.0f, 1e-6f);

  const Mesh& b = scene.meshes[1];
  EXPECT_EQ(b.triangle_count(), 1u);  // the POINTS primitive is skipped
  EXPECT_TRUE(b.normals.empty());
  bool warned_mode = false;
  for (const std::string& w : scene.warnings)
    warned_mode = warned_mode || w.find("mode 0") != std::string::npos;
  EXPECT_TRUE(warned_mode);

  // Every mesh keeps its winding consistent with its normals, mirrored or not.
  for (const Mesh* m : {&scene.meshes[0], &scene.meshes[2]}) {
    const float3 fn = cross(m->positions[m->indices[1]] - m->positions[m->indices[0]],
                            m->positions[m->indices[2]] - m->positions[m->indices[0]]);
    EXPECT_GT(dot(fn, m->normals[0]), 0.0f);
  }
  expect_near3(scene.meshes[2].positions[1], make_f3(-1, 0, 0), 1e-6f, "mirrored v1");

  ASSERT_EQ(scene.materials.size(), 2u);  // glow + the default for mesh 1
  const Material& glow = scene.materials[size_t(a.material_ids[0])];
  expect_near3(glow.base_color, make_f3(0.5f, 0.25f, 1.0f), 1e-6f, "base colour");
  EXPECT_NEAR(glow.metallic, 0.3f, 1e-6f);
  EXPECT_NEAR(glow.roughness, 0.6f, 1e-6f);
  expect_near3(glow.emission, make_f3(4.0f, 2.0f, 0.0f), 1e-6f, "emission x strength");
  EXPECT_NE(b.material_ids[0], a.material_ids[0]);

  ASSERT_EQ(scene.lights.size(), 2u);
  EXPECT_EQ(scene.lights[0].type, LightType::Sun);
  EXPECT_NEAR(scene.lights[0].intensity, 3.0f, 1e-6f);
  expect_near3(scene.lights[0].direction, make_f3(-1, 0, 0), 1e-5f, "sun: Ry(90) applied to -Z");
  EXPECT_EQ(scene.lights[1].type, LightType::Spot);
  expect_near3(scene.lights[1].position, make_f3(0, 5, 0), 1e-5f, "spot position");
  expect_near3(scene.lights[1].direction, make_f3(0, -1, 0), 1e-5f, "spot direction");
  expect_near3(scene.lights[1].color, make_f3(1.0f, 0.5f, 0.25f), 1e-6f, "spot colour");
  EXPECT_NEAR(scene.lights[1].inner_cone, 0.2f, 1e-6f);
  EXPECT_NEAR(scene.lights[1].outer_cone, 0.4f, 1e-6f);

  ASSERT_TRUE(scene.camera.has_value());
  expect_near3(scene.camera->position, make_f3(1, 2, 3), 1e-5f, "camera position");
  expect_near3(normalize(scene.camera->look_at - scene.camera->position), make_f3(-1, 0, 0), 1e-5f, "view");
  expect_near3(scene.camera->up, make_f3(0, 1, 0), 1e-5f, "up");
  EXPECT_NEAR(scene.camera->fov_y_deg, 0.5f * 180.0f / 3.14159265f, 1e-3f);

  // Broken variants of the same file: an accessor running past its
  // bufferView, an index out of range, a node cycle.
  json past = j;
  past["accessors"][0]["count"] = 1000;
  write_file(tmp_path("past_end.gltf"), past.dump());
  expect_scene_error(tmp_path("past_end.gltf"));
  json bad_index = j;
  bad_index["accessors"][3]["count"] = 3;
  bad_index["bufferViews"][2]["byteOffset"] = 76;  // reads the UV bytes 0xff as indices
  write_file(tmp_path("bad_index.gltf"), bad_index.dump());
  expect_scene_error(tmp_path("bad_index.gltf"));
  json cycle = j;
  cycle["nodes"][1]["children"] = {0};
  write_file(tmp_path("cycle.gltf"), cycle.dump());
  expect_scene_error(tmp_path("cycle.gltf"));
}

TEST(GltfLoader, MissingFileIsNotFound) {
  const std::string path = tmp_path("does_not_exist.glb");
  std::filesystem::remove(path);
  const SceneError e = expect_scene_error(path);
  EXPECT_TRUE(e.not_found);
  EXPECT_EQ(std::string(e.what()).rfind("cannot open", 0), 0u) << e.what();
}

TEST(GltfLoader, GarbageFilesThrow) {
  std::mt19937 rng(7);
  std::string noise(4096, '\0');
  for (char& c : noise) c = char(rng());
  write_file(tmp_path("noise.glb"), noise);
  write_file(tmp_path("fake_magic.glb"), "glTF" + noise);
  write_file(tmp_path("text.gltf"), "{ \"asset\": { \"version\": \"2.0\" }, \"meshes\": [ { oops");
  write_file(tmp_path("empty.gltf"), "");
  // A real model cut in half: the binary chunk is shorter than the header says.
  std::ifstream in(std::string(SDF_MODELS_DIR) + "/suzanne.glb", std::ios::binary);
  const std::string suzanne((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GT(suzanne.size(), 1000u);
  write_file(tmp_path("truncated.glb"), suzanne.substr(0, suzanne.size() / 2));
  for (const char* name : {"noise.glb", "fake_magic.glb", "text.gltf", "empty.gltf", "truncated.glb"}) {
    SCOPED_TRACE(name);
    const SceneError e = expect_scene_error(tmp_path(name));
    EXPECT_FALSE(e.not_found);
  }
}
