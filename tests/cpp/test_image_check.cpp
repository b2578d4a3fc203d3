// The JPEG structure check (scene/image_check.h) against real encoder output:
// JPEGs written by OpenImageIO (libjpeg-turbo: baseline and progressive, with
// JFIF/EXIF segments) pass it and load as textures with the pixels written;
// every truncation of them is refused; frame sizes are refused exactly above
// the documented texture limits.
#include <gtest/gtest.h>
#include <OpenImageIO/imageio.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "glb_builder.h"
#include "scene/gltf_loader.h"
#include "scene/gltf_loader_io.h"
#include "scene/image_check.h"

namespace {

using sdf::image_check::jpeg_problem;

constexpr int kW = 37, kH = 23;

// An RGB gradient: red along x, green along y, blue constant.
float source_pixel(int x, int y, int c) { return c == 0 ? x / float(kW - 1) : c == 1 ? y / float(kH - 1) : 0.5f; }

std::vector<uint8_t> write_jpeg(bool progressive) {
  std::filesystem::create_directories(SDF_TEST_TMP);
  const std::string path = std::string(SDF_TEST_TMP) + (progressive ? "/prog.jpg" : "/base.jpg");
  OIIO::ImageSpec spec(kW, kH, 3, OIIO::TypeDesc::UINT8);
  spec.attribute("jpeg:progressive", progressive ? 1 : 0);
  spec.attribute("ImageDescription", "image_check test");  // an EXIF segment
  spec.attribute("CompressionQuality", 95);
  std::vector<uint8_t> px(size_t(kW) * kH * 3);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x)
      for (int c = 0; c < 3; ++c) px[(size_t(y) * kW + x) * 3 + c] = uint8_t(source_pixel(x, y, c) * 255.0f + 0.5f);
  auto out = OIIO::ImageOutput::create(path);
  EXPECT_TRUE(out && out->open(path, spec) && out->write_image(OIIO::TypeDesc::UINT8, px.data()) && out->close());
  std::ifstream f(path, std::ios::binary);
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

// A one-triangle GLB whose base colour texture is `jpg`, stored in the BIN chunk.
std::vector<uint8_t> glb_with_texture(const std::vector<uint8_t>& jpg) {
  std::vector<uint8_t> bin(60, 0);
  const float pos[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0}, uv[6] = {0, 0, 1, 0, 0, 1};
  std::memcpy(bin.data(), pos, sizeof pos);
  std::memcpy(bin.data() + 36, uv, sizeof uv);
  bin.insert(bin.end(), jpg.begin(), jpg.end());
  nlohmann::json g = {
      {"asset", {{"version", "2.0"}}},
      {"scenes", {{{"nodes", {0}}}}},
      {"nodes", {{{"mesh", 0}}}},
      {"meshes", {{{"primitives", {{{"attributes", {{"POSITION", 0}, {"TEXCOORD_0", 1}}}, {"material", 0}}}}}}},
      {"materials", {{{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}}}},
      {"textures", {{{"source", 0}}}},
      {"images", {{{"bufferView", 2}, {"mimeType", "image/jpeg"}}}},
      {"accessors",
       {{{"bufferView", 0}, {"componentType", 5126}, {"count", 3}, {"type", "VEC3"}},
        {{"bufferView", 1}, {"componentType", 5126}, {"count", 3}, {"type", "VEC2"}}}},
      {"bufferViews",
       {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 36}},
        {{"buffer", 0}, {"byteOffset", 36}, {"byteLength", 24}},
        {{"buffer", 0}, {"byteOffset", 60}, {"byteLength", jpg.size()}}}}};
  return test_glb::make_glb(g, bin);
}

// sRGB-encoded value of a linear texel (the loader linearises base colour).
float to_srgb(float v) { return v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1.0f / 2.4f) - 0.055f; }

TEST(JpegCheck, EncoderOutputPassesAndLoadsWithItsPixels) {
  for (bool progressive : {false, true}) {
    SCOPED_TRACE(progressive ? "progressive" : "baseline");
    const std::vector<uint8_t> jpg = write_jpeg(progressive);
    ASSERT_GT(jpg.size(), 100u);
    EXPECT_EQ(jpeg_problem(jpg.data(), jpg.size()), "");
    const std::vector<uint8_t> glb = glb_with_texture(jpg);
    const sdf::Scene scene = sdf::load_gltf_from_memory(glb.data(), glb.size(), "jpeg.glb", "");
    EXPECT_TRUE(scene.warnings.empty()) << scene.warnings.front();
    ASSERT_EQ(scene.textures.size(), 1u);
    const sdf::Texture& t = scene.textures[0];
    ASSERT_EQ(t.width, kW);
    ASSERT_EQ(t.height, kH);
    ASSERT_GE(t.channels, 3);
    double err = 0.0;
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x)
        for (int c = 0; c < 3; ++c)
          err += std::fabs(to_srgb(t.pixels[(size_t(y) * kW + x) * t.channels + c]) - source_pixel(x, y, c));
    EXPECT_LT(err / (kW * kH * 3), 0.02) << "mean error against the pixels written";
  }
}

TEST(JpegCheck, EveryTruncationIsRefused) {
  for (bool progressive : {false, true}) {
    const std::vector<uint8_t> jpg = write_jpeg(progressive);
    for (size_t n = 0; n < jpg.size(); ++n)
      ASSERT_NE(jpeg_problem(jpg.data(), n), "") << (progressive ? "progressive" : "baseline") << ", " << n
                                                  << " of " << jpg.size() << " bytes";
  }
}

// The frame header's dimensions, rewritten in the encoder's output.
std::vector<uint8_t> with_frame_size(std::vector<uint8_t> jpg, uint32_t w, uint32_t h) {
  for (size_t i = 2; i + 9 < jpg.size(); ++i)
    if (jpg[i] == 0xFF && jpg[i + 1] == 0xC0) {
      jpg[i + 5] = uint8_t(h >> 8), jpg[i + 6] = uint8_t(h);
      jpg[i + 7] = uint8_t(w >> 8), jpg[i + 8] = uint8_t(w);
      return jpg;
    }
  ADD_FAILURE() << "no SOF0 in the encoder's output";
  return jpg;
}

TEST(JpegCheck, FrameSizeAgainstTheTextureLimits) {
  const std::vector<uint8_t> jpg = write_jpeg(false);
  const uint32_t side = uint32_t(sdf::gltf_io::kMaxTextureSide);
  const uint32_t square = uint32_t(std::sqrt(double(sdf::gltf_io::kMaxTexturePixels)));  // 8192
  struct Size {
    uint32_t w, h;
    bool ok;
  };
  for (const Size& s : {Size{side, 1, true}, Size{side + 1, 1, false}, Size{1, side + 1, false},
                        Size{square, square, true}, Size{square, square + 1, false}, Size{65535, 65535, false},
                        Size{0, 8, false}, Size{8, 0, false}}) {
    const std::vector<uint8_t> edited = with_frame_size(jpg, s.w, s.h);
    const std::string why = jpeg_problem(edited.data(), edited.size());
    EXPECT_EQ(why.empty(), s.ok) << s.w << "x" << s.h << ": " << why;
    if (!s.ok && s.w && s.h) {
      EXPECT_NE(why.find("above the texture size limit"), std::string::npos) << why;
    }
  }
}

// Lengths that lie: each segment's length field set past the end of the data
// and below 2.
TEST(JpegCheck, SegmentLengthsThatLieAreRefused) {
  const std::vector<uint8_t> jpg = write_jpeg(true);
  int segments = 0;
  for (size_t i = 2; i + 3 < jpg.size(); ++i) {
    if (jpg[i] != 0xFF || jpg[i + 1] < 0xC0 || jpg[i + 1] == 0xD8 || jpg[i + 1] == 0xD9 ||
        (jpg[i + 1] >= 0xD0 && jpg[i + 1] <= 0xD7))
      continue;
    ++segments;
    for (uint32_t len : {uint32_t(jpg.size() - i), 1u, 0u}) {
      std::vector<uint8_t> edited = jpg;
      edited[i + 2] = uint8_t(len >> 8), edited[i + 3] = uint8_t(len);
      EXPECT_NE(jpeg_problem(edited.data(), edited.size()), "") << "marker at " << i << ", length " << len;
    }
  }
  EXPECT_GE(segments, 8);
}

}  // namespace
