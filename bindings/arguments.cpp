// Argument parsing for the Python module: vectors, arrays (read in place where
// the dtype and layout allow), matrices, file checks and enum names. Every
// error names the argument.
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "bindings.h"
#include "scene/displacement_names.h"

namespace sdf::python {

std::atomic<int64_t> conversion_count{0};

std::string repr_str(const py::handle& obj) { return py::repr(obj).cast<std::string>(); }

double nice(float f) {
  if (!std::isfinite(f)) return double(f);
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof buf - 1, f);
  *r.ptr = '\0';
  return std::strtod(buf, nullptr);
}

py::tuple tup(float3 v) { return py::make_tuple(nice(v.x), nice(v.y), nice(v.z)); }

namespace {

std::string shape_text(const py::array& a) {
  std::ostringstream s;
  s << "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s << (i ? ", " : "") << a.shape(i);
  s << (a.ndim() == 1 ? ",)" : ")");
  return s.str();
}

// Any input as a numpy array without copying (np.asarray), or TypeError.
py::array as_ndarray(const py::handle& obj, const char* name) {
  if (py::isinstance<py::array>(obj)) return py::reinterpret_borrow<py::array>(obj);
  try {
    return py::module_::import("numpy").attr("asarray")(obj);
  } catch (py::error_already_set&) {
    throw py::type_error(std::string(name) + ": expected an array, got " + repr_str(py::type::of(obj)));
  }
}

void check_shape(const py::array& a, const char* name, int cols, const char* what) {
  bool ok = cols == 0 ? a.ndim() == 1 : (a.ndim() == 2 && a.shape(1) == cols);
  if (!ok) {
    std::string want = cols == 0 ? "(N,)" : "(N, " + std::to_string(cols) + ")";
    throw py::value_error(std::string(name) + ": expected " + what + " of shape " + want + ", got shape " +
                          shape_text(a));
  }
}

char dtype_kind(const py::array& a) { return a.dtype().kind(); }

}  // namespace

float3 to_float3(const py::handle& obj, const char* name) {
  if (!py::isinstance<py::sequence>(obj) && !py::isinstance<py::array>(obj))
    throw py::type_error(std::string(name) + ": expected 3 numbers, got " + repr_str(obj));
  py::array a = as_ndarray(obj, name);
  char k = dtype_kind(a);
  if (k != 'f' && k != 'i' && k != 'u')
    throw py::type_error(std::string(name) + ": expected 3 numbers, got " + repr_str(obj));
  if (a.size() != 3 || a.ndim() != 1)
    throw py::value_error(std::string(name) + ": expected 3 numbers, got " + repr_str(obj));
  auto f = convert<double>(a, name);
  float3 v = make_f3(float(f.at(0)), float(f.at(1)), float(f.at(2)));
  if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z))
    throw py::value_error(std::string(name) + ": " + repr_str(obj) + " is not finite");
  return v;
}

float3 to_direction(const py::handle& obj, const char* name) {
  float3 v = to_float3(obj, name);
  float len = length(v);
  if (!(len > 1e-20f) || !std::isfinite(len))
    throw py::value_error(std::string(name) + ": " + repr_str(obj) + " must be a non-zero vector");
  return v * (1.0f / len);
}

void check_range(const char* name, double value, double lo, double hi) {
  if (!(value >= lo && value <= hi)) {
    std::ostringstream msg;
    msg << name << " = " << value << " is out of range [" << lo << ", " << hi << "]";
    throw py::value_error(msg.str());
  }
}

float3 to_color(const py::handle& obj, const char* name, float hi) {
  float3 c = to_float3(obj, name);
  if (!(c.x >= 0.0f && c.y >= 0.0f && c.z >= 0.0f && c.x <= hi && c.y <= hi && c.z <= hi)) {
    std::ostringstream msg;
    msg << name << " = " << repr_str(obj) << " is out of range: each component in [0, " << hi << "]";
    throw py::value_error(msg.str());
  }
  return c;
}

py::array_t<float, py::array::c_style> float_array(const py::handle& obj, const char* name) {
  using Out = py::array_t<float, py::array::c_style>;
  if (py::isinstance<Out>(obj)) return py::reinterpret_borrow<Out>(obj);
  py::array a = as_ndarray(obj, name);
  char k = dtype_kind(a);
  if (k != 'f' && k != 'i' && k != 'u')
    throw py::type_error(std::string(name) + ": expected a float32 array, got dtype " + repr_str(a.dtype()) + " (" +
                         repr_str(py::type::of(obj)) + ")");
  conversion_count++;
  return convert<float>(a, name);
}

py::array_t<float, py::array::c_style> float_rows(const py::handle& obj, const char* name, int cols) {
  auto a = float_array(obj, name);
  check_shape(a, name, cols, "a float32 array");
  return a;
}

py::array_t<uint32_t, py::array::c_style> index_rows(const py::handle& obj, const char* name, int cols) {
  using Out = py::array_t<uint32_t, py::array::c_style>;
  using Signed = py::array_t<int32_t, py::array::c_style>;
  py::array a = as_ndarray(obj, name);
  char k = dtype_kind(a);
  if (k != 'i' && k != 'u')
    throw py::type_error(std::string(name) + ": expected an int32 or uint32 array, got dtype " +
                         repr_str(a.dtype()));
  check_shape(a, name, cols, "an integer array");
  bool in_place = py::isinstance<Out>(a) || py::isinstance<Signed>(a);
  if (k == 'i' && a.size() > 0) {
    py::object lo = a.attr("min")();
    if (lo.cast<int64_t>() < 0)
      throw py::value_error(std::string(name) + ": contains negative value " + repr_str(lo));
  }
  if (a.size() > 0 && a.itemsize() > 4) {
    py::object hi = a.attr("max")();
    if (hi.cast<uint64_t>() > 0xffffffffull)
      throw py::value_error(std::string(name) + ": value " + repr_str(hi) + " does not fit 32 bits");
  }
  if (in_place) {
    // Same bits: a non-negative int32 array read as uint32, no copy.
    return py::reinterpret_borrow<Out>(a.attr("view")(py::dtype::of<uint32_t>()));
  }
  conversion_count++;
  return convert<uint32_t>(a, name);
}

Matrix4 to_matrix4(const py::handle& obj, const char* name) {
  py::array a = as_ndarray(obj, name);
  char k = dtype_kind(a);
  if (k != 'f' && k != 'i' && k != 'u')
    throw py::type_error(std::string(name) + ": expected a 4x4 numeric matrix, got " + repr_str(py::type::of(obj)));
  if (a.ndim() != 2 || a.shape(0) != 4 || a.shape(1) != 4)
    throw py::value_error(std::string(name) + ": expected a 4x4 matrix, got shape " + shape_text(a));
  auto d = convert<double>(a, name);
  Matrix4 m;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      double v = d.at(i, j);
      if (!std::isfinite(v)) throw py::value_error(std::string(name) + ": matrix has non-finite entries");
      m.m[i][j] = float(v);
    }
  return m;
}

namespace {
[[noreturn]] void raise_errno(PyObject* type, int err, const std::string& path, const std::string& what) {
  py::object exc = py::reinterpret_borrow<py::object>(type)(err, what, path);
  PyErr_SetObject(type, exc.ptr());
  throw py::error_already_set();
}
}  // namespace

void raise_file_not_found(const std::string& path, const std::string& what) {
  raise_errno(PyExc_FileNotFoundError, ENOENT, path, what);
}

void raise_os_error(const std::string& path, const std::string& message) {
  // OSError's str() only shows the message while filename is unset (with it,
  // it prints "[Errno None] None: path"); the message names the file itself.
  (void)path;
  py::object exc = py::reinterpret_borrow<py::object>(PyExc_OSError)(message);
  PyErr_SetObject(PyExc_OSError, exc.ptr());
  throw py::error_already_set();
}

void check_readable_file(const std::string& path, const char* name) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::file_status st = fs::status(path, ec);
  if (!fs::exists(st)) raise_file_not_found(path, std::string(name) + ": no such file");
  if (fs::is_directory(st)) raise_errno(PyExc_IsADirectoryError, EISDIR, path, std::string(name) + ": is a directory");
  FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) {
    int err = errno;
    raise_errno(err == EACCES ? PyExc_PermissionError : PyExc_OSError, err, path,
                std::string(name) + ": " + std::strerror(err));
  }
  std::fclose(f);
}

// --- names ------------------------------------------------------------------

RenderMode parse_mode(const std::string& name) {
  if (name == "sdf") return RenderMode::Sdf;
  if (name == "triangles") return RenderMode::Triangles;
  throw py::value_error("mode: unknown mode '" + name + "' (use 'sdf' or 'triangles')");
}

int parse_de(const std::string& name) {
  int de = distance_kind_from_name(name);
  if (de < 0) throw py::value_error("de: unknown distance estimator '" + name + "' (use one of: " + distance_kind_names() + ")");
  return de;
}

Strategy parse_strategy(const py::object& name) {
  if (name.is_none()) return Strategy::Fast;
  if (!py::isinstance<py::str>(name))
    throw py::type_error("strategy: expected 'fast', 'reference' or None, got " + repr_str(name));
  std::string s = name.cast<std::string>();
  if (s == "fast") return Strategy::Fast;
  if (s == "reference") return Strategy::Reference;
  throw py::value_error("strategy: unknown strategy '" + s + "' (use 'fast', 'reference' or None)");
}

TextureMode parse_texture_mode(const std::string& name) {
  TextureMode mode;
  if (!parse_texture_mode_name(name, mode))
    throw py::value_error("texture_mode: unknown value '" + name + "' (use 'hit' or 'centroid')");
  return mode;
}

DefaultLight parse_default_light(const std::string& name) {
  DefaultLight light;
  if (!parse_default_light_name(name, light))
    throw py::value_error("default_light: unknown value '" + name + "' (use 'auto', 'on' or 'off')");
  return light;
}

DeviceKind parse_device(const std::string& name) {
  DeviceKind kind;
  if (!parse_device_name(name, kind))
    throw py::value_error("device: unknown device '" + name + "' (use 'embree', 'portable', 'cuda' or 'metal')");
  return kind;
}

const char* mode_name(RenderMode mode) { return mode == RenderMode::Sdf ? "sdf" : "triangles"; }
const char* strategy_name(Strategy strategy) { return strategy == Strategy::Fast ? "fast" : "reference"; }

std::string de_name(int de) { return distance_kind_name(de); }

}  // namespace sdf::python
