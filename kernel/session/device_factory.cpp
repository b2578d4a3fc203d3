#include "session/device_factory.h"

#include <stdexcept>
#include <string>

#include "device/cpu/cpu_device.h"
#if defined(SDF_HAVE_CUDA)
#  include "device/cuda/cuda_device.h"
#endif
#if defined(SDF_HAVE_METAL)
#  include "device/metal/metal_device.h"
#endif

namespace sdf {

bool device_compiled(DeviceKind kind) {
  switch (kind) {
    case DeviceKind::Embree:
    case DeviceKind::Portable: return true;
#if defined(SDF_HAVE_CUDA)
    case DeviceKind::Cuda: return true;
#endif
#if defined(SDF_HAVE_METAL)
    case DeviceKind::Metal: return true;
#endif
    default: return false;
  }
}

std::unique_ptr<Device> make_device(DeviceKind kind, const PackedScene& packed, KernelGeometry& geometry,
                                    BuildMonitor* monitor) {
  switch (kind) {
    case DeviceKind::Embree: return make_embree_device(packed, geometry, monitor);
    case DeviceKind::Portable: return make_portable_device(packed, geometry, monitor);
#if defined(SDF_HAVE_CUDA)
    case DeviceKind::Cuda: return make_cuda_device(packed, geometry, monitor);
#endif
#if defined(SDF_HAVE_METAL)
    case DeviceKind::Metal: return make_metal_device(packed, geometry, monitor);
#endif
    default: break;
  }
  const char* why = kind == DeviceKind::Cuda ? "this build has no CUDA device (nvcc was not found when it was "
                                               "configured, or -DSDF_CUDA=OFF)"
                                             : "this build has no Metal device (it is built on Apple platforms only)";
  throw std::invalid_argument(std::string("device '") + device_name(kind) + "': " + why);
}

}  // namespace sdf
