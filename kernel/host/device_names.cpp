#include "host/device.h"

namespace sdf {

const char* device_name(DeviceKind kind) {
  switch (kind) {
    case DeviceKind::Embree: return "embree";
    case DeviceKind::Portable: return "portable";
    case DeviceKind::Cuda: return "cuda";
    case DeviceKind::Metal: return "metal";
  }
  return "unknown";
}

bool parse_device_name(const std::string& name, DeviceKind& kind) {
  for (DeviceKind k : {DeviceKind::Embree, DeviceKind::Portable, DeviceKind::Cuda, DeviceKind::Metal}) {
    if (name == device_name(k)) {
      kind = k;
      return true;
    }
  }
  return false;
}

}  // namespace sdf
