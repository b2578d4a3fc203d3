// Packing: host meshes and materials into one PackedPrimitive per triangle.
// Material textures are read here, once per triangle at its centroid UV, so
// the backends never touch a texture (the design's "fetched at load time").
#include "scene/packing.h"

#include "scene/instances.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <cmath>
#include <map>
#include <stdexcept>

#include "scene/mesh_ops.h"
#include "scene/tangents.h"
#include "scene/texture.h"
#include "scene/texture_pool.h"

namespace sdf {

namespace {

// A material with its texture indices resolved to pointers (null: none).
struct ResolvedMaterial {
  Material m;
  const Texture* base_color = nullptr;
  const Texture* metallic_roughness = nullptr;
  const Texture* emissive = nullptr;
};

// One mesh ready to pack: refined if requested, with the list of triangles
// that survive validation and where its primitives start.
struct MeshJob {
  const Mesh* mesh = nullptr;
  Mesh refined;  // used when max_edge > 0
  std::vector<uint32_t> triangles;
  size_t first_prim = 0;
  uint32_t object = 0;
};

bool finite3(float3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// Vertex normal, or the face normal where the stored one is unusable.
float3 usable_normal(float3 n, float3 face) { return finite3(n) && dot(n, n) > 1e-12f ? normalize(n) : face; }

void store(float* dst, float3 p) {
  dst[0] = p.x;
  dst[1] = p.y;
  dst[2] = p.z;
}

float3 rgb(float4 c) { return make_f3(c.x, c.y, c.z); }

KernelMaterial kernel_material(const Material& m) {
  KernelMaterial k{};
  k.base_color[0] = m.base_color.x, k.base_color[1] = m.base_color.y, k.base_color[2] = m.base_color.z;
  k.base_color[3] = m.alpha;
  k.emission[0] = m.emission.x, k.emission[1] = m.emission.y, k.emission[2] = m.emission.z;
  k.roughness = m.roughness;
  k.metallic = m.metallic;
  k.normal_scale = m.normal_scale;
  k.alpha_cutoff = m.alpha_cutoff;
  k.alpha_mode = m.alpha_mask ? SDF_ALPHA_MASK : SDF_ALPHA_OPAQUE;
  k.base_color_texture = k.metallic_roughness_texture = k.emissive_texture = k.normal_texture = -1;
  return k;
}

// The tables texture mode "hit" reads: one KernelMaterial per scene
// material then the default, and the textures they use (each scene texture
// once per colour space) with their mip levels.
void build_hit_tables(const Scene& scene, PackedScene& out) {
  std::map<std::pair<int, bool>, int32_t> made;  // (scene texture, sRGB) -> kernel texture
  auto kernel_texture = [&](int index, bool srgb, const Material& m, const char* role) -> int32_t {
    if (index < 0 || size_t(index) >= scene.textures.size()) return -1;  // warned about by the caller
    auto key = std::make_pair(index, srgb);
    if (auto it = made.find(key); it != made.end()) return it->second;
    const Texture& tex = scene.textures[size_t(index)];
    int32_t result = -1;
    if (tex.width > 0 && tex.height > 0 && tex.channels > 0 &&
        tex.pixels.size() >= size_t(tex.width) * size_t(tex.height) * size_t(tex.channels)) {
      out.textures.push_back(append_texture_levels(tex, srgb, out.texels));
      result = int32_t(out.textures.size()) - 1;
    } else {
      out.warnings.push_back("material " + m.name + ": " + role + " texture " + tex.name +
                             " has no pixels: ignored");
    }
    made[key] = result;
    return result;
  };
  for (const Material& m : scene.materials) {
    KernelMaterial k = kernel_material(m);
    k.base_color_texture = kernel_texture(m.base_color_texture, true, m, "base colour");
    k.metallic_roughness_texture = kernel_texture(m.metallic_roughness_texture, false, m, "metallic-roughness");
    k.emissive_texture = kernel_texture(m.emissive_texture, true, m, "emissive");
    k.normal_texture = kernel_texture(m.normal_texture, false, m, "normal");
    out.materials.push_back(k);
  }
  out.materials.push_back(kernel_material(Material{}));  // prims with material id -1
}

bool material_has_textures(const Material& m) {
  return m.base_color_texture >= 0 || m.metallic_roughness_texture >= 0 || m.emissive_texture >= 0 ||
         m.normal_texture >= 0;
}

uint32_t visibility_flags(const Mesh& m) {
  return (m.visible_camera ? 0u : SDF_PRIM_HIDDEN_CAMERA) | (m.visible_shadow ? 0u : SDF_PRIM_NO_SHADOW) |
         (m.holdout ? SDF_PRIM_HOLDOUT : 0u);
}

}  // namespace

PackedScene pack_scene(const Scene& scene, const PackOptions& options) {
  const std::vector<Mesh>& meshes = options.meshes ? *options.meshes : scene.meshes;
  const std::vector<Instance>& instances = options.instances ? *options.instances : scene.instances;
  PackedScene out;
  std::atomic<bool> bad_texture{false}, bad_material{false};

  auto resolve_texture = [&](int index) -> const Texture* {
    if (index < 0) return nullptr;
    if (size_t(index) >= scene.textures.size()) {
      bad_texture = true;
      return nullptr;
    }
    return &scene.textures[size_t(index)];
  };
  std::vector<ResolvedMaterial> materials;
  for (const Material& m : scene.materials) {
    ResolvedMaterial r;
    r.m = m;
    r.base_color = resolve_texture(m.base_color_texture);
    r.metallic_roughness = resolve_texture(m.metallic_roughness_texture);
    r.emissive = resolve_texture(m.emissive_texture);
    materials.push_back(r);
  }
  const ResolvedMaterial fallback;  // the default Material, untextured

  // Serial set-up: refinement, validation and prim offsets per mesh.
  std::vector<MeshJob> jobs(meshes.size());
  size_t total = 0;
  for (size_t i = 0; i < meshes.size(); ++i) {
    throw_if_cancelled(options.monitor);
    MeshJob& job = jobs[i];
    job.mesh = &meshes[i];
    if (options.max_edge > 0.0f) {
      job.refined = split_long_edges(meshes[i], options.max_edge);
      job.mesh = &job.refined;
    }
    const size_t n = job.mesh->triangle_count();
    job.triangles.reserve(n);
    for (size_t t = 0; t < n; ++t) {
      if ((t & 0xffff) == 0) throw_if_cancelled(options.monitor);  // ~1 ms of validation
      if (triangle_is_valid(*job.mesh, t)) job.triangles.push_back(uint32_t(t));
    }
    out.dropped_degenerate += n - job.triangles.size();
    job.first_prim = total;
    job.object = uint32_t(i) & 0xffffffu;  // 24 bits above the flag byte
    total += job.triangles.size();
  }
  if (meshes.size() > 0x1000000u)
    out.warnings.push_back("more than 2^24 meshes: object indices wrap around");
  out.prims.resize(total);
  if (!instances.empty()) {
    out.mesh_instanced = instanced_meshes(meshes, instances);  // checks the table
    for (const Instance& inst : instances) out.instances.push_back(make_kernel_instance(inst));
  }
  out.material_ids.assign(total, -1);
  out.mesh_has_uvs.resize(jobs.size());
  bool any_uvs = false;
  for (size_t i = 0; i < jobs.size(); ++i) {
    out.mesh_has_uvs[i] = jobs[i].mesh->uvs.size() == jobs[i].mesh->positions.size() ? 1 : 0;
    any_uvs = any_uvs || (out.mesh_has_uvs[i] && !jobs[i].triangles.empty());
  }
  if (any_uvs) out.uvs.assign(total * 6, 0.0f);
  bool normal_maps = false;
  if (options.hit_textures) {
    build_hit_tables(scene, out);
    for (const KernelMaterial& k : out.materials) normal_maps = normal_maps || k.normal_texture >= 0;
    for (const KernelMaterial& k : out.materials) out.alpha_masked = out.alpha_masked || k.alpha_mode == SDF_ALPHA_MASK;
    out.object_uvs.assign(out.mesh_has_uvs.begin(), out.mesh_has_uvs.end());
    if (normal_maps && any_uvs) out.tangents.assign(total * 4, 0u);
  }
  bool any_pass_index = false;
  for (const Mesh& m : meshes) any_pass_index = any_pass_index || m.pass_index != 0;
  for (const Material& m : scene.materials) any_pass_index = any_pass_index || m.pass_index != 0;
  if (any_pass_index) out.pass_indices.assign(total * 2, 0);

  for (const MeshJob& job : jobs) {
    const Mesh& mesh = *job.mesh;
    const bool has_normals = options.smooth_shading && mesh.normals.size() == mesh.positions.size();
    const bool has_uvs = mesh.uvs.size() == mesh.positions.size();
    const bool has_ids = !mesh.material_ids.empty();
    if (has_ids && mesh.material_ids.size() != mesh.triangle_count()) bad_material = true;
    const uint32_t base_flags = (job.object << 8) | (mesh.displaced ? SDF_PRIM_DISPLACED : 0u) |
                                (has_normals ? SDF_PRIM_HAS_NORMALS : 0u) | visibility_flags(mesh);
    out.visibility_flags |= visibility_flags(mesh);
    // Vertex tangents for the normal maps (only meshes with UVs can have them).
    std::vector<uint32_t> tangent_codes;
    std::vector<uint8_t> tangent_signs;
    if (!out.tangents.empty() && has_uvs) {
      const std::vector<float4> tangents = mesh_vertex_tangents(mesh);
      tangent_codes.resize(tangents.size());
      tangent_signs.resize(tangents.size());
      for (size_t v = 0; v < tangents.size(); ++v) {
        const float4 t = tangents[v];
        const float3 d = make_f3(t.x, t.y, t.z);
        // No tangent (degenerate UVs): flagged (bit 3 + k), the kernel leaves it out.
        const bool usable = dot(d, d) > 0.0f;
        tangent_codes[v] = usable ? encode_octahedral(d) : 0u;
        tangent_signs[v] = uint8_t((t.w < 0.0f ? 1 : 0) | (usable ? 0 : 8));
      }
    }
    if (!has_uvs && options.hit_textures) {
      // Textures need UVs: say which material of which mesh loses them.
      std::vector<char> named(scene.materials.size(), 0);
      for (size_t t = 0; t < mesh.triangle_count(); ++t) {
        const long id = has_ids ? (t < mesh.material_ids.size() ? long(mesh.material_ids[t]) : -1L) : 0L;
        if (id < 0 || size_t(id) >= scene.materials.size() || named[size_t(id)]) continue;
        named[size_t(id)] = 1;
        const Material& m = scene.materials[size_t(id)];
        if (material_has_textures(m))
          out.warnings.push_back("mesh " + mesh.name + ": material " + m.name + " has " +
                                 (m.normal_texture >= 0 ? "a normal map and other textures" : "textures") +
                                 " but the mesh has no UVs (TEXCOORD_0): the textures are ignored");
      }
    }

    tbb::parallel_for(
        tbb::blocked_range<size_t>(0, job.triangles.size(), 1024),
        [&](const tbb::blocked_range<size_t>& range) {
          if (build_cancelled(options.monitor)) return;  // thrown after the loop
          for (size_t k = range.begin(); k != range.end(); ++k) {
            const size_t t = job.triangles[k];
            const uint32_t i0 = mesh.indices[3 * t], i1 = mesh.indices[3 * t + 1],
                           i2 = mesh.indices[3 * t + 2];
            const float3 p0 = mesh.positions[i0], p1 = mesh.positions[i1], p2 = mesh.positions[i2];
            PackedPrimitive& prim = out.prims[job.first_prim + k];
            store(prim.v0, p0);
            store(prim.v1, p1);
            store(prim.v2, p2);
            // The face normal is stored even without vertex normals: a backend can
            // then read n0 without checking the flag.
            const float3 face = normalize(cross(p1 - p0, p2 - p0));
            if (has_normals) {
              prim.n0 = encode_octahedral(usable_normal(mesh.normals[i0], face));
              prim.n1 = encode_octahedral(usable_normal(mesh.normals[i1], face));
              prim.n2 = encode_octahedral(usable_normal(mesh.normals[i2], face));
            } else {
              prim.n0 = prim.n1 = prim.n2 = encode_octahedral(face);
            }

            // Material: an empty material list means one default material.
            const size_t pi = job.first_prim + k;
            const ResolvedMaterial* mat = &fallback;
            const long id = has_ids ? (t < mesh.material_ids.size() ? long(mesh.material_ids[t]) : -1L) : 0L;
            if (id >= 0 && size_t(id) < materials.size()) {
              mat = &materials[size_t(id)];
              out.material_ids[pi] = int32_t(id);
            } else if (!(materials.empty() && id == 0)) {
              bad_material = true;
            }

            float3 base = mat->m.base_color, emission = mat->m.emission;
            float roughness = mat->m.roughness, metallic = mat->m.metallic;
            if (has_uvs) {
              // Textures without UVs are ignored: there is nothing to look up.
              const float2 a = mesh.uvs[i0], b = mesh.uvs[i1], c = mesh.uvs[i2];
              float* uv = &out.uvs[6 * pi];
              uv[0] = a.x, uv[1] = a.y, uv[2] = b.x, uv[3] = b.y, uv[4] = c.x, uv[5] = c.y;
              if (!tangent_codes.empty()) {
                uint32_t* tw = &out.tangents[4 * pi];
                tw[0] = tangent_codes[i0], tw[1] = tangent_codes[i1], tw[2] = tangent_codes[i2];
                tw[3] = uint32_t(tangent_signs[i0]) | (uint32_t(tangent_signs[i1]) << 1) |
                        (uint32_t(tangent_signs[i2]) << 2);  // sign bits 0..2, missing bits 3..5
              }
              const float u = (a.x + b.x + c.x) * (1.0f / 3.0f), v = (a.y + b.y + c.y) * (1.0f / 3.0f);
              if (mat->base_color) base = base * rgb(texture_sample_bilinear(*mat->base_color, u, v));
              if (mat->metallic_roughness) {
                const float4 mr = texture_sample_bilinear(*mat->metallic_roughness, u, v);
                roughness *= mr.y;  // glTF: G = roughness, B = metallic
                metallic *= mr.z;
              }
              if (mat->emissive) emission = emission * rgb(texture_sample_bilinear(*mat->emissive, u, v));
            }
            prim.base_color = encode_color_srgb8(base);
            prim.rough_metal = float_to_unorm16(roughness) | (float_to_unorm16(metallic) << 16);
            prim.emission = encode_rgb9e5(emission);
            prim.flags = base_flags;
            if (!out.pass_indices.empty()) {
              out.pass_indices[2 * pi] = mesh.pass_index;
              out.pass_indices[2 * pi + 1] = mat->m.pass_index;
            }
          }
        });
    throw_if_cancelled(options.monitor);
  }

  // Bounds in world space: an instanced mesh's prims (object space) count
  // once per instance, moved there. Its emissive prims are not NEE-sampled
  // (the session realizes emissive meshes' instances: none should remain).
  std::vector<Bounds> object_bounds(out.mesh_instanced.size());
  for (size_t i = 0; i < out.prims.size(); ++i) {
    const PackedPrimitive& p = out.prims[i];
    const int64_t mesh = out.instanced_mesh(uint32_t(i));
    const bool instanced = mesh >= 0;
    Bounds& b = instanced ? object_bounds[size_t(mesh)] : out.bounds;
    if (p.emission != 0u && !instanced) out.emissive_prims.push_back(uint32_t(i));
    b.grow(prim_v0(p));
    b.grow(prim_v1(p));
    b.grow(prim_v2(p));
  }
  for (const KernelInstance& inst : out.instances) {
    const Bounds w = transformed_bounds(object_bounds[inst.mesh], inst.to_world);
    if (w.empty()) continue;
    out.bounds.grow(w.lo);
    out.bounds.grow(w.hi);
  }
  if (bad_material)
    out.warnings.push_back("some triangles have material ids out of range: they use the default material");
  if (bad_texture)
    out.warnings.push_back("some materials name textures that do not exist: those are ignored");
  if (out.dropped_degenerate > 0)
    out.warnings.push_back(std::to_string(out.dropped_degenerate) +
                           " degenerate or non-finite triangles dropped");
  return out;
}

}  // namespace sdf
