// The sdfdisplace._native extension module: registers every class and
// function (one binding file each) and the exception translations.
#include <stdexcept>

#include "bindings.h"
#include "session/device_factory.h"
#include "scene/gltf_loader.h"

namespace sdf::python {
namespace {

void translate_exceptions() {
  // Kernel errors: std::invalid_argument (bad parameters, with the parameter,
  // value and range in the message) -> ValueError; SceneError -> OSError
  // (FileNotFoundError when the file is missing).
  py::register_local_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const std::invalid_argument& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const SceneError& e) {
      PyErr_SetString(e.not_found ? PyExc_FileNotFoundError : PyExc_OSError, e.what());
    }
  });
}

}  // namespace
}  // namespace sdf::python

PYBIND11_MODULE(_native, m) {
  using namespace sdf::python;
  m.doc() =
      "sdfdisplace: ray traced triangle meshes with procedural displacement added at trace time.\n\n"
      "Each triangle is marched as the zero set of udTriangle(p) - r + h(p), h a displacement\n"
      "operator (Displacement), so there is no tessellation and no displacement map.\n\n"
      "    import sdfdisplace as sd\n"
      "    scene = sd.Scene.load('model.glb')\n"
      "    image = sd.render(scene, sd.RenderSettings(width=320, height=240),\n"
      "                      sd.Displacement('sinxyz', scale=0.01, freq=40))\n"
      "    image.save('out.png')\n\n"
      "Classes: Scene, Material, PointLight, SpotLight, SunLight, AreaLight, Camera, Displacement,\n"
      "RenderSettings, Image, Tracer, Renderer. Functions: render, intersect, compiled_devices.\n"
      "Exception: Cancelled.\n"
      "Units are world units; colours linear RGB; glTF and the loader are Y-up.";
  translate_exceptions();
  init_scene_objects(m);
  init_scene(m);
  init_displacement(m);
  init_render(m);
  init_intersect(m);
  init_renderer(m);
  m.attr("__version__") = SDF_VERSION_STRING;
  m.def("compiled_devices",
        [] {
          std::vector<std::string> names;
          using sdf::DeviceKind;
          for (DeviceKind k : {DeviceKind::Embree, DeviceKind::Portable, DeviceKind::Cuda, DeviceKind::Metal})
            if (sdf::device_compiled(k)) names.push_back(sdf::device_name(k));
          return names;
        },
        "compiled_devices() -> list[str]: the devices this build has ('embree' and 'portable' always;\n"
        "'cuda' when built with nvcc, 'metal' on Apple platforms). A compiled GPU device still needs\n"
        "its GPU: rendering on it raises RuntimeError naming the device when there is none.");
  m.def("_conversion_count", [] { return conversion_count.load(); },
        "Testing aid: how many input arrays have been converted (copied to another dtype or layout)\n"
        "before being read, since the module was loaded. float32 / int32 / uint32 C-contiguous input\n"
        "is read in place and not counted.");
}
