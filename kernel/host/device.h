// What a render device is to the host: it takes the kernel contract
// (core/kernel_data.h, geometry from host/kernel_geometry.h) and renders a
// frame's sample passes, or answers batches of closest-hit queries. One
// implementation per backend (device/cpu: embree and portable; device/cuda;
// device/metal); the session picks one by name (session/device_factory.h).
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>

#include "core/kernel_data.h"
#include "core/surface_hit.h"
#include "host/render.h"

namespace sdf {

struct TraceCounters {
  uint64_t rays = 0;
  uint64_t march_steps = 0;
  uint64_t intersect_calls = 0;
  void add(const TraceCounters& o) {
    rays += o.rays;
    march_steps += o.march_steps;
    intersect_calls += o.intersect_calls;
  }
};

struct FrameInputs {
  const KernelData* kd = nullptr;  // the frame's contract; kd->width / height: the full image
  PixelRect rect;                  // the pixels traced
  int spp = 1;
  double time_limit = 0.0;         // seconds from the start of the passes, 0: none
  bool transparent_background = false;
};

class Device {
 public:
  virtual ~Device() = default;
  // The name the settings use: "embree", "portable", "cuda", "metal".
  virtual const char* name() const = 0;
  // Renders in.rect's pixels with the callbacks served on this thread (a
  // device runs its passes elsewhere and polls between them). The Image holds
  // rect (x_offset, y_offset, full size set); stats: seconds, rays, march
  // steps, samples_done, time_limited, cancelled, nonfinite samples. in.kd's
  // geometry fields are the host's; a device reads its own copy of them. Throws
  // Cancelled when cancelled without keep_partial.
  virtual Image render_frame(const FrameInputs& in, const RenderCallbacks& callbacks) = 0;
  // Closest hits of n rays (finished SurfaceHits: t, prim, ng, eps, grad_h);
  // found[i] is 1 for a hit, 0 for a miss.
  virtual void intersect(const Ray* rays, size_t n, SurfaceHit* hits, uint8_t* found,
                         TraceCounters& counters) const = 0;
  // Memory of the device's acceleration structure (bytes).
  virtual size_t bvh_bytes() const = 0;
  // Memory of the device's own copies of the geometry (Embree's triangle
  // buffers, a GPU's arrays), beyond the host's prims and pieces.
  virtual size_t geometry_bytes() const { return 0; }
  // The packed prims' shading changed in place (same positions and flags:
  // RenderSession::update_shading); a device holding a copy refreshes it.
  virtual void update_prims(const PackedPrimitive* prims, size_t count) {}
};

// "embree", "portable", "cuda", "metal".
const char* device_name(DeviceKind kind);
// False for a name that is none of them.
bool parse_device_name(const std::string& name, DeviceKind& kind);

}  // namespace sdf
