#include "bench_cases.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <memory>

#include "scene/displacement_names.h"
#include "scene/mesh_ops.h"
#include "scene/texture.h"

namespace sdf::bench {

// Wavelength 5% of the diagonal; amplitudes 0.3% ("small") and 1.2% ("large").
const std::vector<BenchCase>& bench_cases() {
  static const std::vector<BenchCase> cases = {
    {"triangles", RenderMode::Triangles, "none", 0.0f}, {"sdf scale 0", RenderMode::Sdf, "none", 0.0f},
    {"sinxyz small", RenderMode::Sdf, "sinxyz", 0.003f}, {"sinxyz large", RenderMode::Sdf, "sinxyz", 0.012f},
    {"fbm small", RenderMode::Sdf, "fbm", 0.003f},       {"fbm large", RenderMode::Sdf, "fbm", 0.012f},
    {"map small", RenderMode::Sdf, "map", 0.003f},       {"map large", RenderMode::Sdf, "map", 0.012f},
  };
  return cases;
}
constexpr float kWavelengthFraction = 0.05f;

namespace {

size_t status_bytes(const char* field) {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line))
    if (line.rfind(field, 0) == 0) return size_t(std::stoull(line.substr(std::strlen(field)))) * 1024;
  return 0;
}

}  // namespace

size_t peak_rss_bytes() { return status_bytes("VmHWM:"); }
size_t rss_bytes() { return status_bytes("VmRSS:"); }
void reset_peak_rss() { std::ofstream("/proc/self/clear_refs") << "5"; }

// freq is radians per unit for sinxyz (period 2 pi / freq) and noise cells
// per unit for the noise operators (feature size 1 / freq).
float freq_for_wavelength(int op, float wavelength) {
  return op == SDF_OP_SINXYZ ? 2.0f * SDF_PI / wavelength : 1.0f / wavelength;
}

DisplacementParams case_displacement(const BenchCase& c, float diagonal) {
  if (c.op == "none" || c.op == "map") return make_displacement_none();
  float wavelength = kWavelengthFraction * diagonal;
  int op = displacement_op_from_name(c.op);
  return make_displacement(op, c.amplitude * diagonal, freq_for_wavelength(op, wavelength), 4,
                           2.0f, 0.5f, -1.0f, 0);
}

// The height-map cases: surface space with a 1024^2 map of waves 5% of the
// UV square long (amplitude = half the scale about midlevel 0.5).
SurfaceDisplacement case_surface(const BenchCase& c, float diagonal) {
  SurfaceDisplacement s;
  if (c.op != "map") return s;
  static const std::shared_ptr<const Texture> map = [] {
    auto t = std::make_shared<Texture>();
    t->name = "bench waves";
    t->width = t->height = 1024;
    t->channels = 1;
    t->pixels.resize(size_t(1024) * 1024);
    const float k = 2.0f * SDF_PI / kWavelengthFraction;
    for (int j = 0; j < 1024; ++j)
      for (int i = 0; i < 1024; ++i)
        t->pixels[size_t(j) * 1024 + i] = 0.5f + 0.5f * std::sin(k * (i + 0.5f) / 1024.0f) *
                                                      std::sin(k * (j + 0.5f) / 1024.0f);
    return t;
  }();
  s.space = DisplaceSpace::Surface;
  s.height_map = map;
  s.midlevel = 0.5f;
  s.scale = 2.0f * c.amplitude * diagonal;
  return s;
}

// Meshes without UVs get a planar projection of the scene's box (x, y) for
// the height-map cases.
void add_planar_uvs(Scene& scene) {
  const Bounds b = scene.bounds();
  const float3 ext = b.hi - b.lo;
  const float side = std::max(std::max(ext.x, ext.y), 1e-30f);
  for (Mesh& m : scene.meshes) {
    if (m.uvs.size() == m.positions.size()) continue;
    m.uvs.resize(m.positions.size());
    for (size_t i = 0; i < m.positions.size(); ++i)
      m.uvs[i] = make_f2((m.positions[i].x - b.lo.x) / side, (b.hi.y - m.positions[i].y) / side);
  }
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}


std::vector<std::string> bench_case_names() {
  std::vector<std::string> names;
  for (const BenchCase& c : bench_cases()) names.push_back(c.name);
  return names;
}

bool case_selected(const BenchCase& c, const std::vector<std::string>& names) {
  return names.empty() || std::find(names.begin(), names.end(), c.name) != names.end();
}

void subdivide_to(Scene& scene, size_t target) {
  for (Mesh& m : scene.meshes) {
    int levels = 0;
    while (m.triangle_count() * (size_t(1) << (2 * (levels + 1))) <= target * 5 / 4) ++levels;
    m = subdivide_flat(m, levels);
  }
}

void write_json(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write " + path);
  out << text << "\n";
}

}  // namespace sdf::bench
