// The CPU render loop: sample passes over 16x16 tiles in parallel (oneTBB),
// polled from the calling thread for progress and cancellation.
#include "device/cpu/render.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <cfloat>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <future>
#include <memory>
#include <thread>

#include "core/integrator.h"
#include "device/cpu/embree_accel.h"
#include "device/cpu/kernel_data_builder.h"
#include "device/cpu/settings_check.h"
#include "scene/packing.h"

namespace sdf {
namespace {

constexpr int kTile = 16;
using Clock = std::chrono::steady_clock;

struct Accumulator {
  int width, height;
  std::vector<float> sum;         // RGBA per pixel, summed in sample order (deterministic)
  std::vector<int> samples;       // samples finished per pixel
  Image* image;                   // AOVs of sample 0 go straight here
};

struct RenderJob {
  const KernelData* kd;
  const EmbreeAccel* accel;
  int spp;
  double time_limit;
  Clock::time_point start;
  std::atomic<bool> cancel{false};
  std::atomic<bool> out_of_time{false};
  std::atomic<int64_t> tiles_done{0};
  int64_t tiles_total = 0;
  std::atomic<int64_t> nonfinite_samples{0};  // discarded, reported as a warning
  tbb::enumerable_thread_specific<TraceCounters> counters;
};

void render_tile(RenderJob& job, Accumulator& acc, int tile, int sample) {
  int tiles_x = (acc.width + kTile - 1) / kTile;
  int x0 = (tile % tiles_x) * kTile, y0 = (tile / tiles_x) * kTile;
  int x1 = std::min(x0 + kTile, acc.width), y1 = std::min(y0 + kTile, acc.height);
  CpuTracer tracer{job.accel, &job.counters.local()};
  Image& img = *acc.image;
  for (int y = y0; y < y1; ++y) {
    for (int x = x0; x < x1; ++x) {
      PathSample ps = integrate_sample(*job.kd, tracer, x, y, sample);
      size_t i = size_t(y) * acc.width + x;
      // A non-finite sample must never reach a pixel: it is discarded (the
      // pixel keeps its other samples) and counted.
      if (!std::isfinite(ps.radiance.x) || !std::isfinite(ps.radiance.y) || !std::isfinite(ps.radiance.z) ||
          !std::isfinite(ps.alpha)) {
        job.nonfinite_samples.fetch_add(1, std::memory_order_relaxed);
        ps.radiance = make_f3(0.0f);
        ps.alpha = 0.0f;
      }
      acc.sum[i * 4 + 0] += ps.radiance.x;
      acc.sum[i * 4 + 1] += ps.radiance.y;
      acc.sum[i * 4 + 2] += ps.radiance.z;
      acc.sum[i * 4 + 3] += ps.alpha;
      acc.samples[i]++;
      if (sample == 0) {
        img.depth[i] = ps.depth;
        img.normal[i * 3 + 0] = ps.normal.x;
        img.normal[i * 3 + 1] = ps.normal.y;
        img.normal[i * 3 + 2] = ps.normal.z;
        img.albedo[i * 3 + 0] = ps.albedo.x;
        img.albedo[i * 3 + 1] = ps.albedo.y;
        img.albedo[i * 3 + 2] = ps.albedo.z;
        img.prim_id[i] = ps.prim;
      }
    }
  }
}

// Runs the sample passes; stops early on cancel or time limit, between tiles.
void run_passes(RenderJob& job, Accumulator& acc, int tiles) {
  for (int s = 0; s < job.spp; ++s) {
    tbb::parallel_for(0, tiles, [&](int tile) {
      if (job.cancel.load(std::memory_order_relaxed) || job.out_of_time.load(std::memory_order_relaxed)) return;
      if (job.time_limit > 0.0 &&
          std::chrono::duration<double>(Clock::now() - job.start).count() > job.time_limit) {
        job.out_of_time = true;
        return;
      }
      render_tile(job, acc, tile, s);
      job.tiles_done.fetch_add(1, std::memory_order_relaxed);
    });
    if (job.cancel || job.out_of_time) return;
  }
}

void resolve(const Accumulator& acc, bool transparent_background, Image& img) {
  int min_samples = acc.samples.empty() ? 0 : acc.samples[0];
  for (size_t i = 0; i < acc.samples.size(); ++i) {
    int n = acc.samples[i];
    min_samples = std::min(min_samples, n);
    float inv = n > 0 ? 1.0f / float(n) : 0.0f;
    for (int c = 0; c < 4; ++c) img.color[i * 4 + c] = acc.sum[i * 4 + c] * inv;
    if (!transparent_background) img.color[i * 4 + 3] = 1.0f;
  }
  img.stats.samples_done = min_samples;
}

}  // namespace

Image render(const Scene& scene, const RenderSettings& settings, const DisplacementParams& displacement,
             const ProgressCallback& progress) {
  check_render_settings(settings);
  check_displacement(displacement);
  auto start = Clock::now();
  std::unique_ptr<tbb::global_control> thread_cap;
  if (settings.threads > 0)
    thread_cap = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                       size_t(settings.threads));

  PackOptions pack_options;
  pack_options.max_edge = settings.max_edge;
  pack_options.smooth_shading = settings.smooth_shading;
  PackedScene packed = pack_scene(scene, pack_options);
  if (packed.prims.empty() && packed.dropped_degenerate > 0)
    throw std::invalid_argument("scene has no triangles to render: all " +
                                std::to_string(packed.dropped_degenerate) +
                                " triangles have non-finite vertices or zero area");
  if (packed.prims.empty()) throw std::invalid_argument("scene has no triangles to render");
  std::vector<std::string> warnings = packed.warnings;
  // A displacement out of proportion to the scene (amplitude plus shell
  // offset above 10% of the bounding-box diagonal) makes every box overlap
  // most of the scene: legal, but almost certainly a unit mistake.
  {
    const float diag = length(packed.bounds.hi - packed.bounds.lo);
    const float reach = displacement.bound + std::max(displacement.offset, 0.0f);
    if (displacement.op != SDF_OP_NONE && std::isfinite(diag) && reach > 0.1f * diag) {
      char buf[200];
      std::snprintf(buf, sizeof buf,
                    "displacement bound %g (amplitude + offset) is more than 10%% of the scene's size (bounding-box "
                    "diagonal %g): rendering will be slow and the surface may swallow the scene",
                    double(reach), double(diag));
      warnings.push_back(buf);
    }
  }

  int strategy = settings.strategy == Strategy::Reference ? SDF_STRATEGY_REFERENCE : SDF_STRATEGY_FAST;
  IntersectParams ip;
  ip.de_kind = settings.de;
  ip.strategy = strategy;
  ip.disp = displacement;
  ip.march = default_march_settings(packed.bounds, displacement, strategy);
  EmbreeAccel accel(packed, settings.mode, ip);

  Camera camera = scene.camera ? *scene.camera
                               : auto_camera(packed.bounds, float(settings.width) / float(settings.height));
  // No lights, no environment, nothing emissive: the default sun and sky.
  const Scene* lighting = &scene;
  Scene default_lighting;
  if (scene.lights.empty() && !scene.has_environment && packed.emissive_prims.empty()) {
    add_default_lighting(default_lighting);
    lighting = &default_lighting;
  }
  KernelDataStorage storage;
  // Displaced emitters are not their flat triangles: light sampling would be
  // biased there, so only BSDF rays find them.
  uint32_t no_light_sampling = settings.mode == RenderMode::Triangles ? 0u : uint32_t(SDF_PRIM_DISPLACED);
  build_kernel_data(*lighting, packed, camera, settings.width, settings.height, settings.bounces, settings.seed,
                    storage, no_light_sampling);
  // The kernel reads 0 as its default 1; FLT_MIN times any tolerance is far
  // below the float spacing of a position, i.e. no offset.
  storage.data.ray_offset_scale = settings.ray_offset_scale > 0.0f ? settings.ray_offset_scale : FLT_MIN;

  Image img;
  img.width = settings.width;
  img.height = settings.height;
  size_t npix = size_t(settings.width) * settings.height;
  img.color.assign(npix * 4, 0.0f);
  img.depth.assign(npix, std::numeric_limits<float>::infinity());
  img.normal.assign(npix * 3, 0.0f);
  img.albedo.assign(npix * 3, 0.0f);
  img.prim_id.assign(npix, -1);
  Accumulator acc{settings.width, settings.height, std::vector<float>(npix * 4, 0.0f),
                  std::vector<int>(npix, 0), &img};

  RenderJob job;
  job.kd = &storage.data;
  job.accel = &accel;
  job.spp = settings.spp;
  job.time_limit = settings.time_limit;
  job.start = start;
  int tiles = ((settings.width + kTile - 1) / kTile) * ((settings.height + kTile - 1) / kTile);
  job.tiles_total = int64_t(tiles) * settings.spp;

  auto render_start = Clock::now();
  // The passes run on a worker thread so this thread can report progress
  // and take cancellation (progress callbacks must run on the caller's thread).
  std::future<void> work = std::async(std::launch::async, [&] { run_passes(job, acc, tiles); });
  std::exception_ptr callback_error;
  while (work.wait_for(std::chrono::milliseconds(50)) != std::future_status::ready) {
    if (!progress || job.cancel) continue;
    try {
      float fraction = float(job.tiles_done.load()) / float(job.tiles_total);
      if (!progress(std::min(fraction, 1.0f))) job.cancel = true;
    } catch (...) {
      callback_error = std::current_exception();
      job.cancel = true;
    }
  }
  work.get();
  if (callback_error) std::rethrow_exception(callback_error);
  if (job.cancel) throw Cancelled();
  if (progress) progress(1.0f);

  resolve(acc, settings.transparent_background, img);
  double render_seconds = std::chrono::duration<double>(Clock::now() - render_start).count();
  TraceCounters total;
  for (const TraceCounters& c : job.counters) total.add(c);
  img.stats.seconds = render_seconds;
  img.stats.rays = total.rays;
  img.stats.rays_per_second = render_seconds > 0.0 ? double(total.rays) / render_seconds : 0.0;
  img.stats.march_steps = total.march_steps;
  img.stats.intersect_calls = total.intersect_calls;
  img.stats.primitive_bytes = accel.primitive_bytes();
  img.stats.bvh_bytes = accel.bvh_bytes();
  img.stats.time_limited = job.out_of_time;
  if (const int64_t n = job.nonfinite_samples.load(); n > 0)
    warnings.push_back(std::to_string(n) + " non-finite samples discarded");
  img.stats.warnings = std::move(warnings);
  return img;
}

}  // namespace sdf
