// Everything the integrator reads about a scene, as plain pointers and
// counts. One layout for every backend: the host fills it (on the CPU,
// kernel_data_builder.cpp points it into a KernelDataStorage); a GPU backend
// copies the arrays to device memory and rewrites the pointers.
//
// Nothing here owns memory, so a KernelData is cheap to copy and pass to
// kernels by value or by reference; it must not outlive the arrays.
#pragma once
#include "bvh.h"
#include "camera.h"
#include "film.h"
#include "instance.h"
#include "lights.h"
#include "material.h"
#include "primitive.h"
#include "primitive_intersect.h"
#include "shell_piece.h"
#include "surface_prism.h"
#include "texture_sample.h"

struct KernelData {
  // Geometry: the packed primitives the tracer's hits index (SurfaceHit::prim).
  const SDF_GLOBAL PackedPrimitive* prims;
  uint32_t prim_count;
  // The fast path's shell pieces (shell_piece.h), the half-spaces beyond
  // their inline planes, and the noise octaves' constants (one table).
  const SDF_GLOBAL ShellPiece* pieces;
  uint32_t piece_count;
  const SDF_GLOBAL float4* piece_planes;
  const SDF_GLOBAL OctaveTable* octaves;
  // The portable BVH (bvh.h): nodes and leaf items; empty (count 0) on the
  // Embree device, which builds its own.
  const SDF_GLOBAL BvhNode* bvh_nodes;
  uint32_t bvh_node_count;
  const SDF_GLOBAL uint32_t* bvh_items;
  uint32_t bvh_item_count;
  // How items are intersected: distance estimator, strategy, displacement
  // and the marcher's tolerances.
  IntersectParams intersect;
  // 1: prims flagged SDF_PRIM_DISPLACED are marched (sdf mode); 0: every
  // prim is its plain triangle (triangles mode, the 1.0x reference).
  uint32_t march_displaced;

  // Analytic lights: point, spot, sun, area (lights.h).
  const SDF_GLOBAL KernelLight* lights;
  uint32_t light_count;

  // Emissive prims that NEE samples, with their power CDF.
  KernelEmitters emitters;

  // Background radiance for rays that escape, and its importance sampling.
  KernelEnvironment env;

  KernelCamera camera;
  KernelFilm film;

  // Per prim: the host's object and material pass indices (2 int32 per prim,
  // object first) for the index passes; null: 0 for every prim.
  const SDF_GLOBAL int32_t* pass_indices;
  // The union of every prim's visibility flags (SDF_PRIM_HIDDEN_CAMERA |
  // NO_SHADOW | HOLDOUT): 0 lets the integrator skip the checks.
  uint32_t visibility_flags;

  int32_t bounces;        // max path segments after the primary hit (0: emission and background only)
  int32_t width, height;  // image size in pixels (the camera's aspect follows it)
  uint32_t seed;          // decorrelates renders: the RNG hashes it with pixel and sample
  float scene_scale;      // bounding-box diagonal of the scene (world units), > 0: the scale for epsilons
  float ray_offset_scale; // > 0: multiplies the spawn offset of secondary and shadow rays (<= 0: 1)

  // Materials at hits (material.h, texture_sample.h, surface_shade.h).
  // SDF_TEXTURE_MODE_CENTROID (0, a zero-initialised KernelData) reads none
  // of the arrays below: the prims' packed colours, as before.
  uint32_t texture_mode;
  // Per prim: UVs (6 floats u0 v0 u1 v1 u2 v2, glTF convention; null when no
  // mesh has UVs), material (-1: the default), and 4 uint32 of vertex
  // tangents (3 octahedral units, then bit k set: vertex k's bitangent sign
  // is -1, bit 3 + k: vertex k has none; null when no material has a normal map).
  const SDF_GLOBAL float* prim_uvs;
  const SDF_GLOBAL int32_t* prim_materials;
  const SDF_GLOBAL uint32_t* prim_tangents;
  // Per object (prim_object): 1 where its mesh has UVs (else its textures are ignored).
  const SDF_GLOBAL uint32_t* object_uvs;
  // The scene's materials then the default one (material_count >= 1 when
  // texture_mode is hit), the textures they name and every texel of every
  // mip level (RGBA8).
  const SDF_GLOBAL KernelMaterial* materials;
  const SDF_GLOBAL KernelTexture* textures;
  const SDF_GLOBAL uint32_t* texels;
  uint32_t material_count;
  uint32_t texture_count;
  uint32_t alpha_masked;  // 1: some material is SDF_ALPHA_MASK: hits are alpha-tested
  uint32_t texel_count;   // of texels (for a backend's copy)
  uint32_t object_count;  // of object_uvs

  // Surface-space displacement's prisms and height maps (surface_prism.h);
  // empty in world space. The procedural operator is intersect.disp.
  KernelSurface surface;

  // Instances (instance.h): hits report one in SurfaceHit::instance; the
  // portable BVH's instance items index here. Empty without instances.
  const SDF_GLOBAL KernelInstance* instances;
  uint32_t instance_count;
};

// The packed prim a BVH item (bvh.h) belongs to; not for instance items.
SDF_DEVICE uint32_t bvh_item_prim(const SDF_GLOBAL KernelData& kd, uint32_t item) {
  uint32_t index = bvh_item_index(item), kind = bvh_item_kind(item);
  if (kind == SDF_BVH_ITEM_PIECE) return kd.pieces[index].owner;
  return kind == SDF_BVH_ITEM_SURFACE ? kd.surface.prisms[index].prim : index;
}

// Light selection for next-event estimation: one choice, uniform over the
// analytic lights, then "the emissive prims" as one light if there are any,
// then the environment map if it is sampled. Uniform is crude (a dim fill
// light gets as many shadow rays as the sun) but needs no power estimate for
// lights whose power depends on the scene's extent (sun, environment); the
// emissive prims among themselves are chosen by power.
SDF_DEVICE uint32_t nee_source_count(const SDF_GLOBAL KernelData& kd) {
  return kd.light_count + (kd.emitters.count > 0u && kd.emitters.total_weight > 0.0f ? 1u : 0u) +
         (kd.env.sampled != 0 ? 1u : 0u);
}

// Probability that NEE picks any one given source (the same for all).
SDF_DEVICE float nee_select_probability(const SDF_GLOBAL KernelData& kd) {
  uint32_t n = nee_source_count(kd);
  return n > 0u ? 1.0f / float(n) : 0.0f;
}
