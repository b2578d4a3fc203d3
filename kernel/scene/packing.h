// Packing a host Scene into the flat arrays the backends read.
#pragma once
#include <string>
#include <vector>

#include "core/primitive.h"
#include "scene/build_monitor.h"
#include "scene/scene.h"

namespace sdf {

struct PackOptions {
  float max_edge = 0.0f;       // > 0: split triangles with longer edges first
  bool smooth_shading = true;  // store vertex normals where the mesh has them
  // Polled per mesh and per chunk of triangles: pack_scene throws Cancelled
  // once it is set (null: not cancellable).
  const BuildMonitor* monitor = nullptr;
};

struct PackedScene {
  std::vector<PackedPrimitive> prims;
  std::vector<uint32_t> emissive_prims;  // indices of prims with non-zero emission
  // Per prim (object, material) pass indices, 2 per prim; empty when every
  // mesh and material has pass index 0.
  std::vector<int32_t> pass_indices;
  // Per prim, the side arrays that hits read beside the 64-byte prim:
  //   uvs           6 floats (u0 v0 u1 v1 u2 v2, glTF convention); empty when
  //                 no mesh has UVs, zeros for the prims of meshes without
  //   material_ids  the scene material index, -1 for the default material
  std::vector<float> uvs;
  std::vector<int32_t> material_ids;
  // Per mesh (PackedPrimitive's object index): whether it has UVs.
  std::vector<uint8_t> mesh_has_uvs;
  uint32_t visibility_flags = 0;  // union of the prims' SDF_PRIM_HIDDEN_CAMERA | NO_SHADOW | HOLDOUT bits
  Bounds bounds;
  size_t dropped_degenerate = 0;  // zero-area or non-finite triangles left out
  std::vector<std::string> warnings;  // e.g. material ids out of range (each kind once)
};

// Fetches base colour, roughness, metallic and emission from the material
// textures at each triangle's centroid UV (bilinear), in parallel.
PackedScene pack_scene(const Scene& scene, const PackOptions& options);

}  // namespace sdf
