// Scene.set_environment: a colour, an equirectangular map from a file or
// from pixels, and the world-to-map rotation (Blender's convention in the
// docstring, scene.cpp).
#include <cmath>

#include "bindings.h"
#include "scene/texture.h"

namespace sdf::python {
namespace {

// The rotation argument of set_environment: a 3x3 proper rotation.
void environment_rotation(const py::object& obj, Environment& env) {
  py::array a = py::module_::import("numpy").attr("asarray")(obj, "float64");
  if (a.ndim() != 2 || a.shape(0) != 3 || a.shape(1) != 3)
    throw py::value_error("rotation: expected a 3x3 matrix, got shape " + repr_str(a.attr("shape")));
  auto d = convert<double>(a, "rotation");
  double r[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      r[i][j] = d.at(i, j);
      if (!std::isfinite(r[i][j])) throw py::value_error("rotation: matrix has non-finite entries");
    }
  // R R^T = I and det R = +1: the sampler maps directions back with R^T.
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double dotp = r[i][0] * r[j][0] + r[i][1] * r[j][1] + r[i][2] * r[j][2];
      if (std::fabs(dotp - (i == j ? 1.0 : 0.0)) > 1e-4)
        throw py::value_error("rotation: not orthonormal (R @ R.T differs from the identity by " +
                              std::to_string(std::fabs(dotp - (i == j ? 1.0 : 0.0))) + ")");
    }
  double det = r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1]) - r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0]) +
               r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0]);
  if (det < 0.0) throw py::value_error("rotation: determinant is -1 (a reflection, not a rotation)");
  env.has_rotation = true;
  for (int i = 0; i < 9; ++i) env.rotation[i] = float(r[i / 3][i % 3]);
}

}  // namespace

void set_environment(PyScene& s, const OptVec3Arg& color_arg, const OptPathArg& path_arg, float strength,
                     const OptArrayArg& pixels_arg, const OptMatrix3Arg& rotation_arg) {
  const py::object &color = color_arg.obj, &path = path_arg.obj, &pixels = pixels_arg.obj;
  s.check_not_busy("set_environment");
  if (color.is_none() && path.is_none() && pixels.is_none())
    throw py::value_error("set_environment: give color, path, pixels or a combination");
  if (!path.is_none() && !pixels.is_none()) throw py::value_error("set_environment: give path or pixels, not both");
  check_range("strength", strength, 0.0, 1e30);
  Environment env;
  env.strength = strength;
  env.color = color.is_none() ? make_f3(1.0f) : to_color(color, "color", 1e30f);
  if (!rotation_arg.obj.is_none()) environment_rotation(rotation_arg.obj, env);
  std::shared_ptr<const Texture> tex;
  if (!path.is_none()) {
    std::string p = py::str(py::module_::import("os").attr("fspath")(path)).cast<std::string>();
    tex = texture_argument(path, "path", !image_file_is_linear(p));
  } else if (!pixels.is_none()) {
    py::array a = float_array(pixels, "pixels");
    if (a.ndim() != 3 || (a.shape(2) != 3 && a.shape(2) != 4) || a.shape(0) < 1 || a.shape(1) < 1)
      throw py::value_error("pixels: expected a float array of shape (H, W, 3) or (H, W, 4), got shape " +
                            repr_str(a.attr("shape")));
    auto t = std::make_shared<Texture>();
    t->name = "environment pixels";
    t->height = int(a.shape(0));
    t->width = int(a.shape(1));
    t->channels = int(a.shape(2));
    const float* src = static_cast<const float*>(a.data());
    t->pixels.assign(src, src + a.size());
    for (float v : t->pixels)
      if (!std::isfinite(v) || v < 0.0f)
        throw py::value_error("pixels: values must be finite and >= 0 (linear radiance), found " + std::to_string(v));
    tex = std::move(t);
  }
  if (tex) {
    if (s.environment_texture < 0) {
      s.scene.textures.emplace_back();
      s.environment_texture = int(s.scene.textures.size()) - 1;
    }
    s.scene.textures[size_t(s.environment_texture)] = *tex;
    env.texture = s.environment_texture;
  }
  s.scene.environment = env;
  s.scene.has_environment = true;
}

}  // namespace sdf::python
