// Bounds-checked reading of glTF accessors. Files are untrusted input: every
// element of an accessor is checked to lie inside its bufferView, and the
// bufferView inside its buffer, before anything is read or allocated, so an
// accessor cannot make the loader allocate more than its buffer's size implies.
#pragma once
#include <tiny_gltf.h>

#include <cstdint>
#include <string>
#include <vector>

namespace sdf {

// A validated view of an accessor's elements.
struct AccessorView {
  const uint8_t* base = nullptr;  // first element; null when count == 0
  size_t stride = 0, count = 0;
  int component_type = 0, components = 0;
  bool normalized = false;
};

// Validates accessor `index` (`what` names its role in messages, e.g.
// "POSITION"). Throws SceneError("<file>: <what> accessor <i> ...") for a
// missing accessor, bufferView or buffer, an invalid type, a stride smaller
// than an element, or elements that run past the bufferView (all size
// arithmetic is overflow-checked).
AccessorView accessor_view(const tinygltf::Model& model, int index, const char* what, const std::string& file);

// Float attributes with `components` components: FLOAT, or (allow_normalized)
// normalized UNSIGNED_BYTE / UNSIGNED_SHORT as TEXCOORD_0 permits.
std::vector<float> read_float_accessor(const tinygltf::Model& model, int index, int components,
                                       bool allow_normalized, const char* what, const std::string& file);

// SCALAR unsigned byte / short / int indices.
std::vector<uint32_t> read_index_accessor(const tinygltf::Model& model, int index, const std::string& file);

}  // namespace sdf
