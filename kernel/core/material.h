// A material as the kernel reads it at a hit (texture mode "hit"): the glTF
// metallic-roughness factors and the indices of their textures in
// KernelData::textures. One table entry per scene material; the default
// material (prims with material id -1) is the scene's default factors with
// no textures, written by the host as the table's last entry.
#pragma once
#include "math.h"

#define SDF_ALPHA_OPAQUE 0u
#define SDF_ALPHA_MASK 1u  // glTF alphaMode MASK: a hit whose alpha is below alpha_cutoff is no hit

// Texture modes (KernelData::texture_mode).
#define SDF_TEXTURE_MODE_CENTROID 0u  // the prim's own colours, fetched at its centroid UV when packed
#define SDF_TEXTURE_MODE_HIT 1u       // the material's textures at the hit's UV, filtered by the ray cone

struct KernelMaterial {
  float base_color[4];  // linear RGB factor and the alpha factor (glTF baseColorFactor)
  float emission[3];    // linear radiance factor (emissiveFactor * strength)
  float roughness, metallic;
  float normal_scale;   // glTF normalTexture.scale: multiplies the map's x and y
  float alpha_cutoff;   // SDF_ALPHA_MASK only
  uint32_t alpha_mode;  // SDF_ALPHA_*
  // Indices into KernelData::textures, -1: none. Base colour and emission
  // are sRGB textures, metallic-roughness (G roughness, B metallic) and the
  // tangent-space normal map linear.
  int32_t base_color_texture, metallic_roughness_texture, emissive_texture, normal_texture;
};
