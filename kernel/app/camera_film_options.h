// CLI options of `render` for the camera's projection and lens and for the
// film (pixel filter, exposure, mist).
#pragma once
#include <CLI/CLI.hpp>

#include <string>

#include "host/render.h"
#include "scene/scene.h"

namespace sdf {

struct CameraFilmOptions {
  std::string projection;  // empty: keep the scene's camera's
  float ortho_scale = 0.0f;
  float aperture = 0.0f, focus_distance = 0.0f;
  int blades = 0;
  float blade_rotation_deg = 0.0f, aperture_ratio = 1.0f;
  bool ortho_set = false, aperture_set = false, focus_set = false, blades_set = false, rotation_set = false,
       ratio_set = false;
  std::string filter = "box", mist_falloff = "quadratic";
};

// Adds --projection, --ortho-scale, --aperture, --focus-distance, --blades,
// --blade-rotation, --aperture-ratio, --filter, --filter-width, --exposure,
// --mist-start, --mist-depth, --mist-falloff.
void add_camera_film_options(CLI::App& cmd, CameraFilmOptions& o, RenderSettings& settings);
// The filter and mist names into the settings; throws std::invalid_argument naming the option.
void apply_film_options(const CameraFilmOptions& o, RenderSettings& settings);
// True when any camera option was given (the camera is then made explicit).
bool camera_options_given(const CameraFilmOptions& o);
// The given options onto `camera`; throws std::invalid_argument naming the option.
void apply_camera_options(const CameraFilmOptions& o, Camera& camera);

}  // namespace sdf
