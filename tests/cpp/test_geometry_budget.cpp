// The loader's geometry budget: a file may make the loader read at most
// max(256 MiB, 64 x its size) of vertices and indices, counted as the loader
// stores them (32 bytes a vertex: position, normal, uv; 8 bytes an index: the
// mesh and the packed copy). Files are built here in memory: one triangle's
// three vertices and a long ubyte index accessor, drawn by K nodes. Nodes
// sharing the mesh with invertible transforms are instances of one stored
// copy and cost nothing; a node with a singular transform (scale 0) reads a
// copy of its own, so a ubyte index costs 1 byte of file and 8 of budget
// per such node, and a few hundred are enough to go over.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstring>
#include <string>
#include <vector>

#include "glb_builder.h"
#include "scene/gltf_loader.h"

namespace {

constexpr size_t kMiB = size_t(1) << 20;
constexpr size_t kVertexCost = 32, kIndexCost = 8;

size_t budget_for(size_t file_size) { return std::max(256 * kMiB, 64 * file_size); }

// A GLB: one 3-vertex triangle, `indices` ubyte indices (0,1,2 repeated),
// the mesh drawn by one node with the identity and by `nodes` root nodes
// scaled by `scale` (0: singular, each reads a copy).
std::vector<uint8_t> instanced_glb(size_t indices, size_t nodes, float scale = 0.0f) {
  std::vector<uint8_t> bin(36);
  const float pos[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  std::memcpy(bin.data(), pos, sizeof pos);
  for (size_t i = 0; i < indices; ++i) bin.push_back(uint8_t(i % 3));
  nlohmann::json g = {
      {"asset", {{"version", "2.0"}}},
      {"scene", 0},
      {"meshes", {{{"primitives", {{{"attributes", {{"POSITION", 0}}}, {"indices", 1}}}}}}},
      {"accessors",
       {{{"bufferView", 0}, {"componentType", 5126}, {"count", 3}, {"type", "VEC3"}},
        {{"bufferView", 1}, {"componentType", 5121}, {"count", indices}, {"type", "SCALAR"}}}},
      {"bufferViews",
       {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 36}},
        {{"buffer", 0}, {"byteOffset", 36}, {"byteLength", indices}}}},
  };
  g["nodes"] = nlohmann::json::array();
  g["scenes"] = {{{"nodes", nlohmann::json::array()}}};
  for (size_t n = 0; n <= nodes; ++n) {
    g["nodes"].push_back({{"mesh", 0}});
    if (n > 0) g["nodes"][n]["scale"] = {scale, scale, scale};
    g["scenes"][0]["nodes"].push_back(n);
  }
  return test_glb::make_glb(g, bin);
}

size_t cost_per_instance(size_t indices) { return 3 * kVertexCost + indices * kIndexCost; }

std::string load_error(const std::vector<uint8_t>& bytes, const std::string& name) {
  try {
    sdf::load_gltf_from_memory(bytes.data(), bytes.size(), name, "");
  } catch (const sdf::SceneError& e) {
    return e.what();
  }
  return "";
}

// The number of instances whose geometry first exceeds the budget, for a file
// whose size does not depend on the node count much (nodes are ~20 bytes).
size_t first_over(size_t indices, size_t file_size) {
  return budget_for(file_size) / cost_per_instance(indices) + 1;
}

void expect_budget_error(const std::string& what, const std::string& name, size_t file_size) {
  EXPECT_EQ(what.rfind(name + ": ", 0), 0u) << what;
  EXPECT_NE(what.find("reads more geometry than its size allows"), std::string::npos) << what;
  const std::string budget = "over " + std::to_string(budget_for(file_size) / kMiB) + " MiB";
  EXPECT_NE(what.find(budget), std::string::npos) << "expected '" << budget << "' in: " << what;
  EXPECT_EQ(what.find('\n'), std::string::npos) << what;
}

// A 50 KB file: the 256 MiB floor applies. Singular copies 10% under it
// load (their triangles are degenerate and dropped: the identity node's
// remain), one copy over it is refused.
TEST(GeometryBudget, SmallFileCappedAtTheFloor) {
  const size_t indices = 40002;
  const size_t probe = instanced_glb(indices, 1).size();
  const size_t over = first_over(indices, probe);
  const std::vector<uint8_t> big = instanced_glb(indices, over + 1);
  ASSERT_LT(big.size() * 64, 256 * kMiB) << "the file should be small enough for the floor";
  expect_budget_error(load_error(big, "many_copies.glb"), "many_copies.glb", big.size());

  const size_t ok_nodes = over * 9 / 10;
  const std::vector<uint8_t> fits = instanced_glb(indices, ok_nodes);
  const sdf::Scene scene = sdf::load_gltf_from_memory(fits.data(), fits.size(), "fits.glb", "");
  EXPECT_EQ(scene.triangle_count(), indices / 3);
}

// Instances of one stored mesh cost the budget nothing: twice the copies
// that went over it load, as instances of the one mesh, every one drawn.
TEST(GeometryBudget, InstancesOfASharedMeshAreNotCopies) {
  const size_t indices = 40002;
  const size_t nodes = 2 * first_over(indices, instanced_glb(indices, 1).size());
  const std::vector<uint8_t> file = instanced_glb(indices, nodes, 2.0f);
  const sdf::Scene scene = sdf::load_gltf_from_memory(file.data(), file.size(), "many_instances.glb", "");
  ASSERT_EQ(scene.meshes.size(), 1u);
  EXPECT_EQ(scene.meshes[0].triangle_count(), indices / 3);
  EXPECT_EQ(scene.instances.size(), nodes + 1);
  EXPECT_EQ(scene.triangle_count(), (nodes + 1) * (indices / 3));
}

// A 5 MiB file: the budget is 64 x its size (320 MiB), above the floor. 300
// MiB of singular copies load; 64 x its size plus one copy is refused,
// naming the 64x figure.
TEST(GeometryBudget, LargeFileCappedAt64TimesItsSize) {
  const size_t indices = 5 * kMiB / 3 * 3;
  const size_t size = instanced_glb(indices, 1).size();
  ASSERT_GT(64 * size, 256 * kMiB);
  const size_t per = cost_per_instance(indices);
  const size_t ok_nodes = 300 * kMiB / per;  // above the floor, under 64x
  ASSERT_GT(ok_nodes * per, 256 * kMiB);
  const std::vector<uint8_t> fits = instanced_glb(indices, ok_nodes);
  ASSERT_LT(ok_nodes * per, budget_for(fits.size()));
  const sdf::Scene scene = sdf::load_gltf_from_memory(fits.data(), fits.size(), "fits.glb", "");
  EXPECT_EQ(scene.triangle_count(), indices / 3);

  const std::vector<uint8_t> big = instanced_glb(indices, first_over(indices, size) + 1);
  expect_budget_error(load_error(big, "large.glb"), "large.glb", big.size());
}

}  // namespace
