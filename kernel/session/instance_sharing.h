// Which instances share one build of their mesh under a render's settings,
// and the scene's meshes with the others realized (scene/instances.h).
// Shared: plain triangles, surface-space displacement (the height map moves
// with the object, as Cycles' displacement in object space) and sdf mode's
// bare triangle. Realized: world-space displacement (a procedural at world
// points differs at every place), emissive meshes (the emitter list holds
// world-space triangles) and every instance on a device without instancing
// (Metal).
#pragma once
#include <memory>
#include <vector>

#include "core/displacement.h"
#include "host/render.h"
#include "scene/instances.h"
#include "scene/packing.h"
#include "scene/scene.h"

namespace sdf {

bool instances_share_build(const Mesh& mesh, const Scene& scene, const RenderSettings& settings,
                           const DisplacementParams& displacement);

struct RealizedMeshes {
  std::vector<Mesh> meshes;
  std::vector<Instance> instances;
  InstanceSources sources;  // the scene's instance behind each instance and copy
};

// Points the options at the realized meshes and instances (none: left as they are).
inline PackOptions packing_realized(PackOptions options, const RealizedMeshes* realized) {
  if (realized) {
    options.meshes = &realized->meshes;
    options.instances = &realized->instances;
  }
  return options;
}

// Null when the scene's own meshes and instances serve as they are.
std::unique_ptr<RealizedMeshes> realize_unshared_instances(const Scene& scene, const RenderSettings& settings,
                                                            const DisplacementParams& displacement);

}  // namespace sdf
