#include "app/camera_film_options.h"

#include <stdexcept>

#include "host/kernel_data_builder.h"

namespace sdf {

void add_camera_film_options(CLI::App& cmd, CameraFilmOptions& o, RenderSettings& s) {
  cmd.add_option("--projection", o.projection, "Camera projection: perspective, orthographic or equirectangular");
  cmd.add_option("--ortho-scale", o.ortho_scale, "Orthographic view width in world units (> 0)")
      ->each([&o](const std::string&) { o.ortho_set = true; });
  cmd.add_option("--aperture", o.aperture, "Thin-lens aperture radius in world units (0: pinhole)")
      ->each([&o](const std::string&) { o.aperture_set = true; });
  cmd.add_option("--focus-distance", o.focus_distance, "Distance of the plane in focus (> 0)")
      ->each([&o](const std::string&) { o.focus_set = true; });
  cmd.add_option("--blades", o.blades, "Aperture polygon corners (0: round, or 3-64)")
      ->each([&o](const std::string&) { o.blades_set = true; });
  cmd.add_option("--blade-rotation", o.blade_rotation_deg, "Aperture polygon rotation in degrees")
      ->each([&o](const std::string&) { o.rotation_set = true; });
  cmd.add_option("--aperture-ratio", o.aperture_ratio, "Anamorphic aperture ratio (1: round bokeh)")
      ->each([&o](const std::string&) { o.ratio_set = true; });
  cmd.add_option("--filter", o.filter, "Pixel filter: box or gaussian")->capture_default_str();
  cmd.add_option("--filter-width", s.filter_width, "Pixel filter width in pixels, 0.01-16 (gaussian: sigma = w/4)")
      ->capture_default_str();
  cmd.add_option("--exposure", s.exposure, "Film exposure in stops (radiance * 2^exposure)")->capture_default_str();
  cmd.add_option("--mist-start", s.mist_start, "Mist pass start distance")->capture_default_str();
  cmd.add_option("--mist-depth", s.mist_depth, "Mist pass depth (distance from 0 to 1)")->capture_default_str();
  cmd.add_option("--mist-falloff", o.mist_falloff, "Mist falloff: quadratic, linear or inverse_quadratic")
      ->capture_default_str();
}

void apply_film_options(const CameraFilmOptions& o, RenderSettings& s) {
  if (o.filter == "box") {
    s.filter = PixelFilter::Box;
  } else if (o.filter == "gaussian") {
    s.filter = PixelFilter::Gaussian;
  } else {
    throw std::invalid_argument("--filter: unknown pixel filter '" + o.filter + "' (use box or gaussian)");
  }
  if (o.mist_falloff == "quadratic") {
    s.mist_falloff = MistFalloff::Quadratic;
  } else if (o.mist_falloff == "linear") {
    s.mist_falloff = MistFalloff::Linear;
  } else if (o.mist_falloff == "inverse_quadratic") {
    s.mist_falloff = MistFalloff::InverseQuadratic;
  } else {
    throw std::invalid_argument("--mist-falloff: unknown falloff '" + o.mist_falloff +
                                "' (use quadratic, linear or inverse_quadratic)");
  }
}

bool camera_options_given(const CameraFilmOptions& o) {
  return !o.projection.empty() || o.ortho_set || o.aperture_set || o.focus_set || o.blades_set || o.rotation_set ||
         o.ratio_set;
}

void apply_camera_options(const CameraFilmOptions& o, Camera& c) {
  if (o.projection == "perspective") {
    c.projection = Projection::Perspective;
  } else if (o.projection == "orthographic") {
    c.projection = Projection::Orthographic;
  } else if (o.projection == "equirectangular") {
    c.projection = Projection::Equirectangular;
  } else if (!o.projection.empty()) {
    throw std::invalid_argument("--projection: unknown projection '" + o.projection +
                                "' (use perspective, orthographic or equirectangular)");
  }
  if (o.ortho_set) c.ortho_scale = o.ortho_scale;
  if (o.aperture_set) c.aperture_radius = o.aperture;
  if (o.focus_set) c.focus_distance = o.focus_distance;
  if (o.blades_set) c.aperture_blades = o.blades;
  if (o.rotation_set) c.aperture_rotation = o.blade_rotation_deg * (SDF_PI / 180.0f);
  if (o.ratio_set) c.aperture_ratio = o.aperture_ratio;
  try {
    check_camera(c);
  } catch (const std::invalid_argument& e) {
    // "camera <field> = ..." named as the option that set it.
    static const char* names[][2] = {{"camera ortho_scale", "--ortho-scale"}, {"camera aperture_radius", "--aperture"},
                                     {"camera focus_distance", "--focus-distance"}, {"camera aperture_blades", "--blades"},
                                     {"camera aperture_rotation", "--blade-rotation (radians)"},
                                     {"camera aperture_ratio", "--aperture-ratio"}};
    std::string msg = e.what();
    for (const auto& n : names)
      if (msg.rfind(n[0], 0) == 0) msg = n[1] + msg.substr(std::string(n[0]).size());
    throw std::invalid_argument(msg);
  }
}

}  // namespace sdf
