// Region renders: the crop window's pixel rule, every layer of a region
// equal bit for bit to the same pixels of the full render, bad regions, and
// EXR tiles with data windows assembled back into the full frame.
#include <gtest/gtest.h>

#include <OpenImageIO/imageio.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>

#include "host/render.h"
#include "host/render_region.h"
#include "io/image_output.h"
#include "io/tile_assemble.h"
#include "scene/gltf_loader.h"

namespace {

sdf::Scene suzanne() { return sdf::load_gltf(std::string(SDF_MODELS_DIR) + "/suzanne.glb"); }

sdf::RenderSettings settings() {
  sdf::RenderSettings s;
  s.width = 61;  // odd sizes: tiles of 16 do not divide them
  s.height = 45;
  s.spp = 2;
  s.bounces = 2;
  return s;
}

DisplacementParams fbm() { return make_displacement(SDF_OP_FBM, 0.02f, 6.0f, 3, 2.0f, 0.5f, -1.0f, 0); }

// Every layer of `part` equals the same pixels of `full`, compared as bits.
template <class T>
void expect_slice(const std::vector<T>& full, const std::vector<T>& part, int full_w, const sdf::PixelRect& r,
                  int per_pixel, const char* layer) {
  ASSERT_EQ(part.size(), size_t(r.width()) * size_t(r.height()) * size_t(per_pixel)) << layer;
  size_t mismatches = 0;
  for (int y = r.y0; y < r.y1; ++y) {
    const T* a = &full[(size_t(y) * size_t(full_w) + size_t(r.x0)) * size_t(per_pixel)];
    const T* b = &part[size_t(y - r.y0) * size_t(r.width()) * size_t(per_pixel)];
    if (std::memcmp(a, b, size_t(r.width()) * size_t(per_pixel) * sizeof(T)) != 0) mismatches++;
  }
  EXPECT_EQ(mismatches, 0u) << layer << " rows differ";
}

void expect_region_of(const sdf::Image& full, const sdf::Image& part, const sdf::PixelRect& r) {
  EXPECT_EQ(part.width, r.width());
  EXPECT_EQ(part.height, r.height());
  EXPECT_EQ(part.x_offset, r.x0);
  EXPECT_EQ(part.y_offset, r.y0);
  EXPECT_EQ(part.full_width, full.width);
  EXPECT_EQ(part.full_height, full.height);
  expect_slice(full.color, part.color, full.width, r, 4, "color");
  expect_slice(full.depth, part.depth, full.width, r, 1, "depth");
  expect_slice(full.normal, part.normal, full.width, r, 3, "normal");
  expect_slice(full.albedo, part.albedo, full.width, r, 3, "albedo");
  expect_slice(full.prim_id, part.prim_id, full.width, r, 1, "prim_id");
}

TEST(RenderRegion, CropWindowsOfAPartitionPartitionThePixels) {
  // Windows [k/n, (k+1)/n) tile [0, 1]: their pixel ranges must tile [0, W)
  // with no gap and no overlap, for any W (pbrt's ceil rule guarantees it).
  for (int w : {1, 7, 16, 61, 640, 1921})
    for (int n : {1, 2, 3, 4, 7}) {
      if (n > w) continue;
      int next = 0;
      for (int k = 0; k < n; ++k) {
        sdf::CropWindow c{double(k) / n, double(k + 1) / n, 0.0, 1.0};
        sdf::PixelRect r = sdf::crop_window_pixels(c, w, 1);
        EXPECT_EQ(r.x0, next) << "W " << w << " n " << n << " k " << k;
        next = r.x1;
      }
      EXPECT_EQ(next, w);
    }
  // The documented example: W = 10, x in [0.25, 0.75) covers ceil(2.5) = 3 .. ceil(7.5) - 1 = 7.
  sdf::PixelRect r = sdf::crop_window_pixels(sdf::CropWindow{0.25, 0.75, 0.0, 0.5}, 10, 9);
  EXPECT_EQ(r, (sdf::PixelRect{3, 0, 8, 5}));
}

TEST(RenderRegion, RegionsEqualTheFullRenderBitForBit) {
  sdf::Scene scene = suzanne();
  sdf::RenderSettings s = settings();
  sdf::Image full = sdf::render(scene, s, fbm());
  ASSERT_EQ(full.x_offset, 0);
  ASSERT_EQ(full.full_width, s.width);
  // A crop window, pixel rectangles across tile borders, a single pixel.
  sdf::RenderSettings c = s;
  c.region = sdf::CropWindow{0.25, 0.75, 0.1, 0.6};
  expect_region_of(full, sdf::render(scene, c, fbm()), sdf::render_rect(c));
  for (sdf::PixelRect r : {sdf::PixelRect{5, 3, 40, 30}, sdf::PixelRect{17, 33, 61, 45}, sdf::PixelRect{30, 20, 31, 21}}) {
    sdf::RenderSettings p = s;
    p.pixel_region = r;
    expect_region_of(full, sdf::render(scene, p, fbm()), r);
  }
}

TEST(RenderRegion, BadRegionsNameTheProblem) {
  sdf::Scene scene = suzanne();
  auto message = [&](const sdf::RenderSettings& s) -> std::string {
    try {
      sdf::render(scene, s, fbm());
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "accepted";
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  struct Case {
    std::optional<sdf::CropWindow> crop;
    std::optional<sdf::PixelRect> pixels;
    const char* expect;
  };
  for (const Case& c : {Case{sdf::CropWindow{-0.1, 0.5, 0.0, 1.0}, {}, "x0 = -0.1"},
                        Case{sdf::CropWindow{0.0, 1.5, 0.0, 1.0}, {}, "x1 = 1.5"},
                        Case{sdf::CropWindow{0.0, 1.0, nan, 1.0}, {}, "y0 = nan"},
                        Case{sdf::CropWindow{0.5, 0.5, 0.0, 1.0}, {}, "x0 must be less than x1"},
                        Case{sdf::CropWindow{0.0, 1.0, 0.7, 0.2}, {}, "y0 must be less than y1"},
                        Case{sdf::CropWindow{0.1, 0.11, 0.0, 1.0}, {}, "covers no pixel"},
                        Case{{}, sdf::PixelRect{0, 0, 62, 10}, "x1 <= width"},
                        Case{{}, sdf::PixelRect{4, 0, 4, 10}, "0 <= x0 < x1"},
                        Case{sdf::CropWindow{}, sdf::PixelRect{0, 0, 4, 4}, "both set"}}) {
    sdf::RenderSettings s = settings();
    s.region = c.crop;
    s.pixel_region = c.pixels;
    std::string m = message(s);
    EXPECT_NE(m.find(c.expect), std::string::npos) << "expected '" << c.expect << "' in: " << m;
  }
}

// The EXR's pixel bytes in their native channel formats, and its spec.
std::vector<unsigned char> read_exr(const std::string& path, OIIO::ImageSpec& spec) {
  auto in = OIIO::ImageInput::open(path);
  EXPECT_TRUE(in) << OIIO::geterror();
  if (!in) return {};
  spec = in->spec();
  std::vector<unsigned char> px(spec.image_bytes(true));
  EXPECT_TRUE(in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::UNKNOWN, px.data()));
  return px;
}

TEST(RenderRegion, ExrTilesAssembleIntoTheFullFrame) {
  std::filesystem::path dir = std::filesystem::path(SDF_TEST_TMP) / "region_tiles";
  std::filesystem::create_directories(dir);
  sdf::Scene scene = suzanne();
  sdf::RenderSettings s = settings();
  sdf::write_image(sdf::render(scene, s, fbm()), (dir / "full.exr").string());
  std::vector<std::string> tiles;
  const double cuts[3] = {0.0, 0.37, 1.0};  // uneven: pixel rule at work
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < 2; ++i) {
      sdf::RenderSettings t = s;
      t.region = sdf::CropWindow{cuts[i], cuts[i + 1], cuts[j], cuts[j + 1]};
      tiles.push_back((dir / ("tile" + std::to_string(j * 2 + i) + ".exr")).string());
      sdf::write_image(sdf::render(scene, t, fbm()), tiles.back());
    }
  OIIO::ImageSpec tile_spec;
  read_exr(tiles[3], tile_spec);
  EXPECT_EQ(tile_spec.x, int(std::ceil(61 * 0.37)));
  EXPECT_EQ(tile_spec.y, int(std::ceil(45 * 0.37)));
  EXPECT_EQ(tile_spec.full_width, 61);
  EXPECT_EQ(tile_spec.full_height, 45);

  sdf::assemble_tiles(tiles, (dir / "assembled.exr").string());
  OIIO::ImageSpec a, f;
  std::vector<unsigned char> assembled = read_exr((dir / "assembled.exr").string(), a);
  std::vector<unsigned char> full = read_exr((dir / "full.exr").string(), f);
  EXPECT_EQ(a.width, f.width);
  EXPECT_EQ(a.height, f.height);
  EXPECT_EQ(a.x, 0);
  EXPECT_EQ(a.channelnames, f.channelnames);
  ASSERT_EQ(assembled.size(), full.size());
  EXPECT_EQ(0, std::memcmp(assembled.data(), full.data(), full.size()));

  // PNG holds just the region's pixels (no data window in PNG).
  std::string png = (dir / "tile3.png").string();
  sdf::RenderSettings t3 = s;
  t3.region = sdf::CropWindow{cuts[1], cuts[2], cuts[1], cuts[2]};
  sdf::write_image(sdf::render(scene, t3, fbm()), png);
  auto png_in = OIIO::ImageInput::open(png);
  ASSERT_TRUE(png_in);
  EXPECT_EQ(png_in->spec().width, tile_spec.width);
  EXPECT_EQ(png_in->spec().height, tile_spec.height);
  EXPECT_EQ(png_in->spec().x, 0);

  // A tile of another frame size is refused, naming the file.
  sdf::RenderSettings other = s;
  other.width = 60;
  other.region = sdf::CropWindow{0.0, 0.5, 0.0, 0.5};
  std::string odd = (dir / "odd.exr").string();
  sdf::write_image(sdf::render(scene, other, fbm()), odd);
  try {
    sdf::assemble_tiles({tiles[0], odd}, (dir / "bad.exr").string());
    FAIL() << "mismatched display window accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("odd.exr"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("display window"), std::string::npos) << e.what();
  }
}

}  // namespace
