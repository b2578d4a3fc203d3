// `sdfdisplace render`: a scene file (or the built-in scene) to an image.
#include <cmath>
#include <cstdio>
#include <string>
#include <iostream>
#include <sstream>
#include <stdexcept>

#include "app/camera_film_options.h"
#include "app/lighting_options.h"
#include "app/cli_options.h"
#include "app/commands.h"
#include "host/render_region.h"
#include "io/image_output.h"
#include "scene/default_scene.h"
#include "scene/gltf_loader.h"
#include "scene/mesh_ops.h"

namespace sdf {
namespace {

struct RenderOptions {
  std::string scene_path;
  std::string out = "render.png";
  std::string size = "640x480";
  std::string mode = "sdf";
  std::string de = "triangle";
  std::string strategy = "fast";
  std::string device = "embree";
  RenderSettings settings;
  DisplacementOptions displacement;
  std::vector<float> camera_pos, look_at;
  float fov = 0.0f;
  bool fov_set = false;
  int subdivide = 0;
  bool flat_shading = false;
  std::string region;  // "x0,x1,y0,y1", empty: the whole image
  CameraFilmOptions camera_film;
  LightingOptions lighting;
};

// --region x0,x1,y0,y1: four comma-separated fractions (pbrt's crop window).
CropWindow parse_region(const std::string& text) {
  std::istringstream in(text);
  double v[4];
  char comma = 0, extra = 0;
  bool ok = bool(in >> v[0]);
  for (int i = 1; ok && i < 4; ++i) ok = bool(in >> comma >> v[i]) && comma == ',';
  if (!ok || (in >> extra))
    throw std::invalid_argument("--region: '" + text + "' is not x0,x1,y0,y1 (four fractions in [0, 1])");
  CropWindow c{v[0], v[1], v[2], v[3]};
  try {
    check_crop_window(c);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("--") + e.what());
  }
  return c;
}

float3 to_f3(const std::vector<float>& v) { return make_f3(v[0], v[1], v[2]); }

int run_render(const RenderOptions& o) {
  RenderSettings s = o.settings;
  parse_size(o.size, s.width, s.height);
  s.mode = parse_mode(o.mode);
  s.de = parse_de_name(o.de);
  s.strategy = parse_strategy(o.strategy);
  s.device = parse_device(o.device);
  s.smooth_shading = !o.flat_shading;
  apply_film_options(o.camera_film, s);
  if (!o.region.empty()) {
    s.region = parse_region(o.region);
    render_rect(s);  // covers at least one pixel at this size
  }
  DisplacementParams d = make_displacement_params(o.displacement);
  s.surface = make_surface_displacement(o.displacement);
  if (o.subdivide < 0 || o.subdivide > 8)
    throw std::invalid_argument("--subdivide = " + std::to_string(o.subdivide) + " is out of range [0, 8]");
  if (o.fov_set && !(o.fov > 0.0f && o.fov < 180.0f))
    throw std::invalid_argument("--fov = " + std::to_string(o.fov) + " is out of range (0, 180) degrees");
  for (const auto* v : {&o.camera_pos, &o.look_at})
    for (float c : *v)
      if (!(std::fabs(c) <= 1e30f))
        throw std::invalid_argument(std::string(v == &o.camera_pos ? "--camera-pos" : "--look-at") +
                                    " coordinate " + std::to_string(c) + " is out of range [-1e30, 1e30]");

  Scene scene = o.scene_path.empty() ? make_default_scene() : load_gltf(o.scene_path);
  for (const std::string& w : scene.warnings) std::cerr << "warning: " << w << "\n";
  if (o.subdivide > 0)
    for (Mesh& m : scene.meshes) m = subdivide_flat(m, o.subdivide);
  apply_lighting_options(o.lighting, scene, s);
  if (!o.camera_pos.empty() || !o.look_at.empty() || o.fov_set || camera_options_given(o.camera_film)) {
    Camera cam = scene.camera ? *scene.camera : auto_camera(scene.bounds(), float(s.width) / float(s.height));
    if (!o.camera_pos.empty()) cam.position = to_f3(o.camera_pos);
    if (!o.look_at.empty()) cam.look_at = to_f3(o.look_at);
    if (o.fov_set) cam.fov_y_deg = o.fov;
    apply_camera_options(o.camera_film, cam);
    scene.camera = cam;
  }

  ProgressBar bar("rendering");
  RenderCallbacks callbacks;
  callbacks.progress = [&](float f, RenderPhase phase) { return bar.update(f, phase_name(phase)); };
  Image img = render(scene, s, d, callbacks);
  bar.finish();
  for (const std::string& w : img.stats.warnings) std::cerr << "warning: " << w << "\n";
  write_image(img, o.out);
  const RenderStats& st = img.stats;
  if (img.width != s.width || img.height != s.height)
    std::printf("%s: region %dx%d at (%d, %d) of the frame\n", o.out.c_str(), img.width, img.height, img.x_offset,
                img.y_offset);
  // Non-finite samples only when there were any: a clean render's line is unchanged.
  std::string nonfinite =
      st.nonfinite_samples > 0 ? ", " + std::to_string(st.nonfinite_samples) + " non-finite samples discarded" : "";
  std::printf("build: %.2f s (packing %.2f s, shell pieces %.2f s, BVH %.2f s)\n", st.build_seconds,
              st.build_phase_seconds[0], st.build_phase_seconds[1], st.build_phase_seconds[2]);
  std::printf("%s: %dx%d, %d spp, %.3f s, %.2f Mrays/s, primitives %s, BVH %s%s%s\n", o.out.c_str(), s.width,
              s.height, st.samples_done, st.seconds, st.rays_per_second * 1e-6,
              format_bytes(st.primitive_bytes).c_str(), format_bytes(st.bvh_bytes).c_str(), nonfinite.c_str(),
              st.time_limited ? " (stopped by --time-limit)" : "");
  return 0;
}

}  // namespace

void register_render_command(CLI::App& app, std::function<int()>& action) {
  auto o = std::make_shared<RenderOptions>();
  CLI::App* cmd = app.add_subcommand("render", "Render a glTF scene (or the built-in scene) to an image");
  cmd->add_option("scene", o->scene_path, "Scene file (.gltf or .glb); none: the built-in default scene");
  cmd->add_option("--out,-o", o->out, "Output image: .png (sRGB) or .exr (linear, all layers)")
      ->capture_default_str();
  cmd->add_option("--size", o->size, "Image size WIDTHxHEIGHT")->capture_default_str();
  cmd->add_option("--spp", o->settings.spp, "Samples per pixel")->capture_default_str();
  cmd->add_option("--bounces", o->settings.bounces, "Maximum path bounces")->capture_default_str();
  cmd->add_option("--mode", o->mode, "sdf (marched, displaced) or triangles (native Embree triangles)")
      ->capture_default_str();
  cmd->add_option("--de", o->de, "Primitive distance estimator: triangle, sphere, box")->capture_default_str();
  cmd->add_option("--strategy", o->strategy, "Marching strategy: fast or reference (the seed technique)")
      ->capture_default_str();
  cmd->add_option("--device", o->device,
                  "Where rays are traced: embree (CPU), portable (the GPU backends' BVH traversal, on the CPU), "
                  "cuda, metal")
      ->capture_default_str();
  add_displacement_options(*cmd, o->displacement);
  add_lighting_options(*cmd, o->lighting);
  cmd->add_option("--threads", o->settings.threads, "Worker threads (0: all cores)")->capture_default_str();
  cmd->add_option("--seed", o->settings.seed, "Sampler seed")->capture_default_str();
  cmd->add_option("--max-edge", o->settings.max_edge, "Split triangles with longer edges first (0: off)")
      ->capture_default_str();
  cmd->add_flag("--compact-shell", o->settings.compact_shell,
                "One shell piece per face: less memory and a faster build, slower tall displacement (as Cycles' "
                "Use Compact BVH)");
  // Lazy is the product default: the flag turns it off (a CLI11 bool flag could only set it true).
  cmd->add_flag_callback("--eager-build", [o] { o->settings.lazy_build = false; },
                         "Build every shell piece before the first sample (RenderSettings.lazy_build = False); by "
                         "default the Embree device traces each region of a large mesh through its triangles' own "
                         "fields until building its pieces pays");
  cmd->add_option("--subdivide", o->subdivide, "Flat-subdivide every mesh N times, 0-8 (each level x4 triangles)")
      ->capture_default_str();
  cmd->add_option("--time-limit", o->settings.time_limit, "Stop after this many seconds (0: no limit)")
      ->capture_default_str();
  cmd->add_option("--camera-pos", o->camera_pos, "Camera position X Y Z")->expected(3);
  cmd->add_option("--look-at", o->look_at, "Camera target X Y Z")->expected(3);
  cmd->add_option("--fov", o->fov, "Vertical field of view in degrees, in (0, 180)")
      ->each([o](const std::string&) { o->fov_set = true; });
  cmd->add_flag("--flat", o->flat_shading, "Flat shading: ignore vertex normals");
  add_camera_film_options(*cmd, o->camera_film, o->settings);
  cmd->add_option("--region", o->region,
                  "Render only the crop window x0,x1,y0,y1 (fractions, y from the top; pixels x from ceil(W*x0) "
                  "to ceil(W*x1)-1, y likewise): EXR keeps the data window, PNG holds just the region");
  cmd->callback([o, &action] { action = [o] { return run_render(*o); }; });
}

}  // namespace sdf
