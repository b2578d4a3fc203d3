// Packed primitive layout, the encoders, and pack_scene: flags, materials,
// texture fetches (synthetic and spot.glb's real texture, decoded here
// independently of the loader), emissive list, bounds, dropped triangles.
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstddef>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>

#include "core/primitive.h"
#include "scene/gltf_loader.h"
#include "scene/packing.h"
#include "scene/texture.h"

using namespace sdf;
using json = nlohmann::json;

namespace {

// IEC 61966-2-1 decode, written out here rather than taken from primitive.h.
double srgb_decode(double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); }

// One 8-bit sRGB step in linear units around linear value v: the tolerance
// of a colour that went through encode_color_srgb8.
double srgb8_step(double v) {
  const double s = v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1 / 2.4) - 0.055;
  const double code = std::floor(std::min(1.0, std::max(0.0, s)) * 255.0);
  return srgb_decode(std::min(255.0, code + 1) / 255.0) - srgb_decode(std::max(0.0, code - 1) / 255.0);
}

Texture make_texture(int w, int h, int channels, std::vector<float> pixels) {
  Texture t;
  t.width = w;
  t.height = h;
  t.channels = channels;
  t.pixels = std::move(pixels);
  return t;
}

}  // namespace

TEST(Packing, PrimitiveLayout) {
  EXPECT_EQ(sizeof(PackedPrimitive), 64u);
  EXPECT_EQ(offsetof(PackedPrimitive, v0), 0u);
  EXPECT_EQ(offsetof(PackedPrimitive, v1), 12u);
  EXPECT_EQ(offsetof(PackedPrimitive, v2), 24u);
  EXPECT_EQ(offsetof(PackedPrimitive, n0), 36u);
  EXPECT_EQ(offsetof(PackedPrimitive, n1), 40u);
  EXPECT_EQ(offsetof(PackedPrimitive, n2), 44u);
  EXPECT_EQ(offsetof(PackedPrimitive, base_color), 48u);
  EXPECT_EQ(offsetof(PackedPrimitive, rough_metal), 52u);
  EXPECT_EQ(offsetof(PackedPrimitive, emission), 56u);
  EXPECT_EQ(offsetof(PackedPrimitive, flags), 60u);
}

TEST(Packing, OctahedralRoundTrip) {
  std::mt19937 rng(1);
  std::normal_distribution<float> g;
  std::vector<float3> dirs = {make_f3(1, 0, 0),
                              make_f3(-1, 0, 0),
                              make_f3(0, 1, 0),
                              make_f3(0, -1, 0),
                              make_f3(0, 0, 1),
                              make_f3(0, 0, -1),
                              normalize(make_f3(1, 1, -1e-7f))};
  for (int i = 0; i < 20000; ++i) dirs.push_back(normalize(make_f3(g(rng), g(rng), g(rng))));
  double worst = 0.0;
  for (const float3& n : dirs) {
    const float3 d = decode_octahedral(encode_octahedral(n));
    const double angle = std::atan2(double(length(cross(n, d))), double(dot(n, d)));
    worst = std::max(worst, angle);
  }
  EXPECT_LT(worst, 1e-3) << "worst angular error (rad)";
}

TEST(Packing, Rgb9e5RoundTrip) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<float> expo(-8.0f, 14.0f), mix(0.0f, 1.0f);
  for (int i = 0; i < 20000; ++i) {
    const float m = std::exp2(expo(rng));
    const float3 c = make_f3(m * mix(rng), m, m * mix(rng) * mix(rng));
    const float3 d = decode_rgb9e5(encode_rgb9e5(c));
    // 9 mantissa bits shared: each channel within half a step of the largest.
    const float tol = m / 512.0f * 1.001f;
    ASSERT_NEAR(d.x, c.x, tol);
    ASSERT_NEAR(d.y, c.y, tol);
    ASSERT_NEAR(d.z, c.z, tol);
  }
  EXPECT_EQ(encode_rgb9e5(make_f3(0.0f)), 0u);
  const float3 big = decode_rgb9e5(encode_rgb9e5(make_f3(1e9f, 0, 0)));
  EXPECT_NEAR(big.x, 65408.0f, 1.0f);  // clamps to the largest representable
}

TEST(Packing, Srgb8RoundTrip) {
  for (int code = 0; code < 256; ++code) {
    const double lin = srgb_decode(code / 255.0);
    const uint32_t e = encode_color_srgb8(make_f3(float(lin), float(lin), float(lin)));
    ASSERT_EQ(e & 0xffu, uint32_t(code));
    ASSERT_EQ((e >> 8) & 0xffu, uint32_t(code));
    ASSERT_EQ((e >> 16) & 0xffu, uint32_t(code));
    ASSERT_NEAR(decode_color_srgb8(e).x, lin, 1e-5);
  }
}

TEST(Packing, SyntheticSceneMaterialsFlagsAndDrops) {
  Scene scene;
  // 2 x 2 base colour texture, top row first: red, green / blue, white.
  scene.textures.push_back(make_texture(2, 2, 3, {1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1}));
  scene.textures.push_back(make_texture(1, 1, 3, {0, 0.5f, 0.25f}));  // MR: G roughness, B metallic
  scene.textures.push_back(make_texture(1, 1, 1, {0.5f}));            // emissive, grey
  Material textured;
  textured.base_color = make_f3(0.5f, 1.0f, 1.0f);
  textured.base_color_texture = 0;
  textured.roughness = 0.8f;
  textured.metallic = 1.0f;
  textured.metallic_roughness_texture = 1;
  textured.emission = make_f3(2.0f, 4.0f, 8.0f);
  textured.emissive_texture = 2;
  scene.materials = {textured, Material{}};

  Mesh a;  // two triangles whose centroid UVs fall on texel centres
  a.positions = {make_f3(0, 0, 0), make_f3(1, 0, 0), make_f3(0, 1, 0),
                 make_f3(5, 5, 5), make_f3(6, 5, 5), make_f3(5, 6, 5)};
  a.normals.assign(6, make_f3(0, 0, 1));
  const float2 red = make_f2(0.25f, 0.25f), blue = make_f2(0.25f, 1.75f);  // 1.75: REPEAT wraps to 0.75
  a.uvs = {red, red, red, blue, blue, blue};
  a.indices = {0, 1, 2, 0, 1, 2, 3, 4, 5};
  a.material_ids = {0, 7, 0};  // 7: out of range -> default material
  Mesh b;
  b.positions = {make_f3(0, 0, 0), make_f3(2, 0, 0), make_f3(0, 0, -3), make_f3(std::nanf(""), 0, 0)};
  b.indices = {0, 1, 2, 0, 1, 3, 0, 0, 1};  // a good one, a NaN one, a degenerate one
  b.material_ids = {1, 1, 1};
  b.displaced = false;
  scene.meshes = {a, b};

  const PackedScene p = pack_scene(scene, PackOptions{});
  ASSERT_EQ(p.prims.size(), 4u);
  EXPECT_EQ(p.dropped_degenerate, 2u);
  // Mesh a: displaced, vertex normals, object 0.
  EXPECT_EQ(p.prims[0].flags, SDF_PRIM_DISPLACED | SDF_PRIM_HAS_NORMALS);
  EXPECT_EQ(p.prims[3].flags, 1u << 8);  // mesh b: object 1, no normals, not displaced
  auto expect_color = [](uint32_t packed, float3 expected, const char* what) {
    const float3 d = decode_color_srgb8(packed);
    EXPECT_NEAR(d.x, expected.x, srgb8_step(expected.x)) << what;
    EXPECT_NEAR(d.y, expected.y, srgb8_step(expected.y)) << what;
    EXPECT_NEAR(d.z, expected.z, srgb8_step(expected.z)) << what;
  };
  expect_color(p.prims[0].base_color, make_f3(0.5f, 0.0f, 0.0f), "factor x red texel");
  expect_color(p.prims[2].base_color, make_f3(0.0f, 0.0f, 1.0f), "factor x blue texel");
  expect_color(p.prims[1].base_color, Material{}.base_color, "default material");
  EXPECT_NEAR(prim_roughness(p.prims[0]), 0.8f * 0.5f, 1e-4f);
  EXPECT_NEAR(prim_metallic(p.prims[0]), 0.25f, 1e-4f);
  const float3 e = prim_emission(p.prims[0]);
  EXPECT_NEAR(e.x, 1.0f, 0.02f);
  EXPECT_NEAR(e.y, 2.0f, 0.02f);
  EXPECT_NEAR(e.z, 4.0f, 0.02f);
  EXPECT_EQ(p.emissive_prims, (std::vector<uint32_t>{0, 2}));
  EXPECT_FALSE(p.warnings.empty());  // the out-of-range material id
  // Bounds over every packed vertex.
  EXPECT_EQ(p.bounds.lo.z, -3.0f);
  EXPECT_EQ(p.bounds.hi.x, 6.0f);
  // The NaN vertex is not in the bounds and no prim holds a NaN.
  for (const PackedPrimitive& q : p.prims)
    for (float v : {q.v0[0], q.v1[0], q.v2[0]}) EXPECT_TRUE(std::isfinite(v));

  PackOptions flat;
  flat.smooth_shading = false;
  flat.max_edge = 0.3f;
  const PackedScene f = pack_scene(scene, flat);
  EXPECT_GT(f.prims.size(), 20u);
  for (const PackedPrimitive& q : f.prims) {
    EXPECT_EQ(q.flags & SDF_PRIM_HAS_NORMALS, 0u);
    for (float3 d : {prim_v1(q) - prim_v0(q), prim_v2(q) - prim_v1(q), prim_v0(q) - prim_v2(q)})
      ASSERT_LE(length(d), 0.3f * 1.0001f);
  }
}

TEST(Packing, TextureFileAndBilinearLookup) {
  std::filesystem::create_directories(SDF_TEST_TMP);
  const std::string path = std::string(SDF_TEST_TMP) + "/two_texels.png";
  const uint8_t px[6] = {0, 64, 255, 200, 128, 0};  // 2 x 1 RGB
  auto out = OIIO::ImageOutput::create(path);
  ASSERT_TRUE(out);
  ASSERT_TRUE(out->open(path, OIIO::ImageSpec(2, 1, 3, OIIO::TypeDesc::UINT8)));
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, px));
  out->close();
  const Texture raw = load_texture_file(path, false), srgb = load_texture_file(path, true);
  ASSERT_EQ(raw.width * raw.height * raw.channels, 6);
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(raw.pixels[size_t(i)], px[i] / 255.0, 1e-6);
    EXPECT_NEAR(srgb.pixels[size_t(i)], srgb_decode(px[i] / 255.0), 1e-6);
  }
  // Texel centres at u = 0.25 and 0.75; halfway between them, and across the
  // REPEAT seam at u = 0, the lookup is the average.
  const float4 t0 = texture_sample_bilinear(raw, 0.25f, 0.5f), mid = texture_sample_bilinear(raw, 0.5f, 0.5f);
  const float4 seam = texture_sample_bilinear(raw, 0.0f, 0.5f),
               q = texture_sample_bilinear(raw, 0.375f, 0.5f);
  EXPECT_NEAR(t0.x, 0.0f, 1e-6f);
  EXPECT_NEAR(t0.y, 64 / 255.0f, 1e-6f);
  EXPECT_NEAR(t0.w, 1.0f, 1e-6f);  // no alpha channel: A = 1
  EXPECT_NEAR(mid.x, 100 / 255.0f, 1e-6f);
  EXPECT_NEAR(seam.z, 127.5f / 255.0f, 1e-6f);
  EXPECT_NEAR(q.x, 50 / 255.0f, 1e-6f);  // a quarter of the way
  const std::string missing = std::string(SDF_TEST_TMP) + "/no_such_texture.png";
  try {
    load_texture_file(missing, true);
    FAIL() << "no error";
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
  }
}

// spot.glb's base colour texture must land in the prims: the GLB is parsed
// here by hand (JSON chunk, binary chunk, accessors, the PNG decoded by OIIO
// from memory), sampled at each centroid UV by this file's own bilinear code.
TEST(Packing, SpotTextureColoursLandInPrims) {
  const std::string path = std::string(SDF_MODELS_DIR) + "/spot.glb";
  std::ifstream in(path, std::ios::binary);
  const std::string glb((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GT(glb.size(), 28u);
  ASSERT_EQ(glb.compare(0, 4, "glTF"), 0);
  auto u32 = [&](size_t at) {
    uint32_t v;
    std::memcpy(&v, glb.data() + at, 4);
    return v;
  };
  const uint32_t json_len = u32(12);
  ASSERT_EQ(u32(16), 0x4E4F534Au);  // "JSON"
  const json j = json::parse(glb.substr(20, json_len));
  const size_t bin_at = 20 + json_len + 8;
  ASSERT_EQ(u32(20 + json_len + 4), 0x004E4942u);  // "BIN\0"
  auto view_bytes = [&](int bv) {
    const json& v = j["bufferViews"][size_t(bv)];
    return glb.data() + bin_at + v.value("byteOffset", size_t(0));
  };

  // The texture image.
  const json& mat = j["materials"][0];
  const int tex = mat["pbrMetallicRoughness"]["baseColorTexture"]["index"];
  const json& image = j["images"][size_t(int(j["textures"][size_t(tex)]["source"]))];
  const int image_view = image["bufferView"];
  OIIO::Filesystem::IOMemReader png(view_bytes(image_view),
                                    size_t(j["bufferViews"][size_t(image_view)]["byteLength"]));
  auto img = OIIO::ImageInput::open("spot_texture.png", nullptr, &png);
  ASSERT_TRUE(img) << OIIO::geterror();
  const int w = img->spec().width, h = img->spec().height, nc = img->spec().nchannels;
  ASSERT_GE(nc, 3);
  std::vector<uint8_t> texels(size_t(w) * size_t(h) * size_t(nc));
  ASSERT_TRUE(img->read_image(0, 0, 0, nc, OIIO::TypeDesc::UINT8, texels.data()));
  std::vector<double> linear(texels.size());
  for (size_t i = 0; i < texels.size(); ++i) linear[i] = srgb_decode(texels[i] / 255.0);
  double factor[3] = {1, 1, 1};
  if (mat["pbrMetallicRoughness"].contains("baseColorFactor"))
    for (int c = 0; c < 3; ++c) factor[c] = mat["pbrMetallicRoughness"]["baseColorFactor"][size_t(c)];
  auto sample = [&](double u, double v, int c) {  // REPEAT, v = 0 top row, texel centres at i + 0.5
    const double x = (u - std::floor(u)) * w - 0.5, y = (v - std::floor(v)) * h - 0.5;
    const double x0 = std::floor(x), y0 = std::floor(y), fx = x - x0, fy = y - y0;
    auto texel = [&](double xi, double yi) {
      const int xx = ((int(xi) % w) + w) % w, yy = ((int(yi) % h) + h) % h;
      return linear[(size_t(yy) * size_t(w) + size_t(xx)) * size_t(nc) + size_t(c)];
    };
    return (texel(x0, y0) * (1 - fx) + texel(x0 + 1, y0) * fx) * (1 - fy) +
           (texel(x0, y0 + 1) * (1 - fx) + texel(x0 + 1, y0 + 1) * fx) * fy;
  };

  // UVs and indices of the one primitive (float VEC2, unsigned short or int).
  const json& prim = j["meshes"][0]["primitives"][0];
  const json& uv_acc = j["accessors"][size_t(int(prim["attributes"]["TEXCOORD_0"]))];
  const json& ix_acc = j["accessors"][size_t(int(prim["indices"]))];
  ASSERT_EQ(int(uv_acc["componentType"]), 5126);
  ASSERT_FALSE(j["bufferViews"][size_t(int(uv_acc["bufferView"]))].contains("byteStride"));
  const char* uv_data = view_bytes(uv_acc["bufferView"]) + uv_acc.value("byteOffset", size_t(0));
  const char* ix_data = view_bytes(ix_acc["bufferView"]) + ix_acc.value("byteOffset", size_t(0));
  const int ix_type = ix_acc["componentType"];
  auto index = [&](size_t i) -> uint32_t {
    if (ix_type == 5123) {
      uint16_t s;
      std::memcpy(&s, ix_data + 2 * i, 2);
      return s;
    }
    uint32_t v;
    std::memcpy(&v, ix_data + 4 * i, 4);
    return v;
  };
  auto uv = [&](uint32_t i, int k) {
    float f;
    std::memcpy(&f, uv_data + 8 * size_t(i) + 4 * size_t(k), 4);
    return double(f);
  };
  const size_t triangles = size_t(ix_acc["count"]) / 3;

  const PackedScene packed = pack_scene(load_gltf(path), PackOptions{});
  ASSERT_EQ(packed.dropped_degenerate, 0u);
  ASSERT_EQ(packed.prims.size(), triangles);
  size_t bad = 0, flipped_differs = 0;
  double worst = 0.0;
  for (size_t t = 0; t < triangles; ++t) {
    double cu = 0, cv = 0;
    for (int k = 0; k < 3; ++k) {
      cu += uv(index(3 * t + size_t(k)), 0) / 3.0;
      cv += uv(index(3 * t + size_t(k)), 1) / 3.0;
    }
    const float3 got = decode_color_srgb8(packed.prims[t].base_color);
    const float g[3] = {got.x, got.y, got.z};
    bool flip_far = false;
    for (int c = 0; c < 3; ++c) {
      const double expected = factor[c] * sample(cu, cv, c);
      const double err = std::abs(g[c] - expected) / srgb8_step(expected);
      worst = std::max(worst, err);
      if (err > 1.0) ++bad;
      // The same lookup with v flipped: shows this test can tell orientations apart.
      if (std::abs(factor[c] * sample(cu, 1.0 - cv, c) - expected) > 4 * srgb8_step(expected))
        flip_far = true;
    }
    if (flip_far) ++flipped_differs;
  }
  EXPECT_EQ(bad, 0u) << "worst error " << worst << " 8-bit steps";
  EXPECT_GT(flipped_differs, triangles / 5) << "the texture is too uniform for this test to mean anything";
}
