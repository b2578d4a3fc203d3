// CLI options of `render` for the scene's lighting: --environment FILE|R,G,B,
// --environment-strength S and --default-light auto|on|off.
#pragma once
#include <CLI/CLI.hpp>

#include <string>

#include "host/render.h"
#include "scene/scene.h"

namespace sdf {

struct LightingOptions {
  std::string environment;  // empty: the scene's own
  float environment_strength = 1.0f;
  bool strength_set = false;
  std::string default_light = "auto";
  std::string texture_mode = "hit";  // --texture-mode (kept with the scene-wide options)
};

void add_lighting_options(CLI::App& cmd, LightingOptions& o);
// The options onto the scene and settings; throws std::invalid_argument
// naming the option (a map that cannot be read names its file).
void apply_lighting_options(const LightingOptions& o, Scene& scene, RenderSettings& settings);

}  // namespace sdf
