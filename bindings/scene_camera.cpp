// The Camera class: perspective, orthographic and equirectangular
// projections with an optional thin lens (depth of field). An immutable value.
#include <cmath>
#include <limits>

#include "bindings.h"

namespace sdf::python {
namespace {

// Everything Camera() and from_matrix() share besides the frame.
struct Optics {
  float fov, shift_x, shift_y, clip_near, clip_far;
  std::string projection;
  float ortho_scale, aperture_radius, focus_distance;
  int64_t aperture_blades;
  float aperture_rotation, aperture_ratio;
};

Projection parse_projection(const std::string& name) {
  if (name == "perspective") return Projection::Perspective;
  if (name == "orthographic") return Projection::Orthographic;
  if (name == "equirectangular") return Projection::Equirectangular;
  throw py::value_error("projection: unknown projection '" + name +
                        "' (use 'perspective', 'orthographic' or 'equirectangular')");
}

const char* projection_name(Projection p) {
  switch (p) {
    case Projection::Perspective: return "perspective";
    case Projection::Orthographic: return "orthographic";
    case Projection::Equirectangular: return "equirectangular";
  }
  return "perspective";
}

Camera make_camera(float3 position, float3 look_at, float3 up, const Optics& o) {
  check_range("fov_y_deg", o.fov, 1e-3, 179.0);
  check_range("clip_near", o.clip_near, 0.0, 1e30);
  check_range("clip_far", o.clip_far, o.clip_near, std::numeric_limits<float>::infinity());
  check_range("shift_x", o.shift_x, -10.0, 10.0);
  check_range("shift_y", o.shift_y, -10.0, 10.0);
  Projection projection = parse_projection(o.projection);
  // An ortho_scale <= 0 is an error whatever the projection: a Blender
  // camera carries one always, and a bad one is a bug upstream.
  if (!(o.ortho_scale > 0.0f && o.ortho_scale <= 1e30f))
    throw py::value_error("ortho_scale = " + py::repr(py::float_(o.ortho_scale)).cast<std::string>() +
                          " is out of range (0, 1e30] (the full width of the view in world units)");
  check_range("aperture_radius", o.aperture_radius, 0.0, 1e30);
  if (!(o.focus_distance > 0.0f && o.focus_distance <= 1e30f))
    throw py::value_error("focus_distance = " + py::repr(py::float_(o.focus_distance)).cast<std::string>() +
                          " is out of range (0, 1e30]");
  if (!(o.aperture_blades == 0 || (o.aperture_blades >= 3 && o.aperture_blades <= 64)))
    throw py::value_error("aperture_blades = " + std::to_string(o.aperture_blades) +
                          " is out of range: 0 (a round aperture) or [3, 64]");
  check_range("aperture_rotation", o.aperture_rotation, -1e4, 1e4);
  check_range("aperture_ratio", o.aperture_ratio, 0.01, 100.0);
  float3 f = look_at - position;
  if (!(length(f) > 1e-20f)) throw py::value_error("look_at: must differ from position");
  if (!(length(cross(normalize(f), normalize(up))) > 1e-6f))
    throw py::value_error("up: must not be parallel to the viewing direction (look_at - position)");
  Camera c;
  c.position = position;
  c.look_at = look_at;
  c.up = up;
  c.fov_y_deg = o.fov;
  c.shift_x = o.shift_x;
  c.shift_y = o.shift_y;
  c.clip_near = o.clip_near;
  c.clip_far = std::isinf(o.clip_far) ? SDF_FLT_MAX : o.clip_far;
  c.projection = projection;
  c.ortho_scale = o.ortho_scale;
  c.aperture_radius = o.aperture_radius;
  c.focus_distance = o.focus_distance;
  c.aperture_blades = int(o.aperture_blades);
  c.aperture_rotation = o.aperture_rotation;
  c.aperture_ratio = o.aperture_ratio;
  return c;
}

const char* optics_doc =
    "fov_y_deg: vertical field of view in degrees, in [0.001, 179] (perspective).\n"
    "shift_x, shift_y: lens shift in units of the image height, in [-10, 10] (perspective and\n"
    "    orthographic; ignored by equirectangular).\n"
    "clip_near, clip_far: ray distance range, 0 <= clip_near <= clip_far.\n"
    "projection: 'perspective', 'orthographic' (parallel rays along the view direction) or\n"
    "    'equirectangular' (a 360 x 180 degree panorama as Cycles' default equirectangular camera:\n"
    "    the image centre looks along the view direction, longitude -180..180 degrees left to\n"
    "    right with +90 at the camera's right, latitude +90 (up) at the top row to -90).\n"
    "ortho_scale: orthographic: the full WIDTH of the view in world units (> 0), as Blender's\n"
    "    Orthographic Scale with the sensor fit along the width (for Blender's AUTO fit on a\n"
    "    portrait image pass ortho_scale * width / height).\n"
    "aperture_radius: thin-lens depth of field (perspective and orthographic): the lens radius\n"
    "    in world units (>= 0; 0 = pinhole, everything sharp). Blender: dof.aperture_fstop gives\n"
    "    radius = focal_length / (2 * fstop) in metres (lens and fstop in the same unit).\n"
    "focus_distance: distance of the plane in focus along the view direction (> 0).\n"
    "aperture_blades: 0 for a round aperture, else the polygon's corner count in [3, 64].\n"
    "aperture_rotation: rotation of the polygon in radians (0: a flat side towards the image's +x).\n"
    "aperture_ratio: anamorphic bokeh, in [0.01, 100]: the aperture's horizontal extent is divided\n"
    "    by it (Cycles' aperture_ratio).";

}  // namespace

void init_camera(py::module_& m) {
  py::class_<Camera>(m, "Camera",
                     "A camera: perspective (pinhole or thin lens), orthographic or equirectangular.\n"
                     "Immutable. The vertical field of view is fixed; the horizontal one follows the\n"
                     "image aspect ratio. Y is up in glTF and the loader; Blender callers pass their Z-up\n"
                     "explicitly (up=(0, 0, 1)) or use Camera.from_matrix.")
      .def(py::init([](const Vec3Arg& position, const Vec3Arg& look_at, const Vec3Arg& up, float fov, float shift_x,
                       float shift_y, float clip_near, float clip_far, const std::string& projection,
                       float ortho_scale, float aperture_radius, float focus_distance, int64_t aperture_blades,
                       float aperture_rotation, float aperture_ratio) {
             return make_camera(to_float3(position.obj, "position"), to_float3(look_at.obj, "look_at"),
                                to_direction(up.obj, "up"),
                                Optics{fov, shift_x, shift_y, clip_near, clip_far, projection, ortho_scale,
                                       aperture_radius, focus_distance, aperture_blades, aperture_rotation,
                                       aperture_ratio});
           }),
           py::arg("position"), py::arg("look_at"), py::arg("up") = py::make_tuple(0.0, 1.0, 0.0),
           py::arg("fov_y_deg") = 40.0f, py::arg("shift_x") = 0.0f, py::arg("shift_y") = 0.0f,
           py::arg("clip_near") = 1e-4f, py::arg("clip_far") = std::numeric_limits<float>::infinity(),
           py::arg("projection") = "perspective", py::arg("ortho_scale") = 6.0f, py::arg("aperture_radius") = 0.0f,
           py::arg("focus_distance") = 10.0f, py::arg("aperture_blades") = 0, py::arg("aperture_rotation") = 0.0f,
           py::arg("aperture_ratio") = 1.0f,
           (std::string("Camera(position, look_at, up=(0, 1, 0), fov_y_deg=40.0, shift_x=0.0, shift_y=0.0,\n"
                        "       clip_near=1e-4, clip_far=inf, projection='perspective', ortho_scale=6.0,\n"
                        "       aperture_radius=0.0, focus_distance=10.0, aperture_blades=0,\n"
                        "       aperture_rotation=0.0, aperture_ratio=1.0)\n\n"
                        "position, look_at: world-space eye and target points (different).\n"
                        "up: the world direction that appears upwards (not parallel to look_at - position).\n") +
            optics_doc)
               .c_str())
      .def_static("from_matrix",
                  [](const MatrixArg& matrix, float fov, float shift_x, float shift_y, float clip_near, float clip_far,
                     const std::string& projection, float ortho_scale, float aperture_radius, float focus_distance,
                     int64_t aperture_blades, float aperture_rotation, float aperture_ratio) {
                    Matrix4 mm = to_matrix4(matrix.obj, "matrix");
                    if (mm.m[3][0] != 0.0f || mm.m[3][1] != 0.0f || mm.m[3][2] != 0.0f || mm.m[3][3] != 1.0f)
                      throw py::value_error("matrix: the last row must be (0, 0, 0, 1)");
                    float3 pos = make_f3(mm.m[0][3], mm.m[1][3], mm.m[2][3]);
                    float3 y = make_f3(mm.m[0][1], mm.m[1][1], mm.m[2][1]);
                    float3 z = make_f3(mm.m[0][2], mm.m[1][2], mm.m[2][2]);
                    if (!(length(z) > 1e-20f) || !(length(y) > 1e-20f))
                      throw py::value_error("matrix: the rotation part is singular");
                    return make_camera(pos, pos - normalize(z), normalize(y),
                                       Optics{fov, shift_x, shift_y, clip_near, clip_far, projection, ortho_scale,
                                              aperture_radius, focus_distance, aperture_blades, aperture_rotation,
                                              aperture_ratio});
                  },
                  py::arg("matrix"), py::arg("fov_y_deg") = 40.0f, py::arg("shift_x") = 0.0f,
                  py::arg("shift_y") = 0.0f, py::arg("clip_near") = 1e-4f,
                  py::arg("clip_far") = std::numeric_limits<float>::infinity(), py::arg("projection") = "perspective",
                  py::arg("ortho_scale") = 6.0f, py::arg("aperture_radius") = 0.0f,
                  py::arg("focus_distance") = 10.0f, py::arg("aperture_blades") = 0,
                  py::arg("aperture_rotation") = 0.0f, py::arg("aperture_ratio") = 1.0f,
                  "Camera.from_matrix(matrix, fov_y_deg=40.0, shift_x=0.0, shift_y=0.0, clip_near=1e-4,\n"
                  "                   clip_far=inf, projection='perspective', ortho_scale=6.0,\n"
                  "                   aperture_radius=0.0, focus_distance=10.0, aperture_blades=0,\n"
                  "                   aperture_rotation=0.0, aperture_ratio=1.0) -> Camera\n\n"
                  "matrix: 4x4 camera-to-world matrix, row-major, applied to column vectors (numpy\n"
                  "    M @ [x, y, z, 1]; Blender's numpy.array(camera.matrix_world)). The camera looks down\n"
                  "    its local -Z axis with local +Y up (glTF and Blender convention); scale is ignored.\n"
                  "The other arguments are as for Camera().")
      .def("matrix",
           [](const Camera& c) {
             float3 f = normalize(c.look_at - c.position);
             float3 r = normalize(cross(f, c.up));
             float3 u = cross(r, f);
             py::array_t<double> a({4, 4});
             auto w = a.mutable_unchecked<2>();
             float3 cols[4] = {r, u, -f, c.position};
             for (int j = 0; j < 4; ++j) {
               w(0, j) = cols[j].x;
               w(1, j) = cols[j].y;
               w(2, j) = cols[j].z;
               w(3, j) = j == 3 ? 1.0 : 0.0;
             }
             return a;
           },
           "The 4x4 camera-to-world matrix (float64; looks down -Z, +Y up), as from_matrix takes it.")
      .def_property_readonly("position", [](const Camera& c) { return tup(c.position); }, "World-space eye position.")
      .def_property_readonly("look_at", [](const Camera& c) { return tup(c.look_at); }, "World-space target point.")
      .def_property_readonly("up", [](const Camera& c) { return tup(c.up); }, "World direction that appears upwards (unit).")
      .def_property_readonly("fov_y_deg", [](const Camera& c) { return nice(c.fov_y_deg); }, "Vertical field of view in degrees.")
      .def_property_readonly("shift_x", [](const Camera& c) { return nice(c.shift_x); }, "Horizontal lens shift in units of the image height.")
      .def_property_readonly("shift_y", [](const Camera& c) { return nice(c.shift_y); }, "Vertical lens shift in units of the image height.")
      .def_property_readonly("clip_near", [](const Camera& c) { return nice(c.clip_near); }, "Nearest ray distance.")
      .def_property_readonly("clip_far", [](const Camera& c) {
        return c.clip_far >= SDF_FLT_MAX ? std::numeric_limits<double>::infinity() : nice(c.clip_far);
      }, "Farthest ray distance (inf: none).")
      .def_property_readonly("projection", [](const Camera& c) { return projection_name(c.projection); },
                             "'perspective', 'orthographic' or 'equirectangular'.")
      .def_property_readonly("ortho_scale", [](const Camera& c) { return nice(c.ortho_scale); },
                             "Orthographic: full width of the view in world units.")
      .def_property_readonly("aperture_radius", [](const Camera& c) { return nice(c.aperture_radius); },
                             "Thin-lens radius in world units (0: pinhole).")
      .def_property_readonly("focus_distance", [](const Camera& c) { return nice(c.focus_distance); },
                             "Distance of the plane in focus along the view direction.")
      .def_property_readonly("aperture_blades", [](const Camera& c) { return c.aperture_blades; },
                             "0: round aperture; else the polygon's corner count.")
      .def_property_readonly("aperture_rotation", [](const Camera& c) { return nice(c.aperture_rotation); },
                             "Rotation of the aperture polygon, radians.")
      .def_property_readonly("aperture_ratio", [](const Camera& c) { return nice(c.aperture_ratio); },
                             "Anamorphic ratio: the aperture's width is divided by it.")
      .def("__repr__", [](const Camera& c) {
        return py::str("Camera(position={}, look_at={}, up={}, fov_y_deg={}, projection={!r}, aperture_radius={})")
            .format(tup(c.position), tup(c.look_at), tup(c.up), nice(c.fov_y_deg), projection_name(c.projection),
                    nice(c.aperture_radius));
      });
}

}  // namespace sdf::python
