// Packing a host Scene into the flat arrays the backends read.
#pragma once
#include <string>
#include <vector>

#include "core/instance.h"
#include "core/material.h"
#include "core/primitive.h"
#include "core/texture_sample.h"
#include "scene/build_monitor.h"
#include "scene/scene.h"

namespace sdf {

struct PackOptions {
  float max_edge = 0.0f;       // > 0: split triangles with longer edges first
  bool smooth_shading = true;  // store vertex normals where the mesh has them
  // Polled per mesh and per chunk of triangles: pack_scene throws Cancelled
  // once it is set (null: not cancellable).
  const BuildMonitor* monitor = nullptr;
  // Also build the tables texture mode "hit" reads (materials, textures with
  // their mip levels, tangents): off for a centroid-only render.
  bool hit_textures = true;
  // Non-null: packed instead of the scene's own meshes and instances (a
  // session's, with some instances realized: scene/instances.h), so that the
  // scene's textures need no copy.
  const std::vector<Mesh>* meshes = nullptr;
  const std::vector<Instance>* instances = nullptr;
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
  // Texture mode "hit" (core/material.h, core/texture_sample.h; empty without
  // PackOptions::hit_textures): the scene's materials then the default one,
  // the textures they use with every mip level in one RGBA8 texel pool,
  // 4 uint32 of vertex tangents per prim (only when some material has a
  // normal map: 3 octahedral, then bit k: vertex k's bitangent sign is -1,
  // bit 3 + k: vertex k has no tangent),
  // mesh_has_uvs as uint32 (the kernel's object_uvs).
  std::vector<KernelMaterial> materials;
  std::vector<KernelTexture> textures;
  std::vector<uint32_t> texels;
  std::vector<uint32_t> tangents;
  std::vector<uint32_t> object_uvs;
  bool alpha_masked = false;  // some used material is alpha-masked
  uint32_t visibility_flags = 0;  // union of the prims' SDF_PRIM_HIDDEN_CAMERA | NO_SHADOW | HOLDOUT bits
  // Instances (scene.instances): the kernel's table (bvh_root unset) and,
  // per mesh, 1 where its prims are in object space and drawn only through
  // instances; both empty without instances.
  std::vector<KernelInstance> instances;
  std::vector<uint8_t> mesh_instanced;
  Bounds bounds;  // world space, instances included

  // The instanced mesh (object index) prim p belongs to, or -1 for the world's prims.
  int64_t instanced_mesh(uint32_t p) const {
    const uint32_t object = prim_object(prims[p]);
    return object < mesh_instanced.size() && mesh_instanced[object] != 0u ? int64_t(object) : -1;
  }
  size_t dropped_degenerate = 0;  // zero-area or non-finite triangles left out
  std::vector<std::string> warnings;  // e.g. material ids out of range (each kind once)
};

// Fetches base colour, roughness, metallic and emission from the material
// textures at each triangle's centroid UV (bilinear), in parallel.
PackedScene pack_scene(const Scene& scene, const PackOptions& options);

}  // namespace sdf
