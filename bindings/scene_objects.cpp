// Python classes for what goes into a scene besides meshes: Material (with an
// optional base colour texture), the four light types and Camera. All are
// immutable values: make a new one to change it.
#include <cmath>
#include <filesystem>

#include "bindings.h"
#include "scene/gltf_loader.h"
#include "scene/texture.h"

namespace sdf::python {
namespace {

// --- textures -----------------------------------------------------------------

std::shared_ptr<const Texture> texture_from_array(const py::handle& obj, const char* name, bool srgb) {
  py::array a = py::module_::import("numpy").attr("asarray")(obj);
  if (a.ndim() == 2) a = a.attr("reshape")(a.shape(0), a.shape(1), 1);
  if (a.ndim() != 3 || a.shape(2) < 1 || a.shape(2) > 4 || a.shape(0) < 1 || a.shape(1) < 1)
    throw py::value_error(std::string(name) + ": expected an image array of shape (H, W), (H, W, 3) or (H, W, 4), got " +
                          repr_str(a.attr("shape")));
  int h = int(a.shape(0)), w = int(a.shape(1)), c = int(a.shape(2));
  char k = a.dtype().kind();
  auto tex = std::make_shared<Texture>();
  if (k == 'u' && (a.itemsize() == 1 || a.itemsize() == 2)) {
    // 8 / 16-bit integers hold sRGB-encoded colour (when srgb), as image files do.
    py::array b = a.itemsize() == 1 ? py::array(convert<uint8_t>(a, name)) : py::array(convert<uint16_t>(a, name));
    try {
      *tex = texture_from_pixels("array", w, h, c, int(8 * a.itemsize()), static_cast<const uint8_t*>(b.data()),
                                 size_t(b.nbytes()), srgb);
    } catch (const SceneError& e) {
      throw py::value_error(std::string(name) + ": " + e.what());
    }
  } else if (k == 'f') {
    // Floats are linear already.
    auto f = convert<float>(a, name);
    tex->name = "array";
    tex->width = w;
    tex->height = h;
    tex->channels = c;
    tex->pixels.assign(f.data(), f.data() + f.size());
  } else {
    throw py::type_error(std::string(name) + ": expected a uint8, uint16 or float image array, got dtype " +
                         repr_str(a.dtype()));
  }
  return tex;
}

std::shared_ptr<const Texture> texture_from_file(const std::string& path, const char* name, bool srgb) {
  check_readable_file(path, name);
  try {
    return std::make_shared<Texture>(load_texture_file(path, srgb));
  } catch (const SceneError& e) {
    if (e.not_found) raise_file_not_found(path, e.what());
    raise_os_error(path, e.what());
  }
}

bool is_path(const py::handle& obj) {
  return py::isinstance<py::str>(obj) || py::hasattr(obj, "__fspath__");
}

std::string fspath(const py::handle& obj) {
  return py::str(py::module_::import("os").attr("fspath")(obj)).cast<std::string>();
}

// --- lights -----------------------------------------------------------------

struct PyLight {
  Light light;
};
struct PyPointLight : PyLight {};
struct PySpotLight : PyLight {};
struct PySunLight : PyLight {};
struct PyAreaLight : PyLight {};

void common_light(Light& l, const Vec3Arg& color, float intensity) {
  l.color = to_color(color.obj, "color", 1e30f);
  check_range("intensity", intensity, 0.0, 1e30);
  l.intensity = intensity;
}

const char* light_doc =
    "Base class of the lights; add them with Scene.add_light. Lights are immutable values.\n\n"
    "Units (as glTF KHR_lights_punctual, radiometric): point and spot intensity is radiant intensity\n"
    "(radiance scale per steradian), sun intensity is irradiance on a surface facing the sun, area\n"
    "intensity is the emitted radiance. color multiplies intensity.";

}  // namespace

py::object light_to_python(const Light& l) {
  switch (l.type) {
    case LightType::Point: return py::cast(PyPointLight{{l}});
    case LightType::Spot: return py::cast(PySpotLight{{l}});
    case LightType::Sun: return py::cast(PySunLight{{l}});
    case LightType::Area: return py::cast(PyAreaLight{{l}});
  }
  return py::none();
}

const Light& light_from_python(const py::handle& obj) {
  if (!py::isinstance<PyLight>(obj))
    throw py::type_error("light: expected a PointLight, SpotLight, SunLight or AreaLight, got " +
                         repr_str(py::type::of(obj)));
  return obj.cast<const PyLight&>().light;
}

std::shared_ptr<const Texture> texture_argument(const py::handle& obj, const char* name, bool srgb) {
  if (obj.is_none()) return nullptr;
  if (is_path(obj)) return texture_from_file(fspath(obj), name, srgb);
  return texture_from_array(obj, name, srgb);
}

void init_scene_objects(py::module_& m) {
  // --- Material ---
  py::class_<PyMaterial>(m, "Material",
                         "A physically based surface (glTF metallic-roughness). Immutable; colours are linear RGB.")
      .def(py::init([](const Vec3Arg& base_color, float roughness, float metallic, const Vec3Arg& emission,
                       const TextureArg& texture, const std::string& name, int64_t pass_index,
                       const TextureArg& height_map, float height_midlevel, float height_scale,
                       const TextureArg& metallic_roughness_texture, const TextureArg& emissive_texture,
                       const TextureArg& normal_texture, float normal_scale, float alpha, const std::string& alpha_mode,
                       float alpha_cutoff) {
             PyMaterial pm;
             pm.material.name = name;
             check_range("pass_index", double(pass_index), 0.0, 16777216.0);
             pm.material.pass_index = int(pass_index);
             pm.material.base_color = to_color(base_color.obj, "base_color", 1.0f);
             check_range("roughness", roughness, 0.0, 1.0);
             check_range("metallic", metallic, 0.0, 1.0);
             pm.material.roughness = roughness;
             pm.material.metallic = metallic;
             pm.material.emission = to_color(emission.obj, "emission", 1e30f);
             pm.base_color_texture = texture_argument(texture.obj, "base_color_texture", true);
             if (pm.base_color_texture && is_path(texture.obj)) pm.texture_path = fspath(texture.obj);
             if (!std::isfinite(height_midlevel)) throw py::value_error("height_midlevel: must be finite");
             if (!std::isfinite(height_scale)) throw py::value_error("height_scale: must be finite");
             pm.height_texture = texture_argument(height_map.obj, "height_map", false);
             pm.material.height_midlevel = height_midlevel;
             pm.material.height_scale = height_scale;
             pm.metallic_roughness_texture =
                 texture_argument(metallic_roughness_texture.obj, "metallic_roughness_texture", false);
             pm.emissive_texture = texture_argument(emissive_texture.obj, "emissive_texture", true);
             pm.normal_texture = texture_argument(normal_texture.obj, "normal_texture", false);
             check_range("normal_scale", normal_scale, -1e3, 1e3);
             pm.material.normal_scale = normal_scale;
             check_range("alpha", alpha, 0.0, 1.0);
             pm.material.alpha = alpha;
             if (alpha_mode != "opaque" && alpha_mode != "mask")
               throw py::value_error("alpha_mode: expected 'opaque' or 'mask', got '" + alpha_mode + "'");
             pm.material.alpha_mask = alpha_mode == "mask";
             check_range("alpha_cutoff", alpha_cutoff, 0.0, 1.0);
             pm.material.alpha_cutoff = alpha_cutoff;
             return pm;
           }),
           py::arg("base_color") = py::make_tuple(0.8, 0.8, 0.8), py::arg("roughness") = 0.5f,
           py::arg("metallic") = 0.0f, py::arg("emission") = py::make_tuple(0.0, 0.0, 0.0),
           py::arg("base_color_texture") = py::none(), py::arg("name") = "", py::arg("pass_index") = 0,
           py::arg("height_map") = py::none(), py::arg("height_midlevel") = 0.5f, py::arg("height_scale") = 1.0f,
           py::arg("metallic_roughness_texture") = py::none(), py::arg("emissive_texture") = py::none(),
           py::arg("normal_texture") = py::none(), py::arg("normal_scale") = 1.0f, py::arg("alpha") = 1.0f,
           py::arg("alpha_mode") = "opaque", py::arg("alpha_cutoff") = 0.5f,
           "Material(base_color=(0.8, 0.8, 0.8), roughness=0.5, metallic=0.0, emission=(0, 0, 0),\n"
           "         base_color_texture=None, name='', pass_index=0, height_map=None,\n"
           "         height_midlevel=0.5, height_scale=1.0, metallic_roughness_texture=None,\n"
           "         emissive_texture=None, normal_texture=None, normal_scale=1.0, alpha=1.0,\n"
           "         alpha_mode='opaque', alpha_cutoff=0.5)\n\n"
           "base_color: linear RGB albedo, each in [0, 1].\n"
           "roughness: perceptual roughness in [0, 1].\n"
           "metallic: in [0, 1].\n"
           "emission: linear RGB emitted radiance (>= 0): an emissive material is a light source.\n"
           "base_color_texture: None, an image file path (sRGB-encoded, read through OpenImageIO) or an\n"
           "    array of shape (H, W), (H, W, 3) or (H, W, 4), row 0 at the top: uint8/uint16 arrays are\n"
           "    sRGB-encoded, float arrays linear. It multiplies base_color and is looked up at each\n"
           "    triangle's centroid UV (glTF convention: v = 0 is the top row; Blender callers pass 1 - v).\n"
           "    The pixels are copied when the Material is made.\n"
           "name: a label.\n"
           "pass_index: the value of the material index pass (Image.material_index) where this material\n"
           "    is seen, in [0, 2**24] (Blender's material pass_index); 0 is also the value where nothing\n"
           "    was hit.\n"
           "height_map, height_midlevel, height_scale: this material's displacement in space 'surface'\n"
           "    (Displacement(space='surface')): d = (height - height_midlevel) * height_scale along the\n"
           "    normal, as Cycles' Displacement node (Height, Midlevel, Scale). height_map: None, an image\n"
           "    path (channel 0, values as stored) or a float array (H, W) or (H, W, C), row 0 at the top.\n"
           "The glTF textures, read at every hit (RenderSettings(texture_mode='hit'), the default), each an\n"
           "image path or an array as base_color_texture:\n"
           "metallic_roughness_texture: linear, glTF's layout: G multiplies roughness, B metallic.\n"
           "emissive_texture: sRGB-encoded like base_color_texture; multiplies emission.\n"
           "normal_texture: a linear tangent-space normal map (tangents computed from the UVs), its XY\n"
           "    scaled by normal_scale (Blender's Normal Map Strength).\n"
           "alpha: multiplies the base colour texture's alpha; alpha_mode 'mask': where alpha <\n"
           "    alpha_cutoff there is no surface (glTF MASK); 'opaque' ignores alpha.")
      .def_property_readonly("name", [](const PyMaterial& p) { return p.material.name; }, "The label given when made.")
      .def_property_readonly("has_height_map", [](const PyMaterial& p) { return bool(p.height_texture); },
                             "Whether the material has a height map (space 'surface').")
      .def_property_readonly("pass_index", [](const PyMaterial& p) { return p.material.pass_index; },
                             "The material index pass's value for this material.")
      .def_property_readonly("base_color", [](const PyMaterial& p) { return tup(p.material.base_color); },
                             "Linear RGB base colour.")
      .def_property_readonly("roughness", [](const PyMaterial& p) { return nice(p.material.roughness); }, "Perceptual roughness in [0, 1].")
      .def_property_readonly("metallic", [](const PyMaterial& p) { return nice(p.material.metallic); }, "Metallic factor in [0, 1].")
      .def_property_readonly("emission", [](const PyMaterial& p) { return tup(p.material.emission); },
                             "Linear RGB emitted radiance.")
      .def_property_readonly("base_color_texture",
                             [](const PyMaterial& p) -> py::object {
                               if (!p.base_color_texture) return py::none();
                               if (!p.texture_path.empty()) return py::str(p.texture_path);
                               const Texture& t = *p.base_color_texture;
                               py::array_t<float> a({t.height, t.width, t.channels});
                               std::copy(t.pixels.begin(), t.pixels.end(), a.mutable_data());
                               return std::move(a);
                             },
                             "None, the texture's file path, or (for an array texture) a copy of its linear\n"
                             "float32 pixels, shape (H, W, C).")
      .def("__repr__", [](const PyMaterial& p) {
        const Material& mm = p.material;
        return py::str("Material(name={!r}, base_color={}, roughness={}, metallic={}, emission={}, textured={})")
            .format(mm.name, tup(mm.base_color), nice(mm.roughness), nice(mm.metallic), tup(mm.emission),
                    bool(p.base_color_texture || p.metallic_roughness_texture || p.emissive_texture ||
                         p.normal_texture));
      });

  // --- Lights ---
  py::class_<PyLight>(m, "Light", light_doc)
      .def_property_readonly("color", [](const PyLight& l) { return tup(l.light.color); }, "Linear RGB colour.")
      .def_property_readonly("intensity", [](const PyLight& l) { return nice(l.light.intensity); },
                             "Strength; the unit depends on the light type (see the class docs).")
      .def("__repr__", [](const PyLight& p) {
        const Light& l = p.light;
        const char* names[] = {"PointLight", "SpotLight", "SunLight", "AreaLight"};
        return py::str("{}(position={}, direction={}, color={}, intensity={})")
            .format(names[int(l.type)], tup(l.position), tup(l.direction), tup(l.color), nice(l.intensity));
      });

  py::class_<PyPointLight, PyLight>(m, "PointLight", "A point light (a small sphere when radius > 0).")
      .def(py::init([](const Vec3Arg& position, const Vec3Arg& color, float intensity, float radius) {
             PyPointLight p;
             p.light.type = LightType::Point;
             p.light.position = to_float3(position.obj, "position");
             common_light(p.light, color, intensity);
             check_range("radius", radius, 0.0, 1e30);
             p.light.radius = radius;
             return p;
           }),
           py::arg("position"), py::arg("color") = py::make_tuple(1.0, 1.0, 1.0), py::arg("intensity") = 1.0f,
           py::arg("radius") = 0.0f,
           "PointLight(position, color=(1, 1, 1), intensity=1.0, radius=0.0)\n\n"
           "position: world-space position.\ncolor: linear RGB.\n"
           "intensity: radiant intensity (>= 0); irradiance at distance d is intensity / d^2.\n"
           "radius: radius of the emitting sphere in world units (>= 0; 0 = a point, hard shadows).")
      .def_property_readonly("position", [](const PyLight& l) { return tup(l.light.position); }, "World-space position (the centre, for an area light).")
      .def_property_readonly("radius", [](const PyLight& l) { return nice(l.light.radius); }, "Radius of the emitting sphere in world units (0: a point).");

  py::class_<PySpotLight, PyLight>(m, "SpotLight", "A spot light: a point light limited to a cone.")
      .def(py::init([](const Vec3Arg& position, const Vec3Arg& direction, const Vec3Arg& color, float intensity,
                       float inner_cone, float outer_cone, float radius) {
             PySpotLight p;
             p.light.type = LightType::Spot;
             p.light.position = to_float3(position.obj, "position");
             p.light.direction = to_direction(direction.obj, "direction");
             common_light(p.light, color, intensity);
             check_range("outer_cone", outer_cone, 1e-6, SDF_PI * 0.5);
             check_range("inner_cone", inner_cone, 0.0, outer_cone);
             check_range("radius", radius, 0.0, 1e30);
             p.light.inner_cone = inner_cone;
             p.light.outer_cone = outer_cone;
             p.light.radius = radius;
             return p;
           }),
           py::arg("position"), py::arg("direction"), py::arg("color") = py::make_tuple(1.0, 1.0, 1.0),
           py::arg("intensity") = 1.0f, py::arg("inner_cone") = 0.0f, py::arg("outer_cone") = 0.7853982f,
           py::arg("radius") = 0.0f,
           "SpotLight(position, direction, color=(1, 1, 1), intensity=1.0, inner_cone=0.0,\n"
           "          outer_cone=pi/4, radius=0.0)\n\n"
           "position: world-space position.\ndirection: the way the light shines (normalised here).\n"
           "color: linear RGB.\n"
           "intensity: radiant intensity on the axis (>= 0).\n"
           "inner_cone, outer_cone: half-angles in radians (glTF convention): full intensity inside\n"
           "    inner_cone, falling to zero at outer_cone; 0 <= inner_cone <= outer_cone <= pi/2.\n"
           "radius: radius of the emitting sphere (>= 0).")
      .def_property_readonly("position", [](const PyLight& l) { return tup(l.light.position); }, "World-space position (the centre, for an area light).")
      .def_property_readonly("direction", [](const PyLight& l) { return tup(l.light.direction); }, "Unit direction the light travels.")
      .def_property_readonly("inner_cone", [](const PyLight& l) { return nice(l.light.inner_cone); }, "Half-angle of full intensity, radians.")
      .def_property_readonly("outer_cone", [](const PyLight& l) { return nice(l.light.outer_cone); }, "Half-angle where the intensity reaches zero, radians.")
      .def_property_readonly("radius", [](const PyLight& l) { return nice(l.light.radius); }, "Radius of the emitting sphere in world units (0: a point).");

  py::class_<PySunLight, PyLight>(m, "SunLight", "A distant light (the sun): parallel rays from one direction.")
      .def(py::init([](const Vec3Arg& direction, const Vec3Arg& color, float intensity, float angle) {
             PySunLight p;
             p.light.type = LightType::Sun;
             p.light.direction = to_direction(direction.obj, "direction");
             common_light(p.light, color, intensity);
             check_range("angle", angle, 0.0, SDF_PI * 0.5);
             p.light.radius = 0.5f * angle;  // the kernel stores the angular radius
             return p;
           }),
           py::arg("direction"), py::arg("color") = py::make_tuple(1.0, 1.0, 1.0), py::arg("intensity") = 1.0f,
           py::arg("angle") = 0.0f,
           "SunLight(direction, color=(1, 1, 1), intensity=1.0, angle=0.0)\n\n"
           "direction: the way the light travels (from the sun towards the scene), normalised here.\n"
           "color: linear RGB.\n"
           "intensity: irradiance on a surface facing the sun (>= 0).\n"
           "angle: angular DIAMETER of the sun disc in radians, in [0, pi/2] (as Blender's Sun 'Angle';\n"
           "    0 = hard shadows).")
      .def_property_readonly("direction", [](const PyLight& l) { return tup(l.light.direction); }, "Unit direction the light travels.")
      .def_property_readonly("angle", [](const PyLight& l) { return nice(2.0f * l.light.radius); }, "Angular diameter of the sun disc, radians.");

  py::class_<PyAreaLight, PyLight>(m, "AreaLight", "A rectangular area light, emitting from one side.")
      .def(py::init([](const Vec3Arg& position, const Vec3Arg& u_axis, const Vec3Arg& v_axis, const Vec3Arg& color,
                       float intensity, float spread) {
             PyAreaLight p;
             check_range("spread", spread, 1e-4, SDF_PI);
             p.light.spread = spread;
             p.light.type = LightType::Area;
             p.light.position = to_float3(position.obj, "position");
             p.light.u_axis = to_float3(u_axis.obj, "u_axis");
             p.light.v_axis = to_float3(v_axis.obj, "v_axis");
             float3 n = cross(p.light.u_axis, p.light.v_axis);
             if (!(length(n) > 1e-20f))
               throw py::value_error("u_axis, v_axis: must be non-zero and not parallel");
             p.light.direction = normalize(n);
             common_light(p.light, color, intensity);
             return p;
           }),
           py::arg("position"), py::arg("u_axis"), py::arg("v_axis"),
           py::arg("color") = py::make_tuple(1.0, 1.0, 1.0), py::arg("intensity") = 1.0f,
           py::arg("spread") = SDF_PI,
           "AreaLight(position, u_axis, v_axis, color=(1, 1, 1), intensity=1.0, spread=pi)\n\n"
           "position: centre of the rectangle.\n"
           "u_axis, v_axis: HALF-extent vectors: the corners are position +- u_axis +- v_axis; they must\n"
           "    not be parallel. The light emits towards cross(u_axis, v_axis).\n"
           "color: linear RGB.\n"
           "intensity: emitted radiance (>= 0).\n"
           "spread: Blender's Spread in radians, in [1e-4, pi]: pi is a Lambertian emitter; smaller\n"
           "    values focus the light like a soft-box grid, the radiance at angle theta off the normal\n"
           "    scaled by max(tan(s/2) - tan(theta), 0) / (tan(s/2) - s/2) (as Cycles), which keeps the\n"
           "    emitted power.")
      .def_property_readonly("position", [](const PyLight& l) { return tup(l.light.position); }, "World-space position (the centre, for an area light).")
      .def_property_readonly("direction", [](const PyLight& l) { return tup(l.light.direction); },
                             "The emitting side: normalize(cross(u_axis, v_axis)).")
      .def_property_readonly("u_axis", [](const PyLight& l) { return tup(l.light.u_axis); }, "First half-extent vector of the rectangle.")
      .def_property_readonly("v_axis", [](const PyLight& l) { return tup(l.light.v_axis); }, "Second half-extent vector of the rectangle.")
      .def_property_readonly("spread", [](const PyLight& l) { return nice(l.light.spread); },
                             "Spread of the emission in radians (pi: Lambertian).");

  init_camera(m);  // scene_camera.cpp
}

}  // namespace sdf::python
