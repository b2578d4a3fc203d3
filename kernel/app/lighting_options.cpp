#include "app/lighting_options.h"

#include <cmath>
#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "scene/texture.h"

namespace sdf {
namespace {

// "R,G,B": three finite, non-negative numbers; false if the text is not that shape.
bool parse_rgb(const std::string& text, float3& rgb) {
  std::istringstream in(text);
  float v[3];
  char c1 = 0, c2 = 0, extra = 0;
  if (!(in >> v[0] >> c1 >> v[1] >> c2 >> v[2]) || c1 != ',' || c2 != ',' || (in >> extra)) return false;
  for (float x : v)
    if (!(x >= 0.0f && x <= 1e30f))
      throw std::invalid_argument("--environment: colour '" + text + "' needs finite values >= 0");
  rgb = make_f3(v[0], v[1], v[2]);
  return true;
}

TextureMode parse_texture_mode(const std::string& name) {
  TextureMode mode;
  if (!parse_texture_mode_name(name, mode))
    throw std::invalid_argument("--texture-mode: unknown value '" + name + "' (use hit or centroid)");
  return mode;
}

DefaultLight parse_default_light(const std::string& name) {
  DefaultLight light;
  if (!parse_default_light_name(name, light))
    throw std::invalid_argument("--default-light: unknown value '" + name + "' (use auto, on or off)");
  return light;
}

}  // namespace

void add_lighting_options(CLI::App& cmd, LightingOptions& o) {
  cmd.add_option("--environment", o.environment,
                 "World light: an equirectangular map (any image OpenImageIO reads; EXR and HDR linear, others "
                 "sRGB) or a colour R,G,B (linear); replaces the scene's");
  cmd.add_option("--environment-strength", o.environment_strength,
                 "Strength of the environment (multiplies its colour or map): --environment's, else the scene's own")
      ->each([&o](const std::string&) { o.strength_set = true; });
  cmd.add_option("--default-light", o.default_light,
                 "Default sun and sky: auto (when the scene has no lights and no environment; emission does "
                 "not count), on (always), off (never)")
      ->capture_default_str();
  cmd.add_option("--texture-mode", o.texture_mode,
                 "Where material textures are read: hit (at every hit's UV, mip-mapped by the pixel footprint; "
                 "normal maps and alpha masks too) or centroid (once per triangle at its centroid UV)")
      ->capture_default_str();
}

void apply_lighting_options(const LightingOptions& o, Scene& scene, RenderSettings& settings) {
  settings.default_light = parse_default_light(o.default_light);
  settings.texture_mode = parse_texture_mode(o.texture_mode);
  if (o.strength_set && !(o.environment_strength >= 0.0f && o.environment_strength <= 1e30f))
    throw std::invalid_argument("--environment-strength = " + std::to_string(o.environment_strength) +
                                " is out of range [0, 1e30]");
  if (!o.environment.empty()) {
    Environment env;
    float3 rgb;
    if (parse_rgb(o.environment, rgb)) {
      env.color = rgb;
    } else {
      if (!std::filesystem::is_regular_file(o.environment))
        throw std::invalid_argument("--environment: '" + o.environment +
                                    "' is neither a readable image file nor a colour R,G,B");
      Texture map;
      try {
        map = load_texture_file(o.environment, !image_file_is_linear(o.environment));
      } catch (const std::exception& e) {
        throw std::invalid_argument(std::string("--environment: ") + e.what());
      }
      env.color = make_f3(1.0f);
      env.texture = int(scene.textures.size());
      scene.textures.push_back(std::move(map));
    }
    scene.environment = env;
    scene.has_environment = true;
  } else if (o.strength_set && !scene.has_environment) {
    throw std::invalid_argument("--environment-strength: the scene has no environment to scale (give "
                                "--environment too)");
  }
  if (o.strength_set) scene.environment.strength = o.environment_strength;
}

}  // namespace sdf
