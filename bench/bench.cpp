// `sdfdisplace bench`: triangles mode against sdf mode on real models, in
// one process: each run of a case is paired with a triangles run just before
// it, and the ratio reported is the median of the paired ratios.
#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "app/cli_options.h"
#include "app/commands.h"
#include "bench_cases.h"
#include "instancing.h"
#include "ttfp.h"
#include "scene/gltf_loader.h"
#include "session/render_session.h"

namespace sdf {
namespace {

using namespace bench;

struct BenchOptions {
  std::string models_dir = SDF_DEFAULT_MODELS_DIR;
  std::vector<std::string> models = {"suzanne", "stanford-bunny", "fandisk"};
  int runs = 3;
  std::string size = "640x480";
  int spp = 4;
  int bounces = 3;
  int threads = 0;
  std::string strategy = "fast";
  std::string device = "embree";
  bool vs_embree = false;  // also time each case on the Embree device, paired
  std::string json_path;
  bool compact_shell = false;      // RenderSettings::compact_shell
  // The render-only table times a finished build (eager) unless lazy_build:
  // then a session's second render, after its first built what rays reach.
  bool lazy_build = false;
  bool eager_build = false;        // --ttfp: RenderSettings::lazy_build = false (else the product default)
  std::vector<std::string> cases;  // case names to run; empty: all
  int suzanne_target = 15000;  // triangles after flat subdivision
  bool ttfp = false;           // the time-to-first-pixel table instead (ttfp.cpp)
  size_t ttfp_triangles = 1000000;
  std::vector<int> instances;  // non-empty: the instancing table for these counts instead (instancing.cpp)
};

// --lazy-build: one session per run; its first render (untimed) builds the
// regions its rays reach, so the second one's stats are the render alone.
Image second_render(const Scene& scene, const RenderSettings& s, const DisplacementParams& d) {
  RenderSession session(scene, s, d);
  session.render(s);
  return session.render(s);
}

Scene load_bench_scene(const BenchOptions& o, const std::string& model) {
  Scene scene = load_gltf(o.models_dir + "/" + model + ".glb");
  if (model == "suzanne") subdivide_to(scene, size_t(o.suzanne_target));
  add_planar_uvs(scene);
  return scene;
}

int run_bench(const BenchOptions& o) {
  if (!o.instances.empty()) {
    InstancingOptions i;
    i.models_dir = o.models_dir;
    i.runs = o.runs;
    i.threads = o.threads;
    i.counts = o.instances;
    i.device = o.device;
    i.json_path = o.json_path;
    if (o.size != "640x480") i.size = o.size;
    return run_instancing(i);
  }
  if (o.ttfp) {
    TtfpOptions t;
    t.models_dir = o.models_dir;
    t.triangles = o.ttfp_triangles;
    t.runs = o.runs;
    t.threads = o.threads;
    t.cases = o.cases;
    t.json_path = o.json_path;
    t.compact_shell = o.compact_shell;
    t.lazy_build = !o.eager_build;
    return run_ttfp(t);
  }
  RenderSettings s;
  parse_size(o.size, s.width, s.height);
  s.spp = o.spp;
  s.bounces = o.bounces;
  s.threads = o.threads;
  s.strategy = parse_strategy(o.strategy);
  s.device = parse_device(o.device);
  s.compact_shell = o.compact_shell;
  s.lazy_build = o.lazy_build;
  const bool vs_embree = o.vs_embree && s.device != DeviceKind::Embree;
  std::printf("device %s%s%s%s\n", device_name(s.device), vs_embree ? " (vs embree: this device's seconds / Embree's)" : "",
              s.compact_shell ? ", compact shell" : "",
              s.lazy_build ? ", lazy build (second render of a session)" : "");
  nlohmann::json report = nlohmann::json::array();
  std::printf("%-15s %-13s %7s %9s %8s %9s %9s %10s %10s %10s %7s\n", "model", "case", "tris", "seconds",
              "Mrays/s", "steps/ray", "calls/ray", "prim", "bvh", "peak RSS", "ratio");
  for (const std::string& model : o.models) {
    Scene scene = load_bench_scene(o, model);
    float diagonal = scene.bounds().diagonal();
    RenderSettings ts = s;
    ts.mode = RenderMode::Triangles;
    DisplacementParams none = make_displacement_none();
    for (const BenchCase& c : bench_cases()) {
      if (!case_selected(c, o.cases)) continue;
      RenderSettings cs = s;
      cs.mode = c.mode;
      cs.surface = case_surface(c, diagonal);
      DisplacementParams d = case_displacement(c, diagonal);
      std::vector<double> seconds, paired, ratios, embree_ratios;
      RenderSettings es = cs;
      es.device = DeviceKind::Embree;
      Image img;
      // An sdf case under --lazy-build renders twice per session (the
      // triangles reference keeps one render per run).
      const bool twice = s.lazy_build && c.mode != RenderMode::Triangles;
      auto render_case = [&](const RenderSettings& rs) {
        return twice ? second_render(scene, rs, d) : render(scene, rs, d);
      };
      reset_peak_rss();
      for (int r = 0; r < o.runs; ++r) {
        // Each run is paired with a triangles run just before it, so the
        // ratio compares renders seconds apart on this shared machine.
        double tri = c.mode == RenderMode::Triangles ? 0.0 : render(scene, ts, none).stats.seconds;
        img = render_case(cs);
        seconds.push_back(img.stats.seconds);
        if (vs_embree) embree_ratios.push_back(img.stats.seconds / render_case(es).stats.seconds);
        if (tri > 0.0) {
          paired.push_back(tri);
          ratios.push_back(img.stats.seconds / tri);
        }
      }
      double med = median(seconds);
      const RenderStats& st = img.stats;
      double rays = double(std::max<uint64_t>(st.rays, 1));
      double ratio = ratios.empty() ? 1.0 : median(ratios);
      size_t rss = peak_rss_bytes();
      std::printf("%-15s %-13s %7zu %9.3f %8.2f %9.2f %9.2f %10s %10s %10s %6.2fx", model.c_str(),
                  c.name.c_str(), scene.triangle_count(), med, rays / med * 1e-6, double(st.march_steps) / rays,
                  double(st.intersect_calls) / rays, format_bytes(st.primitive_bytes).c_str(),
                  format_bytes(st.bvh_bytes).c_str(), format_bytes(rss).c_str(), ratio);
      if (vs_embree) std::printf("  vs embree %.2fx", median(embree_ratios));
      std::printf("\n");
      std::fflush(stdout);
      report.push_back({{"model", model},
                        {"case", c.name},
                        {"triangles", scene.triangle_count()},
                        {"scale", d.scale},
                        {"freq", d.freq},
                        {"seconds_median", med},
                        {"seconds_runs", seconds},
                        {"paired_triangles_seconds", paired},
                        {"ratio_runs", ratios},
                        {"rays", st.rays},
                        {"rays_per_second", rays / med},
                        {"march_steps_per_ray", double(st.march_steps) / rays},
                        {"intersect_calls_per_ray", double(st.intersect_calls) / rays},
                        {"primitive_bytes", st.primitive_bytes},
                        {"bvh_bytes", st.bvh_bytes},
                        {"peak_rss_bytes", rss},
                        {"ratio_to_triangles", ratio},
                        {"device", device_name(s.device)},
                        {"compact_shell", s.compact_shell},
                        {"lazy_build", s.lazy_build},
                        {"ratio_to_embree_runs", embree_ratios},
                        {"ratio_to_embree", embree_ratios.empty() ? 0.0 : median(embree_ratios)}});
    }
  }
  if (!o.json_path.empty()) write_json(o.json_path, report.dump(2));
  return 0;
}

}  // namespace

void register_bench_command(CLI::App& app, std::function<int()>& action) {
  auto o = std::make_shared<BenchOptions>();
  CLI::App* cmd = app.add_subcommand("bench", "Benchmark sdf mode against native triangles on real models");
  cmd->add_option("--models-dir", o->models_dir, "Folder with the .glb models")->capture_default_str();
  cmd->add_option("--models", o->models, "Model names (files MODEL.glb)")->capture_default_str();
  cmd->add_option("--runs", o->runs, "Runs per case (the median is reported)")->capture_default_str()
      ->check(CLI::Range(1, 100));
  cmd->add_option("--size", o->size, "Image size WIDTHxHEIGHT")->capture_default_str();
  cmd->add_option("--spp", o->spp, "Samples per pixel")->capture_default_str();
  cmd->add_option("--bounces", o->bounces, "Maximum path bounces")->capture_default_str();
  cmd->add_option("--threads", o->threads, "Worker threads (0: all cores)")->capture_default_str();
  cmd->add_option("--strategy", o->strategy, "fast or reference")->capture_default_str();
  cmd->add_option("--device", o->device, "embree, portable, cuda or metal")->capture_default_str();
  cmd->add_flag("--compact-shell", o->compact_shell,
                "Build with one shell piece per face (RenderSettings.compact_shell; the triangles reference is "
                "unchanged)");
  cmd->add_flag("--lazy-build", o->lazy_build,
                "Build lazily (RenderSettings.lazy_build: from 64 regions of 4096 triangles, e.g. "
                "--suzanne-triangles 1000000) and time each sdf case's second render of one session, after the "
                "first built the regions whose rays paid for it (default: everything built first)");
  cmd->add_flag("--eager-build", o->eager_build,
                "--ttfp: build every shell piece before the first sample (RenderSettings.lazy_build = False; "
                "default: lazy, as the product)");
  cmd->add_flag("--vs-embree", o->vs_embree,
                "Also time every case on the Embree device right after it: the 'vs embree' column");
  std::vector<std::string> case_names;
  for (const BenchCase& c : bench_cases()) case_names.push_back(c.name);
  cmd->add_option("--cases", o->cases, "Only these cases (quoted names, e.g. \"map large\"); default: all")
      ->check(CLI::IsMember(case_names));
  cmd->add_flag("--ttfp", o->ttfp,
                "Time to first pixel and memory instead: every case on Suzanne subdivided to --ttfp-triangles, "
                "16x16, 1 spp, against triangles mode");
  cmd->add_option("--ttfp-triangles", o->ttfp_triangles, "Triangles of the --ttfp scene (about)")
      ->capture_default_str()
      ->check(CLI::Range(size_t(1000), size_t(64) << 20));
  cmd->add_option("--instances", o->instances,
                 "Instancing instead: Suzanne (3.9k triangles) drawn N times, instanced against realized, for "
                 "each N given (e.g. --instances 1 10 100 1000 10000); 320x240 unless --size")
      ->check(CLI::Range(1, 1000000));
  cmd->add_option("--suzanne-triangles", o->suzanne_target,
                  "Render-only table: Suzanne flat-subdivided to about this many triangles")
      ->capture_default_str()
      ->check(CLI::Range(1000, 1 << 26));
  cmd->add_option("--json", o->json_path, "Also write the results as JSON to this file");
  cmd->callback([o, &action] { action = [o] { return run_bench(*o); }; });
}

}  // namespace sdf
