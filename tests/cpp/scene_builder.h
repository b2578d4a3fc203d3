// Small hand-built scenes for render-level tests: axis-aligned quads with
// their own materials, a black environment, an explicit camera.
#pragma once
#include "scene/scene.h"

namespace testscene {

// A quad (two triangles) from corner o along edges a and b; the face normal
// is normalize(cross(a, b)).
inline int add_quad(sdf::Scene& s, float3 o, float3 a, float3 b, const sdf::Material& m) {
  sdf::Mesh mesh;
  mesh.positions = {o, o + a, o + a + b, o + b};
  mesh.indices = {0, 1, 2, 0, 2, 3};
  s.materials.push_back(m);
  mesh.material_ids = {int32_t(s.materials.size() - 1), int32_t(s.materials.size() - 1)};
  mesh.displaced = false;
  s.meshes.push_back(mesh);
  return int(s.meshes.size()) - 1;
}

inline sdf::Material diffuse(float albedo, float3 emission = make_f3(0.0f)) {
  sdf::Material m;
  m.base_color = make_f3(albedo);
  m.roughness = 1.0f;
  m.metallic = 0.0f;
  m.emission = emission;
  return m;
}

inline void black_environment(sdf::Scene& s) {
  s.environment.color = make_f3(0.0f);
  s.has_environment = true;
}

inline sdf::Camera camera(float3 from, float3 to, float3 up, float fov_deg) {
  sdf::Camera c;
  c.position = from;
  c.look_at = to;
  c.up = up;
  c.fov_y_deg = fov_deg;
  return c;
}

// A sun straight down (-y) of the given intensity, a black environment and a
// camera looking down from (0, 4, 0) at the origin with -z up: the set-up of
// the tests that look at quads lying in the y = 0 plane.
inline void sun_from_above(sdf::Scene& s, float intensity) {
  sdf::Light sun;
  sun.type = sdf::LightType::Sun;
  sun.direction = make_f3(0.0f, -1.0f, 0.0f);
  sun.intensity = intensity;
  s.lights.push_back(sun);
  black_environment(s);
  s.camera = camera(make_f3(0.0f, 4.0f, 0.0f), make_f3(0.0f), make_f3(0.0f, 0.0f, -1.0f), 60.0f);
}

}  // namespace testscene
