// Accessor validation and reading (see gltf_accessor.h).
#include "scene/gltf_accessor.h"

#include <cstring>

#include "scene/gltf_loader.h"

namespace sdf {

namespace {

[[noreturn]] void fail(const std::string& file, const std::string& m) { throw SceneError(file + ": " + m); }

template <typename T>
double load(const uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof v);  // buffers carry no alignment guarantee
  return double(v);
}

// Component c of an accessor element, as stored.
double component(const uint8_t* e, int type, int c) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return e[c];
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
      return load<uint16_t>(e + 2 * c);
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
      return load<uint32_t>(e + 4 * c);
    case TINYGLTF_COMPONENT_TYPE_FLOAT:
      return load<float>(e + 4 * c);
    default:
      return 0.0;
  }
}

}  // namespace

AccessorView accessor_view(const tinygltf::Model& model, int index, const char* what, const std::string& file) {
  const std::string name = std::string(what) + " accessor " + std::to_string(index);
  if (index < 0 || size_t(index) >= model.accessors.size())
    fail(file, name + " does not exist (the file has " + std::to_string(model.accessors.size()) + " accessors)");
  const tinygltf::Accessor& acc = model.accessors[size_t(index)];
  if (acc.bufferView < 0 || size_t(acc.bufferView) >= model.bufferViews.size())
    fail(file, name + " references bufferView " + std::to_string(acc.bufferView) + ", which does not exist");
  const tinygltf::BufferView& bv = model.bufferViews[size_t(acc.bufferView)];
  if (bv.buffer < 0 || size_t(bv.buffer) >= model.buffers.size())
    fail(file, name + ": bufferView " + std::to_string(acc.bufferView) + " references buffer " +
                   std::to_string(bv.buffer) + ", which does not exist");
  const std::vector<unsigned char>& data = model.buffers[size_t(bv.buffer)].data;
  if (bv.byteOffset > data.size() || bv.byteLength > data.size() - bv.byteOffset)
    fail(file, name + ": bufferView " + std::to_string(acc.bufferView) + " (offset " +
                   std::to_string(bv.byteOffset) + ", length " + std::to_string(bv.byteLength) +
                   ") runs past the end of buffer " + std::to_string(bv.buffer) + " (" +
                   std::to_string(data.size()) + " bytes)");
  AccessorView v;
  v.component_type = acc.componentType;
  v.components = acc.type >= 0 ? tinygltf::GetNumComponentsInType(uint32_t(acc.type)) : -1;
  const int component_size =
      acc.componentType >= 0 ? tinygltf::GetComponentSizeInBytes(uint32_t(acc.componentType)) : -1;
  if (v.components <= 0 || component_size <= 0) fail(file, name + " has an invalid type or component type");
  const size_t element = size_t(v.components) * size_t(component_size);
  v.stride = bv.byteStride ? bv.byteStride : element;
  if (v.stride < element)
    fail(file, name + ": byteStride " + std::to_string(bv.byteStride) + " is smaller than an element (" +
                   std::to_string(element) + " bytes)");
  v.count = acc.count;
  v.normalized = acc.normalized;
  if (v.count > 0) {
    const size_t span = bv.byteLength;
    // (count - 1) * stride + element <= span - byteOffset, without overflow.
    if (acc.byteOffset > span || element > span - acc.byteOffset ||
        (v.count - 1) > (span - acc.byteOffset - element) / v.stride)
      fail(file, name + ": " + std::to_string(v.count) + " elements at offset " +
                     std::to_string(acc.byteOffset) + " run past the end of bufferView " +
                     std::to_string(acc.bufferView) + " (" + std::to_string(span) + " bytes)");
    v.base = data.data() + bv.byteOffset + acc.byteOffset;
  }
  return v;
}

std::vector<float> read_float_accessor(const tinygltf::Model& model, int index, int components,
                                       bool allow_normalized, const char* what, const std::string& file) {
  const AccessorView v = accessor_view(model, index, what, file);
  const std::string name = std::string(what) + " accessor " + std::to_string(index);
  if (v.components != components)
    fail(file, name + " has " + std::to_string(v.components) + " components, expected " +
                   std::to_string(components));
  const bool is_float = v.component_type == TINYGLTF_COMPONENT_TYPE_FLOAT;
  const bool is_unorm = allow_normalized && v.normalized &&
                        (v.component_type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ||
                         v.component_type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT);
  if (!is_float && !is_unorm)
    fail(file, name + " has unsupported component type " + std::to_string(v.component_type));
  const float scale = is_float                                                    ? 1.0f
                      : v.component_type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ? 1.0f / 255.0f
                                                                                  : 1.0f / 65535.0f;
  // count <= buffer bytes / element size here, so this allocation is bounded
  // by the buffer's real size.
  std::vector<float> out(v.count * size_t(components));
  for (size_t i = 0; i < v.count; ++i)
    for (int c = 0; c < components; ++c)
      out[i * size_t(components) + size_t(c)] = float(component(v.base + i * v.stride, v.component_type, c)) * scale;
  return out;
}

std::vector<uint32_t> read_index_accessor(const tinygltf::Model& model, int index, const std::string& file) {
  const AccessorView v = accessor_view(model, index, "index", file);
  if (v.components != 1 || (v.component_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
                            v.component_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
                            v.component_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT))
    fail(file, "index accessor " + std::to_string(index) + " is not SCALAR unsigned byte/short/int");
  std::vector<uint32_t> out(v.count);
  for (size_t i = 0; i < v.count; ++i) out[i] = uint32_t(component(v.base + i * v.stride, v.component_type, 0));
  return out;
}

}  // namespace sdf
