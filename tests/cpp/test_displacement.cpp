// Tests for kernel/core/noise.h and kernel/core/displacement.h: every claimed
// bound (|h| <= H, |grad h| <= Lip, Lipschitz pairs, displacement_range) is
// checked on random samples, the analytic gradients against central finite
// differences, and the gradient-noise Lipschitz constant by re-running its
// branch-and-bound certificate. Tightness (observed / claimed) is printed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "core/displacement.h"
#include "scene/displacement_names.h"

namespace {

float3 rand3(std::mt19937& rng, float lo, float hi) {
  std::uniform_real_distribution<float> U(lo, hi);
  return make_f3(U(rng), U(rng), U(rng));
}
float3 rand_dir(std::mt19937& rng) {
  std::normal_distribution<float> N(0.0f, 1.0f);
  return normalize(make_f3(N(rng), N(rng), N(rng)));
}

struct Setting {
  float scale, freq;
  int octaves;
  float lacunarity, gain;
};

std::vector<Setting> settings_for(int op) {
  switch (op) {
    case SDF_OP_NONE:
      return {{0.0f, 1.0f, 1, 2.0f, 0.5f}};
    case SDF_OP_SINXYZ:
      return {{1.0f, 1.0f, 1, 2, 0.5f}, {0.25f, 7.5f, 1, 2, 0.5f}, {3.0f, 0.2f, 1, 2, 0.5f}};
    case SDF_OP_CELLS:
      return {{1.0f, 1.0f, 1, 2, 0.5f}, {0.3f, 4.0f, 1, 2, 0.5f}, {2.0f, 0.25f, 1, 2, 0.5f}};
    default:  // fbm, ridged
      return {{1.0f, 1.0f, 1, 2.0f, 0.5f},
              {0.5f, 2.0f, 4, 2.0f, 0.5f},
              {0.1f, 0.7f, 8, 2.5f, 0.6f},
              {2.0f, 3.0f, 16, 1.5f, 0.4f}};
  }
}

DisplacementParams make(int op, const Setting& s, uint32_t seed = 17u) {
  return make_displacement(op, s.scale, s.freq, s.octaves, s.lacunarity, s.gain, -1.0f, seed);
}

std::string describe(int op, const Setting& s) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "%s scale=%g freq=%g octaves=%d lac=%g gain=%g",
                sdf::displacement_op_name(op), s.scale, s.freq, s.octaves, s.lacunarity, s.gain);
  return buf;
}

// Highest spatial frequency in use, for finite-difference steps.
float max_freq(int op, const Setting& s) {
  if (op != SDF_OP_FBM && op != SDF_OP_RIDGED) return s.freq;
  return s.freq * std::pow(s.lacunarity, float(s.octaves - 1));
}

class DisplacementOpTest : public ::testing::TestWithParam<int> {};

std::string op_param_name(const ::testing::TestParamInfo<int>& info) {
  return sdf::displacement_op_name(info.param);
}

}  // namespace

// --- noise primitives ---------------------------------------------------------------

TEST(Noise, GradientNoiseRangeAndGradientBound) {
  std::mt19937 rng(1);
  float max_n = 0.0f, max_g = 0.0f;
  for (int i = 0; i < 1000000; ++i) {
    float3 p = rand3(rng, -300.0f, 300.0f);
    float3 g;
    float n = gradient_noise_grad(p, uint32_t(i & 7), g);
    ASSERT_LE(std::fabs(n), 1.0f);
    ASSERT_LE(length(g), SDF_NOISE_LIPSCHITZ);
    max_n = std::max(max_n, std::fabs(n));
    max_g = std::max(max_g, length(g));
  }
  // The cell centre with all gradients pointing outwards reaches |n| = 1.
  std::printf("[tightness] gradient noise: max|n| = %.4f (bound 1), max|grad| / Lip = %.4f (Lip %.4f)\n",
              max_n, max_g / SDF_NOISE_LIPSCHITZ, SDF_NOISE_LIPSCHITZ);
  EXPECT_GT(max_n, 0.8f);
}

TEST(Noise, GradientNoiseMatchesFiniteDifferences) {
  std::mt19937 rng(2);
  // Central differences over the step actually taken in float (p + h rounds):
  // truncation ~ h^2 |n'''| / 6, rounding ~ 1e-7 / h.
  const float h = 2e-3f;
  for (int i = 0; i < 20000; ++i) {
    float3 p = rand3(rng, -4.0f, 4.0f);
    float3 g;
    gradient_noise_grad(p, 5u, g);
    float3 fd;
    for (int k = 0; k < 3; ++k) {
      float3 e = make_f3(k == 0 ? h : 0.0f, k == 1 ? h : 0.0f, k == 2 ? h : 0.0f);
      float3 a = p + e, b = p - e;
      float step = (&a.x)[k] - (&b.x)[k];
      (&fd.x)[k] = (gradient_noise(a, 5u) - gradient_noise(b, 5u)) / step;
    }
    ASSERT_LE(length(fd - g), 2e-3f) << "at " << p.x << " " << p.y << " " << p.z;
  }
}

// The raw noise at the cell centre with every gradient pointing away from its
// corner is 3/2: the value bound is attained, so the 2/3 normalisation is exact.
TEST(Noise, ValueBoundIsAttainedAtTheCellCentre) {
  double n = 0;
  for (int c = 0; c < 8; ++c) {
    double d[3] = {0.5 - (c & 1), 0.5 - ((c >> 1) & 1), 0.5 - ((c >> 2) & 1)};
    n += 0.125 * (std::fabs(d[0]) + std::fabs(d[1]) + std::fabs(d[2]));  // g_c = sign(d)
  }
  EXPECT_DOUBLE_EQ(n, 1.5);
  EXPECT_GE(double(SDF_NOISE_VALUE_SCALE) * 1.5, 1.0);
}

TEST(Noise, CellularRangeLipschitzAndContinuity) {
  std::mt19937 rng(3);
  float max_g = 0.0f, max_ratio = 0.0f;
  int fd_bad = 0, fd_n = 0;
  for (int i = 0; i < 300000; ++i) {
    float3 p = rand3(rng, -100.0f, 100.0f);
    float3 g;
    float G = cellular_f1_grad(p, 9u, g);
    ASSERT_GE(G, 0.0f);
    ASSERT_LE(G, SDF_CELL_MAX);
    ASSERT_LE(length(g), 1.0f + 1e-5f);
    max_g = std::max(max_g, G);
    // Pairs, many straddling cell faces (where a bare 27-cell search jumps).
    float3 q = p + rand_dir(rng) * std::pow(10.0f, -3.0f + 3.0f * float(i % 1000) / 1000.0f);
    float Gq = cellular_f1(q, 9u);
    float dpq = length(q - p);
    ASSERT_LE(std::fabs(Gq - G), dpq * (1.0f + 1e-4f) + 2e-5f);
    if (dpq > 1e-2f) max_ratio = std::max(max_ratio, std::fabs(Gq - G) / dpq);
    if (i % 10 == 0) {
      const float h = 1e-4f;
      float3 fd = make_f3(cellular_f1(p + make_f3(h, 0, 0), 9u) - cellular_f1(p - make_f3(h, 0, 0), 9u),
                          cellular_f1(p + make_f3(0, h, 0), 9u) - cellular_f1(p - make_f3(0, h, 0), 9u),
                          cellular_f1(p + make_f3(0, 0, h), 9u) - cellular_f1(p - make_f3(0, 0, h), 9u)) /
                  (2.0f * h);
      ++fd_n;
      if (length(fd - g) > 1e-2f) ++fd_bad;  // kinks: Voronoi faces, the cap D
    }
  }
  std::printf(
      "[tightness] cellular G: max G = %.4f (bound %.4f), max |dG|/|dp| = %.4f (Lip 1); FD mismatch %.3f%%\n",
      max_g, SDF_CELL_MAX, max_ratio, 100.0 * fd_bad / fd_n);
  EXPECT_LT(fd_bad, fd_n / 100);
  EXPECT_GT(max_ratio, 0.99f);
}

// --- certificate of the gradient-noise Lipschitz constant -----------------------------
//
// Re-runs the branch and bound described in noise.h, in double precision:
// over u in [0, 1/2]^3 (up to axis permutation), sup over all gradient sign
// patterns of |grad n_raw(u)| is the largest norm of the zonotope spanned by
// 24 generators m_ck = grad(w_c) d_ck + w_c e_k. Each box is bounded by the
// exact zonotope norm at its centre plus the sum over generators of their
// interval-arithmetic deviation over the box.
namespace {
namespace cert {

struct Iv {
  double lo, hi;
};
Iv mul(Iv a, Iv b) {
  double p0 = a.lo * b.lo, p1 = a.lo * b.hi, p2 = a.hi * b.lo, p3 = a.hi * b.hi;
  return {std::min(std::min(p0, p1), std::min(p2, p3)), std::max(std::max(p0, p1), std::max(p2, p3))};
}
Iv add(Iv a, Iv b) { return {a.lo + b.lo, a.hi + b.hi}; }
double fade(double t) { return t * t * t * (t * (6 * t - 15) + 10); }
double fade_d(double t) { return 30 * t * t * (t - 1) * (t - 1); }

void generators(const double* u, double m[24][3]) {
  int n = 0;
  for (int c = 0; c < 8; ++c) {
    int b[3] = {c & 1, (c >> 1) & 1, (c >> 2) & 1};
    double a[3], da[3], d[3];
    for (int i = 0; i < 3; ++i) {
      double s = fade(u[i]);
      a[i] = b[i] ? s : 1 - s;
      da[i] = b[i] ? fade_d(u[i]) : -fade_d(u[i]);
      d[i] = u[i] - b[i];
    }
    double w = a[0] * a[1] * a[2];
    double gw[3] = {da[0] * a[1] * a[2], a[0] * da[1] * a[2], a[0] * a[1] * da[2]};
    for (int k = 0; k < 3; ++k, ++n)
      for (int l = 0; l < 3; ++l) m[n][l] = gw[l] * d[k] + (l == k ? w : 0.0);
  }
}

// Intervals of the generators over a box inside [0, 1/2]^3 (fade and fade'
// are increasing there).
void generators_box(const double* lo, const double* hi, Iv m[24][3]) {
  int n = 0;
  for (int c = 0; c < 8; ++c) {
    int b[3] = {c & 1, (c >> 1) & 1, (c >> 2) & 1};
    Iv a[3], da[3], d[3];
    for (int i = 0; i < 3; ++i) {
      Iv s = {fade(lo[i]), fade(hi[i])}, ds = {fade_d(lo[i]), fade_d(hi[i])};
      a[i] = b[i] ? s : Iv{1 - s.hi, 1 - s.lo};
      da[i] = b[i] ? ds : Iv{-ds.hi, -ds.lo};
      d[i] = {lo[i] - b[i], hi[i] - b[i]};
    }
    Iv gw[3] = {mul(mul(da[0], a[1]), a[2]), mul(mul(a[0], da[1]), a[2]), mul(mul(a[0], a[1]), da[2])};
    for (int k = 0; k < 3; ++k, ++n)
      for (int l = 0; l < 3; ++l) {
        if (l == k) {
          Iv o = {1, 1};
          for (int j = 0; j < 3; ++j)
            if (j != k) o = mul(o, a[j]);
          m[n][l] = mul(add(mul(da[k], d[k]), a[k]), o);
        } else {
          m[n][l] = mul(gw[l], d[k]);
        }
      }
  }
}

double norm3(const double* v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

// max over sign patterns of |sum_j s_j m_j|: the optimum is a zonotope vertex;
// every vertex lies on a face whose normal is a cross product of two
// generators; generators (nearly) orthogonal to that normal get both signs.
double zonotope_max_norm(double m[24][3]) {
  double len[24];
  for (int j = 0; j < 24; ++j) len[j] = norm3(m[j]);
  double best = 0.0;
  bool any_pair = false;
  for (int i = 0; i < 24; ++i)
    for (int j = i + 1; j < 24; ++j) {
      if (len[i] < 1e-14 || len[j] < 1e-14) continue;
      double v[3] = {m[i][1] * m[j][2] - m[i][2] * m[j][1], m[i][2] * m[j][0] - m[i][0] * m[j][2],
                     m[i][0] * m[j][1] - m[i][1] * m[j][0]};
      double lv = norm3(v);
      if (lv < 1e-9 * len[i] * len[j]) continue;
      any_pair = true;
      double base[3] = {0, 0, 0};
      int zero[24], nz = 0;
      for (int k = 0; k < 24; ++k) {
        if (len[k] < 1e-14) continue;
        double dd = (m[k][0] * v[0] + m[k][1] * v[1] + m[k][2] * v[2]) / lv;
        if (std::fabs(dd) <= 1e-9 * len[k]) {
          zero[nz++] = k;
        } else {
          double s = dd > 0 ? 1.0 : -1.0;
          for (int l = 0; l < 3; ++l) base[l] += s * m[k][l];
        }
      }
      if (nz > 20) return 1e300;  // would be too slow; fail the certificate
      for (long mask = 0; mask < (1L << nz); ++mask) {
        double z[3] = {base[0], base[1], base[2]};
        for (int t = 0; t < nz; ++t)
          for (int l = 0; l < 3; ++l) z[l] += ((mask >> t) & 1 ? 1.0 : -1.0) * m[zero[t]][l];
        best = std::max(best, norm3(z));
      }
    }
  if (!any_pair)
    for (int k = 0; k < 24; ++k) best += len[k];
  return best;
}

}  // namespace cert
}  // namespace

TEST(NoiseCertificate, GradientBound) {
  const double T = double(SDF_NOISE_RAW_GRAD_BOUND);
  struct Box {
    double lo[3], hi[3];
  };
  std::vector<Box> stack{{{0, 0, 0}, {0.5, 0.5, 0.5}}};
  double max_seen = 0.0;
  long evals = 0;
  while (!stack.empty()) {
    Box b = stack.back();
    stack.pop_back();
    if (b.lo[0] > b.hi[1] || b.lo[1] > b.hi[2]) continue;  // keep u0 <= u1 <= u2
    double u0[3];
    for (int i = 0; i < 3; ++i) u0[i] = 0.5 * (b.lo[i] + b.hi[i]);
    double m[24][3];
    cert::generators(u0, m);
    double F = cert::zonotope_max_norm(m);
    ++evals;
    max_seen = std::max(max_seen, F);
    ASSERT_LE(F, T) << "gradient noise exceeds its certified bound at u = " << u0[0] << " " << u0[1] << " "
                    << u0[2];
    cert::Iv mb[24][3];
    cert::generators_box(b.lo, b.hi, mb);
    double E = 0.0;
    for (int j = 0; j < 24; ++j) {
      double dev[3];
      for (int l = 0; l < 3; ++l)
        dev[l] = std::max(std::fabs(mb[j][l].hi - m[j][l]), std::fabs(mb[j][l].lo - m[j][l]));
      E += cert::norm3(dev);
    }
    if (F + E * (1 + 1e-12) + 1e-12 <= T) continue;
    ASSERT_GT(b.hi[0] - b.lo[0] + b.hi[1] - b.lo[1] + b.hi[2] - b.lo[2], 1e-7) << "no convergence";
    int ax = 0;
    for (int i = 1; i < 3; ++i)
      if (b.hi[i] - b.lo[i] > b.hi[ax] - b.lo[ax]) ax = i;
    Box b1 = b, b2 = b;
    b1.hi[ax] = b2.lo[ax] = 0.5 * (b.lo[ax] + b.hi[ax]);
    stack.push_back(b1);
    stack.push_back(b2);
  }
  std::printf(
      "[certificate] sup |grad n_raw| <= %.4f certified with %ld boxes; largest exact value %.6f (37/8 = "
      "4.625)\n",
      T, evals, max_seen);
  EXPECT_GE(double(SDF_NOISE_LIPSCHITZ), T * double(SDF_NOISE_VALUE_SCALE));
  EXPECT_GT(max_seen, 4.62);  // the bound is tight
}

// --- operators ----------------------------------------------------------------------

TEST_P(DisplacementOpTest, AmplitudeAndGradientBounds) {
  const int op = GetParam();
  std::mt19937 rng(100 + op);
  std::vector<Setting> ss = settings_for(op);
  const int per = 1000000 / int(ss.size());
  for (const Setting& s : ss) {
    SCOPED_TRACE(describe(op, s));
    DisplacementParams d = make(op, s);
    ASSERT_EQ(d.bound, displacement_bound_of(d));
    ASSERT_EQ(d.lipschitz, displacement_lipschitz_of(d));
    float max_h = 0.0f, max_g = 0.0f;
    for (int i = 0; i < per; ++i) {
      float3 p = rand3(rng, -40.0f, 40.0f) / s.freq;
      if (i % 16 == 0) p = rand3(rng, -1000.0f, 1000.0f);
      float3 g;
      float h = displacement_eval_grad(d, p, g);
      ASSERT_LE(std::fabs(h), d.bound) << "at " << p.x << " " << p.y << " " << p.z;
      ASSERT_LE(length(g), d.lipschitz * (1.0f + 1e-5f)) << "at " << p.x << " " << p.y << " " << p.z;
      if (i % 64 == 0) {
        ASSERT_EQ(h, displacement_eval(d, p));
      }
      max_h = std::max(max_h, std::fabs(h));
      max_g = std::max(max_g, length(g));
    }
    if (op != SDF_OP_NONE)
      std::printf("[tightness] %-60s H=%-8.4g Lip=%-8.4g max|h|/H=%.3f max|grad|/Lip=%.3f\n",
                  describe(op, s).c_str(), d.bound, d.lipschitz, max_h / d.bound, max_g / d.lipschitz);
  }
}

// Central differences against the analytic gradient. Ridged has creases on
// the zero sets of its octaves and cells on Voronoi faces (and where the cap D
// takes over); a stencil straddling one disagrees legitimately. Such stencils
// are recognised by the analytic gradient's symmetric second difference
// g(p + e) + g(p - e) - 2 g(p), which is O(h^2) where h is smooth and the
// jump at a crease, and left out (their share is printed). Everywhere else
// the match must hold; a wrong but continuous gradient fails everywhere.
TEST_P(DisplacementOpTest, GradientMatchesFiniteDifferences) {
  const int op = GetParam();
  std::mt19937 rng(200 + op);
  for (const Setting& s : settings_for(op)) {
    SCOPED_TRACE(describe(op, s));
    DisplacementParams d = make(op, s);
    // Small coordinates keep the float rounding of p (and of p * f) far below
    // the step; at least one noise cell is covered.
    float R = 0.5f * std::max(1.0f, 1.0f / s.freq), ulp = R * 1.2e-7f;
    float h = std::max(2e-4f / max_freq(op, s), 4e-5f * R);
    // Truncation ~ (h f)^2 Lip; evaluation and argument rounding ~ 1 / h.
    float tol = 5e-3f * d.lipschitz + (4e-7f * d.bound + 4.0f * ulp * d.lipschitz) / h + 1e-6f;
    int skipped = 0, n = 10000;
    for (int i = 0; i < n; ++i) {
      float3 p = rand3(rng, -R, R);
      float3 g, gp, gm;
      displacement_eval_grad(d, p, g);
      float df[3];
      bool crease = false;
      for (int k = 0; k < 3; ++k) {
        float3 e = make_f3(k == 0 ? h : 0.0f, k == 1 ? h : 0.0f, k == 2 ? h : 0.0f);
        float3 pp = p + e, pm = p - e;
        float hp = displacement_eval_grad(d, pp, gp), hm = displacement_eval_grad(d, pm, gm);
        float step = (k == 0 ? pp.x - pm.x : (k == 1 ? pp.y - pm.y : pp.z - pm.z));  // exact in float
        df[k] = (hp - hm) / step;
        if (length(gp + gm - g * 2.0f) > tol) crease = true;
      }
      if (crease) {
        ++skipped;
        continue;
      }
      float3 fd = make_f3(df[0], df[1], df[2]);
      ASSERT_LE(length(fd - g), tol) << "at " << p.x << " " << p.y << " " << p.z;
    }
    EXPECT_LT(skipped, n / 10);  // the 8-octave ridged setting has ~6%: dense creases at 427 cycles/unit
    if (op == SDF_OP_SINXYZ || op == SDF_OP_FBM || op == SDF_OP_NONE) {
      EXPECT_EQ(skipped, 0) << "a smooth operator's gradient jumps";
    }
    if (op != SDF_OP_NONE)
      std::printf("[fd] %-60s stencils straddling a crease: %.2f%%\n", describe(op, s).c_str(),
                  100.0 * skipped / n);
  }
}

TEST_P(DisplacementOpTest, LipschitzPairs) {
  const int op = GetParam();
  std::mt19937 rng(300 + op);
  for (const Setting& s : settings_for(op)) {
    SCOPED_TRACE(describe(op, s));
    DisplacementParams d = make(op, s);
    float max_ratio = 0.0f;
    for (int i = 0; i < 60000; ++i) {
      float3 p = rand3(rng, -20.0f, 20.0f) / s.freq;
      float dist = std::pow(10.0f, -3.0f + 4.0f * float(i % 1000) / 1000.0f) / max_freq(op, s);
      float3 q = p + rand_dir(rng) * dist;
      float dh = std::fabs(displacement_eval(d, p) - displacement_eval(d, q));
      float dpq = length(q - p);
      ASSERT_LE(dh, d.lipschitz * dpq * (1.0f + 1e-4f) + 1e-5f * d.bound + 1e-30f);
      if (d.lipschitz * dpq > 1e-3f * d.bound) max_ratio = std::max(max_ratio, dh / (d.lipschitz * dpq));
    }
    if (op != SDF_OP_NONE)
      std::printf("[tightness] %-60s max |dh| / (Lip |dp|) = %.3f\n", describe(op, s).c_str(), max_ratio);
  }
}

TEST_P(DisplacementOpTest, RangeEnclosesSamples) {
  const int op = GetParam();
  std::mt19937 rng(400 + op);
  std::uniform_real_distribution<float> U(0.0f, 1.0f);
  for (const Setting& s : settings_for(op)) {
    SCOPED_TRACE(describe(op, s));
    DisplacementParams d = make(op, s);
    double width_ratio = 0.0;
    int boxes = 2000;
    for (int b = 0; b < boxes; ++b) {
      // One box in four far out, where the float noise argument is coarse.
      float3 c = rand3(rng, -30.0f, 30.0f) / s.freq * (b % 4 == 0 ? 100.0f : 1.0f);
      float3 e = make_f3(std::pow(10.0f, -3.0f + 4.0f * U(rng)), std::pow(10.0f, -3.0f + 4.0f * U(rng)),
                         std::pow(10.0f, -3.0f + 4.0f * U(rng))) /
                 s.freq;
      // Far and a few ulps wide: the rounding of the noise argument dominates.
      if (b % 8 == 0) e = abs(c) * (2e-7f * (1.0f + 8.0f * U(rng)));
      float3 lo = c - e, hi = c + e;
      float hmin, hmax;
      displacement_range(d, lo, hi, hmin, hmax);
      ASSERT_GE(hmin, -d.bound);
      ASSERT_LE(hmax, d.bound);
      ASSERT_LE(hmin, hmax);
      float omin = SDF_FLT_MAX, omax = -SDF_FLT_MAX;
      for (int k = 0; k < 40; ++k) {
        float3 t =
            k < 8 ? make_f3(float(k & 1), float((k >> 1) & 1), float((k >> 2) & 1)) : rand3(rng, 0.0f, 1.0f);
        float3 p = lo + (hi - lo) * t;
        p = min(max(p, lo), hi);
        float h = displacement_eval(d, p);
        ASSERT_GE(h, hmin) << "box " << lo.x << " " << lo.y << " " << lo.z << " / " << hi.x << " " << hi.y
                           << " " << hi.z;
        ASSERT_LE(h, hmax) << "box " << lo.x << " " << lo.y << " " << lo.z << " / " << hi.x << " " << hi.y
                           << " " << hi.z;
        omin = std::min(omin, h);
        omax = std::max(omax, h);
      }
      if (hmax > hmin) width_ratio += double(omax - omin) / double(hmax - hmin);
    }
    if (op != SDF_OP_NONE)
      std::printf("[tightness] %-60s range: mean sampled width / claimed width = %.3f\n",
                  describe(op, s).c_str(), width_ratio / boxes);
  }
}

INSTANTIATE_TEST_SUITE_P(Ops, DisplacementOpTest,
                         ::testing::Values(int(SDF_OP_NONE), int(SDF_OP_SINXYZ), int(SDF_OP_FBM),
                                           int(SDF_OP_CELLS), int(SDF_OP_RIDGED)),
                         op_param_name);

// sinxyz reaches both bounds exactly: |h| = |s| at (pi/2, pi/2, pi/2) / f and
// |grad h| = |s| f at (pi/2, pi/2, 0) / f.
TEST(Displacement, SinxyzBoundsAreAttained) {
  DisplacementParams d = make_displacement(SDF_OP_SINXYZ, 0.5f, 3.0f, 1, 2.0f, 0.5f, -1.0f, 0u);
  EXPECT_FLOAT_EQ(d.bound, 0.5f);
  EXPECT_NEAR(d.lipschitz, 1.5f, 1e-5f);  // 1.5 rounded up by 1e-6
  float q = 0.5f * SDF_PI / 3.0f;
  EXPECT_NEAR(displacement_eval(d, make_f3(q, q, q)), 0.5f, 1e-6f);
  float3 g;
  displacement_eval_grad(d, make_f3(q, q, 0.0f), g);
  EXPECT_NEAR(length(g), 1.5f, 1e-5f);
}

TEST(Displacement, DerivedConstants) {
  // fbm, 3 octaves, lacunarity 2, gain 0.5: W = 1.75, Q = 1 + 1 + 1 = 3.
  DisplacementParams f = make_displacement(SDF_OP_FBM, 2.0f, 5.0f, 3, 2.0f, 0.5f, 0.25f, 1u);
  EXPECT_FLOAT_EQ(f.bound, 2.0f);
  EXPECT_NEAR(f.lipschitz, 2.0 * 5.0 * SDF_NOISE_LIPSCHITZ * 3.0 / 1.75, 1e-4);
  EXPECT_FLOAT_EQ(f.offset, 0.25f);
  DisplacementParams r = make_displacement(SDF_OP_RIDGED, 2.0f, 5.0f, 3, 2.0f, 0.5f, -1.0f, 1u);
  EXPECT_NEAR(r.lipschitz, 2.0 * f.lipschitz, 1e-4);
  EXPECT_FLOAT_EQ(r.offset, 2.0f);  // offset < 0: r = H
  DisplacementParams c = make_displacement(SDF_OP_CELLS, 0.5f, 4.0f, 1, 2.0f, 0.5f, -1.0f, 1u);
  EXPECT_NEAR(c.lipschitz, 2.0 * 0.5 * 4.0 / (3.0 - std::sqrt(3.0)), 1e-5);
  EXPECT_GE(double(SDF_CELL_MAX), 3.0 - std::sqrt(3.0) - 1e-7);
  DisplacementParams n = make_displacement_none();
  EXPECT_EQ(n.bound, 0.0f);
  EXPECT_EQ(n.lipschitz, 0.0f);
  EXPECT_EQ(n.offset, 0.0f);
  EXPECT_EQ(displacement_eval(n, make_f3(1, 2, 3)), 0.0f);
  EXPECT_EQ(sdf::displacement_check(n), "");
}

TEST(Displacement, NamesAndChecks) {
  for (int op = 0; op < SDF_OP_COUNT; ++op)
    EXPECT_EQ(sdf::displacement_op_from_name(sdf::displacement_op_name(op)), op);
  for (int k = 0; k < SDF_DE_COUNT; ++k)
    EXPECT_EQ(sdf::distance_kind_from_name(sdf::distance_kind_name(k)), k);
  EXPECT_EQ(sdf::displacement_op_from_name("perlin"), -1);
  EXPECT_EQ(sdf::distance_kind_from_name("Triangle"), -1);
  EXPECT_STREQ(sdf::displacement_op_name(SDF_OP_RIDGED), "ridged");
  DisplacementParams ok = make_displacement(SDF_OP_FBM, 0.1f, 3.0f, 5, 2.0f, 0.5f, -1.0f, 0u);
  EXPECT_EQ(sdf::displacement_check(ok), "");
  struct Case {
    DisplacementParams d;
    const char* word;
  } cases[] = {
      {make_displacement(SDF_OP_FBM, -0.1f, 3.0f, 5, 2.0f, 0.5f, -1.0f, 0u), "scale"},
      {make_displacement(SDF_OP_FBM, 0.1f, 0.0f, 5, 2.0f, 0.5f, -1.0f, 0u), "freq"},
      {make_displacement(SDF_OP_SINXYZ, 0.1f, 2e6f, 1, 2.0f, 0.5f, -1.0f, 0u), "freq"},
      {make_displacement(SDF_OP_FBM, 0.1f, 3.0f, 17, 2.0f, 0.5f, -1.0f, 0u), "octaves"},
      {make_displacement(SDF_OP_RIDGED, 0.1f, 3.0f, 5, 4.5f, 0.5f, -1.0f, 0u), "lacunarity"},
      {make_displacement(SDF_OP_FBM, 0.1f, 3.0f, 5, 2.0f, 1.0f, -1.0f, 0u), "gain"},
      {make_displacement(SDF_OP_CELLS, 0.1f, 3.0f, 1, 2.0f, 0.5f, 0.0f, 0u), ""},
  };
  for (const Case& c : cases) {
    std::string m = sdf::displacement_check(c.d);
    if (*c.word) {
      EXPECT_NE(m.find(c.word), std::string::npos) << m;
    } else {
      EXPECT_EQ(m, "");
    }
  }
  DisplacementParams bad = ok;
  bad.offset = -2.0f;
  EXPECT_NE(sdf::displacement_check(bad).find("offset"), std::string::npos);
  bad = ok;
  bad.op = 9;
  EXPECT_NE(sdf::displacement_check(bad).find("op"), std::string::npos);
  bad = ok;
  bad.lipschitz *= 0.5f;
  EXPECT_NE(sdf::displacement_check(bad).find("lipschitz"), std::string::npos);
  bad = ok;
  bad.scale = NAN;
  EXPECT_NE(sdf::displacement_check(bad).find("scale"), std::string::npos);
}
