// The environment's world-to-map rotation: with the rotation documented for
// Blender's world (Scene.set_environment), every world direction reads the
// texel that Blender's own equirectangular formula picks (EEVEE's
// node_tex_environment_equirectangular: u = 0.5 - atan2(y, x) / 2 pi,
// v = 0.5 + atan2(z, hypot(x, y)) / pi, v = 1 the top row), and the
// importance sampler's directions come from the texel it chose.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/lights.h"
#include "core/sampling.h"
#include "host/kernel_data_builder.h"

namespace {

constexpr double kPi = 3.14159265358979323846;
const float kBlender[9] = {0, -1, 0, 0, 0, 1, -1, 0, 0};  // map (x, y, z) = (-y_b, z_b, -x_b)

struct Map {
  int w = 48, h = 24;
  std::vector<float> rgb, marginal, conditional;
  KernelEnvironment env{};
};

// Texel k holds radiance (k + 1, 0, 0) so a lookup names its texel.
void make_map(Map& m, bool rotated) {
  m.rgb.assign(size_t(m.w * m.h * 3), 0.0f);
  for (int k = 0; k < m.w * m.h; ++k) m.rgb[size_t(k) * 3] = float(k + 1);
  m.env.pixels = m.rgb.data();
  m.env.width = m.w;
  m.env.height = m.h;
  m.env.strength = 1.0f;
  m.env.inv_mean_weight = sdf::build_env_cdf(m.rgb, m.w, m.h, m.marginal, m.conditional);
  m.env.marginal = m.marginal.data();
  m.env.conditional = m.conditional.data();
  m.env.sampled = 1;
  m.env.rotated = rotated ? 1 : 0;
  for (int i = 0; i < 9; ++i) m.env.rotation[i] = kBlender[i];
}

// Blender's texel for a Z-up direction, or -1 within 1e-4 of a texel edge.
int blender_texel(double x, double y, double z, int w, int h) {
  double u = 0.5 - std::atan2(y, x) / (2.0 * kPi);
  double v = 0.5 + std::atan2(z, std::hypot(x, y)) / kPi;
  u -= std::floor(u);
  double col = u * w, row = (1.0 - v) * h;  // rows top first: v = 1 is row 0
  if (std::fabs(col - std::round(col)) < 1e-3 || std::fabs(row - std::round(row)) < 1e-3) return -1;
  return int(row) * w + int(col);
}

TEST(EnvironmentRotation, BlenderDirectionsReadBlendersTexels) {
  Map m;
  make_map(m, true);
  int checked = 0;
  for (uint32_t i = 0; i < 20000; ++i) {
    RngState s = rng_init(i, 0u, 99u);
    float3 d = sample_uniform_sphere(make_f2(u32_to_unit_float(rng_hash(s, 0)), u32_to_unit_float(rng_hash(s, 1))));
    int k = blender_texel(d.x, d.y, d.z, m.w, m.h);
    if (k < 0) continue;
    ASSERT_EQ(env_eval(m.env, d).x, float(k + 1)) << "direction " << d.x << " " << d.y << " " << d.z;
    checked++;
  }
  EXPECT_GT(checked, 19000);
  // Landmarks: +X (Blender's front) is the centre column, +Y a quarter to the
  // left of it, +Z the top row.
  // (Slightly off the texel edges the exact axes fall on: u grows clockwise seen from above.)
  EXPECT_EQ(int(env_eval(m.env, normalize(make_f3(1.0f, -0.05f, 0.01f))).x) - 1, (m.h / 2 - 1) * m.w + m.w / 2);
  EXPECT_EQ((int(env_eval(m.env, normalize(make_f3(0.05f, 1.0f, 0.01f))).x) - 1) % m.w, m.w / 4);
  EXPECT_LT(int(env_eval(m.env, make_f3(0.0f, 0.0f, 1.0f)).x) - 1, m.w);
  // Without the rotation +Z is on the horizon row, not the top one.
  Map plain;
  make_map(plain, false);
  EXPECT_GT(int(env_eval(plain.env, make_f3(0.0f, 0.0f, 1.0f)).x) - 1, m.w * (m.h / 2 - 1));
}

TEST(EnvironmentRotation, SampledDirectionsComeFromTheSampledTexel) {
  Map m;
  make_map(m, true);
  for (uint32_t i = 0; i < 5000; ++i) {
    RngState s = rng_init(i, 1u, 5u);
    LightSample ls;
    ASSERT_TRUE(env_sample(m.env, make_f2(u32_to_unit_float(rng_hash(s, 0)), u32_to_unit_float(rng_hash(s, 1))), ls));
    int k = blender_texel(ls.wi.x, ls.wi.y, ls.wi.z, m.w, m.h);
    if (k < 0) continue;
    // The weight is the texel's radiance over the pdf, and the pdf is what MIS sees for that direction.
    ASSERT_NEAR(ls.weight.x * ls.pdf, float(k + 1), 1e-3f * float(k + 1));
    ASSERT_NEAR(env_pdf(m.env, ls.wi), ls.pdf, 1e-3f * ls.pdf);
  }
}

}  // namespace
