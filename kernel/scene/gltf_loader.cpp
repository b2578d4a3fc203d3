// glTF 2.0 loader. tinygltf parses the file (gltf_loader_io.cpp vets the bytes,
// the external files and the images it sees); this file walks the node
// hierarchy, reads accessors through gltf_accessor.h (validated against their
// buffers before reading: files are untrusted input) and flattens meshes to
// world space.
// tinygltf comes from Debian's shared library: TINYGLTF_IMPLEMENTATION must not
// be defined here (see the platform notes).
#include "scene/gltf_loader.h"

#include <tiny_gltf.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include "scene/gltf_accessor.h"
#include "scene/gltf_loader_io.h"
#include "scene/instances.h"
#include "scene/mesh_ops.h"
#include "scene/texture.h"

namespace sdf {

namespace {

// Column-major 4x4, the glTF convention (m[column * 4 + row]); double so deep
// hierarchies do not accumulate float error.
using Mat4 = std::array<double, 16>;

Mat4 identity() { return {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}; }

Mat4 mul(const Mat4& a, const Mat4& b) {
  Mat4 r{};
  for (int c = 0; c < 4; ++c)
    for (int i = 0; i < 4; ++i)
      for (int k = 0; k < 4; ++k) r[c * 4 + i] += a[k * 4 + i] * b[c * 4 + k];
  return r;
}

// Local transform: the matrix if given, else T * R * S.
Mat4 local_transform(const tinygltf::Node& node) {
  if (node.matrix.size() == 16) {
    Mat4 m;
    std::copy(node.matrix.begin(), node.matrix.end(), m.begin());
    return m;
  }
  Mat4 m = identity();
  if (node.rotation.size() == 4) {
    double x = node.rotation[0], y = node.rotation[1], z = node.rotation[2], w = node.rotation[3];
    const double n = std::sqrt(x * x + y * y + z * z + w * w);
    if (n > 0) x /= n, y /= n, z /= n, w /= n;
    // clang-format off
    m = {1 - 2 * (y * y + z * z), 2 * (x * y + z * w),     2 * (x * z - y * w),     0,   // column 0
         2 * (x * y - z * w),     1 - 2 * (x * x + z * z), 2 * (y * z + x * w),     0,   // column 1
         2 * (x * z + y * w),     2 * (y * z - x * w),     1 - 2 * (x * x + y * y), 0,   // column 2
         0,                       0,                       0,                       1};  // column 3
    // clang-format on
  }
  if (node.scale.size() == 3)
    for (int c = 0; c < 3; ++c)
      for (int r = 0; r < 3; ++r) m[c * 4 + r] *= node.scale[size_t(c)];
  if (node.translation.size() == 3)
    for (int r = 0; r < 3; ++r) m[12 + r] = node.translation[size_t(r)];
  return m;
}

float3 xform_point(const Mat4& m, float3 p) {
  return make_f3(float(m[0] * p.x + m[4] * p.y + m[8] * p.z + m[12]),
                 float(m[1] * p.x + m[5] * p.y + m[9] * p.z + m[13]),
                 float(m[2] * p.x + m[6] * p.y + m[10] * p.z + m[14]));
}
float3 xform_dir(const Mat4& m, float3 d) {
  return make_f3(float(m[0] * d.x + m[4] * d.y + m[8] * d.z), float(m[1] * d.x + m[5] * d.y + m[9] * d.z),
                 float(m[2] * d.x + m[6] * d.y + m[10] * d.z));
}
double det3(const Mat4& m) {
  return m[0] * (m[5] * m[10] - m[9] * m[6]) - m[4] * (m[1] * m[10] - m[9] * m[2]) +
         m[8] * (m[1] * m[6] - m[5] * m[2]);
}
// Inverse transpose of the upper 3x3, up to a positive factor: the cofactor
// matrix times sign(det). Normals are renormalised after, so the factor does not
// matter, and a near-singular scale does not blow up.
Mat4 normal_matrix(const Mat4& m) {
  auto a = [&](int r, int c) { return m[c * 4 + r]; };
  Mat4 n{};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      const int r1 = (r + 1) % 3, r2 = (r + 2) % 3, c1 = (c + 1) % 3, c2 = (c + 2) % 3;
      n[c * 4 + r] = a(r1, c1) * a(r2, c2) - a(r1, c2) * a(r2, c1);  // cofactor (r, c)
    }
  if (det3(m) < 0)
    for (double& v : n) v = -v;
  return n;
}

using gltf_io::one_line;

// Deepest node hierarchy accepted (the walk is recursive).
constexpr int kMaxNodeDepth = 1000;

// A mesh primitive read into world space, before primitives are merged.
struct Part {
  std::vector<float3> positions, normals;
  std::vector<float2> uvs;
  std::vector<float4> tangents;  // xyz world space, w the bitangent sign
  std::vector<uint32_t> indices;
  int32_t material = 0;
};

struct Loader {
  Loader(const std::string& p, const tinygltf::Model& m, Scene& s) : path(p), model(m), scene(s) {}
  const std::string& path;
  const tinygltf::Model& model;
  Scene& scene;
  std::map<std::pair<int, bool>, int> texture_cache;  // (glTF texture, sRGB) -> scene texture
  int default_material = -1;
  bool camera_found = false, warned_ortho = false;
  std::set<int> warned_sparse;
  size_t used_bytes = 0, budget_bytes = 0;
  size_t skipped_primitives = 0;
  std::vector<char> visited;
  // Per glTF mesh: how many nodes name it, and the scene mesh its instances
  // draw (kNotLoaded until read; kEmpty: it has no triangles).
  static constexpr int kNotLoaded = -1, kEmpty = -2;
  std::vector<int> mesh_uses;
  std::vector<int> shared_mesh;

  void warn(const std::string& m) { scene.warnings.push_back(path + ": " + m); }
  [[noreturn]] void fail(const std::string& m) { throw SceneError(path + ": " + m); }

  void note_sparse(int index, const char* what) {
    if (index >= 0 && size_t(index) < model.accessors.size() && model.accessors[size_t(index)].sparse.isSparse &&
        warned_sparse.insert(index).second)
      warn(std::string(what) + " accessor " + std::to_string(index) +
           " is sparse: the sparse substitutions are not applied");
  }
  std::vector<float> read_floats(int index, int components, bool allow_normalized, const char* what) {
    note_sparse(index, what);
    return read_float_accessor(model, index, components, allow_normalized, what, path);
  }
  std::vector<uint32_t> read_indices(int index) {
    note_sparse(index, "index");
    return read_index_accessor(model, index, path);
  }

  // Geometry read so far, against the budget: a small file could otherwise
  // ask for unbounded memory (short index types, or nodes whose singular
  // transforms each read a copy of a shared mesh). Instances of a shared
  // mesh cost a transform each; a render that must realize them checks its
  // own memory (realize_instances).
  void charge(size_t vertices, size_t indices) {
    used_bytes += vertices * (sizeof(float3) * 2 + sizeof(float2)) + indices * sizeof(uint32_t) * 2;
    if (used_bytes > budget_bytes)
      fail("reads more geometry than its size allows (over " + std::to_string(budget_bytes >> 20) +
           " MiB of vertices and indices)");
  }

  // Scene texture for a glTF texture in a colour space, decoded once per pair.
  int texture(const tinygltf::TextureInfo& info, bool srgb, const std::string& material) {
    return texture(info.index, info.texCoord, srgb, material);
  }
  int texture(int index, int tex_coord, bool srgb, const std::string& material) {
    if (index < 0) return -1;
    if (tex_coord != 0) {
      warn("material " + material + ": texture uses TEXCOORD_" + std::to_string(tex_coord) +
           ", only TEXCOORD_0 is supported; texture ignored");
      return -1;
    }
    tinygltf::TextureInfo info;
    info.index = index;
    auto key = std::make_pair(info.index, srgb);
    if (auto it = texture_cache.find(key); it != texture_cache.end()) return it->second;
    int result = -1;
    if (size_t(info.index) >= model.textures.size() || model.textures[size_t(info.index)].source < 0 ||
        size_t(model.textures[size_t(info.index)].source) >= model.images.size()) {
      warn("material " + material + ": texture " + std::to_string(info.index) +
           " has no valid image; ignored");
    } else {
      const tinygltf::Image& img = model.images[size_t(model.textures[size_t(info.index)].source)];
      const std::string name = img.name.empty() ? img.uri : img.name;
      if (img.image.empty()) {
        // Refused or undecodable: the image decoder or the URI policy has
        // already said why (ExternalAccess warnings); the factors are used.
      } else try {
        scene.textures.push_back(texture_from_pixels(name, img.width, img.height, img.component, img.bits,
                                                     img.image.data(), img.image.size(), srgb));
        result = int(scene.textures.size()) - 1;
        const int sampler = model.textures[size_t(info.index)].sampler;
        if (sampler >= 0 && size_t(sampler) < model.samplers.size()) {
          scene.textures.back().wrap_s = wrap_mode(model.samplers[size_t(sampler)].wrapS);
          scene.textures.back().wrap_t = wrap_mode(model.samplers[size_t(sampler)].wrapT);
        }
      } catch (const SceneError& e) {
        warn(std::string(e.what()) + "; texture ignored");
      }
    }
    texture_cache[key] = result;
    return result;
  }

  // glTF sampler wrap codes (OpenGL's); anything else is REPEAT, glTF's default.
  static TextureWrap wrap_mode(int gl) {
    if (gl == TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE) return TextureWrap::ClampToEdge;
    if (gl == TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT) return TextureWrap::MirroredRepeat;
    return TextureWrap::Repeat;
  }

  void load_materials() {
    for (size_t i = 0; i < model.materials.size(); ++i) {
      const tinygltf::Material& gm = model.materials[i];
      const tinygltf::PbrMetallicRoughness& pbr = gm.pbrMetallicRoughness;
      const std::string label = gm.name.empty() ? std::to_string(i) : gm.name;
      Material m;
      m.name = gm.name;
      if (pbr.baseColorFactor.size() >= 3)
        m.base_color = make_f3(float(pbr.baseColorFactor[0]), float(pbr.baseColorFactor[1]),
                               float(pbr.baseColorFactor[2]));
      m.roughness = clamp(float(pbr.roughnessFactor), 0.0f, 1.0f);
      m.metallic = clamp(float(pbr.metallicFactor), 0.0f, 1.0f);
      float strength = 1.0f;
      if (auto it = gm.extensions.find("KHR_materials_emissive_strength"); it != gm.extensions.end())
        if (it->second.Has("emissiveStrength") && it->second.Get("emissiveStrength").IsNumber())
          strength = float(it->second.Get("emissiveStrength").GetNumberAsDouble());
      if (gm.emissiveFactor.size() >= 3)
        m.emission =
            make_f3(float(gm.emissiveFactor[0]), float(gm.emissiveFactor[1]), float(gm.emissiveFactor[2])) *
            strength;
      m.base_color_texture = texture(pbr.baseColorTexture, true, label);
      m.metallic_roughness_texture = texture(pbr.metallicRoughnessTexture, false, label);
      m.emissive_texture = texture(gm.emissiveTexture, true, label);
      m.normal_texture = texture(gm.normalTexture.index, gm.normalTexture.texCoord, false, label);
      m.normal_scale = std::isfinite(gm.normalTexture.scale) ? float(gm.normalTexture.scale) : 1.0f;
      if (pbr.baseColorFactor.size() >= 4) m.alpha = clamp(float(pbr.baseColorFactor[3]), 0.0f, 1.0f);
      if (gm.alphaMode == "MASK") {
        m.alpha_mask = true;
        m.alpha_cutoff = std::isfinite(gm.alphaCutoff) ? float(gm.alphaCutoff) : 0.5f;
      } else if (gm.alphaMode == "BLEND") {
        warn("material " + label + ": alphaMode BLEND is rendered as OPAQUE");
      }
      read_height_extras(gm, label, m);
      scene.materials.push_back(m);
    }
  }

  // A material's height map for surface-space displacement, from its extras
  // (README, "Height maps in glTF"):
  //   "extras": {"sdf_displace": {"height_texture": <texture index>,
  //                               "midlevel": 0.5, "scale": 1.0}}
  // read as data (no sRGB decoding), channel 0. A map named but unreadable
  // is an error: rendering the mesh flat would hide it.
  void read_height_extras(const tinygltf::Material& gm, const std::string& label, Material& m) {
    if (!gm.extras.IsObject() || !gm.extras.Has("sdf_displace")) return;
    const tinygltf::Value& e = gm.extras.Get("sdf_displace");
    const std::string where = "material " + label + ": extras.sdf_displace";
    if (!e.IsObject()) fail(where + " is not an object");
    auto number = [&](const char* key, float& out) {
      if (!e.Has(key)) return;
      const tinygltf::Value& v = e.Get(key);
      if (!v.IsNumber() || !std::isfinite(v.GetNumberAsDouble()))
        fail(where + "." + key + " is not a finite number");
      out = float(v.GetNumberAsDouble());
    };
    number("midlevel", m.height_midlevel);
    number("scale", m.height_scale);
    if (!e.Has("height_texture")) fail(where + " has no height_texture");
    const tinygltf::Value& t = e.Get("height_texture");
    if (!t.IsInt()) fail(where + ".height_texture is not a texture index");
    const int index = t.GetNumberAsInt();
    if (index < 0 || size_t(index) >= model.textures.size())
      fail(where + ".height_texture " + std::to_string(index) + " does not exist (the file has " +
           std::to_string(model.textures.size()) + " textures)");
    m.height_texture = texture(index, 0, false, label);
    if (m.height_texture < 0) fail(where + ".height_texture " + std::to_string(index) + " could not be read");
  }

  int32_t material_id(int gltf_material, const std::string& mesh) {
    if (gltf_material >= 0 && size_t(gltf_material) < model.materials.size()) return gltf_material;
    if (gltf_material >= 0)
      fail(mesh + ": material " + std::to_string(gltf_material) + " does not exist (the file has " +
           std::to_string(model.materials.size()) + " materials)");
    // The renderer's default (grey dielectric), not glTF's default (a rough metal).
    if (default_material < 0) {
      scene.materials.push_back(Material{});
      scene.materials.back().name = "default";
      default_material = int(scene.materials.size()) - 1;
    }
    return default_material;
  }

  bool read_part(const tinygltf::Primitive& p, const Mat4& world, const Mat4& nmat, bool flip,
                 const std::string& label, Part& part) {
    if (p.mode < -1 || p.mode > TINYGLTF_MODE_TRIANGLE_FAN)
      fail(label + ": invalid primitive mode " + std::to_string(p.mode));
    if (p.mode != TINYGLTF_MODE_TRIANGLES && p.mode != -1) {  // -1: tinygltf's "absent" = TRIANGLES
      warn(label + ": primitive mode " + std::to_string(p.mode) + " is not TRIANGLES; skipped");
      ++skipped_primitives;
      return false;
    }
    auto pos = p.attributes.find("POSITION");
    if (pos == p.attributes.end()) {
      warn(label + ": primitive without POSITION; skipped");
      return false;
    }
    const std::vector<float> P = read_floats(pos->second, 3, false, "POSITION");
    const size_t n = P.size() / 3;
    charge(n, 0);
    for (size_t i = 0; i < n; ++i)
      part.positions.push_back(xform_point(world, make_f3(P[3 * i], P[3 * i + 1], P[3 * i + 2])));
    if (auto it = p.attributes.find("NORMAL"); it != p.attributes.end()) {
      const std::vector<float> N = read_floats(it->second, 3, false, "NORMAL");
      if (N.size() == P.size()) {
        for (size_t i = 0; i < n; ++i)
          part.normals.push_back(normalize(xform_dir(nmat, make_f3(N[3 * i], N[3 * i + 1], N[3 * i + 2]))));
      } else {
        warn(label + ": NORMAL count differs from POSITION count; normals ignored");
      }
    }
    if (auto it = p.attributes.find("TANGENT"); it != p.attributes.end()) {
      const std::vector<float> T = read_floats(it->second, 4, false, "TANGENT");
      if (T.size() / 4 == n) {
        // Tangents lie in the surface: they move with the world matrix. A
        // mirroring one flips the bitangent cross(n, t) relative to the
        // transformed surface, hence the sign.
        for (size_t i = 0; i < n; ++i) {
          float3 t = xform_dir(world, make_f3(T[4 * i], T[4 * i + 1], T[4 * i + 2]));
          float w = (T[4 * i + 3] < 0.0f ? -1.0f : 1.0f) * (flip ? -1.0f : 1.0f);
          float len = length(t);
          t = len > 0.0f && std::isfinite(len) ? t / len : make_f3(0.0f);
          part.tangents.push_back(make_f4(t.x, t.y, t.z, w));
        }
      } else {
        warn(label + ": TANGENT count differs from POSITION count; tangents computed instead");
      }
    }
    if (auto it = p.attributes.find("TEXCOORD_0"); it != p.attributes.end()) {
      const std::vector<float> T = read_floats(it->second, 2, true, "TEXCOORD_0");
      if (T.size() / 2 == n) {
        for (size_t i = 0; i < n; ++i) part.uvs.push_back(make_f2(T[2 * i], T[2 * i + 1]));
      } else {
        warn(label + ": TEXCOORD_0 count differs from POSITION count; UVs ignored");
      }
    }
    if (p.indices >= 0) {
      part.indices = read_indices(p.indices);
      charge(0, part.indices.size());
    } else {
      part.indices.resize(n);
      for (size_t i = 0; i < n; ++i) part.indices[i] = uint32_t(i);
    }
    if (part.indices.size() % 3 != 0) {
      warn(label + ": index count is not a multiple of 3; the last partial triangle is dropped");
      part.indices.resize(part.indices.size() / 3 * 3);
    }
    for (uint32_t idx : part.indices)
      if (idx >= n)
        fail(label + ": index " + std::to_string(idx) + " out of range (" + std::to_string(n) + " vertices)");
    // A mirroring transform reverses the winding (glTF spec, "Transformations").
    if (flip)
      for (size_t t = 0; t + 2 < part.indices.size(); t += 3)
        std::swap(part.indices[t + 1], part.indices[t + 2]);
    return true;
  }

  // A node's mesh: moved to world space where the file uses it once; where
  // several nodes share it, stored once in its own space and drawn by one
  // instance per node (a singular node transform, such as a zero scale,
  // still moves a copy: its triangles are degenerate and dropped).
  void add_mesh(const tinygltf::Node& node, const Mat4& world) {
    if (mesh_uses[size_t(node.mesh)] >= 2) {
      Instance inst;
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c) inst.transform[4 * r + c] = float(world[size_t(c * 4 + r)]);
      float inverse[12];
      if (invert_transform(inst.transform, inverse)) {
        int& index = shared_mesh[size_t(node.mesh)];
        if (index == kNotLoaded) {
          Mesh mesh = read_mesh(node.mesh, identity());  // charged once by read_part
          mesh.name = model.meshes[size_t(node.mesh)].name;
          index = mesh.indices.empty() ? kEmpty : int(scene.meshes.size());
          if (index != kEmpty) scene.meshes.push_back(std::move(mesh));
        }
        if (index == kEmpty) return;
        inst.mesh = uint32_t(index);
        scene.instances.push_back(inst);
        return;
      }
    }
    Mesh mesh = read_mesh(node.mesh, world);
    mesh.name = node.name.empty() ? model.meshes[size_t(node.mesh)].name : node.name;
    if (!mesh.indices.empty()) scene.meshes.push_back(std::move(mesh));
  }

  Mesh read_mesh(int mesh_index, const Mat4& world) {
    const tinygltf::Mesh& gm = model.meshes[size_t(mesh_index)];
    Mesh mesh;
    const std::string label = "mesh " + (gm.name.empty() ? std::to_string(mesh_index) : gm.name);
    const Mat4 nmat = normal_matrix(world);
    const bool flip = det3(world) < 0;
    std::vector<Part> parts;
    for (const tinygltf::Primitive& p : gm.primitives) {
      Part part;
      if (!read_part(p, world, nmat, flip, label, part)) continue;
      part.material = material_id(p.material, label);
      parts.push_back(std::move(part));
    }
    bool all_normals = !parts.empty(), any_normals = false, any_uvs = false, all_tangents = !parts.empty();
    for (const Part& p : parts) {
      all_tangents = all_tangents && !p.tangents.empty();
      all_normals = all_normals && !p.normals.empty();
      any_normals = any_normals || !p.normals.empty();
      any_uvs = any_uvs || !p.uvs.empty();
    }
    // One sdf::Mesh has normals everywhere or nowhere; glTF says a primitive
    // without normals is flat, so a mixed mesh becomes flat as a whole.
    if (any_normals && !all_normals) warn(label + ": some primitives lack NORMAL; the mesh is shaded flat");
    for (const Part& p : parts) {
      const uint32_t base = uint32_t(mesh.positions.size());
      mesh.positions.insert(mesh.positions.end(), p.positions.begin(), p.positions.end());
      if (all_normals) mesh.normals.insert(mesh.normals.end(), p.normals.begin(), p.normals.end());
      // Tangents everywhere or nowhere (packing computes them where absent).
      if (all_tangents) mesh.tangents.insert(mesh.tangents.end(), p.tangents.begin(), p.tangents.end());
      if (any_uvs) {
        if (p.uvs.empty())
          mesh.uvs.resize(mesh.positions.size(), make_f2(0.0f, 0.0f));
        else
          mesh.uvs.insert(mesh.uvs.end(), p.uvs.begin(), p.uvs.end());
      }
      for (uint32_t idx : p.indices) mesh.indices.push_back(base + idx);
      mesh.material_ids.insert(mesh.material_ids.end(), p.indices.size() / 3, p.material);
    }
    return mesh;
  }

  void add_light(const tinygltf::Node& node, const Mat4& world) {
    auto ext = node.extensions.find("KHR_lights_punctual");
    if (ext == node.extensions.end() || !ext->second.Has("light")) return;
    const int index = ext->second.Get("light").GetNumberAsInt();
    if (index < 0 || size_t(index) >= model.lights.size()) {
      warn("node " + node.name + ": light " + std::to_string(index) + " does not exist");
      return;
    }
    const tinygltf::Light& gl = model.lights[size_t(index)];
    Light l;
    static const std::map<std::string, LightType> types = {
        {"point", LightType::Point}, {"spot", LightType::Spot}, {"directional", LightType::Sun}};
    const auto type = types.find(gl.type);
    if (type == types.end()) {
      warn("light " + gl.name + ": unknown type '" + gl.type + "'; skipped");
      return;
    }
    l.type = type->second;
    l.position = xform_point(world, make_f3(0.0f));
    l.direction = normalize(xform_dir(world, make_f3(0.0f, 0.0f, -1.0f)));  // lights shine down local -Z
    if (gl.color.size() >= 3) l.color = make_f3(float(gl.color[0]), float(gl.color[1]), float(gl.color[2]));
    l.intensity = float(gl.intensity);  // glTF cd / lux, used as the renderer's radiometric scale
    l.inner_cone = float(gl.spot.innerConeAngle);
    l.outer_cone = float(gl.spot.outerConeAngle);
    scene.lights.push_back(l);
  }

  void add_camera(const tinygltf::Node& node, const Mat4& world) {
    const tinygltf::Camera& gc = model.cameras[size_t(node.camera)];
    if (gc.type != "perspective") {
      if (!warned_ortho) warn("camera " + gc.name + ": only perspective cameras are supported; skipped");
      warned_ortho = true;
      return;
    }
    Camera cam;
    cam.position = xform_point(world, make_f3(0.0f));
    cam.look_at = cam.position + normalize(xform_dir(world, make_f3(0.0f, 0.0f, -1.0f)));
    cam.up = normalize(xform_dir(world, make_f3(0.0f, 1.0f, 0.0f)));
    if (gc.perspective.yfov > 0) cam.fov_y_deg = float(gc.perspective.yfov * 180.0 / 3.14159265358979323846);
    if (gc.perspective.znear > 0) cam.clip_near = float(gc.perspective.znear);
    if (gc.perspective.zfar > 0) cam.clip_far = float(gc.perspective.zfar);
    scene.camera = cam;
    camera_found = true;
  }

  void visit(int index, const Mat4& parent, std::vector<char>& on_path, int depth) {
    if (index < 0 || size_t(index) >= model.nodes.size())
      fail("node " + std::to_string(index) + " does not exist (the file has " + std::to_string(model.nodes.size()) +
           " nodes)");
    if (on_path[size_t(index)]) fail("the node graph has a cycle: node " + std::to_string(index) + " is its own ancestor");
    // glTF nodes form strict trees; a node reached twice would multiply its
    // subtree (a small file could instance exponentially many meshes).
    if (visited[size_t(index)])
      fail("node " + std::to_string(index) + " has more than one parent (or is listed twice in the scene)");
    if (depth > kMaxNodeDepth) fail("the node hierarchy is deeper than " + std::to_string(kMaxNodeDepth) + " levels");
    visited[size_t(index)] = 1;
    on_path[size_t(index)] = 1;
    const tinygltf::Node& node = model.nodes[size_t(index)];
    const Mat4 world = mul(parent, local_transform(node));
    if (node.mesh >= 0) {
      if (size_t(node.mesh) >= model.meshes.size())
        fail("node " + std::to_string(index) + ": mesh " + std::to_string(node.mesh) + " does not exist");
      add_mesh(node, world);
    }
    add_light(node, world);
    if (node.camera >= 0 && size_t(node.camera) >= model.cameras.size())
      fail("node " + std::to_string(index) + ": camera " + std::to_string(node.camera) + " does not exist");
    if (node.camera >= 0 && !camera_found) add_camera(node, world);
    for (int child : node.children) visit(child, world, on_path, depth + 1);
    on_path[size_t(index)] = 0;
  }

  void run() {
    load_materials();
    std::vector<int> roots;
    if (!model.scenes.empty()) {
      if (model.defaultScene >= 0 && size_t(model.defaultScene) >= model.scenes.size())
        fail("the default scene " + std::to_string(model.defaultScene) + " does not exist (the file has " +
             std::to_string(model.scenes.size()) + " scenes)");
      const int s = model.defaultScene >= 0 ? model.defaultScene : 0;
      roots = model.scenes[size_t(s)].nodes;
    } else {
      std::vector<char> is_child(model.nodes.size(), 0);
      for (const tinygltf::Node& n : model.nodes)
        for (int c : n.children)
          if (c >= 0 && size_t(c) < is_child.size()) is_child[size_t(c)] = 1;
      for (size_t i = 0; i < model.nodes.size(); ++i)
        if (!is_child[i]) roots.push_back(int(i));
    }
    mesh_uses.assign(model.meshes.size(), 0);
    shared_mesh.assign(model.meshes.size(), kNotLoaded);
    for (const tinygltf::Node& n : model.nodes)
      if (n.mesh >= 0 && size_t(n.mesh) < mesh_uses.size()) ++mesh_uses[size_t(n.mesh)];
    std::vector<char> on_path(model.nodes.size(), 0);
    visited.assign(model.nodes.size(), 0);
    for (int r : roots) visit(r, identity(), on_path, 0);
  }
};

}  // namespace

Scene load_gltf_from_memory(const uint8_t* data, size_t size, const std::string& path,
                            const std::string& base_dir) {
  if (size == 0 || data == nullptr) throw SceneError(path + ": empty file");
  if (size > gltf_io::kMaxFileBytes)
    throw SceneError(path + ": larger than " + std::to_string(gltf_io::kMaxFileBytes) + " bytes");
  const bool binary = size >= 4 && std::memcmp(data, "glTF", 4) == 0;  // sniffed: the extension may lie
  size_t length = size;
  if (binary) {
    if (const std::string why = gltf_io::check_glb_layout(data, size, &length); !why.empty())
      throw SceneError(path + ": not a valid glTF binary: " + why);
  } else {
    size_t i = 0;
    while (i < size && (data[i] == ' ' || data[i] == '\t' || data[i] == '\r' || data[i] == '\n')) ++i;
    if (i == size) throw SceneError(path + ": empty file");
    if (i + 3 <= size && data[i] == 0xef && data[i + 1] == 0xbb && data[i + 2] == 0xbf) i += 3;  // UTF-8 BOM
    if (i >= size || data[i] != '{')
      throw SceneError(path + ": neither a glTF binary (no 'glTF' magic) nor glTF JSON (no '{')");
  }

  gltf_io::ExternalAccess access;
  access.base_dir = base_dir;
  while (access.base_dir.size() > 1 && access.base_dir.back() == '/') access.base_dir.pop_back();
  tinygltf::TinyGLTF context;
  context.SetFsCallbacks(gltf_io::fs_callbacks(&access));
  context.SetImageLoader(&gltf_io::load_image, &access);
  tinygltf::Model model;
  std::string err, warn;
  bool ok = false;
  try {
    ok = binary ? context.LoadBinaryFromMemory(&model, &err, &warn, data, unsigned(length), access.base_dir)
                : context.LoadASCIIFromString(&model, &err, &warn, reinterpret_cast<const char*>(data),
                                              unsigned(length), access.base_dir);
  } catch (const std::exception& e) {  // tinygltf's JSON library may throw on odd values
    ok = false;
    err = e.what();
  }
  if (!ok) {
    // A refused external buffer reads "File not found" in tinygltf's words: say why.
    const bool file_error = err.find("File not found") != std::string::npos ||
                            err.find("File read error") != std::string::npos;
    std::string why = file_error && !access.refusals.empty() ? "buffer " + access.refusals.back() : one_line(err);
    if (why.empty()) why = "unknown parse error";
    throw SceneError(path + ": not a valid glTF " + (binary ? "binary" : "file") + ": " + why);
  }
  gltf_io::decode_view_images(model, &access);
  const std::string& version = model.asset.version;
  if (version.size() < 2 || version.compare(0, 2, "2.") != 0)
    throw SceneError(path + ": unsupported glTF version '" + one_line(version) + "' (expected 2.x)");
  if (!model.asset.minVersion.empty() && model.asset.minVersion != "2.0")
    throw SceneError(path + ": requires glTF " + one_line(model.asset.minVersion) + " (supported: 2.0)");
  for (const std::string& ext : model.extensionsRequired)
    if (ext != "KHR_lights_punctual" && ext != "KHR_materials_emissive_strength")
      throw SceneError(path + ": requires the unsupported extension " + one_line(ext));

  Scene scene;
  if (!warn.empty()) scene.warnings.push_back(path + ": " + one_line(warn));
  for (const std::string& r : access.refusals) scene.warnings.push_back(path + ": image " + r);
  for (const std::string& w : access.image_warnings) scene.warnings.push_back(path + ": " + w);
  Loader loader(path, model, scene);
  // Vertices and indices read may take 64x the file's size, and at least
  // 256 MiB.
  loader.budget_bytes = std::max<size_t>(size_t(256) << 20, size * 64);
  loader.run();
  // Geometry hygiene: triangles with non-finite vertices or zero area cannot
  // be marched (udTriangle divides by the area); they are counted and dropped.
  size_t dropped = 0;
  for (Mesh& m : scene.meshes) dropped += drop_bad_triangles(m);
  scene.meshes.erase(std::remove_if(scene.meshes.begin(), scene.meshes.end(),
                                    [](const Mesh& m) { return m.triangle_count() == 0; }),
                     scene.meshes.end());
  if (dropped > 0 && scene.triangle_count() == 0)
    throw SceneError(path + ": nothing left to render: all " + std::to_string(dropped) +
                     " triangles have non-finite vertices or zero area");
  if (dropped > 0)
    scene.warnings.push_back(path + ": " + std::to_string(dropped) +
                             " triangles dropped (non-finite vertices or zero area)");
  if (scene.triangle_count() == 0)
    throw SceneError(path + ": the scene has no triangle meshes" +
                     (loader.skipped_primitives ? " (" + std::to_string(loader.skipped_primitives) +
                                                      " non-triangle primitives skipped)"
                                                : std::string()));
  return scene;
}

Scene load_gltf(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw SceneError("cannot open " + path + ": is a directory");
  std::ifstream file(path, std::ios::binary | std::ios::ate);
  if (!file) {
    const int err = errno;
    throw SceneError("cannot open " + path + ": " + std::strerror(err), err == ENOENT);
  }
  const std::streamoff size = file.tellg();
  if (size < 0) throw SceneError("cannot read " + path);
  if (uint64_t(size) > gltf_io::kMaxFileBytes)
    throw SceneError(path + ": larger than " + std::to_string(gltf_io::kMaxFileBytes) + " bytes");
  std::vector<uint8_t> bytes(static_cast<size_t>(size));
  file.seekg(0);
  if (size > 0 && !file.read(reinterpret_cast<char*>(bytes.data()), size)) throw SceneError("cannot read " + path);
  file.close();
  std::string base = std::filesystem::path(path).parent_path().string();
  if (base.empty()) base = ".";
  return load_gltf_from_memory(bytes.data(), bytes.size(), path, base);
}

}  // namespace sdf
