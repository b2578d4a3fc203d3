// Host-side scene description: meshes and their instances, materials, textures,
// lights, camera and environment. Filled by the glTF loader, the built-in
// default scene, the Python bindings or the Blender add-on; packed into
// PackedPrimitive arrays for the backends by packing.h.
#pragma once
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/math.h"

namespace sdf {

// How texture coordinates outside [0, 1] read (glTF sampler wrapS / wrapT).
enum class TextureWrap { Repeat, ClampToEdge, MirroredRepeat };

// A texture as linear floats, top row first (glTF / OIIO convention).
struct Texture {
  std::string name;
  int width = 0, height = 0, channels = 0;
  std::vector<float> pixels;  // width * height * channels, linear
  TextureWrap wrap_s = TextureWrap::Repeat, wrap_t = TextureWrap::Repeat;
};

struct Material {
  std::string name;
  float3 base_color = make_f3(0.8f);  // linear
  float roughness = 0.5f;
  float metallic = 0.0f;
  float3 emission = make_f3(0.0f);  // linear radiance multiplier (glTF emissiveFactor * strength)
  int base_color_texture = -1;          // index into Scene::textures; RGB(A) multiplied into base_color
  int metallic_roughness_texture = -1;  // glTF convention: G = roughness, B = metallic
  int emissive_texture = -1;
  // Read at hits only (texture mode hit; centroid packing ignores them):
  int normal_texture = -1;   // tangent-space normal map (glTF normalTexture), linear
  float normal_scale = 1.0f;  // normalTexture.scale
  float alpha = 1.0f;         // baseColorFactor's alpha, times the base colour texture's
  bool alpha_mask = false;    // glTF alphaMode MASK: where alpha < alpha_cutoff there is no surface
  float alpha_cutoff = 0.5f;
  int pass_index = 0;  // the material index pass's value for this material (Blender's pass_index), >= 0
  // Surface-space displacement (RenderSettings::displace_space Surface): the
  // base surface moved along its normal by (height - midlevel) * scale,
  // height being channel 0 of this texture at the UV (Cycles' Displacement
  // node: Height, Midlevel, Scale, object units). -1: none.
  int height_texture = -1;
  float height_midlevel = 0.5f;
  float height_scale = 1.0f;
};

// A triangle mesh in world space, or in its object space when instances name
// it (Scene::instances).
struct Mesh {
  std::string name;
  std::vector<float3> positions;
  std::vector<float3> normals;  // empty, or one unit normal per position
  std::vector<float2> uvs;      // empty, or one per position; v = 0 is the top of the image (glTF)
  std::vector<float4> tangents; // empty, or one per position: xyz unit tangent, w = +-1 bitangent sign (glTF TANGENT)
  std::vector<uint32_t> indices;      // 3 per triangle
  std::vector<int32_t> material_ids;  // empty (material 0 / default), or one per triangle
  bool displaced = true;              // false: rendered as plain triangles in sdf mode
  // Ray visibility (Blender's object visibility): camera rays pass through a
  // mesh not visible to the camera, shadow rays through one that casts no
  // shadow; a holdout mesh is a hole in the film (radiance 0, alpha 0).
  bool visible_camera = true, visible_shadow = true, holdout = false;
  int pass_index = 0;  // the object index pass's value for this mesh (Blender's object pass_index), >= 0
  size_t triangle_count() const { return indices.size() / 3; }
};

// One more place a mesh is drawn (glTF nodes sharing a mesh, Blender's
// collection and geometry-nodes instances): the mesh is stored once, in its
// own object space, and each instance moves it by its transform.
struct Instance {
  uint32_t mesh = 0;  // index into Scene::meshes
  // Object to world, row-major 3x4 (the last column the translation); invertible.
  float transform[12] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};
};

enum class LightType { Point, Spot, Sun, Area };

// Units follow glTF KHR_lights_punctual: point/spot intensity in W/sr-like
// radiometric units (radiance scale), sun irradiance, area radiance.
struct Light {
  LightType type = LightType::Point;
  float3 position = make_f3(0.0f);
  float3 direction = make_f3(0.0f, -1.0f, 0.0f);  // the way the light travels (spot, sun, area normal)
  float3 color = make_f3(1.0f);
  float intensity = 1.0f;          // point/spot: radiant intensity; sun: irradiance; area: radiance
  float inner_cone = 0.0f;         // spot, radians
  float outer_cone = 0.7853982f;   // spot, radians
  float radius = 0.0f;             // point/spot soft radius; sun: angular radius in radians
  float3 u_axis = make_f3(1.0f, 0.0f, 0.0f);  // area: half-extent vectors of the rectangle
  float3 v_axis = make_f3(0.0f, 0.0f, 1.0f);
  float spread = SDF_PI;  // area: Blender's spread in radians, (0, pi]; pi is Lambertian
};

enum class Projection { Perspective, Orthographic, Equirectangular };

struct Camera {
  float3 position = make_f3(0.0f, 0.0f, 5.0f);
  float3 look_at = make_f3(0.0f);
  float3 up = make_f3(0.0f, 1.0f, 0.0f);
  float fov_y_deg = 40.0f;               // perspective only
  float shift_x = 0.0f, shift_y = 0.0f;  // lens shift in units of the image height
  float clip_near = 1e-4f, clip_far = SDF_FLT_MAX;
  Projection projection = Projection::Perspective;
  float ortho_scale = 6.0f;  // orthographic: full width of the view in world units (> 0)
  // Thin-lens depth of field (perspective and orthographic); radius 0 is a pinhole.
  float aperture_radius = 0.0f;  // world units, >= 0
  float focus_distance = 10.0f;  // along the viewing direction, > 0
  int aperture_blades = 0;       // 0: round; >= 3: a regular polygon
  float aperture_rotation = 0.0f;  // radians
  float aperture_ratio = 1.0f;     // anamorphic: > 1 narrows the aperture horizontally (Cycles)
};

struct Environment {
  float3 color = make_f3(0.0f);
  float strength = 1.0f;
  int texture = -1;  // equirectangular map, index into Scene::textures
  // World to map directions (row-major 3x3 rotation, d_map = R d_world), for
  // maps in another convention than the kernel's Y-up one (lights.h).
  bool has_rotation = false;
  float rotation[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
};

struct Bounds {
  float3 lo = make_f3(SDF_FLT_MAX);
  float3 hi = make_f3(-SDF_FLT_MAX);
  bool empty() const { return lo.x > hi.x; }
  // As fminf / fmaxf would (a NaN coordinate of p leaves the bound as it
  // is), but inline: GCC keeps fminf a libm call, 6 % of the piece build.
  void grow(float3 p) {
    lo = make_f3(p.x < lo.x ? p.x : lo.x, p.y < lo.y ? p.y : lo.y, p.z < lo.z ? p.z : lo.z);
    hi = make_f3(p.x > hi.x ? p.x : hi.x, p.y > hi.y ? p.y : hi.y, p.z > hi.z ? p.z : hi.z);
  }
  float3 center() const { return (lo + hi) * 0.5f; }
  float diagonal() const { return empty() ? 0.0f : length(hi - lo); }
};

struct Scene {
  std::vector<Mesh> meshes;
  // A mesh that some instance names is drawn only through its instances,
  // never where it stands (scene/instances.h).
  std::vector<Instance> instances;
  std::vector<Material> materials;  // material_ids index here; empty means one default material
  std::vector<Texture> textures;
  std::vector<Light> lights;
  std::optional<Camera> camera;
  Environment environment;
  bool has_environment = false;     // false: the default sky is used if there are no lights
  std::vector<std::string> warnings;  // collected while loading, printed by the callers

  Bounds bounds() const;        // of what is drawn: instanced meshes where their instances put them
  size_t triangle_count() const;  // drawn: an instanced mesh's once per instance
};

// Camera that frames the scene's bounding box (used when a scene has none).
Camera auto_camera(const Bounds& bounds, float aspect);
// Sun and sky added when a scene has no lights and no environment (emissive
// surfaces do not count: a glowing visor does not light a helmet). always:
// the sun in any case, and the sky unless the scene has an environment.
void add_default_lighting(Scene& scene, bool always = false);

}  // namespace sdf
