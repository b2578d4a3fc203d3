#include "device/cpu/cpu_device.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include "device/cpu/embree_accel.h"
#include "device/cpu/portable_accel.h"

namespace sdf {

void CpuDevice::intersect(const Ray* rays, size_t n, SurfaceHit* hits, uint8_t* found,
                          TraceCounters& counters) const {
  tbb::enumerable_thread_specific<TraceCounters> local;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 64), [&](const tbb::blocked_range<size_t>& r) {
    TraceCounters& c = local.local();
    for (size_t i = r.begin(); i != r.end(); ++i) found[i] = accel_->intersect(rays[i], hits[i], &c) ? 1u : 0u;
  });
  for (const TraceCounters& c : local) counters.add(c);
  accel_->throw_if_build_failed();
}

std::unique_ptr<Device> make_embree_device(const PackedScene& packed, const KernelGeometry& geometry,
                                           BuildMonitor* monitor) {
  return std::make_unique<CpuDevice>(std::make_unique<EmbreeAccel>(packed, geometry, monitor), "embree");
}

std::unique_ptr<Device> make_portable_device(const PackedScene& packed, KernelGeometry& geometry,
                                             BuildMonitor* monitor) {
  if (geometry.bvh_nodes.empty()) build_portable_bvh(geometry, packed, monitor);
  return std::make_unique<CpuDevice>(std::make_unique<PortableAccel>(packed, geometry), "portable");
}

}  // namespace sdf
