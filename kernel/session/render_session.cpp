#include "session/render_session.h"

#include <tbb/global_control.h>

#include <algorithm>
#include <cfloat>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "host/kernel_data_builder.h"
#include "host/polled_job.h"
#include "session/device_factory.h"
#include "host/render_region.h"
#include "host/settings_check.h"

namespace sdf {
namespace {

using Clock = std::chrono::steady_clock;

// settings.threads > 0 caps oneTBB for the lifetime of the returned object.
std::unique_ptr<tbb::global_control> thread_cap(int threads) {
  if (threads <= 0) return nullptr;
  return std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, size_t(threads));
}

const char* mode_text(RenderMode m) { return m == RenderMode::Sdf ? "sdf" : "triangles"; }
const char* strategy_text(Strategy s) { return s == Strategy::Fast ? "fast" : "reference"; }

template <class T>
void same_field(const char* name, const T& now, const T& built, const std::string& now_text,
                const std::string& built_text) {
  if (!(now == built))
    throw std::invalid_argument(std::string(name) + " = " + now_text + " differs from the " + built_text +
                                " the Renderer was built with: build a new Renderer to change it");
}

// The scene without its heavy per-vertex arrays: the session reads only
// lights, environment, camera and materials after packing, but keeps the
// meshes' and textures' other fields for code that reads them by index.
Scene shading_copy(const Scene& scene) {
  Scene s;
  s.materials = scene.materials;
  s.lights = scene.lights;
  s.camera = scene.camera;
  s.environment = scene.environment;
  s.has_environment = scene.has_environment;
  s.meshes.reserve(scene.meshes.size());
  for (const Mesh& m : scene.meshes) {
    Mesh c;
    c.name = m.name;
    c.displaced = m.displaced;
    s.meshes.push_back(std::move(c));
  }
  for (size_t i = 0; i < scene.textures.size(); ++i) {
    const Texture& t = scene.textures[i];
    if (int(i) == scene.environment.texture) {
      s.textures.push_back(t);  // the kernel data's environment map
    } else {
      Texture c;
      c.name = t.name;
      s.textures.push_back(std::move(c));  // packing already read it
    }
  }
  return s;
}

bool same_geometry(const PackedPrimitive& a, const PackedPrimitive& b) {
  return std::memcmp(a.v0, b.v0, sizeof a.v0) == 0 && std::memcmp(a.v1, b.v1, sizeof a.v1) == 0 &&
         std::memcmp(a.v2, b.v2, sizeof a.v2) == 0 && (a.flags & SDF_PRIM_DISPLACED) == (b.flags & SDF_PRIM_DISPLACED);
}

}  // namespace

RenderSession::RenderSession(const Scene& scene, const RenderSettings& settings,
                             const DisplacementParams& displacement, const RenderCallbacks& callbacks)
    : build_settings_(settings), displacement_(displacement) {
  check_render_settings(settings);
  check_displacement(displacement);
  auto start = Clock::now();
  auto cap = thread_cap(settings.threads);
  PollState poll;
  // The whole build runs on the worker so that this thread keeps serving
  // progress and cancellation (a million triangles take tens of seconds).
  run_polled(poll, callbacks, [&] {
    poll.monitor.enter(RenderPhase::Packing);
    // Instances that cannot share their mesh's build become meshes of their
    // own for this session (the copy lives through the build only).
    std::unique_ptr<RealizedMeshes> realized = realize_unshared_instances(scene, settings, displacement);
    auto packed = std::make_unique<PackedScene>(pack_scene(scene, pack_options(&poll.monitor, realized.get())));
    realized.reset();
    if (packed->prims.empty() && packed->dropped_degenerate > 0)
      throw std::invalid_argument("scene has no triangles to render: all " +
                                  std::to_string(packed->dropped_degenerate) +
                                  " triangles have non-finite vertices or zero area");
    // A scene without triangles renders its environment (an animation's empty
    // frame, as Cycles does), but only through a camera: there is nothing to frame.
    if (packed->prims.empty() && !scene.camera)
      throw std::invalid_argument("scene has no triangles to render (and no camera to render its environment)");
    IntersectParams ip = make_intersect_params(settings.de, settings.strategy, displacement, packed->bounds);
    auto geometry = std::make_unique<KernelGeometry>(build_kernel_geometry(
        *packed, settings.mode, ip, &poll.monitor, &scene, &settings.surface, settings.compact_shell,
        settings.lazy_build && settings.device == DeviceKind::Embree ? kLazyMinRegions : 0));
    device_ = make_device(settings.device, *packed, *geometry, &poll.monitor);
    geometry_ = std::move(geometry);
    packed_ = std::move(packed);
    poll.monitor.enter(RenderPhase::Rendering);  // closes the last build phase's time
  });
  std::copy(poll.monitor.phase_seconds, poll.monitor.phase_seconds + kBuildPhases, build_phase_seconds_);
  set_shading(scene, packed_->warnings);
  build_seconds_ = std::chrono::duration<double>(Clock::now() - start).count();
}

RenderSession::~RenderSession() = default;

PackOptions RenderSession::pack_options(const BuildMonitor* monitor, const RealizedMeshes* realized) const {
  PackOptions o = packing_realized(PackOptions{}, realized);
  o.max_edge = build_settings_.max_edge;
  o.smooth_shading = build_settings_.smooth_shading;
  o.monitor = monitor;
  return o;
}

void RenderSession::set_shading(const Scene& scene, std::vector<std::string> pack_warnings) {
  shading_ = shading_copy(scene);
  warnings_ = std::move(pack_warnings);
  // A displacement out of proportion to the scene (amplitude plus shell
  // offset above 10% of the bounding-box diagonal) makes every box overlap
  // most of the scene: legal, but almost certainly a unit mistake.
  const float diag = length(packed_->bounds.hi - packed_->bounds.lo);
  const float reach = displacement_.bound + std::max(displacement_.offset, 0.0f);
  if (displacement_.op != SDF_OP_NONE && std::isfinite(diag) && reach > 0.1f * diag) {
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "displacement bound %g (amplitude + offset) is more than 10%% of the scene's size (bounding-box "
                  "diagonal %g): rendering will be slow and the surface may swallow the scene",
                  double(reach), double(diag));
    warnings_.push_back(buf);
  }
}

void RenderSession::check_build_fields(const RenderSettings& s) const {
  const RenderSettings& b = build_settings_;
  same_field("mode", s.mode, b.mode, mode_text(s.mode), mode_text(b.mode));
  same_field("de", s.de, b.de, std::to_string(s.de), std::to_string(b.de));
  same_field("device", s.device, b.device, device_name(s.device), device_name(b.device));
  same_field("surface.space", s.surface.space, b.surface.space, displace_space_name(s.surface.space),
             displace_space_name(b.surface.space));
  same_field("surface.height_map", s.surface.height_map, b.surface.height_map,
             s.surface.height_map ? s.surface.height_map->name : "none",
             b.surface.height_map ? b.surface.height_map->name : "none");
  same_field("strategy", s.strategy, b.strategy, strategy_text(s.strategy), strategy_text(b.strategy));
  same_field("smooth_shading", s.smooth_shading, b.smooth_shading, s.smooth_shading ? "True" : "False",
             b.smooth_shading ? "True" : "False");
  same_field("compact_shell", s.compact_shell, b.compact_shell, s.compact_shell ? "True" : "False",
             b.compact_shell ? "True" : "False");
  same_field("lazy_build", s.lazy_build, b.lazy_build, s.lazy_build ? "True" : "False",
             b.lazy_build ? "True" : "False");
  // Compared as bits: the same float typed twice is the same value.
  same_field("max_edge", std::memcmp(&s.max_edge, &b.max_edge, sizeof(float)) == 0, true,
             std::to_string(s.max_edge), std::to_string(b.max_edge));
}

void RenderSession::update_shading(const Scene& scene) {
  std::unique_ptr<RealizedMeshes> realized = realize_unshared_instances(scene, build_settings_, displacement_);
  PackedScene fresh = pack_scene(scene, pack_options(nullptr, realized.get()));
  realized.reset();
  bool same = fresh.prims.size() == packed_->prims.size();
  for (size_t i = 0; same && i < fresh.prims.size(); ++i) same = same_geometry(fresh.prims[i], packed_->prims[i]);
  if (!same)
    throw std::invalid_argument("geometry changed: build a new Renderer (update_shading takes a scene with the "
                                "same meshes, triangle counts and positions)");
  // Height maps are read at the UVs, through the accel's own contract, and
  // the prisms' ranges were taken there: under a map the UVs are geometry,
  // and their buffer stays.
  if (geometry_->surface.reads_uvs()) {
    if (fresh.uvs != packed_->uvs)
      throw std::invalid_argument(
          "geometry changed: build a new Renderer (the UVs differ, and a height map is read "
          "at them; update_shading takes a scene with the same UVs there)");
    fresh.uvs = std::move(packed_->uvs);
  }
  // Positions and flags are equal, so the BVH, shell pieces and triangle
  // buffers (all derived from positions) stay valid. The prims are copied
  // into the buffer the accel's geometries point to, which then moves back
  // with every other field of the new packing (emitters, pass indices).
  std::copy(fresh.prims.begin(), fresh.prims.end(), packed_->prims.begin());
  device_->update_prims(packed_->prims.data(), packed_->prims.size());
  fresh.prims = std::move(packed_->prims);
  std::vector<std::string> warnings = fresh.warnings;
  *packed_ = std::move(fresh);
  set_shading(scene, std::move(warnings));
}

Image RenderSession::render(const RenderSettings& settings, const RenderCallbacks& callbacks, const Camera* camera) {
  check_render_settings(settings);
  check_build_fields(settings);
  PixelRect rect = render_rect(settings);
  auto cap = thread_cap(settings.threads);

  Camera cam = camera ? *camera
             : shading_.camera ? *shading_.camera
                               : auto_camera(packed_->bounds, float(settings.width) / float(settings.height));
  // No lights and no environment: the default sun and sky (emission alone
  // does not light a scene), as settings.default_light says.
  const Scene* lighting = &shading_;
  Scene default_lighting;
  bool unlit = shading_.lights.empty() && !shading_.has_environment;
  if (settings.default_light == DefaultLight::On || (settings.default_light == DefaultLight::Auto && unlit)) {
    default_lighting = shading_;
    add_default_lighting(default_lighting, settings.default_light == DefaultLight::On);
    lighting = &default_lighting;
  }
  KernelDataStorage storage;
  // Displaced emitters are not their flat triangles: light sampling would be
  // biased there, so only BSDF rays find them.
  uint32_t no_light_sampling = settings.mode == RenderMode::Triangles ? 0u : uint32_t(SDF_PRIM_DISPLACED);
  // kd.width / height stay the full image: the sampler hashes full-image
  // pixel coordinates, so a region's pixels get the full render's samples.
  build_kernel_data(*lighting, *packed_, cam, settings.width, settings.height, settings.bounces, settings.seed,
                    storage, no_light_sampling);
  // The kernel reads 0 as its default 1; FLT_MIN times any tolerance is far
  // below the float spacing of a position, i.e. no offset.
  storage.data.ray_offset_scale = settings.ray_offset_scale > 0.0f ? settings.ray_offset_scale : FLT_MIN;
  storage.data.film = make_kernel_film(settings);
  geometry_->bind(storage.data, *packed_);
  // Hit mode needs the tables (a packing without them renders centroid colours).
  storage.data.texture_mode = settings.texture_mode == TextureMode::Hit && !packed_->materials.empty()
                                  ? SDF_TEXTURE_MODE_HIT
                                  : SDF_TEXTURE_MODE_CENTROID;

  FrameInputs in;
  in.kd = &storage.data;
  in.rect = rect;
  in.spp = settings.spp;
  in.time_limit = settings.time_limit;
  in.transparent_background = settings.transparent_background;
  Image img = device_->render_frame(in, callbacks);
  img.stats.primitive_bytes = primitive_bytes(*packed_, *geometry_, *device_);
  img.stats.bvh_bytes = device_->bvh_bytes();
  img.stats.build_seconds = build_seconds_;
  std::copy(build_phase_seconds_, build_phase_seconds_ + kBuildPhases, img.stats.build_phase_seconds);
  std::vector<std::string> warnings = warnings_;
  warnings.insert(warnings.end(), img.stats.warnings.begin(), img.stats.warnings.end());
  img.stats.warnings = std::move(warnings);
  return img;
}

}  // namespace sdf
