#include "session/instance_sharing.h"

#include "core/primitive_intersect.h"
#include "scene/instances.h"

namespace sdf {
namespace {

bool material_emits(const Scene& scene, int id) {
  if (id < 0 || size_t(id) >= scene.materials.size()) return false;  // the default material: no emission
  const Material& m = scene.materials[size_t(id)];
  return m.emission.x > 0.0f || m.emission.y > 0.0f || m.emission.z > 0.0f;
}

bool mesh_emits(const Mesh& mesh, const Scene& scene) {
  if (mesh.material_ids.empty()) return material_emits(scene, 0);
  std::vector<uint8_t> seen(scene.materials.size(), 0u);
  for (int32_t id : mesh.material_ids) {
    if (id < 0 || size_t(id) >= seen.size() || seen[size_t(id)]) continue;
    seen[size_t(id)] = 1u;
    if (material_emits(scene, id)) return true;
  }
  return false;
}

}  // namespace

bool instances_share_build(const Mesh& mesh, const Scene& scene, const RenderSettings& settings,
                           const DisplacementParams& displacement) {
  if (settings.device == DeviceKind::Metal) return false;
  if (mesh_emits(mesh, scene)) return false;
  if (settings.mode != RenderMode::Sdf || !mesh.displaced) return true;
  if (settings.surface.space == DisplaceSpace::Surface) return true;
  IntersectParams ip{};
  ip.de_kind = settings.de;
  ip.disp = displacement;
  return field_is_bare_triangle(ip);
}

std::unique_ptr<RealizedMeshes> realize_unshared_instances(const Scene& scene, const RenderSettings& settings,
                                                            const DisplacementParams& displacement) {
  if (scene.instances.empty()) return nullptr;
  auto share = [&](const Mesh& m) { return instances_share_build(m, scene, settings, displacement); };
  const std::vector<uint8_t> shared = shared_meshes(scene.meshes, scene.instances, share);
  bool all_shared = true;
  for (const Instance& inst : scene.instances)
    all_shared = all_shared && inst.mesh < shared.size() && shared[inst.mesh];
  if (all_shared) return nullptr;
  auto out = std::make_unique<RealizedMeshes>();
  out->meshes = scene.meshes;
  out->instances = scene.instances;
  realize_instances(out->meshes, out->instances, shared, &out->sources);
  return out;
}

}  // namespace sdf
