// Shared declarations of the sdfdisplace Python module: the Python-facing
// wrapper types, argument parsing helpers with errors that name the argument,
// and the per-file init functions called by module.cpp.
#pragma once
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <atomic>
#include <filesystem>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "core/displacement.h"
#include "host/device.h"
#include "host/render.h"
#include "host/settings_check.h"
#include "scene/scene.h"

namespace py = pybind11;

namespace sdf::python {

// --- argument parsing -------------------------------------------------------

std::string repr_str(const py::handle& obj);  // Python repr() as a string
// A float32 value as the Python float of its shortest decimal form, so that
// Displacement(scale=0.01).scale == 0.01 (not 0.009999999776...).
double nice(float f);
py::tuple tup(float3 v);  // (x, y, z) of nice() values

// Raises TypeError / ValueError naming `name` unless obj is a sequence of 3
// finite numbers.
float3 to_float3(const py::handle& obj, const char* name);
// As to_float3, also requiring a non-zero vector; returns it normalised.
float3 to_direction(const py::handle& obj, const char* name);
// Raises ValueError "name = value is out of range [lo, hi]" (the format of the
// kernel's own checks).
void check_range(const char* name, double value, double lo, double hi);
// A finite, non-negative colour (components in [0, hi]).
float3 to_color(const py::handle& obj, const char* name, float hi);

// Counts the input arrays that had to be converted (another dtype, byte order
// or memory layout) before their data could be read; float32 / int32 / uint32
// C-contiguous arrays are read in place and not counted. Exposed to Python as
// _native._conversion_count() so tests can check the zero-copy path.
extern std::atomic<int64_t> conversion_count;

// a as a C-contiguous T array: a itself when it already is one, else a
// converted copy (numpy's unsafe casting; the callers check value ranges).
template <class T>
py::array_t<T, py::array::c_style> convert(const py::array& a, const char* name) {
  auto c = py::array_t<T, py::array::c_style | py::array::forcecast>::ensure(a);
  if (!c) throw py::type_error(std::string(name) + ": cannot convert dtype " + repr_str(a.dtype()));
  return py::reinterpret_borrow<py::array_t<T, py::array::c_style>>(c);
}

// obj as a C-contiguous float32 array of any shape: borrowed when it already
// is one, else converted (and counted); TypeError for non-numeric input.
py::array_t<float, py::array::c_style> float_array(const py::handle& obj, const char* name);
// obj as a C-contiguous float32 array of shape (N, cols) (cols = 0: (N,)),
// borrowed when it already is one, else converted (and counted). TypeError
// for non-numeric input, ValueError for the wrong shape, both naming `name`.
py::array_t<float, py::array::c_style> float_rows(const py::handle& obj, const char* name, int cols);
// obj as a C-contiguous uint32 array of shape (N, cols) (cols = 0: (N,)).
// int32 and uint32 C-contiguous arrays are read in place; other integer
// arrays are converted; negative values raise ValueError. Floating-point
// input raises TypeError (indices must be integers).
py::array_t<uint32_t, py::array::c_style> index_rows(const py::handle& obj, const char* name, int cols);
// Row-major 4x4 matrix (numpy convention: applied as M @ [x, y, z, 1]).
struct Matrix4 {
  float m[4][4];
};
Matrix4 to_matrix4(const py::handle& obj, const char* name);

// [[noreturn]] helpers raising Python OSError subclasses with errno and filename.
[[noreturn]] void raise_file_not_found(const std::string& path, const std::string& what);
[[noreturn]] void raise_os_error(const std::string& path, const std::string& message);
// FileNotFoundError / IsADirectoryError / PermissionError unless `path` is a
// readable regular file.
void check_readable_file(const std::string& path, const char* name);

// --- wrapper types ----------------------------------------------------------

// A Material as the user describes it: the texture is loaded (and validated)
// when the Material is made, and copied into a scene when first used there.
struct PyMaterial {
  Material material;  // base_color_texture and height_texture left at -1 until added to a scene
  std::shared_ptr<const Texture> base_color_texture;
  std::shared_ptr<const Texture> metallic_roughness_texture, emissive_texture, normal_texture;  // read at hits
  std::shared_ptr<const Texture> height_texture;  // surface-space displacement's height map
  std::string texture_path;  // where the texture came from, if a file
};

struct PyScene {
  Scene scene;
  int default_material = -1;     // index of the material meshes without one share
  int environment_texture = -1;  // the slot set_environment fills (reused when called again)
  // Textures already copied into scene.textures, by their source object
  // (weak: compared by owner, so a freed texture's address is never mistaken).
  std::vector<std::pair<std::weak_ptr<const Texture>, int>> texture_index;
  std::shared_ptr<std::atomic<int>> busy = std::make_shared<std::atomic<int>>(0);
  // Raises RuntimeError while a render or intersect reads the scene.
  void check_not_busy(const char* what) const;
  int material_index(const PyMaterial& m);  // appends it (and its textures)
  int texture_slot(const std::shared_ptr<const Texture>& t);  // index in scene.textures, copied once
};

// Marks a scene as read by another thread (render, Tracer construction) so
// mutating methods refuse to run meanwhile.
class BusyScope {
 public:
  explicit BusyScope(const PyScene& s) : busy_(s.busy) { busy_->fetch_add(1); }
  ~BusyScope() { busy_->fetch_sub(1); }
  BusyScope(const BusyScope&) = delete;
  BusyScope& operator=(const BusyScope&) = delete;

 private:
  std::shared_ptr<std::atomic<int>> busy_;
};

// Only ever made by make_displacement and checked by displacement_check.
struct PyDisplacement {
  DisplacementParams params;
  SurfaceDisplacement surface;  // space "surface": the height source (RenderSettings::surface)
};

// settings with the displacement's space and height map (what Python keeps
// on Displacement is a build setting of the C++ session).
RenderSettings with_surface(const RenderSettings& settings, const PyDisplacement& disp);

// Textures, lights (scene_objects.cpp). texture_argument: None, a path or an
// image array (uint8/uint16 sRGB-encoded if srgb, floats linear).
std::shared_ptr<const Texture> texture_argument(const py::handle& obj, const char* name, bool srgb);
py::object light_to_python(const Light& light);
const Light& light_from_python(const py::handle& obj);  // TypeError for other objects

PyDisplacement default_displacement();  // Displacement() with its defaults

// Parsed names shared by render settings and intersect().
RenderMode parse_mode(const std::string& name);
int parse_de(const std::string& name);
Strategy parse_strategy(const py::object& name);  // None: fast
DeviceKind parse_device(const std::string& name);
DefaultLight parse_default_light(const std::string& name);
TextureMode parse_texture_mode(const std::string& name);
const char* mode_name(RenderMode mode);
const char* strategy_name(Strategy strategy);
std::string de_name(int de);

// render.cpp / renderer.cpp: an Image as a Python sdfdisplace.Image (owning
// it; the arrays view its buffers), and the Python callables of render() and
// Renderer as the C++ callbacks (each re-acquires the GIL; progress takes
// (fraction) or (fraction, phase) by the callable's signature; Ctrl-C
// cancels). TypeError / ValueError naming the argument for bad values.
py::object image_to_python(Image&& image);
RenderCallbacks python_callbacks(const py::object& progress, const py::object& preview, double preview_interval,
                                 bool keep_partial);
const RenderSettings& settings_from(const py::object& obj, std::optional<RenderSettings>& fallback);
const PyDisplacement& displacement_from(const py::object& obj, std::optional<PyDisplacement>& fallback);

// region_args.cpp: RenderSettings.region (x0, x1, y0, y1 fractions) and
// pixel_region (x0, y0, x1, y1 pixels) from None or four values (TypeError /
// ValueError naming the argument), and back as tuples or None.
std::optional<CropWindow> to_region(const py::object& obj);
std::optional<PixelRect> to_pixel_region(const py::object& obj);
py::object region_tuple(const RenderSettings& s);
py::object pixel_region_tuple(const RenderSettings& s);

// --- init functions, one per binding file ------------------------------------
void init_scene(py::module_& m);
void init_scene_objects(py::module_& m);
void init_camera(py::module_& m);  // called by init_scene_objects

// Sets one RenderSettings field through a copy, so a rejected value (settings_check.h's
// ValueError) leaves the settings as they were.
template <class F>
void update_settings(RenderSettings& s, F&& set) {
  RenderSettings t = s;
  set(t);
  check_render_settings(t);
  s = t;
}

// film.cpp: RenderSettings' filter, exposure and mist arguments (ValueError
// for unknown names; ranges are checked with the other settings).
extern const char* film_settings_doc;
void apply_film_args(RenderSettings& s, const std::string& filter, float filter_width, float exposure,
                     float mist_start, float mist_depth, const std::string& mist_falloff);
void def_film_settings(py::class_<RenderSettings>& rs);
std::string film_repr(const RenderSettings& s);
void init_displacement(py::module_& m);
void init_render(py::module_& m);
void init_intersect(py::module_& m);
void init_renderer(py::module_& m);

}  // namespace sdf::python

// --- loosely typed arguments ------------------------------------------------
// Arguments that accept any object at call time and are checked in the function
// body, so a bad value raises TypeError / ValueError naming the argument instead
// of pybind11's generic "incompatible function arguments". The name only serves
// the signatures that help() shows.
#define SDF_LOOSE_ARG(Type, Name)                                                          \
  namespace sdf::python {                                                                  \
  struct Type {                                                                            \
    py::object obj;                                                                        \
  };                                                                                       \
  }                                                                                        \
  namespace pybind11::detail {                                                             \
  template <>                                                                              \
  struct type_caster<sdf::python::Type> {                                                 \
    PYBIND11_TYPE_CASTER(sdf::python::Type, const_name(Name));                             \
    bool load(handle src, bool) {                                                          \
      value.obj = reinterpret_borrow<object>(src);                                         \
      return true;                                                                         \
    }                                                                                      \
    static handle cast(const sdf::python::Type& v, return_value_policy, handle) {          \
      return v.obj.inc_ref();                                                              \
    }                                                                                      \
  };                                                                                       \
  }
SDF_LOOSE_ARG(Vec3Arg, "tuple[float, float, float]")
SDF_LOOSE_ARG(OptVec3Arg, "tuple[float, float, float] | None")
SDF_LOOSE_ARG(ArrayArg, "numpy.ndarray")
SDF_LOOSE_ARG(OptArrayArg, "numpy.ndarray | None")
SDF_LOOSE_ARG(MatrixArg, "numpy.ndarray[4, 4]")
SDF_LOOSE_ARG(OptMatrixArg, "numpy.ndarray[4, 4] | None")
SDF_LOOSE_ARG(OptMatrix3Arg, "numpy.ndarray[3, 3] | None")
SDF_LOOSE_ARG(TextureArg, "str | os.PathLike | numpy.ndarray | None")
SDF_LOOSE_ARG(OptPathArg, "str | os.PathLike | None")
SDF_LOOSE_ARG(CallableArg, "Callable[[float], bool | None] | None")
SDF_LOOSE_ARG(ProgressArg, "Callable[[float], bool | None] | Callable[[float, str], bool | None] | None")
SDF_LOOSE_ARG(PreviewArg, "Callable[[Image], None] | None")
SDF_LOOSE_ARG(RegionArg, "tuple[float, float, float, float] | None")
SDF_LOOSE_ARG(PixelRegionArg, "tuple[int, int, int, int] | None")
SDF_LOOSE_ARG(MaterialArg, "Material | None")
SDF_LOOSE_ARG(MaterialListArg, "list[Material] | None")
SDF_LOOSE_ARG(LightArg, "Light")
SDF_LOOSE_ARG(CameraArg, "Camera | None")
SDF_LOOSE_ARG(SettingsArg, "RenderSettings | None")
SDF_LOOSE_ARG(DisplacementArg, "Displacement | None")
SDF_LOOSE_ARG(TmaxArg, "float | numpy.ndarray")
SDF_LOOSE_ARG(OffsetArg, "float | None")
SDF_LOOSE_ARG(StrategyArg, "str | None")
#undef SDF_LOOSE_ARG

namespace sdf::python {
// Scene.set_environment (scene_environment.cpp).
void set_environment(PyScene& s, const OptVec3Arg& color, const OptPathArg& path, float strength,
                     const OptArrayArg& pixels, const OptMatrix3Arg& rotation);
}  // namespace sdf::python
