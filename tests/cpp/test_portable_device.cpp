// The portable device (the flattened BVH traversed by core code, which the
// CUDA and Metal backends run) against the Embree device: the same hits on
// 1e5 rays per operator and amplitude, and the same images. This is how the
// GPU code path is tested on a machine without a GPU (the comparisons are
// device_compare.h, shared with test_cuda_device.cpp).
#include "device_compare.h"

namespace {

using device_compare::Case;
using sdf::DeviceKind;

TEST(PortableDevice, SameHitsAsEmbreeTriangles) {
  device_compare::expect_same_hits(DeviceKind::Portable, sdf::RenderMode::Triangles, Case{"none", 0.0f});
}

class PortableDeviceOps : public ::testing::TestWithParam<const char*> {};

TEST_P(PortableDeviceOps, SameHitsAsEmbree) {
  for (float amplitude : {0.003f, 0.012f})
    device_compare::expect_same_hits(DeviceKind::Portable, sdf::RenderMode::Sdf, Case{GetParam(), amplitude});
}

INSTANTIATE_TEST_SUITE_P(Ops, PortableDeviceOps, ::testing::Values("sinxyz", "fbm", "cells", "ridged"));

TEST(PortableDevice, SameHitsAsEmbreeOffsetShell) { device_compare::expect_same_hits_offset_shell(DeviceKind::Portable); }

TEST(PortableDevice, SameImageTriangles) {
  device_compare::expect_same_image(DeviceKind::Portable, sdf::RenderMode::Triangles, Case{"none", 0.0f});
}
TEST(PortableDevice, SameImageFbmLarge) {
  device_compare::expect_same_image(DeviceKind::Portable, sdf::RenderMode::Sdf, Case{"fbm", 0.012f});
}
TEST(PortableDevice, SameImageSinxyzSmall) {
  device_compare::expect_same_image(DeviceKind::Portable, sdf::RenderMode::Sdf, Case{"sinxyz", 0.003f});
}

}  // namespace
