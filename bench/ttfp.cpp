// `sdfdisplace bench --ttfp`: time to first pixel and memory of a render of
// Suzanne flat-subdivided to about a million triangles, every bench case
// against triangles mode. One render is what an F12 in Blender or a
// `sdfdisplace render` pays before its first sample is done: packing, the
// shell pieces or prisms, the BVH and one sample of a tiny image.
#include <malloc.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>

#include "app/cli_options.h"
#include "bench_cases.h"
#include "scene/gltf_loader.h"
#include "ttfp.h"

namespace sdf::bench {

namespace {

struct TtfpRun {
  double seconds = 0.0, build_seconds = 0.0;
  double phase_seconds[kBuildPhases] = {};  // of build_seconds: packing, pieces or prisms, BVH
  size_t added_bytes = 0;  // peak resident memory during the render less that before it
  size_t primitive_bytes = 0, bvh_bytes = 0;
};

TtfpRun time_first_pixel(const Scene& scene, const RenderSettings& s, const DisplacementParams& d) {
  using Clock = std::chrono::steady_clock;
  malloc_trim(0);  // what earlier cases freed goes back to the system, so the peak is this render's
  const size_t before = rss_bytes();
  reset_peak_rss();
  const auto start = Clock::now();
  Image img = render(scene, s, d);
  TtfpRun r;
  r.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  const size_t peak = peak_rss_bytes();
  r.added_bytes = peak > before ? peak - before : 0;
  r.build_seconds = img.stats.build_seconds;
  std::copy(img.stats.build_phase_seconds, img.stats.build_phase_seconds + kBuildPhases, r.phase_seconds);
  r.primitive_bytes = img.stats.primitive_bytes;
  r.bvh_bytes = img.stats.bvh_bytes;
  return r;
}

}  // namespace

int run_ttfp(const TtfpOptions& o) {
  Scene scene = load_gltf(o.models_dir + "/suzanne.glb");
  subdivide_to(scene, o.triangles);
  add_planar_uvs(scene);
  const float diagonal = scene.bounds().diagonal();
  RenderSettings s;
  s.width = s.height = 16;
  s.spp = 1;
  s.bounces = 1;
  s.threads = o.threads;
  s.compact_shell = o.compact_shell;
  s.lazy_build = o.lazy_build;
  std::printf("time to first pixel: suzanne flat-subdivided, %zu triangles, 16x16, 1 spp; medians of %d runs%s%s\n",
              scene.triangle_count(), o.runs, o.compact_shell ? "; compact shell" : "",
              o.lazy_build ? "" : "; eager build");
  std::printf("%-13s %9s %7s %9s %7s %7s %7s %11s %10s %10s %7s\n", "case", "seconds", "ratio", "build", "pack",
              "pieces", "bvh s", "added RSS", "prim", "bvh", "memory");
  time_first_pixel(scene, s, make_displacement_none());  // untimed: thread pools and Embree start once
  nlohmann::json report = nlohmann::json::array();
  double tri_seconds = 0.0, tri_bytes = 0.0;
  for (const BenchCase& c : bench_cases()) {
    if (c.mode != RenderMode::Triangles && !case_selected(c, o.cases)) continue;
    RenderSettings cs = s;
    cs.mode = c.mode;
    cs.surface = case_surface(c, diagonal);
    const DisplacementParams d = case_displacement(c, diagonal);
    std::vector<double> seconds, build, bytes, phases[kBuildPhases];
    TtfpRun last;
    for (int r = 0; r < o.runs; ++r) {
      last = time_first_pixel(scene, cs, d);
      seconds.push_back(last.seconds);
      build.push_back(last.build_seconds);
      for (int k = 0; k < kBuildPhases; ++k) phases[k].push_back(last.phase_seconds[k]);
      bytes.push_back(double(last.added_bytes));
    }
    const double sec = median(seconds), mem = median(bytes);
    if (c.mode == RenderMode::Triangles) tri_seconds = sec, tri_bytes = mem;
    const double ratio = tri_seconds > 0.0 ? sec / tri_seconds : 1.0;
    const double mem_ratio = tri_bytes > 0.0 ? mem / tri_bytes : 1.0;
    std::printf("%-13s %9.3f %6.2fx %9.3f %7.3f %7.3f %7.3f %11s %10s %10s %6.2fx\n", c.name.c_str(), sec, ratio,
                median(build), median(phases[0]), median(phases[1]), median(phases[2]), format_bytes(size_t(mem)).c_str(), format_bytes(last.primitive_bytes).c_str(),
                format_bytes(last.bvh_bytes).c_str(), mem_ratio);
    std::fflush(stdout);
    report.push_back({{"case", c.name},
                      {"compact_shell", o.compact_shell},
                      {"lazy_build", o.lazy_build},
                      {"triangles", scene.triangle_count()},
                      {"seconds_median", sec},
                      {"seconds_runs", seconds},
                      {"build_seconds_median", median(build)},
                      {"build_phase_seconds_median",
                       {{"packing", median(phases[0])}, {"shell_pieces", median(phases[1])}, {"bvh", median(phases[2])}}},
                      {"ratio_to_triangles", ratio},
                      {"added_rss_bytes_median", mem},
                      {"memory_ratio_to_triangles", mem_ratio},
                      {"primitive_bytes", last.primitive_bytes},
                      {"bvh_bytes", last.bvh_bytes}});
  }
  if (!o.json_path.empty()) write_json(o.json_path, report.dump(2));
  return 0;
}

}  // namespace sdf::bench
