// RenderSettings, Image and render(): the render runs with the GIL released;
// the progress callback (and Ctrl-C) is served from the calling thread.
#include <algorithm>
#include <climits>
#include <filesystem>

#include "bindings.h"
#include "host/render_region.h"
#include "session/render_session.h"
#include "host/settings_check.h"
#include "io/image_output.h"

namespace sdf::python {
namespace {

struct PyImage {
  std::shared_ptr<Image> image;  // owns the buffers the arrays view
  py::object color, depth, normal, albedo, prim_id;  // numpy views, or None for an absent layer
  py::object position, shading_normal, emission, object_index, material_index, mist;
};

// A numpy array viewing `data` (no copy), kept alive by `owner`.
template <class T>
py::object view(std::vector<T>& data, std::vector<py::ssize_t> shape, const py::capsule& owner) {
  if (data.empty()) return py::none();
  return py::array_t<T>(shape, data.data(), owner);
}

PyImage wrap(Image&& img) {
  PyImage out;
  out.image = std::make_shared<Image>(std::move(img));
  auto* keep = new std::shared_ptr<Image>(out.image);
  py::capsule owner(keep, [](void* p) { delete static_cast<std::shared_ptr<Image>*>(p); });
  Image& im = *out.image;
  py::ssize_t h = im.height, w = im.width;
  out.color = view(im.color, {h, w, 4}, owner);
  out.depth = view(im.depth, {h, w}, owner);
  out.normal = view(im.normal, {h, w, 3}, owner);
  out.albedo = view(im.albedo, {h, w, 3}, owner);
  out.prim_id = view(im.prim_id, {h, w}, owner);
  out.position = view(im.position, {h, w, 3}, owner);
  out.shading_normal = view(im.shading_normal, {h, w, 3}, owner);
  out.emission = view(im.emission, {h, w, 3}, owner);
  out.object_index = view(im.object_index, {h, w}, owner);
  out.material_index = view(im.material_index, {h, w}, owner);
  out.mist = view(im.mist, {h, w}, owner);
  return out;
}

py::dict stats_dict(const RenderStats& s) {
  py::dict d;
  d["seconds"] = s.seconds;
  d["rays"] = s.rays;
  d["rays_per_second"] = s.rays_per_second;
  d["march_steps"] = s.march_steps;
  d["intersect_calls"] = s.intersect_calls;
  d["primitive_bytes"] = s.primitive_bytes;
  d["bvh_bytes"] = s.bvh_bytes;
  d["samples_done"] = s.samples_done;
  d["time_limited"] = s.time_limited;
  d["cancelled"] = s.cancelled;
  d["build_seconds"] = s.build_seconds;
  py::dict phases;
  phases["packing"] = s.build_phase_seconds[0];
  phases["shell_pieces"] = s.build_phase_seconds[1];
  phases["bvh"] = s.build_phase_seconds[2];
  d["build_phase_seconds"] = phases;
  d["nonfinite_samples"] = s.nonfinite_samples;
  d["warnings"] = py::cast(s.warnings);
  return d;
}

PyImage from_color(const ArrayArg& color) {
  py::array arr = float_array(color.obj, "color");
  if (arr.ndim() != 3 || (arr.shape(2) != 3 && arr.shape(2) != 4) || arr.shape(0) < 1 || arr.shape(1) < 1)
    throw py::value_error("color: expected shape (H, W, 3) or (H, W, 4), got " +
                          repr_str(arr.attr("shape")));
  Image img;
  img.height = int(arr.shape(0));
  img.width = int(arr.shape(1));
  const int c = int(arr.shape(2));
  const float* src = static_cast<const float*>(arr.data());
  size_t n = size_t(img.width) * size_t(img.height);
  img.color.resize(n * 4);
  for (size_t i = 0; i < n; ++i)
    for (int k = 0; k < 4; ++k) img.color[i * 4 + k] = k < c ? src[i * c + k] : 1.0f;
  return wrap(std::move(img));
}

void save(const PyImage& im, const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
  if (ext != ".exr" && ext != ".png")
    throw py::value_error("path: '" + path.string() + "' must end in .exr or .png");
  std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  if (!std::filesystem::is_directory(dir)) raise_file_not_found(dir.string(), "path: no such directory");
  try {
    py::gil_scoped_release release;
    write_image(*im.image, path.string());
  } catch (const std::exception& e) {
    raise_os_error(path.string(), e.what());
  }
}

int narrow(const char* name, int64_t v) {
  if (v < INT_MIN || v > INT_MAX) throw py::value_error(std::string(name) + " = " + std::to_string(v) + " is out of range");
  return int(v);
}

template <class T>
void def_int(py::class_<RenderSettings>& c, const char* name, T RenderSettings::*field, const char* doc) {
  c.def_property(
      name, [field](const RenderSettings& s) { return s.*field; },
      [field, name](RenderSettings& s, int64_t v) { update_settings(s, [&](RenderSettings& t) { t.*field = T(narrow(name, v)); }); },
      doc);
}

RenderSettings make_settings(int64_t width, int64_t height, int64_t spp, int64_t bounces, const std::string& mode,
                             const std::string& de, int64_t seed, int64_t threads, const StrategyArg& strategy,
                             bool smooth_shading, float max_edge, double time_limit, bool transparent_background,
                             const RegionArg& region, const PixelRegionArg& pixel_region, const std::string& filter,
                             float filter_width, float exposure, float mist_start, float mist_depth,
                             const std::string& mist_falloff, bool film_transparent, const std::string& device,
                             const std::string& default_light, const std::string& texture_mode,
                             bool compact_shell, bool lazy_build) {
  RenderSettings s;
  s.compact_shell = compact_shell;
  s.lazy_build = lazy_build;
  s.texture_mode = parse_texture_mode(texture_mode);
  s.device = parse_device(device);
  s.default_light = parse_default_light(default_light);
  s.film_transparent = film_transparent;
  apply_film_args(s, filter, filter_width, exposure, mist_start, mist_depth, mist_falloff);
  s.width = narrow("width", width);
  s.height = narrow("height", height);
  s.spp = narrow("spp", spp);
  s.bounces = narrow("bounces", bounces);
  s.mode = parse_mode(mode);
  s.de = parse_de(de);
  check_range("seed", double(seed), 0.0, 4294967295.0);
  s.seed = uint32_t(seed);
  s.threads = narrow("threads", threads);
  s.strategy = parse_strategy(strategy.obj);
  s.smooth_shading = smooth_shading;
  s.max_edge = max_edge;
  s.time_limit = time_limit;
  s.transparent_background = transparent_background;
  s.region = to_region(region.obj);
  s.pixel_region = to_pixel_region(pixel_region.obj);
  if (s.region && s.pixel_region) throw py::value_error("region and pixel_region: give one, not both");
  check_render_settings(s);
  if (s.region || s.pixel_region) render_rect(s);  // fits this size
  return s;
}

template <class T>
const T& arg_or(const py::object& obj, const char* name, const char* type, std::optional<T>& fallback) {
  if (obj.is_none()) return fallback.emplace();
  if (!py::isinstance<T>(obj))
    throw py::type_error(std::string(name) + ": expected an sdfdisplace." + type + " or None, got " +
                         repr_str(py::type::of(obj)));
  return obj.cast<const T&>();
}

// One code path with Renderer: a RenderSession built and rendered once.
py::object render_py(PyScene& scene, const SettingsArg& settings_arg, const DisplacementArg& disp_arg,
                     const ProgressArg& progress, const PreviewArg& preview, double preview_interval,
                     bool keep_partial) {
  std::optional<RenderSettings> default_settings;
  std::optional<PyDisplacement> default_disp;
  const RenderSettings& settings = settings_from(settings_arg.obj, default_settings);
  const PyDisplacement& disp = displacement_from(disp_arg.obj, default_disp);
  RenderCallbacks callbacks = python_callbacks(progress.obj, preview.obj, preview_interval, keep_partial);
  render_rect(settings);  // a bad region fails before the build
  BusyScope busy(scene);
  Image img;
  {
    py::gil_scoped_release release;
    const RenderSettings build = with_surface(settings, disp);
    RenderSession session(scene.scene, build, disp.params, callbacks);
    img = session.render(build, callbacks);
  }
  return image_to_python(std::move(img));
}

}  // namespace

RenderSettings with_surface(const RenderSettings& settings, const PyDisplacement& disp) {
  RenderSettings s = settings;
  s.surface = disp.surface;
  return s;
}

py::object image_to_python(Image&& image) { return py::cast(wrap(std::move(image))); }

const RenderSettings& settings_from(const py::object& obj, std::optional<RenderSettings>& fallback) {
  return arg_or(obj, "settings", "RenderSettings", fallback);
}

const PyDisplacement& displacement_from(const py::object& obj, std::optional<PyDisplacement>& fallback) {
  if (obj.is_none()) return fallback.emplace(default_displacement());
  return arg_or(obj, "displacement", "Displacement", fallback);
}

void init_render(py::module_& m) {
  py::register_exception<Cancelled>(m, "Cancelled", PyExc_RuntimeError);
  m.attr("Cancelled").attr("__doc__") =
      "Raised by render() when the progress callback returned False. (An exception raised by the\n"
      "callback, or KeyboardInterrupt from Ctrl-C, stops the render too and propagates as itself.)";

  py::class_<RenderSettings> rs(m, "RenderSettings",
                                "How to render: image size, sampling, mode and limits. Every assignment is\n"
                                "checked (ValueError naming the parameter and its allowed range).");
  rs.def(py::init(&make_settings), py::arg("width") = 640, py::arg("height") = 480, py::arg("spp") = 4,
         py::arg("bounces") = 4, py::arg("mode") = "sdf", py::arg("de") = "triangle", py::arg("seed") = 0,
         py::arg("threads") = 0, py::arg("strategy") = py::none(), py::arg("smooth_shading") = true,
         py::arg("max_edge") = 0.0f, py::arg("time_limit") = 0.0, py::arg("transparent_background") = false,
         py::arg("region") = py::none(), py::arg("pixel_region") = py::none(), py::arg("filter") = "box",
         py::arg("filter_width") = 1.0f, py::arg("exposure") = 0.0f, py::arg("mist_start") = 5.0f,
         py::arg("mist_depth") = 25.0f, py::arg("mist_falloff") = "quadratic", py::arg("film_transparent") = false,
         py::arg("device") = "embree", py::arg("default_light") = "auto", py::arg("texture_mode") = "hit",
         py::arg("compact_shell") = false, py::arg("lazy_build") = true,
         (std::string("RenderSettings(width=640, height=480, spp=4, bounces=4, mode='sdf', de='triangle', seed=0,\n"
         "               threads=0, strategy=None, smooth_shading=True, max_edge=0.0, time_limit=0.0,\n"
         "               transparent_background=False, region=None, pixel_region=None, filter='box',\n"
         "               filter_width=1.0, exposure=0.0, mist_start=5.0, mist_depth=25.0,\n"
         "               mist_falloff='quadratic', film_transparent=False, device='embree',\n"
         "               default_light='auto', texture_mode='hit', compact_shell=False,\n"
         "               lazy_build=True)\n\n"
         "width, height: image size in pixels, each in [1, 16384].\n"
         "spp: samples per pixel, in [1, 65536].\n"
         "bounces: maximum path bounces, in [0, 64].\n"
         "mode: 'sdf' (triangles marched with the displacement) or 'triangles' (native Embree\n"
         "    triangles, no displacement: the 1.0x reference).\n"
         "de: per-primitive distance estimator: 'triangle' (exact udTriangle), 'sphere' or 'box'.\n"
         "seed: sampler seed, in [0, 2**32 - 1].\n"
         "threads: worker threads, in [0, 1024]; 0 = all cores.\n"
         "strategy: 'fast' (clipped, over-relaxed marcher; None means this) or 'reference' (the seed\n"
         "    technique: march the whole box).\n"
         "smooth_shading: interpolate vertex normals where meshes have them.\n"
         "default_light: the default sun and sky: 'auto' adds them to a scene without lights and\n"
         "    without an environment (emissive surfaces do not count), 'on' always (the sky only\n"
         "    where the scene has no environment), 'off' never.\n"
         "texture_mode: where material textures are read: 'hit' (at every hit's UV, mip-mapped by\n"
         "    the pixel footprint; normal maps and alpha masks too) or 'centroid' (once per triangle\n"
         "    at its centroid UV, the renderer's behaviour before textures at hits).\n"
         "device: where rays are traced: 'embree' (CPU, the default), 'portable' (the BVH traversal\n"
         "    the GPU backends share, run on the CPU), 'cuda' or 'metal' (when built; an error names\n"
         "    the device when this build or machine lacks it).\n"
         "max_edge: > 0 splits longer triangle edges before packing (world units; 0 = off).\n"
         "compact_shell: every face one shell piece instead of one per side where that is faster\n"
         "    (as Cycles' Use Compact BVH): less memory and a faster build (at a million triangles\n"
         "    about half the pieces and BVH), slower renders where the displacement is tall against\n"
         "    the triangles.\n"
         "lazy_build: on the Embree device, in a scene without instances of 64 regions of 4096\n"
         "    triangles or more (about 262k), rays trace each region through its triangles' own\n"
         "    fields first, and a region builds its shell pieces once those rays have cost a quarter\n"
         "    of their build (merged into one BVH between sample passes): a first image at about the\n"
         "    cost of native triangles, less memory; False: everything is built before it.\n"
         "time_limit: seconds (0 = none) of sample passes, the scene build not counted; the render\n"
         "    stops cleanly with the samples finished so far (Image.stats['samples_done'],\n"
         "    ['time_limited']).\n"
         "transparent_background: alpha 0 where the camera sees the environment (coverage alpha);\n"
         "    False: alpha 1 everywhere.\n"
         "film_transparent: camera rays that miss add no environment: colour 0 there, so with\n"
         "    transparent_background the image is premultiplied by its alpha (Blender's Film >\n"
         "    Transparent). The environment still lights the scene and shows in reflections.\n"
         "region: None (the whole image) or a crop window (x0, x1, y0, y1) of fractions in [0, 1],\n"
         "    x0 < x1, y0 < y1, x left to right and y TOP to bottom (pbrt's --cropwindow). It covers the\n"
         "    pixels x from ceil(width*x0) to ceil(width*x1)-1 and y likewise with height, so windows\n"
         "    that partition [0, 1] partition the pixels.\n"
         "pixel_region: None or (x0, y0, x1, y1) in integer pixels, ends exclusive, y from the top\n"
         "    (0 <= x0 < x1 <= width, 0 <= y0 < y1 <= height). Setting either clears the other.\n"
         "    Only those pixels are traced, each with exactly the samples of the full render, so\n"
         "    tiles of a frame reassemble bit-identically; the Image holds just the region\n"
         "    (Image.data_window, Image.full_size).\n") +
          film_settings_doc)
             .c_str());
  def_int(rs, "width", &RenderSettings::width, "Image width in pixels, [1, 16384].");
  def_int(rs, "height", &RenderSettings::height, "Image height in pixels, [1, 16384].");
  def_int(rs, "spp", &RenderSettings::spp, "Samples per pixel, [1, 65536].");
  def_int(rs, "bounces", &RenderSettings::bounces, "Maximum path bounces, [0, 64].");
  def_int(rs, "threads", &RenderSettings::threads, "Worker threads, [0, 1024]; 0 = all cores.");
  def_film_settings(rs);  // film.cpp
  rs.def_property("seed", [](const RenderSettings& s) { return s.seed; },
                  [](RenderSettings& s, int64_t v) {
                    check_range("seed", double(v), 0.0, 4294967295.0);
                    s.seed = uint32_t(v);
                  },
                  "Sampler seed, [0, 2**32 - 1].")
      .def_property("mode", [](const RenderSettings& s) { return mode_name(s.mode); },
                    [](RenderSettings& s, const std::string& v) { s.mode = parse_mode(v); }, "'sdf' or 'triangles'.")
      .def_property("de", [](const RenderSettings& s) { return de_name(s.de); },
                    [](RenderSettings& s, const std::string& v) { s.de = parse_de(v); },
                    "'triangle', 'sphere' or 'box'.")
      .def_property("strategy", [](const RenderSettings& s) { return strategy_name(s.strategy); },
                    [](RenderSettings& s, const py::object& v) { s.strategy = parse_strategy(v); },
                    "'fast' or 'reference' (None sets 'fast').")
      .def_property("texture_mode", [](const RenderSettings& s) { return texture_mode_name(s.texture_mode); },
                    [](RenderSettings& s, const std::string& v) { s.texture_mode = parse_texture_mode(v); },
                    "'hit' or 'centroid' (see the constructor).")
      .def_property("default_light", [](const RenderSettings& s) { return default_light_name(s.default_light); },
                    [](RenderSettings& s, const std::string& v) { s.default_light = parse_default_light(v); },
                    "'auto', 'on' or 'off': the default sun and sky.")
      .def_property("device", [](const RenderSettings& s) { return device_name(s.device); },
                    [](RenderSettings& s, const std::string& v) { s.device = parse_device(v); },
                    "'embree', 'portable', 'cuda' or 'metal'.")
      .def_readwrite("smooth_shading", &RenderSettings::smooth_shading, "Interpolate vertex normals.")
      .def_readwrite("compact_shell", &RenderSettings::compact_shell,
                     "Every face one shell piece: less memory, a faster build, slower tall displacement.")
      .def_readwrite("lazy_build", &RenderSettings::lazy_build,
                     "Trace each region through its triangles' own fields until building its shell pieces\n"
                     "pays (Embree device, no instances, from 64 regions of 4096 triangles); False:\n"
                     "everything built before the first sample.")
      .def_readwrite("transparent_background", &RenderSettings::transparent_background,
                     "Alpha 0 where the camera sees the environment (else alpha 1 everywhere).")
      .def_readwrite("film_transparent", &RenderSettings::film_transparent,
                     "Camera rays that miss add no environment (Film > Transparent).")
      .def_property("max_edge", [](const RenderSettings& s) { return nice(s.max_edge); },
                    [](RenderSettings& s, float v) { update_settings(s, [&](RenderSettings& t) { t.max_edge = v; }); },
                    "Split longer triangle edges before packing (0 = off).")
      .def_property("time_limit", [](const RenderSettings& s) { return s.time_limit; },
                    [](RenderSettings& s, double v) { update_settings(s, [&](RenderSettings& t) { t.time_limit = v; }); },
                    "Seconds, 0 = none.")
      .def_property("region", &region_tuple,
                    [](RenderSettings& s, const RegionArg& v) {
                      s.region = to_region(v.obj);
                      if (s.region) s.pixel_region.reset();
                    },
                    "None or the crop window (x0, x1, y0, y1): fractions in [0, 1], y from the top;\n"
                    "pixels x from ceil(width*x0) to ceil(width*x1)-1, y likewise. Setting it clears\n"
                    "pixel_region.")
      .def_property("pixel_region", &pixel_region_tuple,
                    [](RenderSettings& s, const PixelRegionArg& v) {
                      s.pixel_region = to_pixel_region(v.obj);
                      if (s.pixel_region) s.region.reset();
                    },
                    "None or (x0, y0, x1, y1): integer pixels, ends exclusive, y from the top (checked\n"
                    "against width and height when rendering). Setting it clears region.")
      .def("__repr__", [](const RenderSettings& s) {
        return py::str("RenderSettings(width={}, height={}, spp={}, bounces={}, mode={!r}, de={!r}, seed={}, "
                       "threads={}, strategy={!r}, device={!r}, smooth_shading={}, max_edge={}, compact_shell={}, "
                       "lazy_build={}, time_limit={}, transparent_background={}, film_transparent={}, region={!r}, "
                       "pixel_region={!r}, {})")
            .format(s.width, s.height, s.spp, s.bounces, mode_name(s.mode), de_name(s.de), s.seed, s.threads,
                    strategy_name(s.strategy), device_name(s.device), s.smooth_shading, nice(s.max_edge),
                    s.compact_shell, s.lazy_build, s.time_limit, s.transparent_background, s.film_transparent,
                    region_tuple(s), pixel_region_tuple(s), film_repr(s));
      });

  py::class_<PyImage>(m, "Image",
                      "A rendered image: linear float layers as numpy arrays, row 0 at the top. The arrays\n"
                      "view the renderer's own buffers (no copy) and stay valid as long as any of them (or\n"
                      "the Image) lives; save() writes what they hold.")
      .def_static("from_color", &from_color, py::arg("color"),
                  "Image.from_color(color) -> Image\n\nAn Image holding only a colour layer (the others are "
                  "None), from an (H, W, 3) or\n(H, W, 4) linear float array (copied; alpha 1 if absent): for "
                  "saving composed images.")
      .def_property_readonly("width", [](const PyImage& i) { return i.image->width; }, "Width in pixels.")
      .def_property_readonly("height", [](const PyImage& i) { return i.image->height; }, "Height in pixels.")
      .def_property_readonly("x_offset", [](const PyImage& i) { return i.image->x_offset; },
                             "Column of the full image where the arrays' first column lies (0 unless a region).")
      .def_property_readonly("y_offset", [](const PyImage& i) { return i.image->y_offset; },
                             "Row of the full image (from the top) where the arrays' first row lies.")
      .def_property_readonly("full_width", [](const PyImage& i) {
        return i.image->full_width > 0 ? i.image->full_width : i.image->width;
      }, "Width of the full image the region belongs to (= width unless a region).")
      .def_property_readonly("full_height", [](const PyImage& i) {
        return i.image->full_height > 0 ? i.image->full_height : i.image->height;
      }, "Height of the full image the region belongs to (= height unless a region).")
      .def_property_readonly("data_window", [](const PyImage& i) {
        const Image& m = *i.image;
        return py::make_tuple(m.x_offset, m.y_offset, m.x_offset + m.width, m.y_offset + m.height);
      }, "(x0, y0, x1, y1): the pixels the arrays hold, ends exclusive, y from the top.")
      .def_property_readonly("full_size", [](const PyImage& i) {
        const Image& m = *i.image;
        return py::make_tuple(m.full_width > 0 ? m.full_width : m.width, m.full_height > 0 ? m.full_height : m.height);
      }, "(W, H): the size of the full image.")
      .def_property_readonly("color", [](const PyImage& i) { return i.color; },
                             "(H, W, 4) float32: linear RGB radiance and alpha (coverage).")
      .def_property_readonly("depth", [](const PyImage& i) { return i.depth; },
                             "(H, W) float32: ray distance of the first hit, inf where nothing was hit.")
      .def_property_readonly("normal", [](const PyImage& i) { return i.normal; },
                             "(H, W, 3) float32: world-space geometric normal of the first hit (0 for none).")
      .def_property_readonly("albedo", [](const PyImage& i) { return i.albedo; },
                             "(H, W, 3) float32: base colour of the first hit, averaged over the samples.")
      .def_property_readonly("prim_id", [](const PyImage& i) { return i.prim_id; },
                             "(H, W) int32: packed primitive index of the first hit, -1 where nothing was hit.")
      .def_property_readonly("position", [](const PyImage& i) { return i.position; },
                             "(H, W, 3) float32: world position of the first hit (first sample), 0 for none.")
      .def_property_readonly("shading_normal", [](const PyImage& i) { return i.shading_normal; },
                             "(H, W, 3) float32: world shading normal of the first hit, facing the camera\n"
                             "(the denoiser's normal), averaged over the samples; 0 for none.")
      .def_property_readonly("emission", [](const PyImage& i) { return i.emission; },
                             "(H, W, 3) float32: emitted radiance the camera sees directly (emissive surfaces\n"
                             "and area lights, not the environment), averaged, exposure applied.")
      .def_property_readonly("object_index", [](const PyImage& i) { return i.object_index; },
                             "(H, W) int32: pass_index of the mesh hit first (Scene.add_mesh), first sample;\n"
                             "0 where nothing was hit.")
      .def_property_readonly("material_index", [](const PyImage& i) { return i.material_index; },
                             "(H, W) int32: pass_index of the material hit first (Material), first sample;\n"
                             "0 where nothing was hit.")
      .def_property_readonly("mist", [](const PyImage& i) { return i.mist; },
                             "(H, W) float32: Blender's mist pass (RenderSettings.mist_*), averaged: 0 near,\n"
                             "1 far and where nothing was hit.")
      .def_property_readonly("stats", [](const PyImage& i) { return stats_dict(i.image->stats); },
                             "dict: seconds, rays, rays_per_second, march_steps, intersect_calls,\n"
                             "primitive_bytes, bvh_bytes, samples_done (the fewest samples of any pixel),\n"
                             "time_limited, cancelled (stopped with keep_partial), build_seconds (packing and\n"
                             "BVH), build_phase_seconds (dict of build_seconds' packing, shell_pieces (or the\n"
                             "surface prisms), bvh), nonfinite_samples (NaN or Inf samples, discarded), warnings\n"
                             "(list of str).")
      .def("save", &save, py::arg("path"),
           "save(path)\n\nWrites the image: .exr holds every layer (32-bit float, linear: R,G,B,A, Z, N.X/Y/Z,\n"
           "albedo.R/G/B, position.X/Y/Z, shading_normal.X/Y/Z, emission.R/G/B, object_index,\n"
           "material_index, mist, prim_id) with the data window of a region render in its full display\n"
           "window; .png is 8-bit sRGB RGBA of just the pixels held. ValueError for another extension,\n"
           "FileNotFoundError for a missing directory, OSError when the write fails.")
      .def("__repr__", [](const PyImage& i) {
        return py::str("Image({}x{}, {:.3f} s)").format(i.image->width, i.image->height, i.image->stats.seconds);
      });

  m.def("render", &render_py, py::arg("scene"), py::arg("settings") = py::none(),
        py::arg("displacement") = py::none(), py::arg("progress") = py::none(), py::arg("preview") = py::none(),
        py::arg("preview_interval") = 2.0, py::arg("keep_partial") = false,
        "render(scene, settings=None, displacement=None, progress=None, preview=None,\n"
        "       preview_interval=2.0, keep_partial=False) -> Image\n\n"
        "Path traces the scene with the displacement added at trace time: the same as\n"
        "Renderer(scene, displacement, settings).render(settings, ...).\n\n"
        "scene: a Scene.\n"
        "settings: a RenderSettings (None: the defaults).\n"
        "displacement: a Displacement (None: Displacement(), sinxyz 0.01 at frequency 40).\n"
        "progress: None or a callable progress(fraction) or progress(fraction, phase), called from\n"
        "    this thread about every 50 ms from the start of the scene build (and once with 1.0 at\n"
        "    the end). fraction: the finished share of the samples in [0, 1] (0 while building);\n"
        "    phase: 'packing', 'shell_pieces', 'bvh' or 'rendering' (given when the callable takes\n"
        "    two positional arguments). Returning False (or any false value other than None)\n"
        "    cancels within about a second, during the build too, and render() raises\n"
        "    sdfdisplace.Cancelled; an exception raised by the callback cancels and propagates.\n"
        "preview: None or a callable preview(image) called from this thread, at most every\n"
        "    preview_interval seconds, after a whole sample pass, with an Image of the samples done\n"
        "    so far (all layers; every pixel has stats['samples_done'] samples). Not called after\n"
        "    the last pass.\n"
        "keep_partial: when cancelled during the samples, return the Image of the samples done\n"
        "    (stats['cancelled'] True, stats['samples_done'] the fewest samples of any pixel;\n"
        "    pixels with none are 0) instead of raising Cancelled. A cancel during the build raises.\n\n"
        "The GIL is released while rendering, so other Python threads run; Ctrl-C (KeyboardInterrupt)\n"
        "cancels too. The scene must not be changed meanwhile (its methods raise RuntimeError).\n"
        "Raises ValueError for an empty scene or a bad region.");
}

}  // namespace sdf::python
