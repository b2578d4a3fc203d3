// The CUDA device's frame loop: one kernel launch per sample pass over the
// traced rectangle, accumulating in device memory by the CPU loop's rules
// (device/cpu/cpu_render_loop.cpp), on a worker thread while the calling
// thread serves progress, previews and cancellation (host/polled_job.h).
// Cancel and the time limit act between passes (a pass is one launch).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <limits>
#include <memory>
#include <string>

#include "device/cuda/cuda_device_impl.h"
#include "host/frame_image.h"
#include "host/polled_job.h"

namespace sdf {
namespace {

using Clock = std::chrono::steady_clock;

// The device side of a frame's Image (and the colour sums behind it).
struct FrameStorage {
  DeviceArray<float> sum, depth, normal, position, albedo, shading_normal, emission, mist;
  DeviceArray<int32_t> samples, prim_id, object_index, material_index;

  // Sized and initialised from img's layers (their "nothing yet" values).
  explicit FrameStorage(const Image& img) {
    size_t npix = size_t(img.width) * size_t(img.height);
    sum.resize(npix * 4);
    sum.fill_bytes(0);
    samples.resize(npix);
    samples.fill_bytes(0);
    depth.upload(img.depth);
    normal.upload(img.normal);
    prim_id.upload(img.prim_id);
    position.upload(img.position);
    object_index.upload(img.object_index);
    material_index.upload(img.material_index);
    albedo.upload(img.albedo);
    shading_normal.upload(img.shading_normal);
    emission.upload(img.emission);
    mist.upload(img.mist);
  }

  FrameBuffers buffers(const PixelRect& r) const {
    FrameBuffers fb;
    fb.width = r.width();
    fb.height = r.height();
    fb.x0 = r.x0;
    fb.y0 = r.y0;
    fb.sum = sum.get();
    fb.samples = samples.get();
    fb.depth = depth.get();
    fb.normal = normal.get();
    fb.prim_id = prim_id.get();
    fb.position = position.get();
    fb.object_index = object_index.get();
    fb.material_index = material_index.get();
    fb.albedo = albedo.get();
    fb.shading_normal = shading_normal.get();
    fb.emission = emission.get();
    fb.mist = mist.get();
    return fb;
  }

  // Every layer into img, and the colour sums and counts.
  void download(Image& img, std::vector<float>& color_sum, std::vector<int32_t>& counts) const {
    sum.download(color_sum);
    samples.download(counts);
    depth.download(img.depth);
    normal.download(img.normal);
    prim_id.download(img.prim_id);
    position.download(img.position);
    object_index.download(img.object_index);
    material_index.download(img.material_index);
    albedo.download(img.albedo);
    shading_normal.download(img.shading_normal);
    emission.download(img.emission);
    mist.download(img.mist);
  }
};

}  // namespace

void CudaDevice::upload_frame(const KernelData& host, FrameArrays& f) const {
  KernelData kd = host;
  // Geometry: the device's copies (the host's fields point at the same
  // KernelGeometry's arrays, bound by the session).
  take_geometry_fields(kd, geometry_kd_);
  // The frame's arrays; a null host pointer stays null (the kernel reads
  // null as "none", as on the CPU).
  f.lights.upload(host.lights, host.light_count);
  kd.lights = f.lights.get();
  // count + 1 CDF entries; none without emitters (the integrator then never
  // selects them, so it never reads the CDF).
  const size_t emitters = host.emitters.count;
  f.emitter_prims.upload(host.emitters.prims, emitters);
  f.emitter_cdf.upload(host.emitters.cdf, emitters > 0 ? emitters + 1 : 0);
  kd.emitters.prims = f.emitter_prims.get();
  kd.emitters.cdf = f.emitter_cdf.get();
  const KernelEnvironment& env = host.env;
  size_t w = size_t(std::max(env.width, 0)), h = size_t(std::max(env.height, 0));
  f.env_pixels.upload(env.pixels, w * h * 3);
  f.env_marginal.upload(env.marginal, h + 1);
  f.env_conditional.upload(env.conditional, h * (w + 1));
  kd.env.pixels = f.env_pixels.get();
  kd.env.marginal = f.env_marginal.get();
  kd.env.conditional = f.env_conditional.get();
  f.pass_indices.upload(host.pass_indices, size_t(geometry_kd_.prim_count) * 2);
  kd.pass_indices = f.pass_indices.get();
  // Materials at hits; in centroid mode the kernel reads none of them.
  const size_t prims = geometry_kd_.prim_count;
  const bool hit_mode = host.texture_mode == SDF_TEXTURE_MODE_HIT;
  f.prim_uvs.upload(hit_mode ? host.prim_uvs : nullptr, prims * 6);
  f.prim_materials.upload(hit_mode ? host.prim_materials : nullptr, prims);
  f.prim_tangents.upload(hit_mode ? host.prim_tangents : nullptr, prims * 4);
  f.object_uvs.upload(hit_mode ? host.object_uvs : nullptr, host.object_count);
  f.materials.upload(hit_mode ? host.materials : nullptr, host.material_count);
  f.textures.upload(hit_mode ? host.textures : nullptr, host.texture_count);
  f.texels.upload(hit_mode ? host.texels : nullptr, host.texel_count);
  kd.prim_uvs = f.prim_uvs.get();
  kd.prim_materials = f.prim_materials.get();
  kd.prim_tangents = f.prim_tangents.get();
  kd.object_uvs = f.object_uvs.get();
  kd.materials = f.materials.get();
  kd.textures = f.textures.get();
  kd.texels = f.texels.get();
  f.kd.upload(&kd, 1);
}

Image CudaDevice::render_frame(const FrameInputs& in, const RenderCallbacks& callbacks) {
  Image img = make_frame_image(in);
  FrameArrays frame;
  upload_frame(*in.kd, frame);
  FrameStorage storage(img);
  const FrameBuffers fb = storage.buffers(in.rect);
  DeviceArray<DeviceTotals> totals(1);
  totals.fill_bytes(0);
  std::vector<float> color_sum(img.color.size(), 0.0f);
  std::vector<int32_t> counts(img.prim_id.size(), 0);

  PollState poll;
  poll.monitor.enter(RenderPhase::Rendering);
  const auto start = Clock::now();
  auto last_preview = start;
  std::atomic<int> passes_done{0};
  bool out_of_time = false;
  const int spp = in.spp;
  poll.fraction = [&passes_done, spp] { return spp > 0 ? float(passes_done.load()) / float(spp) : 1.0f; };

  run_polled(poll, callbacks, [&] {
    for (int s = 0; s < spp; ++s) {
      if (poll.monitor.cancelled()) return;
      if (in.time_limit > 0.0 && std::chrono::duration<double>(Clock::now() - start).count() > in.time_limit) {
        out_of_time = true;
        return;
      }
      launch_sample_pass(frame.kd.get(), fb, s, totals.get());
      cuda_wait("sample_pass_kernel");  // a fault inside the kernel surfaces here
      passes_done.store(s + 1);
      if (!callbacks.preview || s + 1 >= spp) continue;
      auto now = Clock::now();
      if (std::chrono::duration<double>(now - last_preview).count() < callbacks.preview_interval) continue;
      auto preview = std::make_unique<Image>(img);
      storage.download(*preview, color_sum, counts);
      resolve_frame_color(color_sum, counts, in.transparent_background, *preview);
      preview->stats.seconds = std::chrono::duration<double>(now - start).count();
      poll.offer_preview(std::move(preview));
      last_preview = now;
    }
  });
  bool cancelled = poll.monitor.cancelled();
  if (cancelled && !callbacks.keep_partial) throw Cancelled();
  if (!cancelled && callbacks.progress) callbacks.progress(1.0f, RenderPhase::Rendering);

  storage.download(img, color_sum, counts);
  resolve_frame_color(color_sum, counts, in.transparent_background, img);
  DeviceTotals t{};
  totals.download(&t, 1);
  double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  img.stats.seconds = seconds;
  img.stats.rays = t.rays;
  img.stats.rays_per_second = seconds > 0.0 ? double(t.rays) / seconds : 0.0;
  img.stats.march_steps = t.march_steps;
  img.stats.intersect_calls = t.intersect_calls;
  img.stats.time_limited = out_of_time;
  img.stats.cancelled = cancelled;
  img.stats.nonfinite_samples = uint64_t(t.nonfinite_samples);
  if (img.stats.nonfinite_samples > 0)
    img.stats.warnings.push_back(std::to_string(img.stats.nonfinite_samples) + " non-finite samples discarded");
  return img;
}

}  // namespace sdf
