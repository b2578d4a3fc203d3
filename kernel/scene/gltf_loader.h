// glTF 2.0 loading (.gltf and .glb) into a host Scene, through Debian's
// shared tinygltf library.
#pragma once
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "scene/scene.h"

namespace sdf {

// Any failure to read a scene or one of its files: the message is one line that
// names the file and what is wrong. not_found is true when the file does not
// exist (callers map it to FileNotFoundError / ENOENT); such messages start
// with "cannot open".
class SceneError : public std::runtime_error {
 public:
  explicit SceneError(const std::string& message, bool not_found = false)
      : std::runtime_error(message), not_found(not_found) {}
  bool not_found;
};

// Loads every triangle mesh instanced by the default scene (or scene 0, or all
// root nodes when the file has no scenes), flattened to world space: one
// sdf::Mesh per node that references a mesh, its primitives merged with
// per-triangle material ids. Also reads pbrMetallicRoughness materials and
// their textures (base colour and emissive converted from sRGB to linear at
// load), KHR_materials_emissive_strength, KHR_lights_punctual and the first
// perspective camera. Unsupported content (non-triangle modes, orthographic
// cameras, texCoord != 0, sparse accessors) is skipped with a line in
// scene.warnings. Not read: sampler wrap modes (lookups always REPEAT, glTF's
// default), alpha, normal/occlusion maps, KHR_texture_transform, light range.
// Primitives without a material get the renderer's default Material (grey
// dielectric), not glTF's default (a rough white metal). Throws SceneError.
//
// Files are untrusted. Every error is one line naming the file: empty,
// truncated or wrong-magic files, invalid JSON, a glTF version other than 2.x,
// references (accessor, bufferView, buffer, index, material, mesh, camera,
// node, scene) out of range, counts and offsets that overflow or run past
// their buffer, invalid primitive modes, node graphs with cycles or shared
// nodes, hierarchies deeper than 1000, and scenes with no triangles left.
// External buffers and images are read only through plain relative paths that
// stay inside the file's folder (no "..", absolute paths, URLs, shell syntax or
// symbolic-link escapes; nothing is expanded): a refused buffer is an error, a
// refused image a warning (the material's factors are used). Images are
// decoded only as PNG or JPEG, only once their structure checks out
// (image_check.h) and only up to gltf_io::kMaxTextureSide / kMaxTexturePixels. The geometry a file may instance (nodes sharing a mesh)
// is capped by a budget proportional to the file's size.
Scene load_gltf(const std::string& path);

// The same from bytes in memory. name_for_errors prefixes every message;
// base_dir is the folder external URIs are resolved against ("" refuses every
// external file).
Scene load_gltf_from_memory(const uint8_t* data, size_t size, const std::string& name_for_errors,
                            const std::string& base_dir);

}  // namespace sdf
