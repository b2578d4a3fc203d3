// The Displacement class: a procedural displacement operator h(p) with its
// amplitude bound and Lipschitz constant, and a batch evaluator.
#include <cmath>
#include <cstring>

#include "bindings.h"
#include "scene/displacement_names.h"

namespace sdf::python {
namespace {

// Displacement()'s defaults (the command line's too).
constexpr float kScale = 0.01f, kFreq = 40.0f, kLacunarity = 2.0f, kGain = 0.5f;
constexpr int kOctaves = 4;

PyDisplacement make(const std::string& op, float scale, float freq, const OffsetArg& offset_arg, int octaves,
                    float lacunarity, float gain, int64_t seed, const std::string& space,
                    const TextureArg& height_map, float midlevel) {
  const py::object& offset = offset_arg.obj;
  int op_id = displacement_op_from_name(op);
  if (op_id < 0)
    throw py::value_error("op: unknown operator '" + op + "' (use one of: " + displacement_op_names() + ")");
  check_range("seed", double(seed), 0.0, 4294967295.0);
  float r = -1.0f;  // make_displacement: r = H
  if (!offset.is_none()) {
    if (!PyNumber_Check(offset.ptr()) || py::isinstance<py::str>(offset))
      throw py::type_error("offset: expected a number or None, got " + repr_str(offset));
    double v = offset.cast<double>();
    if (!(v >= 0.0 && v <= 1e30))
      throw py::value_error("offset = " + repr_str(offset) + " is out of range [0, 1e30] (None: r = bound)");
    r = float(v);
  }
  PyDisplacement d;
  d.params = make_displacement(op_id, scale, freq, octaves, lacunarity, gain, r, uint32_t(seed));
  std::string problem = displacement_check(d.params);
  if (!problem.empty()) throw py::value_error(problem);
  if (!parse_displace_space_name(space, d.surface.space))
    throw py::value_error("space: unknown space '" + space + "' (use 'world' or 'surface')");
  if (!std::isfinite(midlevel)) throw py::value_error("midlevel: must be finite, got " + std::to_string(midlevel));
  d.surface.midlevel = midlevel;
  d.surface.scale = scale;
  d.surface.height_map = texture_argument(height_map.obj, "height_map", false);
  if (d.surface.height_map && d.surface.space != DisplaceSpace::Surface)
    throw py::value_error("height_map: a height map displaces in space='surface', not space='" + space + "'");
  return d;
}

py::object evaluate(const PyDisplacement& d, const ArrayArg& points, bool gradient) {
  auto p = float_rows(points.obj, "points", 3);
  const py::ssize_t n = p.shape(0);
  py::array_t<float> h(n);
  py::array_t<float> g({n, py::ssize_t(3)});
  const float* src = p.data();
  float* hp = h.mutable_data();
  float* gp = g.mutable_data();
  {
    py::gil_scoped_release release;
    for (py::ssize_t i = 0; i < n; ++i) {
      float3 q = make_f3(src[3 * i], src[3 * i + 1], src[3 * i + 2]), grad;
      hp[i] = displacement_eval_grad(d.params, q, grad);
      gp[3 * i] = grad.x;
      gp[3 * i + 1] = grad.y;
      gp[3 * i + 2] = grad.z;
    }
  }
  if (gradient) return py::make_tuple(h, g);
  return std::move(h);
}

}  // namespace

PyDisplacement default_displacement() {
  return make("sinxyz", kScale, kFreq, OffsetArg{py::none()}, kOctaves, kLacunarity, kGain, 0, "world",
              TextureArg{py::none()}, 0.5f);
}

void init_displacement(py::module_& m) {
  py::class_<PyDisplacement> cls(
      m, "Displacement",
      "A procedural displacement operator h(p), evaluated at the world-space point while tracing.\n\n"
      "The displaced surface of each triangle is the zero set of F(p) = udTriangle(p) - r + h(p): it lies\n"
      "r - h(p) from the triangle (a NEGATIVE h raises it), r being the shell offset. Immutable.\n\n"
      "Operators (all satisfy |h| <= |scale| = bound):\n"
      "  'none'    h = 0 (the surface is the shell at distance r; r = 0 gives the plain mesh).\n"
      "  'sinxyz'  scale * sin(freq x) sin(freq y) sin(freq z)  (iq's operator; freq in radians per\n"
      "            world unit, period 2 pi / freq).\n"
      "  'fbm'     fractal sum of gradient-noise octaves (freq in noise cells per world unit).\n"
      "  'cells'   cellular (Worley F1) noise: dimples at the features, creases between cells.\n"
      "  'ridged'  fractal sum of 2|n| - 1: sharp raised ridges.\n"
      "Displacement.ops is the tuple of these names.");
  py::list names;
  for (int i = 0; i < SDF_OP_COUNT; ++i) names.append(displacement_op_name(i));
  cls.attr("ops") = py::tuple(names);
  cls.def(py::init(&make), py::arg("op") = "sinxyz", py::arg("scale") = kScale, py::arg("freq") = kFreq,
           py::arg("offset") = py::none(), py::arg("octaves") = kOctaves, py::arg("lacunarity") = kLacunarity,
           py::arg("gain") = kGain, py::arg("seed") = 0, py::arg("space") = "world",
           py::arg("height_map") = py::none(), py::arg("midlevel") = 0.5f,
           "Displacement(op='sinxyz', scale=0.01, freq=40.0, offset=None, octaves=4, lacunarity=2.0,\n"
           "             gain=0.5, seed=0, space='world', height_map=None, midlevel=0.5)\n\n"
           "op: one of Displacement.ops: 'none', 'sinxyz', 'fbm', 'cells', 'ridged'.\n"
           "scale: amplitude in world units, >= 0 (|h| <= scale).\n"
           "freq: frequency per world unit (radians for sinxyz, noise cells for the others), in (0, 1e6].\n"
           "offset: the shell offset r >= 0 in world units; None: r = bound, the smallest offset that\n"
           "    leaves no holes (with r < bound the surface vanishes where h > r).\n"
           "octaves: fbm / ridged octaves, in [1, 16].\n"
           "lacunarity: fbm / ridged frequency ratio between octaves, in [1, 4].\n"
           "gain: fbm / ridged amplitude ratio between octaves, in (0, 1).\n"
           "seed: noise seed, in [0, 2**32 - 1].\n"
           "space: 'world' (the operator at the world-space point, as above) or 'surface': displacement\n"
           "    mapping, as Cycles' Displacement node: the base surface moved along its interpolated vertex\n"
           "    normal by d, read at the base point under each surface point. d = (height - midlevel) *\n"
           "    scale from height_map if given (for every displaced mesh), else from each material's\n"
           "    height_map (Material(height_map=...)), else d = h(base point) of the operator (positive\n"
           "    outwards). Meshes need UVs for maps.\n"
           "height_map: None, an image path (any format OpenImageIO reads; channel 0, values as stored)\n"
           "    or a float array (H, W) or (H, W, C), row 0 at the top (v = 0; Blender images: flip).\n"
           "midlevel: the height of no displacement (Cycles' Midlevel).\n"
           "Out-of-range values raise ValueError naming the parameter and the allowed range.")
      .def_property_readonly("op", [](const PyDisplacement& d) { return displacement_op_name(d.params.op); }, "The operator name (one of Displacement.ops).")
      .def_property_readonly("scale", [](const PyDisplacement& d) { return nice(d.params.scale); }, "Amplitude in world units: |h| <= scale.")
      .def_property_readonly("freq", [](const PyDisplacement& d) { return nice(d.params.freq); }, "Frequency per world unit (radians for sinxyz, noise cells for the others).")
      .def_property_readonly("offset", [](const PyDisplacement& d) { return nice(d.params.offset); },
                             "The shell offset r in use (bound when made with offset=None).")
      .def_property_readonly("octaves", [](const PyDisplacement& d) { return d.params.octaves; }, "Octaves of fbm and ridged.")
      .def_property_readonly("lacunarity", [](const PyDisplacement& d) { return nice(d.params.lacunarity); }, "Frequency ratio between octaves (fbm, ridged).")
      .def_property_readonly("gain", [](const PyDisplacement& d) { return nice(d.params.gain); }, "Amplitude ratio between octaves (fbm, ridged).")
      .def_property_readonly("seed", [](const PyDisplacement& d) { return d.params.seed; }, "Noise seed.")
      .def_property_readonly("space", [](const PyDisplacement& d) { return displace_space_name(d.surface.space); },
                             "'world' or 'surface' (see the class docs).")
      .def_property_readonly("midlevel", [](const PyDisplacement& d) { return nice(d.surface.midlevel); },
                             "The height map value of no displacement (space 'surface').")
      .def_property_readonly("has_height_map", [](const PyDisplacement& d) { return bool(d.surface.height_map); },
                             "Whether a height map was given.")
      .def_property_readonly("bound", [](const PyDisplacement& d) { return nice(d.params.bound); },
                             "H = sup |h|, the amplitude bound (world units).")
      .def_property_readonly("lipschitz", [](const PyDisplacement& d) { return nice(d.params.lipschitz); },
                             "Lip(h), a proven Lipschitz constant of h: |grad h| <= lipschitz. The marcher steps\n"
                             "F / (1 + lipschitz).")
      .def("evaluate", &evaluate, py::arg("points"), py::arg("gradient") = false,
           "evaluate(points, gradient=False) -> h or (h, grad)\n\n"
           "h(p) at each row of points, an (N, 3) float32 array of world-space points (other dtypes are\n"
           "converted): h is (N,) float32, grad (N, 3) float32 (the analytic gradient). The kernel's own\n"
           "code, the one the renderer uses.")
      .def("__repr__", [](const PyDisplacement& d) {
        return py::str("Displacement(op={!r}, scale={}, freq={}, offset={}, octaves={}, lacunarity={}, gain={}, "
                       "seed={}, bound={}, lipschitz={})")
            .format(displacement_op_name(d.params.op), nice(d.params.scale), nice(d.params.freq), nice(d.params.offset),
                    d.params.octaves, nice(d.params.lacunarity), nice(d.params.gain), d.params.seed, nice(d.params.bound), nice(d.params.lipschitz));
      });
}

}  // namespace sdf::python
