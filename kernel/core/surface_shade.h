// The material at a hit (texture mode "hit"): the point of the base surface
// under the hit, its UV, the material's factors times its textures there
// (filtered by the ray cone, texture_sample.h), the tangent-space normal map
// and the alpha test. Every backend's integrator calls these; in centroid
// mode (KernelData::texture_mode 0) none is called and the prim's packed
// colours are used, as before textures at hits existed.
#pragma once
#include "kernel_data.h"
#include "material.h"
#include "scene_intersect.h"
#include "texture_sample.h"

// Barycentric weights of the base triangle's point under a hit.
struct BaseWeights {
  float w0, w1, w2;
};

// The base triangle's point a hit stands for, found by finish_hit (THE
// place that decides it; every attribute interpolated over the base
// triangle, UVs and tangents, goes through these weights):
//  - plain triangles (triangles mode, undisplaced prims): p is on the
//    triangle, whose closest point is p itself: the hit's barycentrics;
//  - marched (displaced) prims in world space: the closest point of the base
//    triangle;
//  - surface-space prisms: the base point the exact shell map maps p to.
SDF_DEVICE BaseWeights hit_base_weights(SurfaceHit hit) {
  BaseWeights w;
  w.w0 = hit.base_w.x;
  w.w1 = hit.base_w.y;
  w.w2 = hit.base_w.z;
  return w;
}

// The hit's material entry: the prim's, or the default (the table's last).
SDF_DEVICE const SDF_GLOBAL KernelMaterial& hit_material(const SDF_GLOBAL KernelData& kd, uint32_t prim) {
  int32_t id = kd.prim_materials != 0 ? kd.prim_materials[prim] : -1;
  uint32_t index = id >= 0 && uint32_t(id) + 1u < kd.material_count ? uint32_t(id) : kd.material_count - 1u;
  return kd.materials[index];
}

// Where the textures are read at a hit: the UV, the UV area per world area
// of the base triangle (for the footprint) and the cone's width there.
// textured false: the prim's mesh has no UVs, its textures are ignored (as
// centroid packing ignores them).
struct TexCoord {
  float u, v;
  float uv_per_area;
  float width;
  bool textured;
};

// instance: the hit's (SDF_NO_INSTANCE for world-space prims): the area is the world's.
SDF_DEVICE TexCoord hit_tex_coord(const SDF_GLOBAL KernelData& kd, uint32_t prim, uint32_t instance, BaseWeights w,
                                  float cone_width) {
  TexCoord tc;
  tc.u = 0.0f;
  tc.v = 0.0f;
  tc.uv_per_area = 0.0f;
  tc.width = cone_width;
  const SDF_GLOBAL PackedPrimitive& p = kd.prims[prim];
  tc.textured = kd.prim_uvs != 0 && kd.object_uvs != 0 && kd.object_uvs[prim_object(p)] != 0u;
  if (!tc.textured) return tc;
  const SDF_GLOBAL float* uv = kd.prim_uvs + 6u * prim;
  tc.u = uv[0] * w.w0 + uv[2] * w.w1 + uv[4] * w.w2;
  tc.v = uv[1] * w.w0 + uv[3] * w.w1 + uv[5] * w.w2;
  float du1 = uv[2] - uv[0], dv1 = uv[3] - uv[1], du2 = uv[4] - uv[0], dv2 = uv[5] - uv[1];
  float uv_area = fabsf(du1 * dv2 - du2 * dv1);
  float world_area = instance_area2(kd.instances, instance, prim_v1(p) - prim_v0(p), prim_v2(p) - prim_v0(p));
  tc.uv_per_area = world_area > 0.0f ? uv_area / world_area : 0.0f;
  return tc;
}

SDF_DEVICE float4 hit_texture(const SDF_GLOBAL KernelData& kd, int32_t index, TexCoord tc) {
  if (!tc.textured) return make_f4(1.0f, 1.0f, 1.0f, 1.0f);
  return tex_lookup(kd.textures, kd.texture_count, kd.texels, index, tc.u, tc.v, tc.width, tc.uv_per_area);
}

// Whether a hit is a hole of an alpha-masked material (glTF MASK: alpha =
// baseColorFactor.a * texture alpha below the cutoff): rays pass through it.
SDF_DEVICE bool hit_alpha_culled(const SDF_GLOBAL KernelData& kd, SurfaceHit hit, Ray ray) {
  if (kd.alpha_masked == 0u || kd.texture_mode != SDF_TEXTURE_MODE_HIT || kd.material_count == 0u ||
      hit.prim >= kd.prim_count || !(hit.t >= 0.0f && hit.t <= SDF_FLT_MAX))
    return false;
  const SDF_GLOBAL KernelMaterial& m = hit_material(kd, hit.prim);
  if (m.alpha_mode != SDF_ALPHA_MASK) return false;
  TexCoord tc = hit_tex_coord(kd, hit.prim, hit.instance, hit_base_weights(hit), ray.cone_width + ray.cone_spread * hit.t);
  float alpha = m.base_color[3] * hit_texture(kd, m.base_color_texture, tc).w;
  return alpha < m.alpha_cutoff;
}

// What the BSDF and the passes read at a hit.
struct HitShading {
  float3 base_color;
  float roughness, metallic;
  float3 emission;
  float3 ns;  // the shading normal, normal-mapped where the material has a map
};

// Tangent-space normal map (glTF: tangent xyz, bitangent = cross(n, t) * w)
// applied to the unit shading normal ns. The frame's normal is ns turned to
// the outward side (the interpolated vertex normal's, else the face's, the
// side the tangents were made for) and the result is turned back.
// Under an instance the frame's object-space vectors go to world space
// (tangents as vectors, the outward normal as a normal).
SDF_DEVICE float3 apply_normal_map(const SDF_GLOBAL KernelData& kd, uint32_t prim, uint32_t instance, BaseWeights w,
                                   float3 ns, float4 texel, float scale) {
  if (kd.prim_tangents == 0) return ns;
  const SDF_GLOBAL PackedPrimitive& p = kd.prims[prim];
  float3 outward = prim_has_normals(p) ? decode_octahedral(p.n0) * w.w0 + decode_octahedral(p.n1) * w.w1 +
                                             decode_octahedral(p.n2) * w.w2
                                       : prim_face_normal(p);
  bool instanced = instance != SDF_NO_INSTANCE && instance < kd.instance_count;
  if (instanced) outward = xform_normal(kd.instances[instance].to_object, outward);
  bool flip = dot(ns, outward) < 0.0f;
  float3 n = flip ? -ns : ns;
  const SDF_GLOBAL uint32_t* tw = kd.prim_tangents + 4u * prim;
  // Vertices without a tangent (bit 3 + k: degenerate UVs around them) are left out.
  uint32_t bits = tw[3];
  float3 t = make_f3(0.0f);
  if ((bits & 8u) == 0u) t += decode_octahedral(tw[0]) * w.w0;
  if ((bits & 16u) == 0u) t += decode_octahedral(tw[1]) * w.w1;
  if ((bits & 32u) == 0u) t += decode_octahedral(tw[2]) * w.w2;
  if (instanced) t = xform_vector(kd.instances[instance].to_world, t);
  // The bitangent sign of the vertex that weighs most (signs differ only on
  // triangles straddling a mirrored UV seam).
  uint32_t k = w.w0 >= w.w1 && w.w0 >= w.w2 ? 0u : (w.w1 >= w.w2 ? 1u : 2u);
  float sign = ((bits >> k) & 1u) != 0u ? -1.0f : 1.0f;
  if (instanced && kd.instances[instance].mirrored != 0u) sign = -sign;  // cross(n, t) turns over in a mirror
  t = t - n * dot(n, t);
  if (!(dot(t, t) > 1e-12f)) return ns;  // no usable tangent (degenerate UVs): unmapped
  t = normalize(t);
  float3 b = cross(n, t) * sign;
  float x = (texel.x * 2.0f - 1.0f) * scale, y = (texel.y * 2.0f - 1.0f) * scale, z = texel.z * 2.0f - 1.0f;
  float3 m = t * x + b * y + n * z;
  if (!(dot(m, m) > 1e-12f)) return ns;
  m = normalize(m);
  return flip ? -m : m;
}

// The material's emission times its emissive texture at tc.
SDF_DEVICE float3 material_emission(const SDF_GLOBAL KernelData& kd, const SDF_GLOBAL KernelMaterial& m, TexCoord tc) {
  float4 em = hit_texture(kd, m.emissive_texture, tc);
  return make_f3(m.emission[0] * em.x, m.emission[1] * em.y, m.emission[2] * em.z);
}

// An emissive prim's radiance at the point of weights w (a light sample on
// it). The flat triangle is the emitter (displaced ones are never
// light-sampled), so w is the point's own.
SDF_DEVICE float3 emission_at(const SDF_GLOBAL KernelData& kd, uint32_t prim, BaseWeights w, float cone_width) {
  return material_emission(kd, hit_material(kd, prim), hit_tex_coord(kd, prim, SDF_NO_INSTANCE, w, cone_width));
}

// The material at a hit: factors times textures at the base point's UV for
// a footprint of cone_width (the ray cone's width at the hit), and ns with
// the normal map applied.
SDF_DEVICE HitShading shade_hit(const SDF_GLOBAL KernelData& kd, SurfaceHit hit, float cone_width, float3 ns) {
  const SDF_GLOBAL KernelMaterial& m = hit_material(kd, hit.prim);
  BaseWeights w = hit_base_weights(hit);
  TexCoord tc = hit_tex_coord(kd, hit.prim, hit.instance, w, cone_width);
  HitShading s;
  float4 bc = hit_texture(kd, m.base_color_texture, tc);
  s.base_color = make_f3(m.base_color[0] * bc.x, m.base_color[1] * bc.y, m.base_color[2] * bc.z);
  float4 mr = hit_texture(kd, m.metallic_roughness_texture, tc);
  s.roughness = saturate(m.roughness * mr.y);
  s.metallic = saturate(m.metallic * mr.z);
  s.emission = material_emission(kd, m, tc);
  s.ns = ns;
  if (tc.textured && m.normal_texture >= 0 && uint32_t(m.normal_texture) < kd.texture_count)
    s.ns = apply_normal_map(kd, hit.prim, hit.instance, w, ns, hit_texture(kd, m.normal_texture, tc), m.normal_scale);
  return s;
}
