// The portable device on the CPU: the contract's flattened BVH traversed by
// the core (scene_intersect.h), the code path every GPU backend runs. It
// exists so that the GPU path is tested where there is no GPU: its hits are
// compared with the Embree device's.
#pragma once
#include "device/cpu/cpu_accel.h"
#include "host/kernel_geometry.h"

namespace sdf {

class PortableAccel : public CpuAccel {
 public:
  // geometry (its portable BVH built: build_portable_bvh) and packed must
  // outlive the accel.
  PortableAccel(const PackedScene& packed, const KernelGeometry& geometry) : bvh_bytes_(geometry.bvh_bytes()) {
    geometry.bind(kd_, packed);
  }
  bool intersect(Ray ray, SurfaceHit& hit, TraceCounters* counters) const override {
    TraceCounts c = make_trace_counts();
    bool found = scene_intersect(kd_, ray, hit, c);
    count(c, counters);
    return found;
  }
  bool occluded(Ray ray, TraceCounters* counters) const override {
    TraceCounts c = make_trace_counts();
    bool found = scene_occluded(kd_, ray, c);
    count(c, counters);
    return found;
  }
  size_t bvh_bytes() const override { return bvh_bytes_; }
  const KernelData& geometry() const override { return kd_; }

 private:
  static void count(const TraceCounts& c, TraceCounters* counters) {
    counters->rays++;
    counters->march_steps += c.steps;
    counters->intersect_calls += c.calls;
  }
  KernelData kd_{};  // geometry fields only
  size_t bvh_bytes_;
};

}  // namespace sdf
