// The primary passes in EXR files: every layer's channels are there with
// the Image's values (index passes as exact floats, prim_id still UINT).
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "io/image_output.h"

namespace {

sdf::Image with_passes() {
  sdf::Image img;
  img.width = 3;
  img.height = 2;
  for (int i = 0; i < 6; ++i) {
    float f = float(i);
    for (int c = 0; c < 4; ++c) img.color.push_back(0.1f * f + 0.01f * float(c));
    img.depth.push_back(1.0f + f);
    for (int c = 0; c < 3; ++c) {
      img.normal.push_back(0.5f);
      img.albedo.push_back(0.2f);
      img.position.push_back(f * 10.0f + float(c));
      img.shading_normal.push_back(-0.1f * float(c + 1) - f);
      img.emission.push_back(100.0f * f + float(c));
    }
    img.prim_id.push_back(i == 2 ? -1 : 70000000 + i);
    img.object_index.push_back(i * 1000 + 7);
    img.material_index.push_back(16777216 - i);  // 2^24: still exact as a float
    img.mist.push_back(0.125f * f);
  }
  return img;
}

TEST(PassLayers, ExrHoldsEveryPass) {
  const sdf::Image img = with_passes();
  std::filesystem::create_directories(SDF_TEST_TMP);
  const std::string path = std::string(SDF_TEST_TMP) + "/passes.exr";
  sdf::write_image(img, path);
  auto in = OIIO::ImageInput::open(path);
  ASSERT_TRUE(in) << OIIO::geterror();
  const OIIO::ImageSpec& spec = in->spec();
  auto channel = [&](const std::string& name) {
    auto it = std::find(spec.channelnames.begin(), spec.channelnames.end(), name);
    EXPECT_NE(it, spec.channelnames.end()) << name;
    return int(it - spec.channelnames.begin());
  };
  ASSERT_EQ(spec.nchannels, 4 + 1 + 3 + 3 + 1 + 3 + 3 + 3 + 1 + 1 + 1);
  EXPECT_EQ(spec.channelformat(channel("prim_id")), OIIO::TypeDesc::UINT);
  EXPECT_EQ(spec.channelformat(channel("object_index")), OIIO::TypeDesc::FLOAT);
  std::vector<float> all(6 * size_t(spec.nchannels));
  ASSERT_TRUE(in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, all.data()));
  const int pid = channel("prim_id");
  std::vector<uint32_t> ids(6);
  ASSERT_TRUE(in->read_image(0, 0, pid, pid + 1, OIIO::TypeDesc::UINT, ids.data()));
  in->close();
  auto at = [&](size_t i, const std::string& name) { return all[i * size_t(spec.nchannels) + size_t(channel(name))]; };
  const char* xyz[3] = {"X", "Y", "Z"};
  const char* rgb[3] = {"R", "G", "B"};
  for (size_t i = 0; i < 6; ++i) {
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ(at(i, std::string("position.") + xyz[c]), img.position[i * 3 + size_t(c)]);
      EXPECT_EQ(at(i, std::string("shading_normal.") + xyz[c]), img.shading_normal[i * 3 + size_t(c)]);
      EXPECT_EQ(at(i, std::string("emission.") + rgb[c]), img.emission[i * 3 + size_t(c)]);
    }
    EXPECT_EQ(at(i, "object_index"), float(img.object_index[i]));
    EXPECT_EQ(at(i, "material_index"), float(img.material_index[i]));
    EXPECT_EQ(at(i, "mist"), img.mist[i]);
    EXPECT_EQ(ids[i], uint32_t(img.prim_id[i])) << "prim_id stays exact after the new layers";
  }
}

}  // namespace
