// Textures at every hit (texture mode "hit"): the mip pyramid and its
// footprint filtering against brute-force texel averages, a textured quad's
// albedo pass against the texture evaluated analytically per pixel, a normal
// map on a plane against its analytic tangent frame, an alpha cutoff making
// a hole for camera and shadow rays, and centroid mode as before.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/primitive.h"
#include "core/texture_sample.h"
#include "host/render.h"
#include "scene/texture.h"
#include "scene/texture_pool.h"
#include "scene_builder.h"

namespace {

using testscene::add_quad;
using testscene::diffuse;

DisplacementParams no_displacement() { return make_displacement(SDF_OP_SINXYZ, 0.0f, 40.0f, 1, 2.0f, 0.5f, -1.0f, 0); }

sdf::Texture texture8(int w, int h, const std::vector<uint8_t>& rgba, bool srgb) {
  return sdf::texture_from_pixels("test", w, h, 4, 8, rgba.data(), rgba.size(), srgb);
}

std::vector<uint8_t> random_rgba(int w, int h, uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<uint8_t> v(size_t(w) * size_t(h) * 4);
  for (uint8_t& b : v) b = uint8_t(rng() & 0xffu);
  return v;
}

// --- the pyramid and the footprint ------------------------------------------

TEST(TexturesAtHit, MipLevelIsTheBoxAverageOfItsTexels) {
  const int n = 64;
  const std::vector<uint8_t> rgba = random_rgba(n, n, 7);
  for (bool srgb : {false, true}) {
    std::vector<uint32_t> pool;
    const KernelTexture kt = sdf::append_texture_levels(texture8(n, n, rgba, srgb), srgb, pool);
    ASSERT_EQ(kt.level_count, 7u);  // 64 .. 1
    for (uint32_t level = 0; level < kt.level_count; ++level) {
      const int size = n >> level, block = 1 << level;
      for (int j = 0; j < size; j += std::max(1, size / 5))
        for (int i = 0; i < size; i += std::max(1, size / 5)) {
          // Brute force: the mean of the block's level-0 texels, in linear.
          double sum[4] = {0, 0, 0, 0};
          for (int y = j * block; y < (j + 1) * block; ++y)
            for (int x = i * block; x < (i + 1) * block; ++x)
              for (int c = 0; c < 4; ++c) {
                double v = rgba[(size_t(y) * n + size_t(x)) * 4 + size_t(c)] / 255.0;
                sum[c] += (srgb && c < 3) ? double(srgb_to_linear(float(v))) : v;
              }
          // A footprint of `block` texels selects exactly this level; the
          // lookup at the texel's centre is the texel.
          const float footprint = float(block);
          const float lod = tex_level_of_footprint(kt, footprint);
          ASSERT_FLOAT_EQ(lod, float(level));
          const float4 got =
              tex_sample_trilinear(kt, pool.data(), lod, (float(i) + 0.5f) / float(size), (float(j) + 0.5f) / float(size));
          const float g[4] = {got.x, got.y, got.z, got.w};
          for (int c = 0; c < 4; ++c) {
            const double want = sum[c] / double(block * block);
            // One 8-bit rounding of the stored level (in sRGB for colour: its
            // step in linear is at most 1/255 * 12.92^-1 .. 2.4-ish times 1/255).
            const double tol = (srgb && c < 3) ? 0.6 / 255.0 * 2.5 : 0.51 / 255.0;
            ASSERT_NEAR(g[c], want, tol) << "srgb " << srgb << " level " << level << " texel " << i << "," << j
                                         << " channel " << c;
          }
        }
    }
  }
}

TEST(TexturesAtHit, TrilinearBlendsTheTwoLevelsAroundTheFootprint) {
  const int n = 32;
  const std::vector<uint8_t> rgba = random_rgba(n, n, 11);
  std::vector<uint32_t> pool;
  const KernelTexture kt = sdf::append_texture_levels(texture8(n, n, rgba, false), false, pool);
  const float u = 0.37f, v = 0.61f;
  const float footprint = 2.0f * std::sqrt(2.0f);  // level 1.5
  const float lod = tex_level_of_footprint(kt, footprint);
  ASSERT_NEAR(lod, 1.5f, 1e-6f);
  const float4 a = tex_sample_level(kt, pool.data(), 1, u, v), b = tex_sample_level(kt, pool.data(), 2, u, v);
  const float4 m = tex_sample_trilinear(kt, pool.data(), lod, u, v);
  EXPECT_NEAR(m.x, 0.5f * (a.x + b.x), 1e-6f);
  EXPECT_NEAR(m.w, 0.5f * (a.w + b.w), 1e-6f);
  // Beyond the coarsest level: the 1x1 mean; magnified: level 0.
  EXPECT_EQ(tex_level_of_footprint(kt, 1e6f), float(kt.level_count - 1));
  EXPECT_EQ(tex_level_of_footprint(kt, 0.25f), 0.0f);
}

TEST(TexturesAtHit, FootprintCountsTexelsOverTheTrianglesUvDensity) {
  KernelTexture kt{};
  kt.width = 256;
  kt.height = 64;
  kt.level_count = 9;
  // A triangle of world area 2 whose UVs cover area 0.5: 0.25 UV per world
  // unit^2, so sqrt(0.25 * 256 * 64) = 64 texels per world unit; the filter
  // is SDF_TEX_FOOTPRINT_SCALE (half) of the width: 0.5 * 0.5 * 64 = 16.
  EXPECT_NEAR(tex_footprint_texels(kt, 0.5f, 0.25f), 16.0f, 1e-4f);
  EXPECT_NEAR(tex_level_of_footprint(kt, tex_footprint_texels(kt, 0.5f, 0.25f)), 4.0f, 1e-5f);
}

TEST(TexturesAtHit, WrapModes) {
  EXPECT_EQ(wrap_texel(-1, 4, SDF_WRAP_REPEAT), 3);
  EXPECT_EQ(wrap_texel(5, 4, SDF_WRAP_REPEAT), 1);
  EXPECT_EQ(wrap_texel(-1, 4, SDF_WRAP_CLAMP), 0);
  EXPECT_EQ(wrap_texel(9, 4, SDF_WRAP_CLAMP), 3);
  EXPECT_EQ(wrap_texel(4, 4, SDF_WRAP_MIRROR), 3);
  EXPECT_EQ(wrap_texel(-1, 4, SDF_WRAP_MIRROR), 0);
  EXPECT_EQ(wrap_texel(8, 4, SDF_WRAP_MIRROR), 0);
}

// --- renders -----------------------------------------------------------------

// The quad z = 0, x and y in [-1, 1], seen straight on by an orthographic
// camera whose view is exactly the quad: pixel (x, y) (y from the top)
// covers UVs u = (x + [0, 1]) / W, v = (y + [0, 1]) / H.
const int kSize = 64;

sdf::Scene quad_scene(const sdf::Material& m, const sdf::Texture& tex) {
  sdf::Scene s;
  s.textures.push_back(tex);
  add_quad(s, make_f3(-1.0f, -1.0f, 0.0f), make_f3(2.0f, 0.0f, 0.0f), make_f3(0.0f, 2.0f, 0.0f), m);
  s.meshes[0].uvs = {make_f2(0.0f, 1.0f), make_f2(1.0f, 1.0f), make_f2(1.0f, 0.0f), make_f2(0.0f, 0.0f)};
  testscene::black_environment(s);
  s.camera = testscene::camera(make_f3(0.0f, 0.0f, 5.0f), make_f3(0.0f), make_f3(0.0f, 1.0f, 0.0f), 40.0f);
  s.camera->projection = sdf::Projection::Orthographic;
  s.camera->ortho_scale = 2.0f;
  return s;
}

sdf::RenderSettings quad_settings(sdf::TextureMode mode, int spp) {
  sdf::RenderSettings rs;
  rs.width = rs.height = kSize;
  rs.spp = spp;
  rs.bounces = 0;
  rs.mode = sdf::RenderMode::Triangles;
  rs.texture_mode = mode;
  rs.transparent_background = true;
  return rs;
}

// The test's own bilinear lookup (REPEAT, texel centres at (i + 0.5) / n) of
// the texture's linear values.
double bilinear(const sdf::Texture& t, int c, double u, double v) {
  double x = u * t.width - 0.5, y = v * t.height - 0.5;
  double fx = std::floor(x), fy = std::floor(y), tx = x - fx, ty = y - fy;
  auto at = [&](int i, int j) {
    i = ((i % t.width) + t.width) % t.width;
    j = ((j % t.height) + t.height) % t.height;
    return double(t.pixels[(size_t(j) * size_t(t.width) + size_t(i)) * size_t(t.channels) + size_t(c)]);
  };
  int x0 = int(fx), y0 = int(fy);
  return (at(x0, y0) * (1 - tx) + at(x0 + 1, y0) * tx) * (1 - ty) + (at(x0, y0 + 1) * (1 - tx) + at(x0 + 1, y0 + 1) * tx) * ty;
}

TEST(TexturesAtHit, TexturedQuadAlbedoIsTheTextureAtEveryPixel) {
  // 4 x 4 sRGB texels magnified 16 times: the lookups stay on level 0, and
  // the mean of the (piecewise) bilinear texture over a pixel is its value at
  // the pixel's centre wherever no texel-centre line crosses the pixel.
  const std::vector<uint8_t> rgba = random_rgba(4, 4, 3);
  const sdf::Texture tex = texture8(4, 4, rgba, true);
  sdf::Material m = diffuse(1.0f);
  m.base_color = make_f3(1.0f, 0.5f, 0.25f);
  m.base_color_texture = 0;
  const sdf::Scene s = quad_scene(m, tex);
  const sdf::Image img = sdf::render(s, quad_settings(sdf::TextureMode::Hit, 64), no_displacement());
  const float factor[3] = {1.0f, 0.5f, 0.25f};
  size_t checked = 0;
  double worst = 0.0;
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      // Texel centres sit on pixel boundaries 8 + 16k: pixels 7, 8, 23, 24, ... straddle kinks.
      if ((x % 16 == 7 || x % 16 == 8) || (y % 16 == 7 || y % 16 == 8)) continue;
      const double u = (x + 0.5) / kSize, v = (y + 0.5) / kSize;
      for (int c = 0; c < 3; ++c) {
        const double want = factor[c] * bilinear(tex, c, u, v);
        const double got = img.albedo[(size_t(y) * kSize + size_t(x)) * 3 + size_t(c)];
        worst = std::max(worst, std::fabs(got - want));
        ASSERT_NEAR(got, want, 0.01) << "pixel " << x << "," << y << " channel " << c;
      }
      ++checked;
    }
  EXPECT_GT(checked, 3000u);
  EXPECT_LT(worst, 0.01);
}

TEST(TexturesAtHit, CentroidModeKeepsOneColourPerTriangle) {
  const std::vector<uint8_t> rgba = random_rgba(4, 4, 3);
  const sdf::Texture tex = texture8(4, 4, rgba, true);
  sdf::Material m = diffuse(1.0f);
  m.base_color_texture = 0;
  const sdf::Scene s = quad_scene(m, tex);
  const sdf::Image img = sdf::render(s, quad_settings(sdf::TextureMode::Centroid, 4), no_displacement());
  // The triangle below the quad's diagonal X = Y (pixels x + y > W) has its
  // centroid at UV (2/3, 2/3); its colour is the texture there, everywhere on it.
  const double want = bilinear(tex, 0, 2.0 / 3.0, 2.0 / 3.0);
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x)
      if (x + y > kSize + 2) {
        ASSERT_NEAR(img.albedo[(size_t(y) * kSize + size_t(x)) * 3], want, 2e-2) << x << "," << y;
      }
}

sdf::Texture constant_normal_map(uint8_t r, uint8_t g, uint8_t b) {
  const std::vector<uint8_t> px = {r, g, b, 255};
  return texture8(1, 1, px, false);
}

float3 expected_mapped(float3 t, float3 bt, float3 n, uint8_t r, uint8_t g, uint8_t b, float scale) {
  const float x = (r / 255.0f * 2.0f - 1.0f) * scale, y = (g / 255.0f * 2.0f - 1.0f) * scale, z = b / 255.0f * 2.0f - 1.0f;
  return normalize(t * x + bt * y + n * z);
}

void expect_shading_normal(const sdf::Image& img, float3 want) {
  for (int y = 2; y < kSize - 2; y += 3)
    for (int x = 2; x < kSize - 2; x += 3) {
      const float* n = &img.shading_normal[(size_t(y) * kSize + size_t(x)) * 3];
      ASSERT_NEAR(n[0], want.x, 2e-3f) << x << "," << y;
      ASSERT_NEAR(n[1], want.y, 2e-3f) << x << "," << y;
      ASSERT_NEAR(n[2], want.z, 2e-3f) << x << "," << y;
    }
}

TEST(TexturesAtHit, NormalMapOnAPlaneFollowsTheAnalyticTangentFrame) {
  const uint8_t r = 200, g = 90, b = 220;
  sdf::Material m = diffuse(0.5f);
  m.normal_texture = 0;
  m.normal_scale = 0.8f;
  {
    // Computed tangents: T = dp/du = +x; v grows downwards in the image
    // (towards -y), so the bitangent -dp/dv = +y; N = +z.
    const sdf::Scene s = quad_scene(m, constant_normal_map(r, g, b));
    const sdf::Image img = sdf::render(s, quad_settings(sdf::TextureMode::Hit, 1), no_displacement());
    expect_shading_normal(img, expected_mapped(make_f3(1, 0, 0), make_f3(0, 1, 0), make_f3(0, 0, 1), r, g, b, 0.8f));
  }
  {
    // The file's TANGENT: T = +y with w = -1, so B = cross(N, T) * w = +x.
    sdf::Scene s = quad_scene(m, constant_normal_map(r, g, b));
    s.meshes[0].tangents.assign(4, make_f4(0.0f, 1.0f, 0.0f, -1.0f));
    const sdf::Image img = sdf::render(s, quad_settings(sdf::TextureMode::Hit, 1), no_displacement());
    expect_shading_normal(img, expected_mapped(make_f3(0, 1, 0), make_f3(1, 0, 0), make_f3(0, 0, 1), r, g, b, 0.8f));
  }
  {
    // Centroid mode has no normal maps: the face normal.
    const sdf::Scene s = quad_scene(m, constant_normal_map(r, g, b));
    const sdf::Image img = sdf::render(s, quad_settings(sdf::TextureMode::Centroid, 1), no_displacement());
    expect_shading_normal(img, make_f3(0, 0, 1));
  }
}

// Alpha 0 on the left half (u < 0.5), 1 on the right; a 2 x 1 texture with
// CLAMP wrap ramps between u = 0.25 and 0.75.
sdf::Texture half_mask() {
  const std::vector<uint8_t> px = {255, 255, 255, 0, 255, 255, 255, 255};
  sdf::Texture t = texture8(2, 1, px, true);
  t.wrap_s = t.wrap_t = sdf::TextureWrap::ClampToEdge;
  return t;
}

TEST(TexturesAtHit, AlphaCutoffMakesAHoleForCameraRays) {
  sdf::Material m = diffuse(0.7f);
  m.base_color_texture = 0;
  m.alpha_mask = true;
  m.alpha_cutoff = 0.5f;
  const sdf::Scene s = quad_scene(m, half_mask());
  const sdf::Image hit = sdf::render(s, quad_settings(sdf::TextureMode::Hit, 4), no_displacement());
  const sdf::Image centroid = sdf::render(s, quad_settings(sdf::TextureMode::Centroid, 4), no_displacement());
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      const size_t i = size_t(y) * kSize + size_t(x);
      if (x < kSize / 2 - 1) {
        ASSERT_EQ(hit.color[i * 4 + 3], 0.0f) << x << "," << y;
      }
      if (x > kSize / 2) {
        ASSERT_EQ(hit.color[i * 4 + 3], 1.0f) << x << "," << y;
      }
      ASSERT_EQ(centroid.color[i * 4 + 3], 1.0f);  // no alpha test in centroid mode
    }
}

TEST(TexturesAtHit, AlphaCutoffLetsShadowRaysThrough) {
  // A sunlit floor y = 0 and, at y = 1 over its centre, a masked card that
  // the camera does not see: it shadows the floor only where it is opaque.
  auto scene = [](bool with_card) {
    sdf::Scene s;
    s.textures.push_back(half_mask());
    add_quad(s, make_f3(-5.0f, 0.0f, 5.0f), make_f3(10.0f, 0.0f, 0.0f), make_f3(0.0f, 0.0f, -10.0f), diffuse(0.8f));
    if (with_card) {
      sdf::Material m = diffuse(0.0f);
      m.base_color_texture = 0;
      m.alpha_mask = true;
      m.alpha_cutoff = 0.5f;
      // x in [-1, 1] (u = (x + 1) / 2: a hole for x < 0), z in [-1, 1].
      int c = add_quad(s, make_f3(-1.0f, 1.0f, 1.0f), make_f3(2.0f, 0.0f, 0.0f), make_f3(0.0f, 0.0f, -2.0f), m);
      s.meshes[size_t(c)].uvs = {make_f2(0, 0), make_f2(1, 0), make_f2(1, 1), make_f2(0, 1)};
      s.meshes[size_t(c)].visible_camera = false;
    }
    testscene::sun_from_above(s, 3.0f);
    return s;
  };
  sdf::RenderSettings rs;
  rs.width = rs.height = 48;
  rs.spp = 2;
  rs.bounces = 1;
  rs.mode = sdf::RenderMode::Triangles;
  const sdf::Image bare = sdf::render(scene(false), rs, no_displacement());
  const sdf::Image card = sdf::render(scene(true), rs, no_displacement());
  size_t lit = 0, dark = 0;
  const double t = 4.0 * std::tan(3.14159265358979 / 6.0);
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 48; ++x) {
      const double X = (x + 0.5 - 24.0) / 24.0 * t, Z = (y + 0.5 - 24.0) / 24.0 * t;
      if (std::fabs(Z) > 0.9) continue;
      const size_t i = size_t(y) * 48 + size_t(x);
      if (X > -0.9 && X < -0.6) {  // under the hole: the sun gets through
        EXPECT_GT(card.color[i * 4], 0.1f) << x << "," << y;
        ++lit;
      } else if (X > 0.1 && X < 0.9) {  // under the opaque half: shadow
        EXPECT_EQ(card.color[i * 4], 0.0f) << x << "," << y;
        EXPECT_GT(bare.color[i * 4], 0.1f);
        ++dark;
      }
    }
  EXPECT_GT(lit, 20u);
  EXPECT_GT(dark, 50u);
}

TEST(TexturesAtHit, TextureModeNames) {
  sdf::TextureMode m;
  ASSERT_TRUE(sdf::parse_texture_mode_name("centroid", m));
  EXPECT_EQ(m, sdf::TextureMode::Centroid);
  ASSERT_TRUE(sdf::parse_texture_mode_name("hit", m));
  EXPECT_EQ(m, sdf::TextureMode::Hit);
  EXPECT_FALSE(sdf::parse_texture_mode_name("nearest", m));
  EXPECT_EQ(sdf::RenderSettings{}.texture_mode, sdf::TextureMode::Hit);
}

}  // namespace
