// RenderSettings' film fields (pixel filter, exposure, mist), shared by the
// RenderSettings constructor and its properties in render.cpp.
#include <cmath>

#include "bindings.h"
#include "host/settings_check.h"

namespace sdf::python {
namespace {

PixelFilter parse_filter(const std::string& name) {
  if (name == "box") return PixelFilter::Box;
  if (name == "gaussian") return PixelFilter::Gaussian;
  throw py::value_error("filter: unknown pixel filter '" + name + "' (use 'box' or 'gaussian')");
}

const char* filter_name(PixelFilter f) { return f == PixelFilter::Gaussian ? "gaussian" : "box"; }

MistFalloff parse_falloff(const std::string& name) {
  if (name == "quadratic") return MistFalloff::Quadratic;
  if (name == "linear") return MistFalloff::Linear;
  if (name == "inverse_quadratic") return MistFalloff::InverseQuadratic;
  throw py::value_error("mist_falloff: unknown falloff '" + name +
                        "' (use 'quadratic', 'linear' or 'inverse_quadratic')");
}

const char* falloff_name(MistFalloff f) {
  switch (f) {
    case MistFalloff::Quadratic: return "quadratic";
    case MistFalloff::Linear: return "linear";
    case MistFalloff::InverseQuadratic: return "inverse_quadratic";
  }
  return "quadratic";
}

}  // namespace

const char* film_settings_doc =
    "filter: the pixel filter, 'box' or 'gaussian', applied by importance sampling each sample's\n"
    "    position in its pixel (every sample still counts in its own pixel only).\n"
    "filter_width: in pixels, in [0.01, 16]. 'box': samples uniform over a square of this side\n"
    "    around the pixel centre (box 1.0, the default, is the plain pixel square: the images of\n"
    "    earlier versions bit for bit). 'gaussian': standard deviation filter_width / 4 per axis,\n"
    "    cut off at radius 1.5 * filter_width, as Cycles' Gaussian of the same width. Cycles'\n"
    "    default, Blackman-Harris 1.5 px, has a standard deviation of 0.277 * 1.5 = 0.415 px: the\n"
    "    Gaussian of the same spread is filter_width = 1.108 * its width (1.66 for 1.5).\n"
    "exposure: film exposure in stops, in [-32, 32]: radiance (and the emission pass) times\n"
    "    2**exposure (Blender's Film > Exposure).\n"
    "mist_start, mist_depth: the mist pass (Image.mist, as Blender's Mist pass): 0 at camera\n"
    "    distance mist_start (>= 0), 1 at mist_start + mist_depth (> 0) and beyond, 1 where nothing\n"
    "    was hit. The distance is from the camera position (along the view axis for orthographic).\n"
    "mist_falloff: 'quadratic' (the ramp squared, Blender's default), 'linear' or\n"
    "    'inverse_quadratic' (its square root).";

void apply_film_args(RenderSettings& s, const std::string& filter, float filter_width, float exposure,
                     float mist_start, float mist_depth, const std::string& mist_falloff) {
  s.filter = parse_filter(filter);
  s.filter_width = filter_width;
  s.exposure = exposure;
  s.mist_start = mist_start;
  s.mist_depth = mist_depth;
  s.mist_falloff = parse_falloff(mist_falloff);
}

std::string film_repr(const RenderSettings& s) {
  return py::str("filter={!r}, filter_width={}, exposure={}, mist_start={}, mist_depth={}, mist_falloff={!r}")
      .format(filter_name(s.filter), nice(s.filter_width), nice(s.exposure), nice(s.mist_start), nice(s.mist_depth),
              falloff_name(s.mist_falloff))
      .cast<std::string>();
}

void def_film_settings(py::class_<RenderSettings>& rs) {
  rs.def_property("filter", [](const RenderSettings& s) { return filter_name(s.filter); },
                  [](RenderSettings& s, const std::string& v) { s.filter = parse_filter(v); },
                  "Pixel filter: 'box' or 'gaussian'.")
      .def_property("filter_width", [](const RenderSettings& s) { return nice(s.filter_width); },
                    [](RenderSettings& s, float v) { update_settings(s, [&](RenderSettings& t) { t.filter_width = v; }); },
                    "Pixel filter width in pixels, [0.01, 16] (gaussian: standard deviation width / 4).")
      .def_property("exposure", [](const RenderSettings& s) { return nice(s.exposure); },
                    [](RenderSettings& s, float v) { update_settings(s, [&](RenderSettings& t) { t.exposure = v; }); },
                    "Film exposure in stops, [-32, 32]: radiance * 2**exposure.")
      .def_property("mist_start", [](const RenderSettings& s) { return nice(s.mist_start); },
                    [](RenderSettings& s, float v) { update_settings(s, [&](RenderSettings& t) { t.mist_start = v; }); },
                    "Camera distance where the mist pass starts rising from 0 (>= 0).")
      .def_property("mist_depth", [](const RenderSettings& s) { return nice(s.mist_depth); },
                    [](RenderSettings& s, float v) { update_settings(s, [&](RenderSettings& t) { t.mist_depth = v; }); },
                    "Distance over which the mist pass rises to 1 (> 0).")
      .def_property("mist_falloff", [](const RenderSettings& s) { return falloff_name(s.mist_falloff); },
                    [](RenderSettings& s, const std::string& v) { s.mist_falloff = parse_falloff(v); },
                    "'quadratic', 'linear' or 'inverse_quadratic'.");
}

}  // namespace sdf::python
