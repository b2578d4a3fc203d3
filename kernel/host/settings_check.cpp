#include "host/settings_check.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "host/render_region.h"
#include "scene/displacement_names.h"

namespace sdf {
namespace {

template <class T>
void check_range(const char* name, T value, T lo, T hi) {
  if (!(value >= lo && value <= hi)) {
    std::ostringstream msg;
    msg << name << " = " << value << " is out of range [" << lo << ", " << hi << "]";
    throw std::invalid_argument(msg.str());
  }
}

}  // namespace

void check_render_settings(const RenderSettings& s) {
  check_range("width", s.width, 1, 16384);
  check_range("height", s.height, 1, 16384);
  check_range("spp", s.spp, 1, 1 << 16);
  check_range("bounces", s.bounces, 0, 64);
  check_range("de", s.de, 0, int(SDF_DE_COUNT) - 1);
  check_range("threads", s.threads, 0, 1024);
  check_range("max_edge", s.max_edge, 0.0f, 1e30f);
  check_range("time_limit", s.time_limit, 0.0, 1e9);
  check_range("ray_offset_scale", s.ray_offset_scale, 0.0f, 1e4f);
  check_range("filter_width", s.filter_width, 0.01f, 16.0f);
  check_range("exposure", s.exposure, -32.0f, 32.0f);
  check_range("mist_start", s.mist_start, 0.0f, 1e30f);
  check_range("mist_depth", s.mist_depth, 1e-30f, 1e30f);
  if (s.region) check_crop_window(*s.region);  // its pixels depend on the size: render_rect()
}

void check_displacement(const DisplacementParams& d) {
  std::string problem = displacement_check(d);
  if (!problem.empty()) throw std::invalid_argument(problem);
}

}  // namespace sdf
