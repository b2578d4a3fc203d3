// The CPU devices: Embree (the default) and the portable BVH traversal.
#pragma once
#include <memory>

#include "device/cpu/cpu_accel.h"
#include "host/kernel_geometry.h"

namespace sdf {

// packed and geometry must outlive the device; monitor (may be null) is
// polled during the BVH build (Cancelled).
std::unique_ptr<Device> make_embree_device(const PackedScene& packed, const KernelGeometry& geometry,
                                           BuildMonitor* monitor = nullptr);
// Builds geometry's portable BVH first if it has none.
std::unique_ptr<Device> make_portable_device(const PackedScene& packed, KernelGeometry& geometry,
                                             BuildMonitor* monitor = nullptr);

}  // namespace sdf
