#include "scene/instances.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace sdf {
namespace {

double det3(const float m[12]) {
  return double(m[0]) * (double(m[5]) * m[10] - double(m[6]) * m[9]) -
         double(m[1]) * (double(m[4]) * m[10] - double(m[6]) * m[8]) +
         double(m[2]) * (double(m[4]) * m[9] - double(m[5]) * m[8]);
}

// The bytes of a mesh's arrays.
size_t mesh_bytes(const Mesh& m) {
  return m.positions.size() * sizeof(float3) + m.normals.size() * sizeof(float3) +
         m.uvs.size() * sizeof(float2) + m.tangents.size() * sizeof(float4) +
         m.indices.size() * sizeof(uint32_t) + m.material_ids.size() * sizeof(int32_t);
}

double physical_memory_bytes() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  return pages > 0 && page > 0 ? double(pages) * double(page) : 0.0;
}

std::string gib(double bytes) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f GiB", bytes / double(size_t(1) << 30));
  return text;
}

float3 point(const float m[12], float3 p) { return xform_point(m, p); }
float3 vector(const float m[12], float3 v) { return xform_vector(m, v); }

}  // namespace

bool invert_transform(const float m[12], float inv[12]) {
  for (int i = 0; i < 12; ++i)
    if (!std::isfinite(m[i])) return false;
  const double det = det3(m);
  // Relative to the matrix's size: a transform squashing a mesh flat is singular.
  double size = 0.0;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) size = std::fmax(size, std::fabs(double(m[4 * r + c])));
  if (!(std::fabs(det) > 1e-12 * size * size * size) || !std::isfinite(det)) return false;
  const double a = m[0], b = m[1], c = m[2], d = m[4], e = m[5], f = m[6], g = m[8], h = m[9], k = m[10];
  const double r[9] = {(e * k - f * h), -(b * k - c * h), (b * f - c * e),   //
                       -(d * k - f * g), (a * k - c * g), -(a * f - c * d),  //
                       (d * h - e * g), -(a * h - b * g), (a * e - b * d)};
  for (int row = 0; row < 3; ++row) {
    double t = 0.0;
    for (int col = 0; col < 3; ++col) {
      inv[4 * row + col] = float(r[3 * row + col] / det);
      t -= r[3 * row + col] / det * m[4 * col + 3];
    }
    inv[4 * row + 3] = float(t);
  }
  return true;
}

std::vector<uint8_t> instanced_meshes(const std::vector<Mesh>& meshes, const std::vector<Instance>& instances) {
  std::vector<uint8_t> flags(meshes.size(), 0u);
  for (size_t i = 0; i < instances.size(); ++i) {
    const Instance& inst = instances[i];
    if (inst.mesh >= meshes.size())
      throw std::invalid_argument("instance " + std::to_string(i) + " names mesh " + std::to_string(inst.mesh) +
                                  ", but the scene has " + std::to_string(meshes.size()) + " meshes");
    float inv[12];
    if (!invert_transform(inst.transform, inv))
      throw std::invalid_argument("instance " + std::to_string(i) + " (mesh '" + meshes[inst.mesh].name +
                                  "'): its transform is not finite or not invertible");
    flags[inst.mesh] = 1u;
  }
  return flags;
}

KernelInstance make_kernel_instance(const Instance& instance) {
  KernelInstance k{};
  for (int i = 0; i < 12; ++i) k.to_world[i] = instance.transform[i];
  if (!invert_transform(instance.transform, k.to_object))
    throw std::invalid_argument("an instance's transform is not finite or not invertible");
  k.mesh = instance.mesh;
  // The Frobenius norm of the linear part bounds its largest singular value.
  double f = 0.0;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) f += double(instance.transform[4 * r + c]) * instance.transform[4 * r + c];
  k.world_scale = float(std::sqrt(f));
  k.mirrored = det3(instance.transform) < 0.0 ? 1u : 0u;
  k.bvh_root = 0u;
  return k;
}

Bounds transformed_bounds(const Bounds& b, const float m[12]) {
  Bounds out;
  if (b.empty()) return out;
  for (int corner = 0; corner < 8; ++corner) {
    float3 p = make_f3(corner & 1 ? b.hi.x : b.lo.x, corner & 2 ? b.hi.y : b.lo.y, corner & 4 ? b.hi.z : b.lo.z);
    out.grow(point(m, p));
  }
  return out;
}

Mesh transformed_mesh(const Mesh& mesh, const float m[12]) {
  float inv[12];
  if (!invert_transform(m, inv)) throw std::invalid_argument("transformed_mesh: the transform is not invertible");
  const bool mirror = det3(m) < 0.0;
  Mesh out = mesh;
  for (float3& p : out.positions) p = point(m, p);
  for (float3& n : out.normals) n = normalize(xform_normal(inv, n));
  for (float4& t : out.tangents) {
    float3 d = normalize(vector(m, make_f3(t.x, t.y, t.z)));
    t = make_f4(d.x, d.y, d.z, mirror ? -t.w : t.w);
  }
  if (mirror)
    for (size_t t = 0; t + 2 < out.indices.size(); t += 3) std::swap(out.indices[t + 1], out.indices[t + 2]);
  return out;
}

void realized_copies_fit(const std::vector<Mesh>& meshes, const std::vector<Instance>& instances,
                         const std::vector<uint8_t>& shared, double limit_bytes) {
  if (!(limit_bytes > 0.0)) return;  // memory unknown
  std::vector<size_t> copies(meshes.size(), 0);
  double bytes = 0.0;
  size_t count = 0, largest = 0;
  for (const Instance& inst : instances) {
    if (inst.mesh >= meshes.size() || shared[inst.mesh]) continue;  // instanced_meshes names a bad index
    bytes += double(mesh_bytes(meshes[inst.mesh]));
    ++count;
    if (++copies[inst.mesh] > copies[largest]) largest = inst.mesh;
  }
  if (bytes <= limit_bytes) return;
  const std::string mesh = meshes[largest].name.empty() ? "mesh " + std::to_string(largest)
                                                        : "mesh '" + meshes[largest].name + "'";
  throw std::invalid_argument(
      "realizing " + std::to_string(count) + " instances as copies needs " + gib(bytes) +
      " for their meshes alone, more than " + gib(limit_bytes) + " (half of this machine's memory); " + mesh +
      " has " + std::to_string(copies[largest]) +
      " of them. World-space displacement, emissive materials and the Metal device build each instance as a "
      "copy; surface-space displacement (a height map, or the operator at the object-space base point) "
      "shares one build. Or use fewer instances");
}

void realize_instances(std::vector<Mesh>& meshes, std::vector<Instance>& instances,
                       const std::function<bool(const Mesh&)>& share, InstanceSources* sources) {
  realize_instances(meshes, instances, shared_meshes(meshes, instances, share), sources);
}

std::vector<uint8_t> shared_meshes(const std::vector<Mesh>& meshes, const std::vector<Instance>& instances,
                                   const std::function<bool(const Mesh&)>& share) {
  const std::vector<uint8_t> instanced = instanced_meshes(meshes, instances);
  std::vector<uint8_t> shared(meshes.size(), 0u);
  for (size_t m = 0; m < meshes.size(); ++m)
    if (instanced[m]) shared[m] = share(meshes[m]) ? 1u : 0u;
  return shared;
}

void realize_instances(std::vector<Mesh>& meshes, std::vector<Instance>& instances,
                       const std::vector<uint8_t>& shared, InstanceSources* sources) {
  if (sources) *sources = InstanceSources{};
  if (instances.empty()) return;
  const std::vector<uint8_t> instanced = instanced_meshes(meshes, instances);
  if (shared.size() != meshes.size())
    throw std::invalid_argument("realize_instances: one sharing flag per mesh");
  realized_copies_fit(meshes, instances, shared, physical_memory_bytes() / 2.0);
  std::vector<Mesh> realized;
  std::vector<Instance> kept;
  std::vector<uint8_t> still_instanced(meshes.size(), 0u);
  std::vector<uint32_t> kept_source;
  std::vector<int32_t> realized_source;
  for (size_t i = 0; i < instances.size(); ++i) {
    const Instance& inst = instances[i];
    if (shared[inst.mesh]) {
      kept.push_back(inst);
      kept_source.push_back(uint32_t(i));
      still_instanced[inst.mesh] = 1u;
    } else {
      realized.push_back(transformed_mesh(meshes[inst.mesh], inst.transform));
      realized_source.push_back(int32_t(i));
    }
  }
  // Meshes drawn only through instances that are all realized now go.
  std::vector<uint32_t> new_index(meshes.size(), 0u);
  std::vector<Mesh> out;
  for (size_t i = 0; i < meshes.size(); ++i) {
    if (instanced[i] && !still_instanced[i]) continue;
    new_index[i] = uint32_t(out.size());
    out.push_back(std::move(meshes[i]));
  }
  for (Instance& inst : kept) inst.mesh = new_index[inst.mesh];
  if (sources) {
    sources->instance = std::move(kept_source);
    sources->mesh.assign(out.size(), -1);
    sources->mesh.insert(sources->mesh.end(), realized_source.begin(), realized_source.end());
  }
  for (Mesh& m : realized) out.push_back(std::move(m));
  meshes = std::move(out);
  instances = std::move(kept);
}

}  // namespace sdf
