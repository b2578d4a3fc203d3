// The device a session renders on, by kind (RenderSettings::device).
#pragma once
#include <memory>

#include "host/device.h"
#include "host/kernel_geometry.h"

namespace sdf {

// packed and geometry must outlive the device (the portable and GPU devices
// build geometry's portable BVH first). Throws std::invalid_argument naming
// the device when this build lacks it, std::runtime_error when the machine
// has no such device (no GPU), Cancelled when monitor is cancelled.
std::unique_ptr<Device> make_device(DeviceKind kind, const PackedScene& packed, KernelGeometry& geometry,
                                    BuildMonitor* monitor = nullptr);

// Whether this build has the device compiled in (not whether a GPU is there).
bool device_compiled(DeviceKind kind);

}  // namespace sdf
