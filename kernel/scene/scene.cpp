// Scene-wide queries and the defaults a scene gets when its file has no camera
// or lighting of its own.
#include "scene/scene.h"

#include "scene/instances.h"

#include <cmath>

namespace sdf {

namespace {

// The mesh's referenced, finite vertices: a stray unused or NaN vertex would
// otherwise wreck the automatic camera.
Bounds mesh_bounds(const Mesh& m) {
  Bounds b;
  for (uint32_t i : m.indices) {
    if (i >= m.positions.size()) continue;
    const float3 p = m.positions[i];
    if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)) b.grow(p);
  }
  return b;
}

// Per mesh: 1 where an instance names it (names out of range are skipped:
// instanced_meshes() is the check that refuses them).
std::vector<uint8_t> named_by_instances(const Scene& s) {
  std::vector<uint8_t> named(s.meshes.size(), 0u);
  for (const Instance& inst : s.instances)
    if (inst.mesh < s.meshes.size()) named[inst.mesh] = 1u;
  return named;
}

void grow(Bounds& b, const Bounds& other) {
  if (other.empty()) return;
  b.grow(other.lo);
  b.grow(other.hi);
}

}  // namespace

Bounds Scene::bounds() const {
  Bounds b;
  const std::vector<uint8_t> instanced = named_by_instances(*this);
  std::vector<Bounds> object(meshes.size());
  for (size_t i = 0; i < meshes.size(); ++i) {
    object[i] = mesh_bounds(meshes[i]);
    if (!instanced[i]) grow(b, object[i]);
  }
  for (const Instance& inst : instances)
    if (inst.mesh < meshes.size()) grow(b, transformed_bounds(object[inst.mesh], inst.transform));
  return b;
}

size_t Scene::triangle_count() const {
  const std::vector<uint8_t> instanced = named_by_instances(*this);
  size_t n = 0;
  for (size_t i = 0; i < meshes.size(); ++i)
    if (!instanced[i]) n += meshes[i].triangle_count();
  for (const Instance& inst : instances)
    if (inst.mesh < meshes.size()) n += meshes[inst.mesh].triangle_count();
  return n;
}

// Framing: the box's bounding sphere (centre c, radius r) must fit inside the
// narrower of the two view cones, so the camera sits at d = r / sin(half fov)
// from c. That is looser than fitting the box itself, but it holds from any
// direction, so the view angle can be chosen for looks alone.
Camera auto_camera(const Bounds& bounds, float aspect) {
  if (!(aspect > 0.0f) || !std::isfinite(aspect)) aspect = 1.0f;
  float3 center = make_f3(0.0f);
  float radius = 1.0f;
  if (!bounds.empty()) {
    center = bounds.center();
    radius = 0.5f * bounds.diagonal();
    if (!(radius > 0.0f) || !std::isfinite(radius)) radius = 1.0f;  // a single point: a unit view
  }
  Camera cam;
  cam.fov_y_deg = 40.0f;
  const float half_y = 0.5f * cam.fov_y_deg * SDF_PI / 180.0f;
  const float half_x = std::atan(aspect * std::tan(half_y));
  const float half = std::fmin(half_y, half_x);
  const float distance = radius / std::sin(half);
  // A three-quarter view: 30 degrees round from the front (+Z) towards +X and
  // 20 degrees above the horizon, as a photographer would place the camera.
  const float azimuth = 30.0f * SDF_PI / 180.0f, elevation = 20.0f * SDF_PI / 180.0f;
  const float3 dir = make_f3(std::sin(azimuth) * std::cos(elevation), std::sin(elevation),
                             std::cos(azimuth) * std::cos(elevation));
  cam.position = center + dir * distance;
  cam.look_at = center;
  cam.up = make_f3(0.0f, 1.0f, 0.0f);
  // Near plane well in front of the sphere, scaled with the scene so that a
  // tiny model (the bunny is 0.16 units) is not clipped and a big one keeps
  // depth precision.
  cam.clip_near = 1e-3f * distance;
  cam.clip_far = SDF_FLT_MAX;
  return cam;
}

void add_default_lighting(Scene& scene, bool always) {
  if (!always && (!scene.lights.empty() || scene.has_environment)) return;  // the scene has its own light
  Light sun;
  sun.type = LightType::Sun;
  // From upper front left: the direction the light travels is the opposite.
  sun.direction = normalize(make_f3(0.45f, -0.75f, -0.5f));
  sun.color = make_f3(1.0f, 0.95f, 0.86f);  // warm white
  sun.intensity = 2.0f;                     // irradiance
  sun.radius = 0.02f;                       // angular radius (rad): slightly soft shadows
  scene.lights.push_back(sun);
  if (scene.has_environment) return;  // `always`: the scene's own environment stays
  // Soft blue-white sky so the shadow side is not black.
  scene.environment.color = make_f3(0.30f, 0.34f, 0.40f);
  scene.environment.strength = 1.0f;
  scene.environment.texture = -1;
  scene.has_environment = true;
}

}  // namespace sdf
