// The CPU render loop: sample passes over 16x16 tiles (smaller in a small
// rectangle) of the traced rectangle in parallel (oneTBB), run on a worker
// thread while the calling thread serves progress, previews and
// cancellation (polled_job.h).
#include "device/cpu/cpu_accel.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <memory>

#include "core/film_accumulate.h"
#include "host/frame_image.h"
#include "host/polled_job.h"
#include "host/render_region.h"

namespace sdf {
namespace {

constexpr int kTile = 16, kMinTile = 4;
using Clock = std::chrono::steady_clock;

int tile_count(const PixelRect& r, int side) {
  return ((r.width() + side - 1) / side) * ((r.height() + side - 1) / side);
}

// 16x16, halved down to 4x4 while the rectangle holds fewer than four tiles
// a thread: a 16x16 first image or a small crop was one tile, on one core.
// The sampler hashes pixel coordinates, so the image does not depend on it.
int tile_side(const PixelRect& r) {
  const int threads = int(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism));
  int side = kTile;
  while (side > kMinTile && tile_count(r, side) < 4 * threads) side /= 2;
  return side;
}

// The traced rectangle's pixels (core/film_accumulate.h): colour sums and
// counts here, the other layers straight in the Image.
struct Accumulator {
  PixelRect rect;
  std::vector<float> sum;         // RGBA per pixel, summed in sample order (deterministic)
  std::vector<int32_t> samples;   // samples finished per pixel
  Image* image;
  FrameBuffers buffers;           // points at the three above
};

struct RenderJob {
  explicit RenderJob(PollState& p) : cancel(p.monitor.cancel), poll(&p) {}
  const KernelData* kd = nullptr;
  const CpuAccel* accel = nullptr;
  int spp = 1;
  double time_limit = 0.0;
  bool transparent_background = false;
  Clock::time_point start;
  std::atomic<bool>& cancel;  // the PollState's: set by the calling thread
  PollState* poll;
  bool previews = false;      // hand a resolved copy to poll after passes
  double preview_interval = 2.0;
  Clock::time_point last_preview;
  std::atomic<bool> out_of_time{false};
  std::atomic<int64_t> tiles_done{0};
  int64_t tiles_total = 0;
  int tile = kTile;  // side in pixels
  std::atomic<int64_t> nonfinite_samples{0};  // discarded, reported as a warning
  tbb::enumerable_thread_specific<TraceCounters> counters;
};

void render_tile(RenderJob& job, Accumulator& acc, int tile, int sample) {
  const int side = job.tile, tiles_x = (acc.rect.width() + side - 1) / side;
  // Full-image pixel coordinates: the sampler hashes them.
  int x0 = acc.rect.x0 + (tile % tiles_x) * side, y0 = acc.rect.y0 + (tile / tiles_x) * side;
  int x1 = std::min(x0 + side, acc.rect.x1), y1 = std::min(y0 + side, acc.rect.y1);
  CpuTracer tracer{job.accel, &job.counters.local()};
  for (int y = y0; y < y1; ++y) {
    for (int x = x0; x < x1; ++x) {
      PathSample ps = integrate_sample(*job.kd, tracer, x, y, sample);
      uint32_t i = uint32_t(y - acc.rect.y0) * uint32_t(acc.rect.width()) + uint32_t(x - acc.rect.x0);
      if (!accumulate_sample(acc.buffers, i, sample, ps)) job.nonfinite_samples.fetch_add(1, std::memory_order_relaxed);
    }
  }
}

// Between passes no tile is in flight, so the accumulator is read without
// a race; the copy is the calling thread's to keep.
void offer_preview(RenderJob& job, const Accumulator& acc) {
  auto now = Clock::now();
  if (std::chrono::duration<double>(now - job.last_preview).count() < job.preview_interval) return;
  auto preview = std::make_unique<Image>(*acc.image);
  resolve_frame_color(acc.sum, acc.samples, job.transparent_background, *preview);
  preview->stats.seconds = std::chrono::duration<double>(now - job.start).count();
  job.poll->offer_preview(std::move(preview));
  job.last_preview = now;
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
    if (s + 1 < job.spp) job.accel->between_passes();
    if (job.previews && s + 1 < job.spp) offer_preview(job, acc);
  }
}

}  // namespace

Image cpu_render_frame(const CpuAccel& accel, const FrameInputs& in, const RenderCallbacks& callbacks) {
  const PixelRect& r = in.rect;
  Image img = make_frame_image(in);
  size_t npix = size_t(img.width) * size_t(img.height);
  Accumulator acc{r, std::vector<float>(npix * 4, 0.0f), std::vector<int32_t>(npix, 0), &img, FrameBuffers{}};
  acc.buffers = frame_buffers_of(img, r, acc.sum, acc.samples);

  PollState poll;
  poll.monitor.enter(RenderPhase::Rendering);
  auto start = Clock::now();
  RenderJob job(poll);
  job.kd = in.kd;
  job.accel = &accel;
  job.spp = in.spp;
  job.time_limit = in.time_limit;
  job.transparent_background = in.transparent_background;
  job.start = start;
  job.previews = bool(callbacks.preview);
  job.preview_interval = callbacks.preview_interval;
  job.last_preview = start;
  job.tile = tile_side(r);
  int tiles = tile_count(r, job.tile);
  job.tiles_total = int64_t(tiles) * in.spp;
  poll.fraction = [&job] { return float(job.tiles_done.load()) / float(job.tiles_total); };

  run_polled(poll, callbacks, [&] { run_passes(job, acc, tiles); });
  accel.throw_if_build_failed();
  bool cancelled = poll.monitor.cancelled();
  if (cancelled && !callbacks.keep_partial) throw Cancelled();
  if (!cancelled && callbacks.progress) callbacks.progress(1.0f, RenderPhase::Rendering);

  resolve_frame_color(acc.sum, acc.samples, in.transparent_background, img);
  double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  TraceCounters total;
  for (const TraceCounters& c : job.counters) total.add(c);
  img.stats.seconds = seconds;
  img.stats.rays = total.rays;
  img.stats.rays_per_second = seconds > 0.0 ? double(total.rays) / seconds : 0.0;
  img.stats.march_steps = total.march_steps;
  img.stats.intersect_calls = total.intersect_calls;
  img.stats.time_limited = job.out_of_time;
  img.stats.cancelled = cancelled;
  img.stats.nonfinite_samples = uint64_t(job.nonfinite_samples.load());
  if (img.stats.nonfinite_samples > 0)
    img.stats.warnings.push_back(std::to_string(img.stats.nonfinite_samples) + " non-finite samples discarded");
  return img;
}

}  // namespace sdf
