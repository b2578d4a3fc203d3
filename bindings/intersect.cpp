// Batch ray queries against the displaced surface: Tracer (a built
// acceleration structure, reusable) and intersect() (one-shot). Rays run in
// parallel on the chosen device with the GIL released, in chunks, checking
// Ctrl-C between them.
#include <atomic>
#include <cmath>
#include <limits>
#include <vector>

#include "bindings.h"
#include "core/integrator.h"
#include "host/kernel_data_builder.h"
#include "host/kernel_geometry.h"
#include "scene/packing.h"
#include "session/device_factory.h"
#include "session/instance_sharing.h"

namespace sdf::python {
namespace {

struct PyTracer {
  std::unique_ptr<PackedScene> packed;
  std::unique_ptr<KernelGeometry> geometry;  // reads *packed
  std::unique_ptr<Device> device;            // reads both
  RenderMode mode = RenderMode::Sdf;
  // The scene's instance behind each packed instance and each packed mesh
  // (-1: a mesh of the scene's own), where some instances were realized;
  // empty: the packed instances are the scene's.
  InstanceSources sources;
  // Alpha-masked materials (glTF MASK): the materials and textures as a render
  // in texture mode hit reads them, for hit_alpha_culled. Unused otherwise.
  KernelData alpha_kd{};
};

// Rays whose hit is a hole of an alpha-masked material go on from just
// beyond it, as camera rays do (integrator.h intersect_past_holes), in
// batches of the rays still in a hole.
void trace_past_holes(const PyTracer& tr, std::vector<Ray>& rays, std::vector<SurfaceHit>& hits,
                      std::vector<uint8_t>& found, TraceCounters& counters) {
  const KernelData& kd = tr.alpha_kd;
  std::vector<size_t> again;
  std::vector<Ray> next;
  std::vector<SurfaceHit> next_hits;
  std::vector<uint8_t> next_found;
  for (int layer = 0; layer < SDF_ALPHA_MAX_LAYERS; ++layer) {
    again.clear();
    next.clear();
    for (size_t k = 0; k < rays.size(); ++k)
      if (found[k] && hit_alpha_culled(kd, hits[k], rays[k])) {
        Ray r = rays[k];
        r.tmin = past_hole_tmin(kd, hits[k]);
        again.push_back(k);
        next.push_back(r);
      }
    if (again.empty()) return;
    next_hits.resize(next.size());
    next_found.assign(next.size(), 0);
    tr.device->intersect(next.data(), next.size(), next_hits.data(), next_found.data(), counters);
    for (size_t j = 0; j < again.size(); ++j) {
      rays[again[j]] = next[j];
      hits[again[j]] = next_hits[j];
      found[again[j]] = next_found[j];
    }
  }
}

PyTracer make_tracer(PyScene& scene, const PyDisplacement& disp, const std::string& mode, const std::string& de,
                     const StrategyArg& strategy, const std::string& device) {
  PyTracer t;
  DeviceKind kind = parse_device(device);
  t.mode = parse_mode(mode);
  const int de_kind = parse_de(de);
  const Strategy strat = parse_strategy(strategy.obj);
  BusyScope busy(scene);
  py::gil_scoped_release release;
  RenderSettings settings;  // what decides which instances share a build
  settings.mode = t.mode;
  settings.de = de_kind;
  settings.device = kind;
  settings.surface = disp.surface;
  std::unique_ptr<RealizedMeshes> realized = realize_unshared_instances(scene.scene, settings, disp.params);
  t.packed = std::make_unique<PackedScene>(pack_scene(scene.scene, packing_realized(PackOptions{}, realized.get())));
  if (realized) t.sources = std::move(realized->sources);
  realized.reset();
  if (t.packed->prims.empty()) throw std::invalid_argument("scene: has no triangles to trace");
  IntersectParams ip = make_intersect_params(de_kind, strat, disp.params, t.packed->bounds);
  t.geometry =
      std::make_unique<KernelGeometry>(build_kernel_geometry(*t.packed, t.mode, ip, nullptr, &scene.scene, &disp.surface));
  t.device = make_device(kind, *t.packed, *t.geometry);
  if (t.packed->alpha_masked) {
    t.geometry->bind(t.alpha_kd, *t.packed);
    t.alpha_kd.texture_mode = SDF_TEXTURE_MODE_HIT;
    t.alpha_kd.scene_scale = scene_scale_of(t.packed->bounds);
  }
  return t;
}

// The scene's instance (add_instance order) a hit is on, or -1 for a mesh
// drawn without instances: through a packed instance, or on the copy a
// realized instance became.
int32_t scene_instance_of(const PyTracer& tr, const SurfaceHit& hit) {
  if (hit.instance != SDF_NO_INSTANCE)
    return tr.sources.instance.empty() ? int32_t(hit.instance) : int32_t(tr.sources.instance[hit.instance]);
  const uint32_t mesh = prim_object(tr.packed->prims[hit.prim]);
  return mesh < tr.sources.mesh.size() ? tr.sources.mesh[mesh] : -1;
}

py::dict trace(const PyTracer& tr, const ArrayArg& origins, const ArrayArg& directions, float tmin,
               const TmaxArg& tmax_arg) {
  const py::object& tmax = tmax_arg.obj;
  auto o = float_rows(origins.obj, "origins", 3);
  auto d = float_rows(directions.obj, "directions", 3);
  const py::ssize_t n = o.shape(0);
  if (d.shape(0) != n)
    throw py::value_error("directions: expected " + std::to_string(n) + " rows (one per origin), got " +
                          std::to_string(d.shape(0)));
  check_range("tmin", tmin, 0.0, std::numeric_limits<double>::infinity());
  // tmax: one number for every ray, or one per ray.
  py::array_t<float, py::array::c_style> tmax_rows;  // used when tmax is an array
  const bool per_ray = !(py::isinstance<py::float_>(tmax) || py::isinstance<py::int_>(tmax));
  float tmax_all = std::numeric_limits<float>::infinity();
  if (!per_ray) {
    tmax_all = tmax.cast<float>();
    check_range("tmax", tmax_all, tmin, std::numeric_limits<double>::infinity());
  } else {
    tmax_rows = float_rows(tmax, "tmax", 0);
    if (tmax_rows.shape(0) != n)
      throw py::value_error("tmax: expected " + std::to_string(n) + " values (one per ray), got " +
                            std::to_string(tmax_rows.shape(0)));
  }
  py::array_t<float> t_out(n);
  py::array_t<int32_t> prim_out(n), instance_out(n);
  py::array_t<float> n_out({n, py::ssize_t(3)});
  const float* op = o.data();
  const float* dp = d.data();
  const float* tp = per_ray ? tmax_rows.data() : nullptr;
  float* t_w = t_out.mutable_data();
  int32_t* p_w = prim_out.mutable_data();
  int32_t* i_w = instance_out.mutable_data();
  float* n_w = n_out.mutable_data();
  int64_t bad_row = -1;
  TraceCounters counters;
  const py::ssize_t chunk = 1 << 15;
  std::vector<Ray> rays;
  std::vector<float> lens;
  std::vector<py::ssize_t> rows;  // the chunk's valid rows, in order
  std::vector<SurfaceHit> hits;
  std::vector<uint8_t> found;
  for (py::ssize_t begin = 0; begin < n && bad_row < 0; begin += chunk) {
    py::ssize_t end = std::min(n, begin + chunk);
    rays.clear();
    lens.clear();
    rows.clear();
    for (py::ssize_t i = begin; i < end; ++i) {
      float3 org = make_f3(op[3 * i], op[3 * i + 1], op[3 * i + 2]);
      float3 dir = make_f3(dp[3 * i], dp[3 * i + 1], dp[3 * i + 2]);
      float len = length(dir);
      float hi = tp ? tp[i] : tmax_all;
      t_w[i] = std::numeric_limits<float>::infinity();
      p_w[i] = -1;
      i_w[i] = -1;
      n_w[3 * i] = n_w[3 * i + 1] = n_w[3 * i + 2] = 0.0f;
      bool ok = len > 0.0f && std::isfinite(len) && std::isfinite(org.x) && std::isfinite(org.y) &&
                std::isfinite(org.z) && hi >= tmin;
      if (!ok) {
        bad_row = int64_t(i);
        break;
      }
      // Unit direction for the kernel; t reported in units of the given direction.
      rays.push_back(make_ray(org, dir * (1.0f / len), tmin * len, std::fmin(hi * len, SDF_FLT_MAX)));
      lens.push_back(len);
      rows.push_back(i);
    }
    if (bad_row >= 0) break;
    hits.resize(rays.size());
    found.assign(rays.size(), 0);
    {
      py::gil_scoped_release release;
      tr.device->intersect(rays.data(), rays.size(), hits.data(), found.data(), counters);
      if (tr.packed->alpha_masked) trace_past_holes(tr, rays, hits, found, counters);
    }
    for (size_t k = 0; k < rays.size(); ++k) {
      if (!found[k]) continue;
      py::ssize_t i = rows[k];
      const SurfaceHit& hit = hits[k];
      float3 ng = dot(hit.ng, rays[k].dir) > 0.0f ? -hit.ng : hit.ng;  // facing the ray
      t_w[i] = hit.t / lens[k];
      p_w[i] = int32_t(hit.prim);
      i_w[i] = scene_instance_of(tr, hit);
      n_w[3 * i] = ng.x;
      n_w[3 * i + 1] = ng.y;
      n_w[3 * i + 2] = ng.z;
    }
    if (PyErr_CheckSignals() != 0) throw py::error_already_set();
  }
  if (bad_row >= 0)
    throw py::value_error("row " + std::to_string(bad_row) +
                          ": origins and directions must be finite, directions non-zero, and tmax >= tmin");
  py::dict out;
  out["t"] = t_out;
  out["prim"] = prim_out;
  out["instance"] = instance_out;
  out["normal"] = n_out;
  return out;
}

const char* kTraceDoc =
    "origins, directions: (N, 3) float32 arrays (read in place when float32 and C-contiguous;\n"
    "    other dtypes are converted). Directions need not be unit length: t is measured in units of\n"
    "    the given direction, so origins + t * directions is the hit point.\n"
    "tmin: hits closer than this are ignored (>= 0).\n"
    "tmax: a number or an (N,) array: hits farther than this are ignored.\n\n"
    "Returns a dict of numpy arrays: 't' (N,) float32, inf for a miss; 'prim' (N,) int32, the hit\n"
    "packed primitive (the scene's triangles in mesh order, less any degenerate ones; see\n"
    "Tracer.triangles()), -1 for a miss; 'instance' (N,) int32, the Scene.add_instance index of\n"
    "the instance hit (whether it shares its mesh's build or was built as a copy), -1 for a miss or\n"
    "a mesh drawn without instances; 'normal' (N, 3) float32, the unit geometric normal (the\n"
    "field gradient for displaced triangles) turned to face the ray, 0 for a miss.\n"
    "Alpha-masked materials (glTF alphaMode MASK) are holes where their base colour alpha is\n"
    "below the cutoff, as for a render's camera rays: rays go on through them.\n"
    "Rays run in parallel with the GIL released; Ctrl-C interrupts between chunks of 32768 rays.";

}  // namespace

void init_intersect(py::module_& m) {
  const double inf = std::numeric_limits<double>::infinity();
  py::class_<PyTracer>(m, "Tracer",
                       "A scene packed and built into an acceleration structure for ray queries with one\n"
                       "displacement: build it once and call intersect() many times. It holds its own copy of\n"
                       "the scene's triangles, so the Scene may change (or go) afterwards.")
      .def(py::init([](PyScene& scene, const PyDisplacement& displacement, const std::string& mode,
                       const std::string& de, const StrategyArg& strategy, const std::string& device) {
             return make_tracer(scene, displacement, mode, de, strategy, device);
           }),
           py::arg("scene"), py::arg("displacement"), py::arg("mode") = "sdf", py::arg("de") = "triangle",
           py::arg("strategy") = py::none(), py::arg("device") = "embree",
           "Tracer(scene, displacement, mode='sdf', de='triangle', strategy=None, device='embree')\n\n"
           "scene: the Scene to trace (packed now; later changes to it are not seen).\n"
           "displacement: the Displacement added to every displaced mesh.\n"
           "mode, de, strategy, device: as for RenderSettings. ValueError for an empty scene or a\n"
           "device this build lacks; RuntimeError when the machine has no such device (no GPU).")
      .def("intersect", &trace, py::arg("origins"), py::arg("directions"), py::arg("tmin") = 0.0f,
           py::arg("tmax") = inf,
           (std::string("intersect(origins, directions, tmin=0.0, tmax=inf) -> dict\n\nFirst hit of each ray.\n\n") +
            kTraceDoc)
               .c_str())
      .def("triangles",
           [](const PyTracer& t) {
             const auto& prims = t.packed->prims;
             py::array_t<float> a({py::ssize_t(prims.size()), py::ssize_t(3), py::ssize_t(3)});
             float* w = a.mutable_data();
             for (size_t i = 0; i < prims.size(); ++i)
               for (int k = 0; k < 3; ++k) {
                 w[9 * i + k] = prims[i].v0[k];
                 w[9 * i + 3 + k] = prims[i].v1[k];
                 w[9 * i + 6 + k] = prims[i].v2[k];
               }
             return a;
           },
           "triangles() -> (P, 3, 3) float32: the packed primitives' vertices; 'prim' indexes its rows.")
      .def_property_readonly("prim_count", [](const PyTracer& t) { return t.packed->prims.size(); }, "Number of packed primitives (triangles less degenerate ones).")
      .def_property_readonly("device", [](const PyTracer& t) { return std::string(t.device->name()); }, "The device the rays are traced on.")
      .def_property_readonly("bvh_bytes", [](const PyTracer& t) { return t.device->bvh_bytes(); }, "Memory of the device's BVH in bytes.")
      .def_property_readonly("primitive_bytes", [](const PyTracer& t) {
             return primitive_bytes(*t.packed, *t.geometry, *t.device);
           }, "Memory of the packed primitives, shell pieces and the device's copies of them, in bytes.")
      .def_property_readonly("warnings", [](const PyTracer& t) { return t.packed->warnings; },
                             "Messages from packing (dropped degenerate triangles, bad material ids).");

  m.def("intersect",
        [](PyScene& scene, const PyDisplacement& displacement, const ArrayArg& origins, const ArrayArg& directions,
           const TmaxArg& tmax, const std::string& mode, const std::string& de, const StrategyArg& strategy,
           float tmin, const std::string& device) {
          PyTracer t = make_tracer(scene, displacement, mode, de, strategy, device);
          return trace(t, origins, directions, tmin, tmax);
        },
        py::arg("scene"), py::arg("displacement"), py::arg("origins"), py::arg("directions"),
        py::arg("tmax") = inf, py::arg("mode") = "sdf", py::arg("de") = "triangle", py::arg("strategy") = py::none(),
        py::arg("tmin") = 0.0f, py::arg("device") = "embree",
        (std::string("intersect(scene, displacement, origins, directions, tmax=inf, mode='sdf', de='triangle',\n"
                     "          strategy=None, tmin=0.0, device='embree') -> dict\n\n"
                     "First hit of each ray on the displaced scene (builds a Tracer for this one call; use\n"
                     "Tracer for repeated queries).\n\n"
                     "scene, displacement: what to trace, as for Tracer().\n"
                     "mode, de, strategy, device: as for RenderSettings.\n") +
         kTraceDoc)
            .c_str());
}

}  // namespace sdf::python
