// Tests for kernel/core/sin_lanes.h against double-precision std::sin and
// std::cos: the error bound its header claims (and sin_range's slack relies
// on), |result| <= 1, every octant and sign, and the libm fallback beyond
// the reduction's range.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include "core/sin_lanes.h"

namespace {

struct LaneErrors {
  double sin_err = 0.0, cos_err = 0.0;
  float worst_x = 0.0f;
  bool within_one = true;
};

// Four at a time, each lane checked against double precision.
void check(const std::vector<float>& xs, LaneErrors& e) {
  for (size_t i = 0; i + 4 <= xs.size(); i += 4) {
    lanes_f x;
    for (int j = 0; j < 4; ++j) x[j] = xs[i + size_t(j)];
    lanes_f s, c;
    sincos_lanes(x, s, c);
    for (int j = 0; j < 4; ++j) {
      const double xd = double(x[j]);
      const double es = std::fabs(double(s[j]) - std::sin(xd)), ec = std::fabs(double(c[j]) - std::cos(xd));
      if (es > e.sin_err || ec > e.cos_err) e.worst_x = x[j];
      e.sin_err = std::max(e.sin_err, es);
      e.cos_err = std::max(e.cos_err, ec);
      e.within_one = e.within_one && std::fabs(s[j]) <= 1.0f && std::fabs(c[j]) <= 1.0f;
    }
    const lanes_f s_only = sin_lanes(x);
    for (int j = 0; j < 4; ++j) ASSERT_EQ(s_only[j], s[j]) << x[j];
  }
}

}  // namespace

// Uniform over the reduced range, near every multiple of pi/4 (where the
// octant and the polynomial switch), and tiny arguments.
TEST(SinLanes, WithinATenMillionthOfSineAndCosineBelow8192) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> U(-SDF_SIN_LANES_MAX, SDF_SIN_LANES_MAX);
  std::vector<float> xs;
  for (int i = 0; i < 2000000; ++i) xs.push_back(U(rng));
  std::uniform_real_distribution<float> near(-1e-3f, 1e-3f);
  for (int k = -10400; k <= 10400; ++k) {
    const float at = float(double(k) * M_PI / 4.0);
    if (!(std::fabs(at) < SDF_SIN_LANES_MAX)) continue;
    xs.push_back(at);
    xs.push_back(std::nextafter(at, 1e9f));
    xs.push_back(std::nextafter(at, -1e9f));
    xs.push_back(at + near(rng));
  }
  for (float x : {0.0f, -0.0f, 1e-30f, -1e-20f, 1e-7f, 0.5f, -0.785398f, 3.14159265f, 8191.99f, -8191.99f})
    xs.push_back(x);
  while (xs.size() % 4 != 0) xs.push_back(1.0f);
  LaneErrors e;
  check(xs, e);
  std::printf("sin_lanes: max |error| sin %.3g cos %.3g (at x = %.9g) over %zu arguments\n", e.sin_err,
              e.cos_err, double(e.worst_x), xs.size());
  EXPECT_LE(e.sin_err, 1e-7);
  EXPECT_LE(e.cos_err, 1e-7);
  EXPECT_TRUE(e.within_one);
  // Exact where the reduction is: sin 0 = 0 with its sign, cos 0 = 1.
  lanes_f z = lanes_splat(0.0f), s, c;
  z[1] = -0.0f;
  sincos_lanes(z, s, c);
  EXPECT_EQ(s[0], 0.0f);
  EXPECT_TRUE(std::signbit(s[1]));
  EXPECT_EQ(c[0], 1.0f);
}

// Beyond the reduction's range (or NaN) a lane takes libm's result, and
// the other lanes of the call keep theirs.
TEST(SinLanes, FarAndNanLanesFallBackToLibm) {
  lanes_f x;
  x[0] = 1.5f;
  x[1] = 8192.0f;
  x[2] = -3.0e6f;
  x[3] = std::numeric_limits<float>::quiet_NaN();
  lanes_f s, c;
  sincos_lanes(x, s, c);
  EXPECT_NEAR(s[0], std::sin(1.5), 1e-7);
  EXPECT_NEAR(c[0], std::cos(1.5), 1e-7);
  // (libm's, not the reduction's: at 3e6, j DP1 is no longer exact.)
  for (int j = 1; j < 3; ++j) {
    EXPECT_NEAR(s[j], std::sin(double(x[j])), 1e-7) << x[j];
    EXPECT_NEAR(c[j], std::cos(double(x[j])), 1e-7) << x[j];
  }
  EXPECT_TRUE(std::isnan(s[3]));
  EXPECT_TRUE(std::isnan(c[3]));
}
