// The built-in scene. The model is an icosphere (even triangle sizes, unlike a
// UV sphere's slivers at the poles, which matters because every triangle is a
// marched box) pushed radially into a head-like pebble by a few smooth bumps.
// Radial offsets keep it star-shaped, so it cannot self-intersect.
#include "scene/default_scene.h"

#include <cmath>

#include "scene/mesh_ops.h"

namespace sdf {

namespace {

// Unit icosahedron, faces wound counter-clockwise seen from outside.
Mesh icosahedron() {
  const float t = (1.0f + std::sqrt(5.0f)) * 0.5f;
  Mesh m;
  const float v[12][3] = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                          {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  for (const auto& p : v) m.positions.push_back(normalize(make_f3(p[0], p[1], p[2])));
  const uint32_t f[20][3] = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                             {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                             {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                             {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (const auto& tri : f) m.indices.insert(m.indices.end(), {tri[0], tri[1], tri[2]});
  return m;
}

// A Gaussian bump on the unit sphere around direction c, with separate widths
// across (wx) and up (wy), so ridges can be long and thin.
float bump(float3 d, float3 c, float wx, float wy) {
  const float3 k = d - normalize(c);
  return std::exp(-(k.x * k.x / (wx * wx) + k.y * k.y / (wy * wy) + k.z * k.z / (wx * wx)));
}

// The head-like shape as a function of the direction from its centre.
float3 shape(float3 d) {
  float r = 1.0f + 0.10f * d.y;                                     // cranium fuller than the jaw
  r += 0.16f * bump(d, make_f3(0.0f, -0.05f, 1.0f), 0.17f, 0.24f);  // nose
  r += 0.07f * bump(d, make_f3(0.0f, 0.28f, 0.96f), 0.45f, 0.10f) *
       clamp(4.0f * d.z, 0.0f, 1.0f);  // brow ridge, faded out towards the sides
  r -= 0.09f * bump(d, make_f3(0.34f, 0.10f, 0.94f), 0.15f, 0.13f);  // eye sockets
  r -= 0.09f * bump(d, make_f3(-0.34f, 0.10f, 0.94f), 0.15f, 0.13f);
  r += 0.05f * bump(d, make_f3(0.0f, -0.62f, 0.78f), 0.25f, 0.20f);  // chin
  r += 0.04f * bump(d, make_f3(0.95f, 0.05f, -0.1f), 0.18f, 0.30f);  // ears, soft
  r += 0.04f * bump(d, make_f3(-0.95f, 0.05f, -0.1f), 0.18f, 0.30f);
  float3 p = d * r;
  const float jaw = std::fmax(0.0f, -d.y);
  p.x *= 0.80f * (1.0f - 0.18f * jaw * jaw);  // narrower than tall, tapering to the chin
  p.z *= 0.88f;
  // A soft flat base to rest on: below y0 heights are compressed smoothly
  // (value and slope continuous at y0).
  const float y0 = -0.86f, k = 0.15f;
  if (p.y < y0) p.y = y0 - k * (1.0f - std::exp(-(y0 - p.y) / k));
  return p;
}

// Area-weighted vertex normals: smooth over the shared vertices.
void compute_normals(Mesh& m) {
  m.normals.assign(m.positions.size(), make_f3(0.0f));
  for (size_t t = 0; t < m.triangle_count(); ++t) {
    const uint32_t a = m.indices[3 * t], b = m.indices[3 * t + 1], c = m.indices[3 * t + 2];
    const float3 n =
        cross(m.positions[b] - m.positions[a], m.positions[c] - m.positions[a]);  // length = 2 area
    m.normals[a] += n;
    m.normals[b] += n;
    m.normals[c] += n;
  }
  for (float3& n : m.normals) n = normalize(n);
}

}  // namespace

Mesh make_default_model(int levels) {
  Mesh m = subdivide_flat(icosahedron(), levels);
  m.name = "clay_head";
  float min_y = SDF_FLT_MAX;
  for (float3& p : m.positions) {
    p = shape(normalize(p));
    min_y = std::fmin(min_y, p.y);
  }
  for (float3& p : m.positions) p.y -= min_y;  // rest on y = 0
  compute_normals(m);
  m.material_ids.assign(m.triangle_count(), 0);
  m.displaced = true;
  return m;
}

Scene make_default_scene() {
  Scene scene;
  Material clay;
  clay.name = "clay";
  clay.base_color = make_f3(0.60f, 0.33f, 0.20f);  // linear; a warm terracotta clay
  clay.roughness = 0.5f;
  Material floor_mat;
  floor_mat.name = "floor";
  floor_mat.base_color = make_f3(0.40f);
  floor_mat.roughness = 0.8f;
  scene.materials = {clay, floor_mat};

  Mesh model = make_default_model();
  Bounds model_bounds;
  for (const float3& p : model.positions) model_bounds.grow(p);
  scene.meshes.push_back(std::move(model));

  // Big enough that its edge stays out of the camera's view (see below), and no
  // bigger: the scene's size sets the renderer's absolute march tolerance.
  const float s = 30.0f;
  Mesh floor;
  floor.name = "floor";
  floor.positions = {make_f3(-s, 0.0f, -s), make_f3(-s, 0.0f, s), make_f3(s, 0.0f, s), make_f3(s, 0.0f, -s)};
  floor.normals.assign(4, make_f3(0.0f, 1.0f, 0.0f));
  floor.uvs = {make_f2(0.0f, 0.0f), make_f2(0.0f, 1.0f), make_f2(1.0f, 1.0f), make_f2(1.0f, 0.0f)};
  floor.indices = {0, 1, 2, 0, 2, 3};  // counter-clockwise seen from above: faces +Y
  floor.material_ids = {1, 1};
  floor.displaced = false;  // the floor stays a plain triangle pair in sdf mode
  scene.meshes.push_back(std::move(floor));

  add_default_lighting(scene);
  // Framed on the model, not the floor (which would push the camera far away);
  // aspect 1 frames by the vertical field of view, so any wider image holds it.
  // Raised from auto_camera's 20 to 28 degrees so that the top of a 40 degree
  // view looks 8 degrees down and meets the floor (about 23 units away) before
  // its edge: no horizon line.
  Camera cam = auto_camera(model_bounds, 1.0f);
  const float distance = length(cam.position - cam.look_at);
  const float azimuth = 30.0f * SDF_PI / 180.0f, elevation = 28.0f * SDF_PI / 180.0f;
  cam.position = cam.look_at + make_f3(std::sin(azimuth) * std::cos(elevation), std::sin(elevation),
                                       std::cos(azimuth) * std::cos(elevation)) *
                                   distance;
  scene.camera = cam;
  return scene;
}

}  // namespace sdf
