// RenderSettings.region and .pixel_region from and to Python: None or four
// values, checked with errors that name the argument.
#include "bindings.h"
#include "host/render_region.h"

namespace sdf::python {

// None or four numbers; the range checks are check_crop_window's.
std::optional<CropWindow> to_region(const py::object& obj) {
  if (obj.is_none()) return std::nullopt;
  if (!py::isinstance<py::sequence>(obj) || py::isinstance<py::str>(obj))
    throw py::type_error("region: expected (x0, x1, y0, y1) fractions or None, got " + repr_str(obj));
  py::sequence seq = obj;
  if (seq.size() != 4)
    throw py::value_error("region: expected 4 values (x0, x1, y0, y1), got " + std::to_string(seq.size()));
  double v[4];
  for (size_t i = 0; i < 4; ++i) {
    if (!py::isinstance<py::float_>(seq[i]) && !py::isinstance<py::int_>(seq[i]) &&
        !py::hasattr(seq[i], "__float__"))
      throw py::type_error("region: expected numbers, got " + repr_str(obj));
    v[i] = seq[i].cast<double>();
  }
  CropWindow c{v[0], v[1], v[2], v[3]};
  check_crop_window(c);
  return c;
}

// None or four integers (x0, y0, x1, y1), ends exclusive; checked against
// the image size when rendering (render_rect).
std::optional<PixelRect> to_pixel_region(const py::object& obj) {
  if (obj.is_none()) return std::nullopt;
  if (!py::isinstance<py::sequence>(obj) || py::isinstance<py::str>(obj))
    throw py::type_error("pixel_region: expected (x0, y0, x1, y1) integer pixels or None, got " + repr_str(obj));
  py::sequence seq = obj;
  if (seq.size() != 4)
    throw py::value_error("pixel_region: expected 4 integers (x0, y0, x1, y1), got " + std::to_string(seq.size()));
  int v[4];
  for (size_t i = 0; i < 4; ++i) {
    py::object item = seq[i];
    if (py::isinstance<py::bool_>(item) || !py::hasattr(item, "__index__"))
      throw py::type_error("pixel_region: expected integers, got " + repr_str(obj));
    int64_t x = py::reinterpret_steal<py::object>(PyNumber_Index(item.ptr())).cast<int64_t>();
    check_range("pixel_region", double(x), 0.0, 16384.0);
    v[i] = int(x);
  }
  PixelRect r{v[0], v[1], v[2], v[3]};
  if (!(r.x0 < r.x1 && r.y0 < r.y1))
    throw py::value_error("pixel_region " + repr_str(obj) + ": needs x0 < x1 and y0 < y1 (x0, y0, x1, y1; ends "
                          "exclusive)");
  return r;
}

py::object region_tuple(const RenderSettings& s) {
  if (!s.region) return py::none();
  return py::make_tuple(s.region->x0, s.region->x1, s.region->y0, s.region->y1);
}

py::object pixel_region_tuple(const RenderSettings& s) {
  if (!s.pixel_region) return py::none();
  const PixelRect& r = *s.pixel_region;
  return py::make_tuple(r.x0, r.y0, r.x1, r.y1);
}

}  // namespace sdf::python
