// `sdfdisplace scaling`: how time per ray and memory grow with triangle
// count (Suzanne flat-subdivided; triangles, world space and surface space)
// and with frequency at fixed amplitude.
#include <cmath>
#include <cstdio>
#include <memory>

#include "app/cli_options.h"
#include "app/commands.h"
#include "bench_cases.h"
#include "scene/gltf_loader.h"
#include "scene/mesh_ops.h"

namespace sdf {
namespace {

struct ScalingOptions {
  std::string models_dir = SDF_DEFAULT_MODELS_DIR;
  std::string size = "320x240";
  int max_level = 5;  // 968 * 4^5 = 991k triangles
  int threads = 0;
};

void report(const char* label, double x, const Image& img, double rays_baseline_us) {
  const RenderStats& st = img.stats;
  double us_per_ray = st.seconds / double(std::max<uint64_t>(st.rays, 1)) * 1e6;
  // Counts in full, fractions to four digits.
  std::printf(x == std::floor(x) ? "%-10s %12.0f" : "%-10s %12.4g", label, x);
  std::printf(" %9.3f %10.3f %8.2f %9.2f %12s %12s\n", st.seconds, us_per_ray,
              rays_baseline_us > 0 ? us_per_ray / rays_baseline_us : 1.0,
              double(st.march_steps) / double(std::max<uint64_t>(st.rays, 1)),
              format_bytes(st.primitive_bytes).c_str(), format_bytes(st.bvh_bytes).c_str());
  std::fflush(stdout);
}

int run_scaling(const ScalingOptions& o) {
  RenderSettings s;
  parse_size(o.size, s.width, s.height);
  s.spp = 1;
  s.bounces = 1;
  s.threads = o.threads;
  // Time per ray of the built scene, as the render-only bench: a lazy first
  // render's rays would include the coarse tier and the regions' builds
  // (bench --ttfp measures those).
  s.lazy_build = false;
  Scene base = load_gltf(o.models_dir + "/suzanne.glb");
  float diagonal = base.bounds().diagonal();
  const float amplitude = 0.003f * diagonal, wavelength = 0.05f * diagonal;
  DisplacementParams small =
      make_displacement(SDF_OP_SINXYZ, amplitude, 2.0f * SDF_PI / wavelength, 1, 2.0f, 0.5f, -1.0f, 0);
  DisplacementParams none = make_displacement(SDF_OP_NONE, 0.0f, 1.0f, 1, 2.0f, 0.5f, -1.0f, 0);
  std::printf("%-10s %12s %9s %10s %8s %9s %12s %12s\n", "case", "x", "seconds", "us/ray", "vs first",
              "steps/ray", "prim", "bvh");
  // The bench's "map small" case: its height map along the normal.
  const bench::BenchCase* map_case = nullptr;
  for (const bench::BenchCase& c : bench::bench_cases())
    if (c.name == "map small") map_case = &c;
  std::printf("-- triangle count (x = triangles); sinxyz small: amplitude 0.3%%, wavelength 5%% of the diagonal;\n"
              "   map small: the bench's height map (surface space), the same amplitude\n");
  double first_tri = 0.0, first_sdf = 0.0, first_map = 0.0;
  for (int level = 1; level <= o.max_level; ++level) {
    Scene scene = base;
    for (Mesh& m : scene.meshes) m = subdivide_flat(m, level);
    bench::add_planar_uvs(scene);
    double tris = double(scene.triangle_count());
    s.mode = RenderMode::Triangles;
    Image t = render(scene, s, none);
    double t_us = t.stats.seconds / double(t.stats.rays) * 1e6;
    if (first_tri == 0.0) first_tri = t_us;
    report("triangles", tris, t, first_tri);
    s.mode = RenderMode::Sdf;
    Image d = render(scene, s, small);
    double d_us = d.stats.seconds / double(d.stats.rays) * 1e6;
    if (first_sdf == 0.0) first_sdf = d_us;
    report("sdf small", tris, d, first_sdf);
    if (map_case != nullptr) {
      RenderSettings ms = s;
      ms.surface = bench::case_surface(*map_case, diagonal);
      Image m = render(scene, ms, bench::case_displacement(*map_case, diagonal));
      double m_us = m.stats.seconds / double(m.stats.rays) * 1e6;
      if (first_map == 0.0) first_map = m_us;
      report("map small", tris, m, first_map);
    }
  }
  std::printf("-- frequency at fixed amplitude 0.3%% (x = wavelength / diagonal), 15.5k triangles\n");
  Scene scene = base;
  for (Mesh& m : scene.meshes) m = subdivide_flat(m, 2);
  double first = 0.0;
  for (float fraction : {0.2f, 0.1f, 0.05f, 0.025f, 0.0125f}) {
    DisplacementParams d = make_displacement(SDF_OP_SINXYZ, amplitude, 2.0f * SDF_PI / (fraction * diagonal), 1,
                                             2.0f, 0.5f, -1.0f, 0);
    RenderSettings ws = s;
    ws.surface = SurfaceDisplacement{};
    Image img = render(scene, ws, d);
    double us = img.stats.seconds / double(img.stats.rays) * 1e6;
    if (first == 0.0) first = us;
    report("sdf", fraction, img, first);
  }
  return 0;
}

}  // namespace

void register_scaling_command(CLI::App& app, std::function<int()>& action) {
  auto o = std::make_shared<ScalingOptions>();
  CLI::App* cmd = app.add_subcommand("scaling", "Time per ray and memory against triangle count and frequency");
  cmd->add_option("--models-dir", o->models_dir, "Folder with suzanne.glb")->capture_default_str();
  cmd->add_option("--size", o->size, "Image size WIDTHxHEIGHT")->capture_default_str();
  cmd->add_option("--max-level", o->max_level, "Subdivision levels 1..N (x4 triangles each)")
      ->capture_default_str()
      ->check(CLI::Range(1, 6));
  cmd->add_option("--threads", o->threads, "Worker threads (0: all cores)")->capture_default_str();
  cmd->callback([o, &action] { action = [o] { return run_scaling(*o); }; });
}

}  // namespace sdf
