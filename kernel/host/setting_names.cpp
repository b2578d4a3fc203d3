// The names the command line, Python and the add-on use for settings.
#include "host/device.h"

namespace sdf {

const char* default_light_name(DefaultLight light) {
  switch (light) {
    case DefaultLight::Auto: return "auto";
    case DefaultLight::On: return "on";
    case DefaultLight::Off: return "off";
  }
  return "unknown";
}

bool parse_default_light_name(const std::string& name, DefaultLight& light) {
  for (DefaultLight d : {DefaultLight::Auto, DefaultLight::On, DefaultLight::Off}) {
    if (name == default_light_name(d)) {
      light = d;
      return true;
    }
  }
  return false;
}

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

const char* displace_space_name(DisplaceSpace space) {
  return space == DisplaceSpace::Surface ? "surface" : "world";
}

bool parse_displace_space_name(const std::string& name, DisplaceSpace& space) {
  for (DisplaceSpace d : {DisplaceSpace::World, DisplaceSpace::Surface}) {
    if (name == displace_space_name(d)) {
      space = d;
      return true;
    }
  }
  return false;
}

}  // namespace sdf
