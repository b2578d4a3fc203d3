// `sdfdisplace bench --instances`: one mesh drawn N times (a grid of turned
// copies), instanced against the same copies realized as meshes of their
// own: build and render time, prims + pieces and BVH memory, peak RSS. Cases
// that can share a build: triangles mode and the height map (surface space).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>

#include "app/cli_options.h"
#include "bench_cases.h"
#include "instancing.h"
#include "scene/gltf_loader.h"
#include "scene/instances.h"
#include "session/render_session.h"

namespace sdf::bench {
namespace {

using Clock = std::chrono::steady_clock;

// n copies of the scene's one mesh on a square grid, each turned about y.
Scene grid_of(const Scene& base, int n) {
  Scene s = base;
  s.camera.reset();
  const Bounds b = base.bounds();
  const float step = 1.3f * std::fmax(b.hi.x - b.lo.x, b.hi.z - b.lo.z);
  const int side = int(std::ceil(std::sqrt(double(n))));
  for (int i = 0; i < n; ++i) {
    const float a = 0.7f * float(i);
    Instance inst;
    inst.mesh = 0;
    const float c = std::cos(a), sn = std::sin(a);
    const float m[12] = {c, 0, sn, step * float(i % side), 0, 1, 0, 0, -sn, 0, c, -step * float(i / side)};
    for (int k = 0; k < 12; ++k) inst.transform[k] = m[k];
    s.instances.push_back(inst);
  }
  return s;
}

struct Row {
  double build = 0.0, render = 0.0, us_per_ray = 0.0;
  size_t prim_bytes = 0, bvh_bytes = 0, rss = 0, triangles = 0;
};

Row measure(const Scene& scene, const RenderSettings& s, const DisplacementParams& d, int runs) {
  std::vector<double> builds, renders;
  Row row;
  reset_peak_rss();
  for (int r = 0; r < runs; ++r) {
    auto start = Clock::now();
    RenderSession session(scene, s, d);
    builds.push_back(std::chrono::duration<double>(Clock::now() - start).count());
    Image img = session.render(s);
    renders.push_back(img.stats.seconds);
    row.us_per_ray = img.stats.seconds / double(std::max<uint64_t>(img.stats.rays, 1)) * 1e6;
    row.prim_bytes = img.stats.primitive_bytes;
    row.bvh_bytes = img.stats.bvh_bytes;
  }
  row.build = median(builds);
  row.render = median(renders);
  row.rss = peak_rss_bytes();
  row.triangles = scene.triangle_count();
  return row;
}

}  // namespace

int run_instancing(const InstancingOptions& o) {
  Scene base = load_gltf(o.models_dir + "/suzanne.glb");
  subdivide_to(base, o.mesh_triangles);
  add_planar_uvs(base);
  const float diagonal = base.bounds().diagonal();
  RenderSettings s;
  parse_size(o.size, s.width, s.height);
  s.spp = 1;
  s.bounces = 1;
  s.threads = o.threads;
  s.device = parse_device(o.device);
  nlohmann::json report = nlohmann::json::array();
  std::printf("device %s; suzanne at %zu triangles, %s, 1 spp; medians of %d sessions (build = pack + pieces + BVH)\n",
              device_name(s.device), base.triangle_count(), o.size.c_str(), o.runs);
  std::printf("%-10s %-9s %9s %11s %9s %9s %9s %11s %11s %11s\n", "case", "layout", "instances", "triangles",
              "build s", "render s", "us/ray", "prim", "bvh", "peak RSS");
  for (const char* name : {"triangles", "map small"}) {
    const BenchCase* bc = nullptr;
    for (const BenchCase& c : bench_cases())
      if (c.name == name) bc = &c;
    RenderSettings cs = s;
    cs.mode = bc->mode;
    cs.surface = case_surface(*bc, diagonal);
    const DisplacementParams d = case_displacement(*bc, diagonal);
    for (int n : o.counts) {
      Scene inst = grid_of(base, n);
      for (bool realized : {false, true}) {
        if (realized && size_t(n) * base.triangle_count() > o.max_realized_triangles) continue;
        Scene scene = inst;
        if (realized) realize_instances(scene, [](const Mesh&) { return false; });
        Row row = measure(scene, cs, d, o.runs);
        const char* layout = realized ? "realized" : "instanced";
        std::printf("%-10s %-9s %9d %11zu %9.3f %9.3f %9.3f %11s %11s %11s\n", name, layout, n, row.triangles,
                    row.build, row.render, row.us_per_ray, format_bytes(row.prim_bytes).c_str(),
                    format_bytes(row.bvh_bytes).c_str(), format_bytes(row.rss).c_str());
        std::fflush(stdout);
        report.push_back({{"case", name},
                          {"layout", layout},
                          {"instances", n},
                          {"triangles", row.triangles},
                          {"build_seconds_median", row.build},
                          {"render_seconds_median", row.render},
                          {"us_per_ray", row.us_per_ray},
                          {"primitive_bytes", row.prim_bytes},
                          {"bvh_bytes", row.bvh_bytes},
                          {"peak_rss_bytes", row.rss}});
      }
    }
  }
  if (!o.json_path.empty()) write_json(o.json_path, report.dump(2));
  return 0;
}

}  // namespace sdf::bench
