#include "app/cli_options.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include "scene/displacement_names.h"
#include "scene/texture.h"

namespace sdf {

void add_displacement_options(CLI::App& app, DisplacementOptions& o) {
  app.add_option("--displace", o.op, "Displacement operator: none, sinxyz, fbm, cells, ridged")
      ->capture_default_str();
  app.add_option("--scale", o.scale, "Displacement amplitude H (world units)")->capture_default_str();
  app.add_option("--freq", o.freq, "Displacement frequency (per world unit)")->capture_default_str();
  app.add_option("--offset", o.offset, "Shell offset r (world units); -1 means r = H")->capture_default_str();
  app.add_option("--octaves", o.octaves, "Octaves of fbm and ridged (1-16)")->capture_default_str();
  app.add_option("--lacunarity", o.lacunarity, "Frequency ratio between octaves")->capture_default_str();
  app.add_option("--gain", o.gain, "Amplitude ratio between octaves")->capture_default_str();
  app.add_option("--noise-seed", o.seed, "Seed of the noise operators")->capture_default_str();
  app.add_option("--displace-space", o.space,
                 "Where the displacement is defined: world (the operator at the world-space point) or surface "
                 "(the base mesh moved along its normal; the default with --height-map)");
  app.add_option("--height-map", o.height_map,
                 "Height map image (any format OIIO reads; channel 0) for surface space: d = (height - midlevel) * "
                 "scale along the normal, for every displaced mesh");
  app.add_option("--midlevel", o.midlevel, "Height map value of no displacement (Cycles' Midlevel)")
      ->capture_default_str();
}

SurfaceDisplacement make_surface_displacement(const DisplacementOptions& o) {
  SurfaceDisplacement s;
  s.space = o.height_map.empty() ? DisplaceSpace::World : DisplaceSpace::Surface;
  if (!o.space.empty() && !parse_displace_space_name(o.space, s.space))
    throw std::invalid_argument("--displace-space: unknown space '" + o.space + "' (use world or surface)");
  if (!o.height_map.empty() && s.space != DisplaceSpace::Surface)
    throw std::invalid_argument("--height-map: a height map displaces in surface space, not with --displace-space " +
                                o.space);
  if (!std::isfinite(o.midlevel)) throw std::invalid_argument("--midlevel must be finite");
  if (!std::isfinite(o.scale)) throw std::invalid_argument("--scale must be finite");
  s.midlevel = o.midlevel;
  s.scale = o.scale;
  if (!o.height_map.empty()) {
    try {
      s.height_map = std::make_shared<Texture>(load_texture_file(o.height_map, false));
    } catch (const std::exception& e) {
      throw std::invalid_argument(std::string("--height-map: ") + e.what());
    }
  }
  return s;
}

DisplacementParams make_displacement_params(const DisplacementOptions& o) {
  int op = displacement_op_from_name(o.op);
  if (op < 0) throw std::invalid_argument("--displace: unknown operator '" + o.op +
                                          "' (use none, sinxyz, fbm, cells or ridged)");
  DisplacementParams d =
      make_displacement(op, o.scale, o.freq, o.octaves, o.lacunarity, o.gain, o.offset, o.seed);
  std::string problem = displacement_check(d);
  if (!problem.empty()) throw std::invalid_argument(problem);
  return d;
}

int parse_de_name(const std::string& name) {
  int de = distance_kind_from_name(name);
  if (de < 0) throw std::invalid_argument("--de: unknown distance estimator '" + name +
                                          "' (use triangle, sphere or box)");
  return de;
}

RenderMode parse_mode(const std::string& name) {
  if (name == "sdf") return RenderMode::Sdf;
  if (name == "triangles") return RenderMode::Triangles;
  throw std::invalid_argument("--mode: unknown mode '" + name + "' (use sdf or triangles)");
}

Strategy parse_strategy(const std::string& name) {
  if (name == "fast") return Strategy::Fast;
  if (name == "reference") return Strategy::Reference;
  throw std::invalid_argument("--strategy: unknown strategy '" + name + "' (use fast or reference)");
}

DeviceKind parse_device(const std::string& name) {
  DeviceKind kind;
  if (!parse_device_name(name, kind))
    throw std::invalid_argument("--device: unknown device '" + name + "' (use embree, portable, cuda or metal)");
  return kind;
}

void parse_size(const std::string& text, int& width, int& height) {
  int w = 0, h = 0;
  char x = 0, extra = 0;
  std::istringstream in(text);
  if (!(in >> w >> x >> h) || (x != 'x' && x != 'X') || (in >> extra) || w < 1 || h < 1 || w > 16384 ||
      h > 16384)
    throw std::invalid_argument("--size: '" + text + "' is not WIDTHxHEIGHT with each in [1, 16384]");
  width = w;
  height = h;
}

ProgressBar::ProgressBar(std::string label) : label_(std::move(label)), tty_(isatty(STDERR_FILENO) == 1) {}

bool ProgressBar::update(float fraction, const char* phase) {
  if (!tty_) return true;
  int percent = int(fraction * 100.0f);
  bool relabel = phase != nullptr && label_ != phase;
  if (relabel) label_ = phase;
  if (percent == last_percent_ && !relabel) return true;
  last_percent_ = percent;
  const int width = 40;
  int filled = percent * width / 100;
  std::fprintf(stderr, "\r%-12s [%.*s%*s] %3d%%", label_.c_str(), filled, "========================================",
               width - filled, "", percent);
  std::fflush(stderr);
  return true;
}

void ProgressBar::finish() {
  if (tty_ && last_percent_ >= 0) std::fprintf(stderr, "\n");
}

std::string format_bytes(size_t bytes) {
  char buf[64];
  if (bytes >= (size_t(1) << 30))
    std::snprintf(buf, sizeof buf, "%.2f GiB", double(bytes) / double(size_t(1) << 30));
  else if (bytes >= (size_t(1) << 20))
    std::snprintf(buf, sizeof buf, "%.1f MiB", double(bytes) / double(size_t(1) << 20));
  else
    std::snprintf(buf, sizeof buf, "%.1f KiB", double(bytes) / 1024.0);
  return buf;
}

}  // namespace sdf
