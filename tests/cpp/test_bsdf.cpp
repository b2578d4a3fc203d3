// BSDF and sampling tests against analytic values and independent numerical
// integration: energy (white furnace), pdf normalisation, sampled
// distribution vs pdf (chi-square), weight = eval / pdf, reciprocity, the
// Lambert limit, and the warps and generator in sampling.h.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/bsdf.h"
#include "core/sampling.h"

namespace {

constexpr double kPi = 3.14159265358979323846;

float3 dir_from_cos(float mu, float phi = 0.0f) {
  float s = std::sqrt(std::max(0.0f, 1.0f - mu * mu));
  return make_f3(s * std::cos(phi), s * std::sin(phi), mu);
}

struct Estimate {
  double mean, stderr_;
};

// Hemispherical albedo of f*cos for view cosine mu, by BSDF sampling
// (importance sampled: low variance, and it exercises sample + pdf + eval).
Estimate albedo_mc(const BsdfParams& b, float mu, int n, uint32_t seed) {
  float3 wo = dir_from_cos(mu);
  RngState rng = rng_init(seed, 0, 7);
  double s = 0, s2 = 0;
  for (int i = 0; i < n; ++i) {
    float2 u = rng_next_float2(rng);
    float ul = rng_next_float(rng);
    float3 wi;
    float pdf;
    float3 w = bsdf_sample_local(b, wo, u, ul, wi, pdf);
    double v = luminance(w);
    s += v;
    s2 += v * v;
  }
  double m = s / n;
  return {m, std::sqrt(std::max(0.0, s2 / n - m * m) / n)};
}

BsdfParams params(float base, float rough, float metal) {
  return make_bsdf_params(make_f3(base), rough, metal);
}

// Integral over the sphere of g(wi), in a frame around `axis` with polar
// angle theta = pi t^2, so samples crowd around the axis (a peaky lobe).
template <class G>
double sphere_integral(float3 axis, int nt, int np, G g) {
  double sum = 0;
  for (int i = 0; i < nt; ++i) {
    double t = (i + 0.5) / nt;
    double theta = kPi * t * t, dtheta = 2.0 * kPi * t / nt;
    for (int j = 0; j < np; ++j) {
      double phi = 2.0 * kPi * (j + 0.5) / np;
      float3 local = make_f3(float(std::sin(theta) * std::cos(phi)), float(std::sin(theta) * std::sin(phi)),
                             float(std::cos(theta)));
      sum += g(to_world(local, axis)) * std::sin(theta) * dtheta * (2.0 * kPi / np);
    }
  }
  return sum;
}

float3 reflect_z(float3 wo) { return make_f3(-wo.x, -wo.y, wo.z); }

}  // namespace

// White furnace: no material reflects more than it receives, for any view
// angle, roughness and metalness (MC, 3 sigma plus the coat table's 0.3%).
TEST(BsdfEnergy, WhiteFurnaceNeverExceedsOne) {
  const float roughs[] = {0.0f, 0.05f, 0.15f, 0.3f, 0.5f, 0.75f, 1.0f};
  const float metals[] = {0.0f, 0.5f, 1.0f};
  const float mus[] = {1.0f, 0.7f, 0.4f, 0.15f, 0.05f};
  uint32_t seed = 1;
  for (float r : roughs)
    for (float m : metals)
      for (float mu : mus) {
        Estimate e = albedo_mc(params(1.0f, r, m), mu, 20000, seed++);
        EXPECT_LE(e.mean, 1.0 + 3.0 * e.stderr_ + 4e-3)
            << "roughness " << r << " metallic " << m << " mu " << mu;
        EXPECT_GT(e.mean, 0.25) << "roughness " << r << " metallic " << m << " mu " << mu;
      }
}

// The Fresnel-coupled diffuse makes a white dielectric lossless at every
// angle and roughness, which the integrator's furnace test relies on.
TEST(BsdfEnergy, WhiteDielectricIsLossless) {
  uint32_t seed = 100;
  for (float r : {0.0f, 0.2f, 0.5f, 1.0f})
    for (float mu : {1.0f, 0.5f, 0.2f, 0.05f}) {
      Estimate e = albedo_mc(params(1.0f, r, 0.0f), mu, 40000, seed++);
      EXPECT_NEAR(e.mean, 1.0, 4.0 * e.stderr_ + 4e-3) << "roughness " << r << " mu " << mu;
    }
}

// Single-scattering GGX at alpha = 1 has a uniform D = 1/pi; at normal
// incidence the albedo of a white metal is 1 - ln 2 in closed form. Checked
// by quadrature of bsdf_eval alone (no sampling involved).
TEST(BsdfEnergy, RoughMetalNormalIncidenceIsOneMinusLn2) {
  BsdfParams b = params(1.0f, 1.0f, 1.0f);
  float3 wo = make_f3(0.0f, 0.0f, 1.0f);
  double e = sphere_integral(wo, 2000, 64, [&](float3 wi) { return double(bsdf_eval_local(b, wo, wi).x); });
  EXPECT_NEAR(e, 1.0 - std::log(2.0), 1e-3);
}

// The tabulated coat albedo E(mu, alpha) against a fresh integral of the
// Fd-weighted GGX lobe (a mis-indexed or stale table fails here).
TEST(BsdfEnergy, CoatTableMatchesIntegral) {
  for (float r : {0.1f, 0.4f, 0.9f})
    for (float mu : {0.9f, 0.5f, 0.2f}) {
      BsdfParams b = params(1.0f, r, 0.0f);
      float3 wo = dir_from_cos(mu);
      double e = sphere_integral(reflect_z(wo), 1500, 256, [&](float3 wi) {
        if (wi.z <= 0.0f) return 0.0;
        float3 h = normalize(wo + wi);
        double fd = 0.04 + 0.96 * schlick_weight(dot(wo, h));
        return fd * ggx_d(h, b.alpha) * ggx_g2(wo, wi, b.alpha) / (4.0 * wo.z);
      });
      EXPECT_NEAR(coat_albedo(mu, b.alpha), e, 3e-3) << "roughness " << r << " mu " << mu;
    }
}

// bsdf_pdf is a density over the whole sphere: it integrates to 1.
TEST(BsdfSampling, PdfIntegratesToOne) {
  for (float r : {0.05f, 0.2f, 0.5f, 1.0f})
    for (float m : {0.0f, 1.0f})
      for (float mu : {1.0f, 0.6f, 0.2f}) {
        BsdfParams b = params(0.7f, r, m);
        float3 wo = dir_from_cos(mu);
        double total = sphere_integral(reflect_z(wo), 1200, 384,
                                       [&](float3 wi) { return double(bsdf_pdf_local(b, wo, wi)); });
        EXPECT_NEAR(total, 1.0, 4e-3) << "roughness " << r << " metallic " << m << " mu " << mu;
      }
}

// The sampler draws from the density bsdf_pdf claims: chi-square over a
// (cos theta, phi) grid of the upper hemisphere plus one bin for "below".
TEST(BsdfSampling, SampledDistributionMatchesPdf) {
  const int nt = 12, np = 24, n = 200000;
  for (float r : {0.3f, 0.7f})
    for (float mu : {0.9f, 0.4f}) {
      BsdfParams b = params(0.6f, r, 0.3f);
      float3 wo = dir_from_cos(mu, 0.3f);
      std::vector<double> observed(nt * np + 1, 0.0), expected(nt * np + 1, 0.0);
      RngState rng = rng_init(17, 3, 5);
      for (int i = 0; i < n; ++i) {
        float2 u = rng_next_float2(rng);
        float ul = rng_next_float(rng);
        float3 wi;
        float pdf;
        bsdf_sample_local(b, wo, u, ul, wi, pdf);
        if (wi.z <= 0.0f) {
          observed[nt * np] += 1;
          continue;
        }
        int it = std::min(int(wi.z * nt), nt - 1);
        double phi = std::atan2(wi.y, wi.x);
        if (phi < 0) phi += 2 * kPi;
        int ip = std::min(int(phi / (2 * kPi) * np), np - 1);
        observed[it * np + ip] += 1;
      }
      // Expected counts: midpoint rule, 16 x 16 sub-cells per bin (uniform in cos theta and phi).
      double above = 0;
      for (int it = 0; it < nt; ++it)
        for (int ip = 0; ip < np; ++ip) {
          double acc = 0;
          for (int a = 0; a < 16; ++a)
            for (int c = 0; c < 16; ++c) {
              double z = (it + (a + 0.5) / 16) / nt, phi = 2 * kPi * (ip + (c + 0.5) / 16) / np;
              double s = std::sqrt(1 - z * z);
              float3 wi = make_f3(float(s * std::cos(phi)), float(s * std::sin(phi)), float(z));
              acc += bsdf_pdf_local(b, wo, wi);
            }
          double e = acc / 256.0 * (1.0 / nt) * (2 * kPi / np) * n;
          expected[it * np + ip] = e;
          above += e;
        }
      expected[nt * np] = n - above;
      double chi2 = 0;
      int dof = -1;
      for (size_t k = 0; k < observed.size(); ++k) {
        if (expected[k] < 20) continue;
        chi2 += (observed[k] - expected[k]) * (observed[k] - expected[k]) / expected[k];
        ++dof;
      }
      ASSERT_GT(dof, 50);
      // Far tail of chi-square(dof); quadrature error in `expected` is below 1e-3 relative.
      EXPECT_LT(chi2, dof + 6.0 * std::sqrt(2.0 * dof))
          << "roughness " << r << " mu " << mu << " dof " << dof;
    }
}

// For sampled directions: weight = eval / pdf and pdf = bsdf_pdf (world-space API).
TEST(BsdfSampling, WeightIsEvalOverPdf) {
  float3 n = normalize(make_f3(0.3f, 0.8f, -0.5f));
  RngState rng = rng_init(5, 0, 0);
  for (int i = 0; i < 2000; ++i) {
    BsdfParams b = make_bsdf_params(make_f3(0.9f, 0.5f, 0.2f), rng_next_float(rng), rng_next_float(rng));
    float3 wo = to_world(sample_cosine_hemisphere(rng_next_float2(rng)), n);
    if (dot(wo, n) < 1e-3f) continue;
    float3 wi;
    float pdf;
    float3 w = bsdf_sample(b, n, wo, rng_next_float2(rng), rng_next_float(rng), wi, pdf);
    if (max_component(w) == 0.0f) continue;
    float3 f = bsdf_eval(b, n, wo, wi);
    float p = bsdf_pdf(b, n, wo, wi);
    EXPECT_NEAR(p, pdf, 1e-3f * pdf);
    EXPECT_NEAR(w.x, f.x / p, 1e-3f * (f.x / p) + 1e-6f);
    EXPECT_NEAR(w.z, f.z / p, 1e-3f * (f.z / p) + 1e-6f);
  }
}

// f(wo, wi) = f(wi, wo); bsdf_eval includes cos(wi), so divide it out.
TEST(BsdfSampling, Reciprocity) {
  RngState rng = rng_init(9, 0, 0);
  for (int i = 0; i < 5000; ++i) {
    BsdfParams b = make_bsdf_params(make_f3(0.8f, 0.3f, 0.6f), rng_next_float(rng), rng_next_float(rng));
    float3 wo = sample_uniform_sphere(rng_next_float2(rng)), wi = sample_uniform_sphere(rng_next_float2(rng));
    wo.z = std::fabs(wo.z) + 1e-3f;
    wi.z = std::fabs(wi.z) + 1e-3f;
    wo = normalize(wo);
    wi = normalize(wi);
    float3 a = bsdf_eval_local(b, wo, wi) / wi.z, c = bsdf_eval_local(b, wi, wo) / wo.z;
    EXPECT_NEAR(a.x, c.x, 2e-4f * std::max(a.x, 1.0f));
    EXPECT_NEAR(a.y, c.y, 2e-4f * std::max(a.y, 1.0f));
  }
}

// specular = 0, metallic = 0: exactly Lambert, and cosine sampling makes
// every sample's weight the albedo itself.
TEST(BsdfSampling, LambertOnlyEqualsAlbedo) {
  BsdfParams b = make_bsdf_params(make_f3(0.8f, 0.5f, 0.25f), 0.6f, 0.0f);
  b.specular = 0.0f;
  RngState rng = rng_init(2, 0, 0);
  for (int i = 0; i < 1000; ++i) {
    float3 wo = sample_cosine_hemisphere(rng_next_float2(rng));
    float3 wi;
    float pdf;
    float3 w = bsdf_sample_local(b, wo, rng_next_float2(rng), rng_next_float(rng), wi, pdf);
    ASSERT_GT(wi.z, 0.0f);
    EXPECT_NEAR(pdf, wi.z / kPi, 1e-5);
    EXPECT_NEAR(w.x, 0.8f, 1e-5f);
    EXPECT_NEAR(w.y, 0.5f, 1e-5f);
    EXPECT_NEAR(w.z, 0.25f, 1e-5f);
    float3 f = bsdf_eval_local(b, wo, wi);
    EXPECT_NEAR(f.x, 0.8 / kPi * wi.z, 1e-6);
  }
}

// Never NaN or Inf, including degenerate and grazing configurations.
TEST(BsdfSampling, FiniteEverywhere) {
  RngState rng = rng_init(4, 0, 0);
  for (int i = 0; i < 20000; ++i) {
    BsdfParams b = make_bsdf_params(make_f3(rng_next_float(rng)), i % 7 == 0 ? 0.0f : rng_next_float(rng),
                                    i % 5 == 0 ? 1.0f : rng_next_float(rng));
    float3 wo = sample_uniform_sphere(rng_next_float2(rng));
    if (i % 11 == 0) wo = normalize(make_f3(1.0f, 0.0f, 1e-6f));  // grazing
    float3 wi;
    float pdf;
    float3 w = bsdf_sample_local(b, wo, rng_next_float2(rng), rng_next_float(rng), wi, pdf);
    float3 f = bsdf_eval_local(b, wo, wi);
    float p = bsdf_pdf_local(b, wo, wi);
    ASSERT_TRUE(std::isfinite(w.x) && std::isfinite(w.y) && std::isfinite(w.z) && std::isfinite(pdf));
    ASSERT_TRUE(std::isfinite(f.x) && std::isfinite(p));
    ASSERT_GE(w.x, 0.0f);
  }
}

// --- sampling.h ---------------------------------------------------------------

TEST(RngAndWarps, GeneratorIsUniformAndDeterministic) {
  RngState a = rng_init(123, 4, 9), b = rng_init(123, 4, 9), c = rng_init(124, 4, 9);
  double sum = 0, lag = 0;
  float prev = 0.5f;
  int same = 0;
  const int n = 100000;
  for (int i = 0; i < n; ++i) {
    float x = rng_next_float(a);
    ASSERT_GE(x, 0.0f);
    ASSERT_LT(x, 1.0f);
    ASSERT_EQ(x, rng_next_float(b));
    if (x == rng_next_float(c)) ++same;
    sum += x;
    lag += (x - 0.5) * (prev - 0.5);
    prev = x;
  }
  EXPECT_NEAR(sum / n, 0.5, 4e-3);
  EXPECT_NEAR(lag / n, 0.0, 3e-3);  // successive dimensions uncorrelated (var of the product: 1/144)
  EXPECT_LT(same, 5);
  // Neighbouring pixels at the same dimension are uncorrelated too.
  double cross = 0;
  for (uint32_t p = 0; p < uint32_t(n); ++p)
    cross += (u32_to_unit_float(rng_hash(rng_init(p, 0, 0), 3)) - 0.5) *
             (u32_to_unit_float(rng_hash(rng_init(p + 1, 0, 0), 3)) - 0.5);
  EXPECT_NEAR(cross / n, 0.0, 3e-3);
}

TEST(RngAndWarps, WarpsHaveTheirDocumentedDensities) {
  RngState rng = rng_init(1, 1, 1);
  const int n = 200000;
  double cos_mean = 0, cone_z = 0, sphere_z2 = 0, b0 = 0, b1 = 0, b0b0 = 0;
  const float omc = 0.2f;
  for (int i = 0; i < n; ++i) {
    float3 c = sample_cosine_hemisphere(rng_next_float2(rng));
    ASSERT_NEAR(length(c), 1.0f, 1e-5f);
    cos_mean += c.z;
    float3 k = sample_uniform_cone(rng_next_float2(rng), omc);
    ASSERT_GE(k.z, 1.0f - omc - 1e-6f);
    cone_z += k.z;
    float3 s = sample_uniform_sphere(rng_next_float2(rng));
    sphere_z2 += s.z * s.z;
    float2 t = sample_uniform_triangle(rng_next_float2(rng));
    ASSERT_LE(t.x + t.y, 1.0f + 1e-6f);
    b0 += t.x;
    b1 += t.y;
    b0b0 += t.x * t.x;
  }
  EXPECT_NEAR(cos_mean / n, 2.0 / 3.0, 3e-3);      // E[cos] under cos/pi
  EXPECT_NEAR(cone_z / n, 1.0 - omc / 2.0, 1e-3);  // z uniform in [1 - omc, 1]
  EXPECT_NEAR(sphere_z2 / n, 1.0 / 3.0, 3e-3);
  EXPECT_NEAR(b0 / n, 1.0 / 3.0, 3e-3);
  EXPECT_NEAR(b1 / n, 1.0 / 3.0, 3e-3);
  EXPECT_NEAR(b0b0 / n, 1.0 / 6.0, 3e-3);  // E[b^2] = 1/6 for a uniform triangle
}

TEST(RngAndWarps, PowerHeuristicIsAPartitionOfUnity) {
  const float pdfs[] = {0.0f, 1e-30f, 1e-3f, 0.5f, 1.0f, 3.0f, 1e6f, 1e30f, SDF_FLT_MAX};
  for (float a : pdfs)
    for (float b : pdfs) {
      float wa = power_heuristic(a, b), wb = power_heuristic(b, a);
      ASSERT_TRUE(std::isfinite(wa));
      if (a > 0 || b > 0) {
        EXPECT_NEAR(wa + wb, 1.0f, 1e-6f) << a << " " << b;
      }
    }
  EXPECT_FLOAT_EQ(power_heuristic(1.0f, 1.0f), 0.5f);
  EXPECT_FLOAT_EQ(power_heuristic(2.0f, 1.0f), 0.8f);
}

TEST(RngAndWarps, CdfSamplingSkipsEmptyBins) {
  const float cdf[] = {0.0f, 0.0f, 0.25f, 0.25f, 1.0f};  // bins 0 and 2 are empty
  int counts[4] = {0, 0, 0, 0};
  for (int i = 0; i < 4096; ++i) {
    float r;
    uint32_t k = sample_cdf(cdf, 4, (i + 0.5f) / 4096.0f, r);
    ASSERT_LT(k, 4u);
    ASSERT_GE(r, 0.0f);
    ASSERT_LT(r, 1.0f);
    counts[k]++;
  }
  EXPECT_EQ(counts[0], 0);
  EXPECT_EQ(counts[2], 0);
  EXPECT_EQ(counts[1], 1024);
  EXPECT_EQ(counts[3], 3072);
}
