// The CPU devices' tracers behind one interface, so that Embree and the
// portable traversal share the tile loop (cpu_render_loop.cpp) and the
// batch queries (cpu_device.cpp).
#pragma once
#include <memory>

#include "core/scene_intersect.h"
#include "host/device.h"

namespace sdf {

class CpuAccel {
 public:
  virtual ~CpuAccel() = default;
  // Closest hit, finished (core finish_hit), or false.
  virtual bool intersect(Ray ray, SurfaceHit& hit, TraceCounters* counters) const = 0;
  virtual bool occluded(Ray ray, TraceCounters* counters) const = 0;
  virtual size_t bvh_bytes() const = 0;
  virtual size_t geometry_bytes() const { return 0; }
  // Throws what a build during tracing (lazy regions) could not throw from
  // inside the traversal; the loops that trace call it when they finish.
  virtual void throw_if_build_failed() const {}
  // Called by the render loop between sample passes (no ray in flight): an
  // accel built during tracing may reorganise itself there.
  virtual void between_passes() const {}
  // The contract's geometry this accel traces (prims, pieces, BVH, params).
  virtual const KernelData& geometry() const = 0;
};

// The tracer the core integrator is instantiated with on the CPU.
struct CpuTracer {
  const CpuAccel* accel;
  TraceCounters* counters;
  bool intersect(Ray ray, SDF_PRIVATE SurfaceHit& hit) const { return accel->intersect(ray, hit, counters); }
  bool occluded(Ray ray) const { return accel->occluded(ray, counters); }
  float3 shading_normal(SurfaceHit hit, float3 p) const { return hit_shading_normal(accel->geometry(), hit, p); }
};

// Renders a frame's sample passes on oneTBB's threads (Device::render_frame).
Image cpu_render_frame(const CpuAccel& accel, const FrameInputs& in, const RenderCallbacks& callbacks);

// A CPU device around an accel: "embree" or "portable".
class CpuDevice : public Device {
 public:
  CpuDevice(std::unique_ptr<CpuAccel> accel, const char* name) : accel_(std::move(accel)), name_(name) {}
  const char* name() const override { return name_; }
  Image render_frame(const FrameInputs& in, const RenderCallbacks& callbacks) override {
    return cpu_render_frame(*accel_, in, callbacks);
  }
  void intersect(const Ray* rays, size_t n, SurfaceHit* hits, uint8_t* found, TraceCounters& counters) const override;
  size_t bvh_bytes() const override { return accel_->bvh_bytes(); }
  size_t geometry_bytes() const override { return accel_->geometry_bytes(); }
  const CpuAccel& accel() const { return *accel_; }

 private:
  std::unique_ptr<CpuAccel> accel_;
  const char* name_;
};

}  // namespace sdf
