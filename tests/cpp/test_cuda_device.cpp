// The CUDA device against the Embree device, with device_compare.h's bars
// (the portable device's): the same hits on 1e5 rays per operator and
// amplitude, the same images, no non-finite pixel; and its frame loop's
// progress, previews, cancel and shading updates. Without a GPU (or without
// the CUDA build) every such test skips with the reason, and ctest reports
// it as skipped (tests/CMakeLists.txt); what runs everywhere is the error a
// user gets when asking for the device where it cannot run.
#include <string>

#include "device_compare.h"
#include "session/render_session.h"
#if defined(SDF_HAVE_CUDA)
#  include "device/cuda/cuda_device.h"
#endif

namespace {

using device_compare::Case;
using sdf::DeviceKind;

// Empty when the CUDA device can run here; else why not.
std::string cuda_unavailable() {
#if defined(SDF_HAVE_CUDA)
  std::string why;
  return sdf::cuda_gpu_available(&why) ? std::string() : why;
#else
  return "this build has no CUDA device (SDF_CUDA is OFF or nvcc was not found)";
#endif
}

#define SDF_REQUIRE_CUDA_GPU()                                             \
  do {                                                                     \
    std::string why = cuda_unavailable();                                  \
    if (!why.empty()) GTEST_SKIP() << "no CUDA GPU: " << why;              \
  } while (0)

std::string render_error(DeviceKind kind) {
  sdf::Scene scene = device_compare::test_scene();
  sdf::RenderSettings s;
  s.width = 8;
  s.height = 8;
  s.device = kind;
  try {
    sdf::render(scene, s, make_displacement_none());
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

// Asking for the device where it cannot run is an error that names it,
// through the same path the CLI and Python take (render -> make_device).
TEST(CudaDevice, UnavailableDeviceIsAClearError) {
#if defined(SDF_HAVE_CUDA)
  if (cuda_unavailable().empty()) GTEST_SKIP() << "a CUDA GPU is present: the no-GPU error cannot happen here";
  std::string msg = render_error(DeviceKind::Cuda);
  EXPECT_EQ(msg.rfind("device 'cuda': no CUDA-capable GPU found (cudaGetDeviceCount: ", 0), 0u) << msg;
  EXPECT_EQ(msg.back(), ')') << msg;
#else
  std::string msg = render_error(DeviceKind::Cuda);
  EXPECT_EQ(msg.rfind("device 'cuda': this build has no CUDA device", 0), 0u) << msg;
#endif
}

#if defined(SDF_HAVE_CUDA)
// The kernels read the host's bytes: nvcc (CUDA's float2 / float4, 8- and
// 16-byte aligned) and the C++ compiler must lay the contract out alike.
// No GPU needed.
TEST(CudaDevice, ContractLayoutSameForNvccAndCxx) { EXPECT_NO_THROW(sdf::check_cuda_contract_layout()); }
#endif

TEST(CudaDevice, SameHitsAsEmbreeTriangles) {
  SDF_REQUIRE_CUDA_GPU();
  device_compare::expect_same_hits(DeviceKind::Cuda, sdf::RenderMode::Triangles, Case{"none", 0.0f});
}

class CudaDeviceOps : public ::testing::TestWithParam<const char*> {};

TEST_P(CudaDeviceOps, SameHitsAsEmbree) {
  SDF_REQUIRE_CUDA_GPU();
  for (float amplitude : {0.003f, 0.012f})
    device_compare::expect_same_hits(DeviceKind::Cuda, sdf::RenderMode::Sdf, Case{GetParam(), amplitude});
}

INSTANTIATE_TEST_SUITE_P(Ops, CudaDeviceOps, ::testing::Values("sinxyz", "fbm", "cells", "ridged"));

TEST(CudaDevice, SameHitsAsEmbreeOffsetShell) {
  SDF_REQUIRE_CUDA_GPU();
  device_compare::expect_same_hits_offset_shell(DeviceKind::Cuda);
}

TEST(CudaDevice, SameImageTriangles) {
  SDF_REQUIRE_CUDA_GPU();
  device_compare::expect_same_image(DeviceKind::Cuda, sdf::RenderMode::Triangles, Case{"none", 0.0f});
}
TEST(CudaDevice, SameImageFbmLarge) {
  SDF_REQUIRE_CUDA_GPU();
  device_compare::expect_same_image(DeviceKind::Cuda, sdf::RenderMode::Sdf, Case{"fbm", 0.012f});
}
TEST(CudaDevice, SameImageSinxyzSmall) {
  SDF_REQUIRE_CUDA_GPU();
  device_compare::expect_same_image(DeviceKind::Cuda, sdf::RenderMode::Sdf, Case{"sinxyz", 0.003f});
}

// The frame loop's services between passes: progress rises to 1, previews
// come after whole passes (every pixel with the same count), and a cancel
// with keep_partial returns the passes done.
TEST(CudaDevice, ProgressPreviewsAndCancelBetweenPasses) {
  SDF_REQUIRE_CUDA_GPU();
  sdf::Scene scene = device_compare::test_scene();
  DisplacementParams d = device_compare::case_displacement(Case{"fbm", 0.012f}, scene.bounds().diagonal());
  sdf::RenderSettings s;
  s.width = 160;
  s.height = 120;
  s.spp = 8;
  s.device = DeviceKind::Cuda;
  sdf::RenderCallbacks cb;
  float last = -1.0f;
  int previews = 0;
  cb.progress = [&](float f, sdf::RenderPhase) {
    last = f;
    return true;
  };
  cb.preview_interval = 0.0;
  cb.preview = [&](sdf::Image&& img) {
    previews++;
    EXPECT_GT(img.stats.samples_done, 0);
    EXPECT_LT(img.stats.samples_done, s.spp);
  };
  sdf::Image full = sdf::render(scene, s, d, cb);
  EXPECT_EQ(full.stats.samples_done, s.spp);
  EXPECT_FLOAT_EQ(last, 1.0f);
  EXPECT_GT(previews, 0);
  EXPECT_GT(full.stats.rays, uint64_t(s.width * s.height * s.spp));

  // Many short passes: the first progress call of the rendering phase
  // (about 50 ms in) cancels, and the loop stops at the next pass boundary.
  s.spp = 1024;
  sdf::RenderCallbacks stop;
  stop.keep_partial = true;
  stop.progress = [](float, sdf::RenderPhase phase) { return phase != sdf::RenderPhase::Rendering; };
  sdf::Image partial = sdf::render(scene, s, d, stop);
  EXPECT_TRUE(partial.stats.cancelled);
  EXPECT_LT(partial.stats.samples_done, s.spp);
  for (float v : partial.color) ASSERT_TRUE(std::isfinite(v));
}

// update_shading re-uploads the prims: the CUDA device then renders the new
// colours as the Embree device does.
TEST(CudaDevice, UpdateShadingReachesTheDevice) {
  SDF_REQUIRE_CUDA_GPU();
  sdf::Scene scene = device_compare::test_scene();
  sdf::RenderSettings s;
  s.width = 64;
  s.height = 48;
  s.spp = 1;
  sdf::RenderSettings sc = s;
  sc.device = DeviceKind::Cuda;
  sdf::RenderSession embree(scene, s, make_displacement_none());
  sdf::RenderSession cuda(scene, sc, make_displacement_none());
  for (sdf::Material& m : scene.materials) m.base_color = make_f3(0.9f, 0.1f, 0.05f);
  embree.update_shading(scene);
  cuda.update_shading(scene);
  sdf::Image a = embree.render(s), b = cuda.render(sc);
  ASSERT_EQ(a.albedo.size(), b.albedo.size());
  size_t close = 0, red = 0, pixels = a.albedo.size() / 3;
  for (size_t i = 0; i < pixels; ++i) {
    close += std::fabs(a.albedo[i * 3] - b.albedo[i * 3]) <= 1e-3f;
    red += b.prim_id[i] >= 0 && b.albedo[i * 3] > 4.0f * b.albedo[i * 3 + 1];
  }
  EXPECT_GE(double(close), 0.99 * double(pixels));
  EXPECT_GT(red, pixels / 10);
}

}  // namespace
