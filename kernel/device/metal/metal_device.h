// The Metal device (Apple platforms, -DSDF_METAL=ON): the kernel contract
// copied into MTLBuffers, a primitive acceleration structure over the
// geometry's item boxes (bounding-box geometry, one box per BVH item), and
// the sdf_integrate kernel with the item intersection function linked in
// (sdf_kernels.metal). Plain C++ here; the Objective-C++ is metal_device.mm.
#pragma once
#include <memory>

#include "host/device.h"
#include "host/kernel_geometry.h"
#include "scene/build_monitor.h"
#include "scene/packing.h"

namespace sdf {

// packed and geometry must outlive the device. Throws std::runtime_error
// naming the Metal call that failed (no Metal device, no ray tracing
// support, the kernel library missing, a failed build or dispatch).
std::unique_ptr<Device> make_metal_device(const PackedScene& packed, const KernelGeometry& geometry,
                                          BuildMonitor* monitor = nullptr);

}  // namespace sdf
