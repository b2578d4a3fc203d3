// Image output: EXR channel names and values, PNG sRGB transfer, errors. Files
// are read back with OpenImageIO and checked against values computed here.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <stdexcept>

#include "io/image_output.h"

using namespace sdf;

namespace {

std::string tmp_path(const std::string& name) {
  std::filesystem::create_directories(SDF_TEST_TMP);
  return std::string(SDF_TEST_TMP) + "/" + name;
}

// 4 x 3 image with distinct values in every layer.
Image synthetic() {
  Image img;
  img.width = 4;
  img.height = 3;
  const size_t n = 12;
  for (size_t i = 0; i < n; ++i) {
    for (int c = 0; c < 4; ++c) img.color.push_back(0.1f * float(i) + 0.01f * float(c));
    img.depth.push_back(i == 5 ? std::numeric_limits<float>::infinity() : 1.5f + float(i));
    for (int c = 0; c < 3; ++c) img.normal.push_back(c == 1 ? 1.0f : -0.25f * float(c) + 0.01f * float(i));
    for (int c = 0; c < 3; ++c) img.albedo.push_back(0.05f * float(i + size_t(c)));
    img.prim_id.push_back(i == 5 ? -1 : int32_t(i) * 3000001);  // up to 33,000,011 > 2^24
  }
  return img;
}

// The sRGB encoding of a linear value, written out independently of the code
// under test (IEC 61966-2-1), then quantised to 8 bits.
int srgb_byte(double v) {
  v = std::min(1.0, std::max(0.0, v));
  const double s = v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055;
  return int(std::lround(s * 255.0));
}

}  // namespace

TEST(ImageOutput, ExrChannelsAndValues) {
  const Image img = synthetic();
  const std::string path = tmp_path("layers.exr");
  write_image(img, path);

  auto in = OIIO::ImageInput::open(path);
  ASSERT_TRUE(in) << OIIO::geterror();
  const OIIO::ImageSpec& spec = in->spec();
  ASSERT_EQ(spec.width, 4);
  ASSERT_EQ(spec.height, 3);
  const std::vector<std::string> expected = {"R",   "G",   "B",        "A",        "Z",        "N.X",
                                             "N.Y", "N.Z", "albedo.R", "albedo.G", "albedo.B", "prim_id"};
  ASSERT_EQ(spec.nchannels, int(expected.size()));
  std::vector<std::string> sorted_names = spec.channelnames, sorted_expected = expected;
  std::sort(sorted_names.begin(), sorted_names.end());
  std::sort(sorted_expected.begin(), sorted_expected.end());
  ASSERT_EQ(sorted_names, sorted_expected);
  auto channel = [&](const std::string& name) {
    return int(std::find(spec.channelnames.begin(), spec.channelnames.end(), name) -
               spec.channelnames.begin());
  };
  EXPECT_EQ(spec.channelformat(channel("R")), OIIO::TypeDesc::FLOAT);
  EXPECT_EQ(spec.channelformat(channel("prim_id")), OIIO::TypeDesc::UINT);

  std::vector<float> all(12 * size_t(spec.nchannels));
  ASSERT_TRUE(in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, all.data()));
  const int pid = channel("prim_id");
  std::vector<uint32_t> ids(12);
  ASSERT_TRUE(in->read_image(0, 0, pid, pid + 1, OIIO::TypeDesc::UINT, ids.data()));
  in->close();

  auto at = [&](size_t i, const std::string& name) {
    return all[i * size_t(spec.nchannels) + size_t(channel(name))];
  };
  const char* rgba[4] = {"R", "G", "B", "A"};
  const char* nxyz[3] = {"N.X", "N.Y", "N.Z"};
  const char* alb[3] = {"albedo.R", "albedo.G", "albedo.B"};
  for (size_t i = 0; i < 12; ++i) {
    for (int c = 0; c < 4; ++c)
      EXPECT_EQ(at(i, rgba[c]), img.color[4 * i + size_t(c)]) << i;  // 32-bit float: exact
    if (i == 5)
      EXPECT_TRUE(std::isinf(at(i, "Z")));
    else
      EXPECT_EQ(at(i, "Z"), img.depth[i]);
    for (int c = 0; c < 3; ++c) EXPECT_EQ(at(i, nxyz[c]), img.normal[3 * i + size_t(c)]);
    for (int c = 0; c < 3; ++c) EXPECT_EQ(at(i, alb[c]), img.albedo[3 * i + size_t(c)]);
    // Exact as UINT, including ids above 2^24 and "none" as the bit pattern of -1.
    EXPECT_EQ(ids[i], i == 5 ? 0xffffffffu : uint32_t(img.prim_id[i])) << i;
  }
}

TEST(ImageOutput, ExrLeavesOutEmptyLayers) {
  Image img;
  img.width = 2;
  img.height = 2;
  img.color.assign(16, 0.25f);
  const std::string path = tmp_path("color_only.exr");
  write_image(img, path);
  auto in = OIIO::ImageInput::open(path);
  ASSERT_TRUE(in);
  EXPECT_EQ(in->spec().nchannels, 4);
}

TEST(ImageOutput, PngAppliesSrgbTransfer) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<float> values = {0.0f,  0.001f, 0.0031308f, 0.05f, 0.18f, 0.5f,
                                     0.75f, 1.0f,   2.0f,       -1.0f, nan,   0.9f};
  Image img;
  img.width = int(values.size());
  img.height = 1;
  for (size_t i = 0; i < values.size(); ++i) {
    img.color.insert(img.color.end(),
                     {values[i], values[(i + 1) % values.size()], values[(i + 2) % values.size()]});
    img.color.push_back(i % 3 == 0 ? 0.5f : 1.0f);  // alpha: linear, straight
  }
  const std::string path = tmp_path("transfer.png");
  write_image(img, path);

  // Read the stored bytes as they are: by default OIIO would premultiply.
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  auto in = OIIO::ImageInput::open(path, &config);
  ASSERT_TRUE(in) << OIIO::geterror();
  ASSERT_EQ(in->spec().nchannels, 4);
  EXPECT_EQ(in->spec().format, OIIO::TypeDesc::UINT8);
  std::vector<uint8_t> px(values.size() * 4);
  ASSERT_TRUE(in->read_image(0, 0, 0, 4, OIIO::TypeDesc::UINT8, px.data()));
  for (size_t i = 0; i < values.size(); ++i) {
    for (int c = 0; c < 3; ++c) {
      const float v = values[(i + size_t(c)) % values.size()];
      const int expected = std::isnan(v) ? 0 : srgb_byte(v);
      EXPECT_NEAR(int(px[4 * i + size_t(c)]), expected, 0) << "linear " << v;
    }
    EXPECT_EQ(int(px[4 * i + 3]), i % 3 == 0 ? 128 : 255);
  }
  // Well-known points of the curve, so a wrong formula in both places still fails.
  EXPECT_EQ(int(px[4 * 4]), 118);  // 0.18 (mid grey) -> 118
  EXPECT_EQ(int(px[4 * 5]), 188);  // 0.5 -> 188
  EXPECT_EQ(int(px[4 * 8]), 255);  // 2.0 clamps
}

TEST(ImageOutput, Errors) {
  Image img;
  img.width = 2;
  img.height = 2;
  img.color.assign(16, 0.5f);
  const std::string bad_ext = tmp_path("image.jpg");
  try {
    write_image(img, bad_ext);
    FAIL() << "no error for .jpg";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(bad_ext), std::string::npos) << e.what();
  }
  const std::string no_dir = tmp_path("no/such/dir/image.png");
  try {
    write_image(img, no_dir);
    FAIL() << "no error for a missing directory";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(no_dir), std::string::npos) << e.what();
  }
  Image wrong = img;
  wrong.depth.assign(3, 1.0f);  // neither empty nor 4 values
  EXPECT_THROW(write_image(wrong, tmp_path("wrong.exr")), std::runtime_error);
  Image empty;
  EXPECT_THROW(write_image(empty, tmp_path("empty.png")), std::runtime_error);
}
