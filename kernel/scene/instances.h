// Instances on the host: checking the table, the kernel's form of each
// entry, the world bounds of instanced meshes, and realizing instances as
// world-space meshes where they cannot share one build (world-space
// displacement, emissive meshes, a device without instancing).
#pragma once
#include <functional>
#include <vector>

#include "core/instance.h"
#include "scene/scene.h"

namespace sdf {

// Per mesh: 1 where some instance names it (it is then drawn only through
// its instances). Throws std::invalid_argument for an instance naming no
// mesh or with a non-finite or singular transform.
std::vector<uint8_t> instanced_meshes(const std::vector<Mesh>& meshes, const std::vector<Instance>& instances);
inline std::vector<uint8_t> instanced_meshes(const Scene& scene) {
  return instanced_meshes(scene.meshes, scene.instances);
}

// The inverse of a row-major 3x4 affine transform; false when singular or
// not finite.
bool invert_transform(const float m[12], float inv[12]);

// The kernel's entry (KernelInstance) for an instance: both transforms, the
// world scale bound and the mirror flag; bvh_root is the device's to set.
KernelInstance make_kernel_instance(const Instance& instance);

// The box of `b` moved by the transform (its 8 corners' bounds).
Bounds transformed_bounds(const Bounds& b, const float m[12]);

// The mesh moved into world space by the transform: positions, normals (by
// the inverse transpose), tangents (with the bitangent sign flipped by a
// mirror), winding reversed by a mirror as glTF does.
Mesh transformed_mesh(const Mesh& mesh, const float m[12]);

// Throws std::invalid_argument, naming the count, the bytes and the mesh
// with the most copies, when the meshes of the instances whose mesh is not
// shared (shared[mesh] = 0) would take more than limit_bytes as copies.
void realized_copies_fit(const std::vector<Mesh>& meshes, const std::vector<Instance>& instances,
                         const std::vector<uint8_t>& shared, double limit_bytes);

// Where realize_instances' output came from: per output instance, the
// input instance it is; per output mesh, the input instance it copies, or
// -1 for an input mesh.
struct InstanceSources {
  std::vector<uint32_t> instance;
  std::vector<int32_t> mesh;
};

// Every instance whose mesh `share` rejects becomes a world-space mesh of
// its own; a mesh left with no instance is removed (it was drawn only
// through them), and the instances' mesh indices follow. Copies that would
// take more than half of the machine's memory are refused first
// (realized_copies_fit): a small file can instance a mesh many times.
// `share` is asked once per instanced mesh (shared_meshes).
void realize_instances(std::vector<Mesh>& meshes, std::vector<Instance>& instances,
                       const std::function<bool(const Mesh&)>& share, InstanceSources* sources = nullptr);
// The predicate's answers, asked once per instanced mesh (a predicate may
// scan the mesh's materials, and a mesh may have thousands of instances):
// 1 where it shares, 0 where it does not or has no instance.
std::vector<uint8_t> shared_meshes(const std::vector<Mesh>& meshes, const std::vector<Instance>& instances,
                                   const std::function<bool(const Mesh&)>& share);
// realize_instances with those answers given.
void realize_instances(std::vector<Mesh>& meshes, std::vector<Instance>& instances,
                       const std::vector<uint8_t>& shared, InstanceSources* sources = nullptr);
inline void realize_instances(Scene& scene, const std::function<bool(const Mesh&)>& share) {
  realize_instances(scene.meshes, scene.instances, share);
}

}  // namespace sdf
