// The Scene class: glTF loading, meshes from numpy arrays (read in place when
// they are float32 / int32 / uint32 and C-contiguous), materials, lights,
// environment and camera.
#include <algorithm>
#include <cmath>
#include <cstring>

#include "bindings.h"
#include "scene/default_scene.h"
#include "scene/gltf_loader.h"
#include "scene/instances.h"

namespace sdf::python {
namespace {

// A row-major affine 4x4 matrix as the scene's 3x4 (ValueError unless the
// last row is (0, 0, 0, 1) and the matrix invertible).
Instance instance_of(const Matrix4& t, const char* name) {
  const auto& m = t.m;
  if (m[3][0] != 0.0f || m[3][1] != 0.0f || m[3][2] != 0.0f || m[3][3] != 1.0f)
    throw py::value_error(std::string(name) + ": the last row must be (0, 0, 0, 1) (an affine matrix)");
  Instance inst;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) inst.transform[4 * r + c] = m[r][c];
  float inverse[12];
  if (!invert_transform(inst.transform, inverse))
    throw py::value_error(std::string(name) + ": the matrix is singular");
  return inst;
}

// Moves the mesh by the matrix: positions, normals by the inverse transpose,
// a mirror's winding flipped (transformed_mesh).
void apply_transform(const Matrix4& t, Mesh& mesh) { mesh = transformed_mesh(mesh, instance_of(t, "transform").transform); }

// Copies an (N, K) float32 array into a vector of K-float structs.
template <class V>
std::vector<V> copy_rows(const py::array_t<float, py::array::c_style>& a) {
  static_assert(sizeof(V) % sizeof(float) == 0, "float rows");
  std::vector<V> out(size_t(a.shape(0)));
  if (!out.empty()) std::memcpy(out.data(), a.data(), out.size() * sizeof(V));
  return out;
}

void check_rows(const py::array& a, const char* name, py::ssize_t n, const char* per) {
  if (a.shape(0) != n)
    throw py::value_error(std::string(name) + ": expected " + std::to_string(n) + " rows (one per " + per +
                          "), got " + std::to_string(a.shape(0)));
}

const PyMaterial& as_material(const py::handle& obj, const char* name) {
  if (!py::isinstance<PyMaterial>(obj))
    throw py::type_error(std::string(name) + ": expected an sdfdisplace.Material, got " +
                         repr_str(py::type::of(obj)));
  return obj.cast<const PyMaterial&>();
}

// add_mesh's material arguments, checked before anything is added: the
// materials used and, per triangle, an index into that list.
struct MaterialPlan {
  std::vector<const PyMaterial*> used;  // empty: the scene's default material
  std::vector<uint32_t> local;          // per triangle; empty: all use used[0]
};

MaterialPlan plan_materials(size_t triangles, const MaterialArg& material_arg, const OptArrayArg& material_ids,
                            const MaterialListArg& materials_arg) {
  const py::object &material = material_arg.obj, &materials = materials_arg.obj;
  bool has_ids = !material_ids.obj.is_none(), has_list = !materials.is_none();
  if (!material.is_none() && (has_list || has_ids))
    throw py::value_error("material: give either material or materials (with material_ids), not both");
  if (has_ids && !has_list) throw py::value_error("material_ids: needs materials=[...] to index into");
  MaterialPlan plan;
  if (!material.is_none()) plan.used.push_back(&as_material(material, "material"));
  if (!has_list) return plan;
  if (!py::isinstance<py::sequence>(materials) || py::isinstance<py::str>(materials))
    throw py::type_error("materials: expected a list of sdfdisplace.Material");
  for (const py::handle& h : py::sequence(materials)) plan.used.push_back(&as_material(h, "materials"));
  if (plan.used.empty()) throw py::value_error("materials: the list is empty");
  if (!has_ids && plan.used.size() > 1)
    throw py::value_error("material_ids: required when materials has more than one entry");
  if (has_ids) {
    auto ids = index_rows(material_ids.obj, "material_ids", 0);
    check_rows(ids, "material_ids", py::ssize_t(triangles), "triangle");
    plan.local.assign(ids.data(), ids.data() + ids.size());
    for (uint32_t id : plan.local)
      if (id >= plan.used.size())
        throw py::value_error("material_ids: value " + std::to_string(id) + " is out of range [0, " +
                              std::to_string(plan.used.size() - 1) + "] (indices into materials)");
  }
  return plan;
}

// Adds the planned materials to the scene; per-triangle scene indices.
std::vector<int32_t> commit_materials(PyScene& s, const MaterialPlan& plan, size_t triangles) {
  std::vector<int32_t> scene_index;
  for (const PyMaterial* pm : plan.used) scene_index.push_back(s.material_index(*pm));
  if (scene_index.empty()) {
    if (s.default_material < 0) s.default_material = s.material_index(PyMaterial{});
    scene_index.push_back(s.default_material);
  }
  if (plan.local.empty()) return std::vector<int32_t>(triangles, scene_index[0]);
  std::vector<int32_t> ids(triangles);
  for (size_t i = 0; i < triangles; ++i) ids[i] = scene_index[plan.local[i]];
  return ids;
}

int add_mesh(PyScene& s, const ArrayArg& positions, const ArrayArg& indices, const OptArrayArg& uvs,
             const OptArrayArg& normals, const OptMatrixArg& transform, const MaterialArg& material,
             const OptArrayArg& material_ids, const MaterialListArg& materials, const std::string& name,
             bool displaced, bool visible_camera, bool visible_shadow, bool holdout, int64_t pass_index) {
  s.check_not_busy("add_mesh");
  check_range("pass_index", double(pass_index), 0.0, 16777216.0);
  auto pos = float_rows(positions.obj, "positions", 3);
  auto idx = index_rows(indices.obj, "indices", 3);
  const py::ssize_t n = pos.shape(0);
  Mesh mesh;
  mesh.name = name;
  mesh.displaced = displaced;
  mesh.visible_camera = visible_camera;
  mesh.visible_shadow = visible_shadow;
  mesh.holdout = holdout;
  mesh.pass_index = int(pass_index);
  mesh.positions = copy_rows<float3>(pos);
  mesh.indices.resize(size_t(idx.size()));
  if (!mesh.indices.empty()) std::memcpy(mesh.indices.data(), idx.data(), mesh.indices.size() * sizeof(uint32_t));
  if (!mesh.indices.empty()) {
    uint32_t hi = *std::max_element(mesh.indices.begin(), mesh.indices.end());
    if (py::ssize_t(hi) >= n)
      throw py::value_error("indices: value " + std::to_string(hi) + " is out of range [0, " +
                            std::to_string(n - 1) + "] (rows of positions)");
  }
  if (!uvs.obj.is_none()) {
    auto a = float_rows(uvs.obj, "uvs", 2);
    check_rows(a, "uvs", n, "position");
    mesh.uvs = copy_rows<float2>(a);
  }
  if (!normals.obj.is_none()) {
    auto a = float_rows(normals.obj, "normals", 3);
    check_rows(a, "normals", n, "position");
    mesh.normals = copy_rows<float3>(a);
  }
  if (!transform.obj.is_none()) apply_transform(to_matrix4(transform.obj, "transform"), mesh);
  // Nothing is added to the scene unless every argument was good.
  MaterialPlan plan = plan_materials(mesh.triangle_count(), material, material_ids, materials);
  mesh.material_ids = commit_materials(s, plan, mesh.triangle_count());
  s.scene.meshes.push_back(std::move(mesh));
  return int(s.scene.meshes.size()) - 1;
}

PyScene load(const std::string& path) {
  check_readable_file(path, "path");
  PyScene s;
  try {
    py::gil_scoped_release release;
    s.scene = load_gltf(path);
  } catch (const SceneError& e) {
    if (e.not_found) raise_file_not_found(path, e.what());
    raise_os_error(path, e.what());
  }
  return s;
}

}  // namespace

void PyScene::check_not_busy(const char* what) const {
  if (busy->load() > 0)
    throw std::runtime_error(std::string(what) + ": the scene is being rendered or traced in another thread");
}

int PyScene::texture_slot(const std::shared_ptr<const Texture>& t) {
  auto found = std::find_if(texture_index.begin(), texture_index.end(),
                            [&](const auto& e) { return !e.first.owner_before(t) && !t.owner_before(e.first); });
  if (found != texture_index.end()) return found->second;
  scene.textures.push_back(*t);
  texture_index.emplace_back(t, int(scene.textures.size()) - 1);
  return int(scene.textures.size()) - 1;
}

int PyScene::material_index(const PyMaterial& pm) {
  Material m = pm.material;
  if (pm.base_color_texture) m.base_color_texture = texture_slot(pm.base_color_texture);
  if (pm.metallic_roughness_texture) m.metallic_roughness_texture = texture_slot(pm.metallic_roughness_texture);
  if (pm.emissive_texture) m.emissive_texture = texture_slot(pm.emissive_texture);
  if (pm.normal_texture) m.normal_texture = texture_slot(pm.normal_texture);
  if (pm.height_texture) m.height_texture = texture_slot(pm.height_texture);
  scene.materials.push_back(m);
  return int(scene.materials.size()) - 1;
}

void init_scene(py::module_& m) {
  py::class_<PyScene>(m, "Scene",
                      "Triangle meshes in world space with materials, lights, an environment and a camera.\n\n"
                      "Build one with Scene() and add_mesh / add_light / set_environment / set_camera, or\n"
                      "load a glTF file with Scene.load(path). Meshes, materials and textures are copied into\n"
                      "the scene (it owns its data). A scene that has no lights, no environment and nothing\n"
                      "emissive is rendered with a default sun and sky; one without a camera gets a\n"
                      "three-quarter view framing its bounds.")
      .def(py::init<>(), "Scene(): an empty scene.")
      .def_static("load", [](const std::filesystem::path& p) { return load(p.string()); }, py::arg("path"),
                  "Scene.load(path) -> Scene\n\n"
                  "path: a .gltf or .glb file (str or os.PathLike).\n"
                  "Reads a glTF 2.0 file (.gltf or .glb, Y-up): every triangle mesh of the default scene\n"
                  "flattened to world space, its metallic-roughness materials and textures, punctual lights\n"
                  "and the first perspective camera. Unsupported content is skipped with a line in\n"
                  "Scene.warnings. Raises FileNotFoundError if the file does not exist, OSError if it (or a\n"
                  "file it references) cannot be read or parsed.")
      .def_static("default", [] {
             PyScene s;
             s.scene = make_default_scene();
             return s;
           },
           "Scene.default() -> Scene\n\nThe built-in scene: a smooth head-like model about 2 units tall "
           "on a floor (Y up),\nwith a sun, sky and camera. Mesh 0 is the model (displaced), mesh 1 the floor "
           "(not displaced).")
      .def("add_mesh", &add_mesh, py::arg("positions"), py::arg("indices"), py::arg("uvs") = py::none(),
           py::arg("normals") = py::none(), py::arg("transform") = py::none(), py::arg("material") = py::none(),
           py::arg("material_ids") = py::none(), py::arg("materials") = py::none(), py::arg("name") = "",
           py::arg("displaced") = true, py::arg("visible_camera") = true, py::arg("visible_shadow") = true,
           py::arg("holdout") = false, py::arg("pass_index") = 0,
           "add_mesh(positions, indices, uvs=None, normals=None, transform=None, material=None,\n"
           "         material_ids=None, materials=None, name='', displaced=True, visible_camera=True,\n"
           "         visible_shadow=True, holdout=False, pass_index=0) -> int\n\n"
           "Adds a triangle mesh and returns its index.\n\n"
           "positions: (N, 3) float32 vertex positions.\n"
           "indices: (M, 3) int32 or uint32 vertex indices, each in [0, N-1].\n"
           "uvs: optional (N, 2) float32 texture coordinates, glTF convention (v = 0 is the top row of\n"
           "    the image; Blender callers pass 1 - v).\n"
           "normals: optional (N, 3) float32 vertex normals (smooth shading).\n"
           "transform: optional 4x4 affine matrix, row-major, applied to column vectors (numpy\n"
           "    M @ [x, y, z, 1]); normals get its inverse transpose.\n"
           "material: one Material for the whole mesh (default: a grey Material()).\n"
           "materials, material_ids: a list of Materials and an (M,) int32 array of indices into it, one per\n"
           "    triangle (material_ids may be left out when the list has one entry).\n"
           "name: a label.\n"
           "displaced: False renders the mesh as plain triangles (a floor, say) even in sdf mode.\n"
           "visible_camera: False: camera rays pass through the mesh (it still shows in reflections,\n"
           "    casts shadows and emits light), as Blender's Ray Visibility > Camera.\n"
           "visible_shadow: False: the mesh casts no shadow (shadow rays pass through it).\n"
           "holdout: True: the mesh is a hole in the film where the camera sees it directly: radiance 0\n"
           "    and alpha 0 there (Blender's holdout; the alpha shows with\n"
           "    RenderSettings(transparent_background=True), which is what gives alpha at all: without\n"
           "    it alpha is 1 everywhere and the hole is black). Reflections and shadows see it as a\n"
           "    normal mesh.\n"
           "pass_index: the value of the object index pass (Image.object_index) where the mesh is seen,\n"
           "    in [0, 2**24] (Blender's object pass_index; 0 is also the value where nothing was hit).\n\n"
           "The arrays are copied into the scene. float32 / int32 / uint32 C-contiguous arrays are read\n"
           "in place (no intermediate copy); other numeric dtypes or layouts are converted first.\n"
           "Raises TypeError for non-numeric arrays (or float indices), ValueError for wrong shapes or\n"
           "out-of-range indices; on error the scene is left unchanged.")
      .def("add_instance",
           [](PyScene& s, int64_t mesh, const MatrixArg& transform) {
             s.check_not_busy("add_instance");
             if (mesh < 0 || uint64_t(mesh) >= s.scene.meshes.size())
               throw py::index_error("add_instance: mesh " + std::to_string(mesh) + " does not exist (the scene has " +
                                     std::to_string(s.scene.meshes.size()) + " meshes)");
             Instance inst = instance_of(to_matrix4(transform.obj, "transform"), "transform");
             inst.mesh = uint32_t(mesh);
             s.scene.instances.push_back(inst);
             return s.scene.instances.size() - 1;
           },
           py::arg("mesh"), py::arg("transform"),
           "add_instance(mesh, transform) -> int\n\n"
           "Draws mesh `mesh` (an index add_mesh returned) once more, moved by `transform` (a 4x4\n"
           "affine matrix, row-major, as add_mesh's), and returns the instance's index. A mesh with\n"
           "instances is drawn only through them, not where it stands: give it an identity instance\n"
           "to keep that place too. Instances share one build of the mesh (its prims, prisms and BVH)\n"
           "in triangles mode and with surface-space displacement, where the height map moves with\n"
           "each instance (object units, as Cycles' displacement); world-space displacement and\n"
           "emissive meshes are built once per instance (realized), the same image either way.\n"
           "Raises IndexError for a mesh that does not exist, ValueError for a singular or\n"
           "non-affine matrix.")
      .def_property_readonly("instance_count", [](const PyScene& s) { return s.scene.instances.size(); },
                             "Number of instances (add_instance, glTF nodes sharing a mesh).")
      .def("add_light",
           [](PyScene& s, const LightArg& light) {
             s.check_not_busy("add_light");
             s.scene.lights.push_back(light_from_python(light.obj));
             return int(s.scene.lights.size()) - 1;
           },
           py::arg("light"),
           "add_light(light) -> int\n\nlight: a PointLight, SpotLight, SunLight or AreaLight, copied into the "
           "scene.\nReturns its index.")
      .def("clear_lights",
           [](PyScene& s) {
             s.check_not_busy("clear_lights");
             s.scene.lights.clear();
           },
           "Removes every light.")
      .def_property_readonly("lights",
                             [](const PyScene& s) {
                               py::list out;
                               for (const Light& l : s.scene.lights) out.append(light_to_python(l));
                               return out;
                             },
                             "The lights, as a new list of copies.")
      .def("set_environment", &set_environment, py::arg("color") = py::none(), py::arg("path") = py::none(),
           py::arg("strength") = 1.0f, py::arg("pixels") = py::none(), py::arg("rotation") = py::none(),
           "set_environment(color=None, path=None, strength=1.0, pixels=None, rotation=None)\n\n"
           "The light from infinitely far away (what rays that leave the scene see).\n"
           "color: linear RGB radiance (>= 0); with a map it multiplies the map (default (1, 1, 1)).\n"
           "path: an equirectangular image file; .exr / .hdr are linear, other formats sRGB-encoded.\n"
           "strength: multiplier (>= 0).\n"
           "pixels: instead of path, an equirectangular map as an (H, W, 3) or (H, W, 4) float array of\n"
           "    linear radiance, row 0 at the TOP (the zenith; Blender's Image.pixels are bottom row first:\n"
           "    flip them); alpha is ignored. Copied.\n"
           "rotation: None, or a 3x3 rotation matrix R (orthonormal, det +1) taking world directions to\n"
           "    the map's frame: the map is looked up at R @ d for a world direction d. The map's own\n"
           "    convention is Y up: direction (x, y, z) is at u = 0.5 + atan2(x, -z) / (2 pi) (u = 0 the\n"
           "    left column), v = acos(y) / pi (v = 0 the top row).\n"
           "    Blender's world (Z up; Cycles' Environment Texture, equirectangular: u = 0.5 -\n"
           "    atan2(y, x) / (2 pi), v = 0.5 + atan2(z, hypot(x, y)) / pi with v = 1 the top row, so +X\n"
           "    is the centre column and +Y a quarter to the left of it) maps with\n"
           "        R = [[0, -1, 0], [0, 0, 1], [-1, 0, 0]]   (map (x, y, z) = (-y_b, z_b, -x_b))\n"
           "    and the image's rows flipped to top-first. A Mapping node in front of the texture that\n"
           "    rotates by a about Z makes it R @ Rz(a) for its Point type (it turns the lookup vector)\n"
           "    and R @ Rz(-a) for Texture (the inverse), Rz(a) the counter-clockwise rotation.\n"
           "A scene with an environment gets no default sky. Black: set_environment(color=(0, 0, 0)).")
      .def("set_camera",
           [](PyScene& s, const CameraArg& camera_arg) {
             const py::object& camera = camera_arg.obj;
             s.check_not_busy("set_camera");
             if (camera.is_none()) {
               s.scene.camera.reset();
               return;
             }
             if (!py::isinstance<Camera>(camera))
               throw py::type_error("camera: expected an sdfdisplace.Camera or None");
             s.scene.camera = camera.cast<Camera>();
           },
           py::arg("camera"),
           "set_camera(camera)\n\ncamera: the Camera to render with (copied); None: frame the scene automatically.")
      .def_property_readonly("camera",
                             [](const PyScene& s) -> py::object {
                               return s.scene.camera ? py::cast(*s.scene.camera) : py::none();
                             },
                             "The scene's Camera (a copy), or None (automatic framing).")
      .def("bounds",
           [](const PyScene& s) -> py::object {
             Bounds b = s.scene.bounds();
             if (b.empty()) return py::none();
             return py::make_tuple(tup(b.lo), tup(b.hi));
           },
           "bounds() -> ((xmin, ymin, zmin), (xmax, ymax, zmax)) or None\n\n"
           "The axis-aligned box of every referenced, finite vertex (undisplaced); None when empty.")
      .def_property_readonly("triangle_count", [](const PyScene& s) { return s.scene.triangle_count(); }, "Triangles drawn over all meshes (an instanced mesh's once per instance).")
      .def_property_readonly("mesh_count", [](const PyScene& s) { return s.scene.meshes.size(); }, "Number of meshes.")
      .def_property_readonly("material_count", [](const PyScene& s) { return s.scene.materials.size(); }, "Number of materials.")
      .def_property_readonly("mesh_names",
                             [](const PyScene& s) {
                               py::list out;
                               for (const Mesh& mesh : s.scene.meshes) out.append(mesh.name);
                               return out;
                             },
                             "The meshes' names, in order.")
      .def_property_readonly("warnings", [](const PyScene& s) { return s.scene.warnings; },
                             "Messages about content skipped while loading.")
      .def("__repr__", [](const PyScene& s) {
        return py::str("Scene(meshes={}, triangles={}, materials={}, lights={}, camera={})")
            .format(s.scene.meshes.size(), s.scene.triangle_count(), s.scene.materials.size(),
                    s.scene.lights.size(), s.scene.camera ? "set" : "auto");
      });
}

}  // namespace sdf::python
