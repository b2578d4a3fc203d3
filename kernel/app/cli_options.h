// Options shared by the `render` and `bench` subcommands of the CLI.
#pragma once
#include <CLI/CLI.hpp>

#include <string>
#include <vector>

#include "core/displacement.h"
#include "host/device.h"
#include "host/render.h"

namespace sdf {

struct DisplacementOptions {
  std::string op = "sinxyz";
  float scale = 0.01f;
  float freq = 40.0f;
  float offset = -1.0f;  // -1: r = H
  int octaves = 4;
  float lacunarity = 2.0f;
  float gain = 0.5f;
  uint32_t seed = 0;
  // Surface space (--displace-space, --height-map, --midlevel); "" is world,
  // or surface when a height map is given.
  std::string space;
  std::string height_map;
  float midlevel = 0.5f;
};

// Adds --displace/--scale/--freq/--offset/--octaves/--lacunarity/--gain.
void add_displacement_options(CLI::App& app, DisplacementOptions& o);
// Throws std::invalid_argument naming the bad option.
DisplacementParams make_displacement_params(const DisplacementOptions& o);
// The surface-space settings, the height map read (OIIO, values as stored:
// a height map is data, never sRGB-decoded). Throws std::invalid_argument
// naming the option or file.
SurfaceDisplacement make_surface_displacement(const DisplacementOptions& o);

int parse_de_name(const std::string& name);  // throws std::invalid_argument
RenderMode parse_mode(const std::string& name);
Strategy parse_strategy(const std::string& name);
DeviceKind parse_device(const std::string& name);

// "1920x1080" -> width, height; throws std::invalid_argument.
void parse_size(const std::string& text, int& width, int& height);

// A one-line progress bar on stderr when it is a terminal.
class ProgressBar {
 public:
  explicit ProgressBar(std::string label);
  // phase (may be null) replaces the label: the scene build's phases show
  // before the samples start.
  bool update(float fraction, const char* phase = nullptr);
  void finish();

 private:
  std::string label_;
  bool tty_;
  int last_percent_ = -1;
};

std::string format_bytes(size_t bytes);

}  // namespace sdf
