// sdfdisplace.Renderer (build once, render many) and the Python callbacks
// shared with render(): progress (1 or 2 arguments) and preview.
#include <cmath>
#include <memory>

#include "bindings.h"
#include "host/render_region.h"
#include "session/render_session.h"

namespace sdf::python {
namespace {

// True when `cb` accepts (fraction, phase): inspect.signature(cb).bind(0.0,
// "") succeeds. Callables without a signature (some builtins) get one argument.
bool takes_phase(const py::object& cb) {
  try {
    py::object sig = py::module_::import("inspect").attr("signature")(cb);
    sig.attr("bind")(0.0, "rendering");
    return true;
  } catch (py::error_already_set&) {
    return false;
  }
}

// A callback result: None and true values continue, false values cancel.
bool keep_going(const py::object& r) {
  if (r.is_none()) return true;
  int truth = PyObject_IsTrue(r.ptr());
  if (truth < 0) throw py::error_already_set();
  return truth == 1;
}

void check_callable(const py::object& cb, const char* name) {
  if (!cb.is_none() && !PyCallable_Check(cb.ptr()))
    throw py::type_error(std::string(name) + ": expected a callable or None, got " + repr_str(cb));
}

struct PyRenderer {
  std::unique_ptr<RenderSession> session;
  std::atomic<bool> busy{false};
};

// Refuses a second thread: the session is not thread-safe.
class UseScope {
 public:
  explicit UseScope(PyRenderer& r) : r_(r) {
    // RuntimeError, as a Scene that is being rendered refuses changes.
    if (r_.busy.exchange(true)) throw std::runtime_error("Renderer: already rendering in another thread");
  }
  ~UseScope() { r_.busy = false; }

 private:
  PyRenderer& r_;
};

std::unique_ptr<PyRenderer> make_renderer(PyScene& scene, const DisplacementArg& disp_arg,
                                          const SettingsArg& settings_arg, const ProgressArg& progress) {
  std::optional<RenderSettings> default_settings;
  std::optional<PyDisplacement> default_disp;
  const RenderSettings& settings = settings_from(settings_arg.obj, default_settings);
  const PyDisplacement& disp = displacement_from(disp_arg.obj, default_disp);
  RenderCallbacks callbacks = python_callbacks(progress.obj, py::none(), 2.0, false);
  auto r = std::make_unique<PyRenderer>();
  BusyScope busy(scene);
  py::gil_scoped_release release;
  r->session = std::make_unique<RenderSession>(scene.scene, with_surface(settings, disp), disp.params, callbacks);
  return r;
}

py::object renderer_render(PyRenderer& r, const SettingsArg& settings_arg, const ProgressArg& progress,
                           const PreviewArg& preview, double preview_interval, bool keep_partial,
                           const CameraArg& camera_arg) {
  std::optional<RenderSettings> fallback;
  // The surface space is the Renderer's Displacement's, not a RenderSettings field in Python.
  RenderSettings settings =
      settings_arg.obj.is_none() ? r.session->build_settings() : settings_from(settings_arg.obj, fallback);
  settings.surface = r.session->build_settings().surface;
  const Camera* camera = nullptr;
  if (!camera_arg.obj.is_none()) {
    if (!py::isinstance<Camera>(camera_arg.obj))
      throw py::type_error("camera: expected an sdfdisplace.Camera or None, got " +
                           repr_str(py::type::of(camera_arg.obj)));
    camera = &camera_arg.obj.cast<const Camera&>();
  }
  RenderCallbacks callbacks = python_callbacks(progress.obj, preview.obj, preview_interval, keep_partial);
  r.session->check_build_fields(settings);
  render_rect(settings);
  UseScope use(r);
  Image img;
  {
    py::gil_scoped_release release;
    img = r.session->render(settings, callbacks, camera);
  }
  return image_to_python(std::move(img));
}

void renderer_update_shading(PyRenderer& r, PyScene& scene) {
  UseScope use(r);
  BusyScope busy(scene);
  py::gil_scoped_release release;
  r.session->update_shading(scene.scene);
}

}  // namespace

RenderCallbacks python_callbacks(const py::object& progress, const py::object& preview, double preview_interval,
                                 bool keep_partial) {
  check_callable(progress, "progress");
  check_callable(preview, "preview");
  check_range("preview_interval", preview_interval, 0.0, 1e9);
  RenderCallbacks cb;
  cb.preview_interval = preview_interval;
  cb.keep_partial = keep_partial;
  const bool with_phase = !progress.is_none() && takes_phase(progress);
  // Always set, so Ctrl-C is noticed even without a Python callback. Runs
  // on the calling thread with the GIL re-acquired; an exception cancels the
  // render and propagates from it.
  cb.progress = [progress, with_phase](float fraction, RenderPhase phase) -> bool {
    py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) throw py::error_already_set();
    if (progress.is_none()) return true;
    return keep_going(with_phase ? progress(fraction, phase_name(phase)) : progress(fraction));
  };
  if (!preview.is_none()) {
    cb.preview = [preview](Image&& image) {
      py::gil_scoped_acquire gil;
      preview(image_to_python(std::move(image)));  // the worker's snapshot, handed over without a copy
    };
  }
  return cb;
}

void init_renderer(py::module_& m) {
  py::class_<PyRenderer>(
      m, "Renderer",
      "Build once, render many: packs the scene and builds its acceleration structure once,\n"
      "then renders frames with other per-frame settings, another camera or updated\n"
      "shading without a rebuild (the viewport's case). render() is one Renderer used once.\n"
      "Use it from one thread at a time (a call from another thread meanwhile raises\n"
      "RuntimeError); render() releases the GIL.")
      .def(py::init(&make_renderer), py::arg("scene"), py::arg("displacement") = py::none(),
           py::arg("settings") = py::none(), py::arg("progress") = py::none(),
           "Renderer(scene, displacement=None, settings=None, progress=None)\n\n"
           "Packs `scene` and builds the BVH with `displacement` (None: Displacement()) and the build\n"
           "fields of `settings` (mode, de, strategy, smooth_shading, max_edge, compact_shell,\n"
           "lazy_build; None: the defaults).\n"
           "It copies what it needs: the Scene may change afterwards. progress: as for render()\n"
           "(phases 'packing', 'shell_pieces', 'bvh'); returning False cancels within a second and\n"
           "raises sdfdisplace.Cancelled. ValueError for an empty scene or bad settings.")
      .def("render", &renderer_render, py::arg("settings") = py::none(), py::arg("progress") = py::none(),
           py::arg("preview") = py::none(), py::arg("preview_interval") = 2.0,
           py::arg("keep_partial") = false, py::arg("camera") = py::none(),
           "render(settings=None, progress=None, preview=None, preview_interval=2.0, keep_partial=False,\n"
           "       camera=None) -> Image\n\n"
           "One frame with the built scene. settings (None: the construction's): width, height, spp,\n"
           "bounces, seed, threads, time_limit, region / pixel_region and transparent_background apply\n"
           "per frame; the build fields (mode, de, strategy, smooth_shading, max_edge, compact_shell,\n"
           "lazy_build) must equal the construction's (ValueError naming the field). camera: an\n"
           "sdfdisplace.Camera overriding the scene's (no rebuild). progress, preview,\n"
           "preview_interval, keep_partial: as for sdfdisplace.render().")
      .def("update_shading", &renderer_update_shading, py::arg("scene"),
           "update_shading(scene)\n\n"
           "Re-reads materials (colour, roughness, metallic, emission), lights, environment and\n"
           "camera from a scene with the SAME triangles (same meshes, counts and positions, and\n"
           "under a height map the same UVs) and updates the built scene without rebuilding the\n"
           "BVH. ValueError 'geometry changed: build a new Renderer' otherwise.")
      .def_property_readonly(
          "build_seconds", [](const PyRenderer& r) { return r.session->build_seconds(); },
          "Seconds the construction took (packing, shell pieces, BVH).")
      .def_property_readonly(
          "prim_count", [](const PyRenderer& r) { return r.session->prim_count(); },
          "Packed primitives (triangles after validation and max_edge splitting).")
      .def_property_readonly(
          "warnings", [](const PyRenderer& r) { return r.session->warnings(); },
          "Packing and scene-proportion warnings (list of str).")
      .def("__repr__", [](const PyRenderer& r) {
        return py::str("Renderer({} primitives, built in {:.3f} s)").format(r.session->prim_count(),
                                                                           r.session->build_seconds());
      });
}

}  // namespace sdf::python
