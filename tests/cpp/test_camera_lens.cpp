// Camera projections, the thin lens and its aperture, and the film's pixel
// filter, against closed forms: parallel orthographic rays spanning
// ortho_scale, lens rays meeting at the focus plane, aperture samples inside
// their polygon with area-proportional counts, jitter histograms against
// the filter's cdf, and the panorama's directions.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/film.h"
#include "core/sampling.h"
#include "host/kernel_data_builder.h"

namespace {

constexpr double kPi = 3.14159265358979323846;

float u01(uint32_t i, uint32_t dim) {
  RngState s = rng_init(i, 7u, 12345u);
  return u32_to_unit_float(rng_hash(s, dim));
}

sdf::Camera base_camera() {
  sdf::Camera c;
  c.position = make_f3(1.0f, 2.0f, 3.0f);
  c.look_at = make_f3(1.0f, 2.0f, -7.0f);  // looking down -z
  c.up = make_f3(0.0f, 1.0f, 0.0f);
  c.fov_y_deg = 40.0f;
  return c;
}

// Binomial tolerance: count of n trials with probability p stays within 5 sigma.
void expect_fraction(size_t hits, size_t n, double p, const std::string& what) {
  double sigma = std::sqrt(p * (1.0 - p) / double(n));
  EXPECT_NEAR(double(hits) / double(n), p, 5.0 * sigma + 1e-12) << what;
}

TEST(CameraLens, OrthographicRaysAreParallelAndSpanOrthoScale) {
  sdf::Camera c = base_camera();
  c.projection = sdf::Projection::Orthographic;
  c.ortho_scale = 4.0f;
  const int w = 200, h = 100;
  KernelCamera k = sdf::make_kernel_camera(c, w, h);
  Ray left = camera_generate_ray(k, 0, 50, w, h, make_f2(0.0f, 0.5f));
  Ray right = camera_generate_ray(k, w - 1, 50, w, h, make_f2(1.0f, 0.5f));
  Ray top = camera_generate_ray(k, 100, 0, w, h, make_f2(0.5f, 0.0f));
  Ray bottom = camera_generate_ray(k, 100, h - 1, w, h, make_f2(0.5f, 1.0f));
  for (const Ray* r : {&left, &right, &top, &bottom}) {
    EXPECT_NEAR(r->dir.x, 0.0f, 1e-7f);
    EXPECT_NEAR(r->dir.y, 0.0f, 1e-7f);
    EXPECT_NEAR(r->dir.z, -1.0f, 1e-7f);
    EXPECT_NEAR(r->origin.z, 3.0f, 1e-6f) << "origins lie in the camera's plane";
  }
  // The full width is ortho_scale, the height follows the aspect; +x is right, row 0 the top.
  EXPECT_NEAR(right.origin.x - left.origin.x, 4.0f, 1e-5f);
  EXPECT_NEAR(top.origin.y - bottom.origin.y, 2.0f, 1e-5f);
  EXPECT_NEAR(0.5f * (left.origin.x + right.origin.x), 1.0f, 1e-5f);
  EXPECT_NEAR(0.5f * (top.origin.y + bottom.origin.y), 2.0f, 1e-5f);
  EXPECT_NEAR(left.cone_width, 4.0f / float(w), 1e-6f) << "a pixel wide";
  EXPECT_EQ(left.cone_spread, 0.0f);
}

// Every lens sample of one film point crosses the focus plane where the
// pinhole ray does: origin + t dir with dot(origin + t dir - position, forward) = focus.
TEST(CameraLens, ThinLensRaysMeetAtTheFocusPlane) {
  for (sdf::Projection proj : {sdf::Projection::Perspective, sdf::Projection::Orthographic}) {
    sdf::Camera c = base_camera();
    c.projection = proj;
    c.aperture_radius = 0.25f;
    c.focus_distance = 7.0f;
    c.aperture_blades = proj == sdf::Projection::Perspective ? 0 : 5;
    const int w = 64, h = 48;
    KernelCamera k = sdf::make_kernel_camera(c, w, h);
    KernelCamera pin = k;
    pin.aperture_radius = 0.0f;
    const float3 fwd = make_f3(0.0f, 0.0f, -1.0f);
    for (int px : {0, 20, 63})
      for (int py : {0, 30, 47}) {
        float2 jitter = make_f2(0.3f, 0.8f);
        Ray p0 = camera_generate_ray(pin, px, py, w, h, jitter, make_f2(0.5f, 0.5f));
        float3 target = p0.origin + p0.dir * (7.0f / dot(p0.dir, fwd));
        double spread = 0.0;
        for (uint32_t i = 0; i < 64; ++i) {
          Ray r = camera_generate_ray(k, px, py, w, h, jitter, make_f2(u01(i, 0), u01(i, 1)));
          float t = (7.0f - dot(r.origin - c.position, fwd)) / dot(r.dir, fwd);
          float3 q = r.origin + r.dir * t;
          EXPECT_NEAR(length(q - target), 0.0f, 2e-5f * 7.0f) << "pixel " << px << "," << py;
          // The lens point lies on the aperture plane, within the radius.
          EXPECT_NEAR(dot(r.origin - p0.origin, fwd), 0.0f, 1e-5f);
          EXPECT_LE(length(r.origin - p0.origin), 0.25f * 1.0001f);
          spread = std::max(spread, double(length(r.origin - p0.origin)));
        }
        EXPECT_GT(spread, 0.15) << "the lens samples cover the aperture";
      }
  }
}

// Samples of an n-gon aperture lie inside it (each edge's apothem) and hit
// regions in proportion to their area: the inner polygon scaled by 1/2
// (area 1/4), each of the n fan sectors (1/n), the right half-plane (1/2).
TEST(CameraLens, PolygonApertureSamplesFillThePolygonUniformly) {
  const size_t n_samples = 200000;
  for (int blades : {3, 5, 6, 8}) {
    const float rot = 0.4f;
    const double half = kPi / blades, apothem = std::cos(half);
    size_t inner = 0, right = 0;
    std::vector<size_t> sector(size_t(blades), 0);
    for (size_t i = 0; i < n_samples; ++i) {
      float2 a = sample_aperture(blades, rot, 1.0f, make_f2(u01(uint32_t(i), 0), u01(uint32_t(i), 1)));
      double r = std::hypot(a.x, a.y), phi = std::atan2(a.y, a.x);
      // Distance to the centre along each edge normal (normals at rot + 2 pi k / n).
      double support = 0.0;
      int k_best = 0;
      for (int k = 0; k < blades; ++k) {
        double nk = rot + 2.0 * kPi * k / blades;
        double d = a.x * std::cos(nk) + a.y * std::sin(nk);
        if (d > support) {
          support = d;
          k_best = k;
        }
      }
      ASSERT_LE(support, apothem * (1.0 + 1e-5)) << blades << " blades: sample outside the polygon";
      if (support <= 0.5 * apothem) inner++;
      sector[size_t(k_best)]++;
      if (a.x > 0.0f) right++;
      (void)r;
      (void)phi;
    }
    expect_fraction(inner, n_samples, 0.25, std::to_string(blades) + " blades: inner half-scale polygon");
    for (int k = 0; k < blades; ++k)
      expect_fraction(sector[size_t(k)], n_samples, 1.0 / blades, std::to_string(blades) + " blades: sector");
    // The right half-plane's share of the polygon's area, by the polygon's own geometry:
    // integrate its width over x on a fine grid.
    double area_right = 0.0, area = 0.0;
    const int grid = 2000;
    for (int gx = 0; gx < grid; ++gx)
      for (int gy = 0; gy < grid; ++gy) {
        double x = -1.0 + 2.0 * (gx + 0.5) / grid, y = -1.0 + 2.0 * (gy + 0.5) / grid;
        bool in = true;
        for (int k = 0; k < blades && in; ++k) {
          double nk = rot + 2.0 * kPi * k / blades;
          in = x * std::cos(nk) + y * std::sin(nk) <= apothem;
        }
        if (in) {
          area += 1.0;
          if (x > 0.0) area_right += 1.0;
        }
      }
    expect_fraction(right, n_samples, area_right / area, std::to_string(blades) + " blades: x > 0");
  }
}

TEST(CameraLens, RoundApertureAndAnamorphicRatio) {
  const size_t n = 100000;
  size_t inner = 0;
  for (size_t i = 0; i < n; ++i) {
    float2 a = sample_aperture(0, 0.0f, 0.5f, make_f2(u01(uint32_t(i), 0), u01(uint32_t(i), 1)));
    // Ratio 2 halves x: (2x, y) is on the unit disk.
    float r = std::hypot(2.0f * a.x, a.y);
    ASSERT_LE(r, 1.0f + 1e-6f);
    if (r < 0.5f) inner++;
  }
  expect_fraction(inner, n, 0.25, "disk of radius 1/2");
}

// Equirectangular: centre column along forward, a quarter to the right along
// right, the top row up; every direction unit.
TEST(CameraLens, EquirectangularDirections) {
  sdf::Camera c = base_camera();
  c.projection = sdf::Projection::Equirectangular;
  const int w = 360, h = 180;
  KernelCamera k = sdf::make_kernel_camera(c, w, h);
  auto dir_at = [&](float x, float y) {
    return camera_generate_ray(k, int(x), int(y), w, h, make_f2(x - std::floor(x), y - std::floor(y))).dir;
  };
  float3 centre = dir_at(180.0f, 90.0f), quarter = dir_at(270.0f, 90.0f), left = dir_at(90.0f, 90.0f);
  float3 top = dir_at(10.0f, 0.0f), behind = dir_at(0.0f, 90.0f);
  EXPECT_NEAR(centre.z, -1.0f, 1e-6f);
  EXPECT_NEAR(quarter.x, 1.0f, 1e-6f) << "+90 degrees longitude is the camera's right";
  EXPECT_NEAR(left.x, -1.0f, 1e-6f);
  EXPECT_NEAR(top.y, 1.0f, 1e-6f) << "the top row is the zenith";
  EXPECT_NEAR(behind.z, 1.0f, 1e-6f) << "the left edge looks backwards";
  // 30 degrees up and 45 to the right: pixel (225, 60).
  float3 d = dir_at(225.0f, 60.0f);
  EXPECT_NEAR(d.y, std::sin(kPi / 6), 1e-5f);
  EXPECT_NEAR(d.x, std::cos(kPi / 6) * std::sin(kPi / 4), 1e-5f);
  EXPECT_NEAR(d.z, -std::cos(kPi / 6) * std::cos(kPi / 4), 1e-5f);
}

TEST(CameraLens, DegenerateValuesNameTheField) {
  auto message = [](sdf::Camera c) -> std::string {
    try {
      sdf::make_kernel_camera(c, 10, 10);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  sdf::Camera c = base_camera();
  c.projection = sdf::Projection::Orthographic;
  c.ortho_scale = 0.0f;
  EXPECT_NE(message(c).find("ortho_scale"), std::string::npos);
  c = base_camera();
  c.aperture_radius = -0.1f;
  EXPECT_NE(message(c).find("aperture_radius"), std::string::npos);
  c = base_camera();
  c.focus_distance = 0.0f;
  EXPECT_NE(message(c).find("focus_distance"), std::string::npos);
  c = base_camera();
  c.aperture_blades = 2;
  EXPECT_NE(message(c).find("aperture_blades"), std::string::npos);
  EXPECT_EQ(message(base_camera()), "");
}

// --- film ---------------------------------------------------------------------

double normal_cdf(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

// Kolmogorov-Smirnov distance of the samples' marginal against a cdf.
template <class Cdf>
double ks_distance(std::vector<double> v, Cdf cdf) {
  std::sort(v.begin(), v.end());
  double d = 0.0, n = double(v.size());
  for (size_t i = 0; i < v.size(); ++i) {
    double f = cdf(v[i]);
    d = std::max(d, std::max(std::fabs(f - double(i) / n), std::fabs(double(i + 1) / n - f)));
  }
  return d;
}

TEST(Film, JitterHistogramsMatchTheFilters) {
  const size_t n = 200000;
  const double ks_limit = 1.95 / std::sqrt(double(n));  // 0.1% level
  for (float width : {0.5f, 1.5f, 3.0f}) {
    KernelFilm f{};
    f.filter_type = SDF_FILTER_GAUSSIAN;
    f.filter_width = width;
    std::vector<double> xs, ys;
    double sigma = 0.25 * width;
    for (size_t i = 0; i < n; ++i) {
      float2 j = film_filter_jitter(f, make_f2(u01(uint32_t(i), 0), u01(uint32_t(i), 1)));
      xs.push_back(j.x - 0.5);
      ys.push_back(j.y - 0.5);
      ASSERT_LE(std::hypot(j.x - 0.5, j.y - 0.5), 1.5 * width * (1.0 + 1e-5)) << "cut off at 1.5 width";
    }
    auto cdf = [sigma](double x) { return normal_cdf(x / sigma); };
    EXPECT_LT(ks_distance(xs, cdf), ks_limit) << "gaussian width " << width << ", x";
    EXPECT_LT(ks_distance(ys, cdf), ks_limit) << "gaussian width " << width << ", y";

    f.filter_type = SDF_FILTER_BOX;
    xs.clear();
    for (size_t i = 0; i < n; ++i) xs.push_back(film_filter_jitter(f, make_f2(u01(uint32_t(i), 0), 0.5f)).x - 0.5);
    auto box = [width](double x) { return std::clamp(x / width + 0.5, 0.0, 1.0); };
    EXPECT_LT(ks_distance(xs, box), ks_limit) << "box width " << width;
  }
}

// Box width 1 (and a zeroed film, which older KernelData had) is the plain
// jitter, bit for bit: every image rendered before the filter existed.
TEST(Film, BoxWidthOneIsThePlainJitter) {
  KernelFilm zeroed{};
  KernelFilm box{};
  box.filter_type = SDF_FILTER_BOX;
  box.filter_width = 1.0f;
  for (uint32_t i = 0; i < 100000; ++i) {
    float2 u = make_f2(u01(i, 0), u01(i, 1));
    for (const KernelFilm* f : {&zeroed, &box}) {
      float2 j = film_filter_jitter(*f, u);
      ASSERT_EQ(float_as_uint(j.x), float_as_uint(u.x));
      ASSERT_EQ(float_as_uint(j.y), float_as_uint(u.y));
    }
  }
  EXPECT_EQ(film_exposure_scale(zeroed), 1.0f);
}

TEST(Film, MistFalloffs) {
  KernelFilm f{};
  f.mist_start = 2.0f;
  f.mist_inv_depth = 1.0f / 8.0f;
  f.mist_falloff = 2.0f;
  EXPECT_EQ(film_mist(f, 1.0f), 0.0f);
  EXPECT_FLOAT_EQ(film_mist(f, 6.0f), 0.25f);
  EXPECT_EQ(film_mist(f, 11.0f), 1.0f);
  f.mist_falloff = 1.0f;
  EXPECT_FLOAT_EQ(film_mist(f, 6.0f), 0.5f);
  f.mist_falloff = 0.5f;
  EXPECT_FLOAT_EQ(film_mist(f, 4.0f), 0.5f);
}

}  // namespace
