// Tests for kernel/core/distance.h against independent computations: dense
// sampling of the triangle / sphere / cube surface in double precision, and
// central finite differences for the gradients.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "core/distance.h"

namespace {

struct D3 {
  double x, y, z;
};
D3 d3(float3 v) { return {v.x, v.y, v.z}; }
double dist(D3 a, D3 b) {
  return std::sqrt((a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y) + (a.z - b.z) * (a.z - b.z));
}
D3 bary(D3 a, D3 b, D3 c, double u, double v) {
  double w = 1.0 - u - v;
  return {w * a.x + u * b.x + v * c.x, w * a.y + u * b.y + v * c.y, w * a.z + u * b.z + v * c.z};
}

// Brute-force distance to the triangle: minimum over a barycentric grid of N
// divisions, then a finer grid around the best sample. Every triangle point
// is within `coarse` (the longest edge / N) of a coarse sample, so the true
// distance lies in [result - coarse, result].
double brute_triangle(float3 pf, float3 af, float3 bf, float3 cf, double* coarse) {
  D3 p = d3(pf), a = d3(af), b = d3(bf), c = d3(cf);
  const int N = 64;
  double best = 1e300, bu = 0, bv = 0;
  for (int i = 0; i <= N; ++i)
    for (int j = 0; i + j <= N; ++j) {
      double d = dist(p, bary(a, b, c, double(i) / N, double(j) / N));
      if (d < best) best = d, bu = double(i) / N, bv = double(j) / N;
    }
  const int M = 64;
  double cu = bu, cv = bv;
  for (int i = -M; i <= M; ++i)
    for (int j = -M; j <= M; ++j) {
      double u = cu + double(i) / (N * M), v = cv + double(j) / (N * M);
      if (u < 0 || v < 0 || u + v > 1) continue;
      best = std::min(best, dist(p, bary(a, b, c, u, v)));
    }
  *coarse = std::max(dist(a, b), std::max(dist(b, c), dist(c, a))) / N;
  return best;
}

// Exact distance in long double by the Karush-Kuhn-Tucker cases: the plane
// projection when it lies inside, else the nearest of the three segments.
// Independent of the float code and far more precise, so the float results
// can be held to a few ulps.
typedef long double LD;
struct L3 {
  LD x, y, z;
};
L3 l3(float3 v) { return {v.x, v.y, v.z}; }
L3 lsub(L3 a, L3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
LD ldot(L3 a, L3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
L3 lcross(L3 a, L3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
LD lseg(L3 p, L3 a, L3 b) {
  L3 e = lsub(b, a), pa = lsub(p, a);
  LD ee = ldot(e, e), t = ee > 0 ? ldot(e, pa) / ee : 0;
  t = t < 0 ? 0 : (t > 1 ? 1 : t);
  L3 q = {pa.x - e.x * t, pa.y - e.y * t, pa.z - e.z * t};
  return std::sqrt(ldot(q, q));
}
double exact_triangle(float3 pf, float3 af, float3 bf, float3 cf) {
  L3 p = l3(pf), a = l3(af), b = l3(bf), c = l3(cf);
  L3 ab = lsub(b, a), ac = lsub(c, a), ap = lsub(p, a), n = lcross(ab, ac);
  LD nn = ldot(n, n);
  if (nn > 0) {
    LD v = ldot(lcross(ap, ac), n) / nn, w = ldot(lcross(ab, ap), n) / nn;
    if (v >= 0 && w >= 0 && v + w <= 1) return double(std::fabs(ldot(n, ap)) / std::sqrt(nn));
  }
  return double(std::min(lseg(p, a, b), std::min(lseg(p, b, c), lseg(p, c, a))));
}

float3 rand3(std::mt19937& rng, float lo, float hi) {
  std::uniform_real_distribution<float> U(lo, hi);
  return make_f3(U(rng), U(rng), U(rng));
}

struct Tri {
  float3 a, b, c;
};

// Triangles of varied shape, size and position, including slivers.
Tri random_triangle(std::mt19937& rng) {
  std::uniform_real_distribution<float> U(0.0f, 1.0f);
  float size = std::pow(10.0f, -2.0f + 4.0f * U(rng));
  float3 o = rand3(rng, -1.0f, 1.0f) * (size * 3.0f);
  Tri t{o + rand3(rng, -size, size), o + rand3(rng, -size, size), o + rand3(rng, -size, size)};
  if (U(rng) < 0.15f) t.c = t.a + (t.b - t.a) * U(rng) + rand3(rng, -size, size) * 1e-3f;  // sliver
  return t;
}

float tri_scale(const Tri& t) {
  return std::max(length(t.b - t.a), std::max(length(t.c - t.b), length(t.a - t.c))) +
         max_component(abs(t.a)) * 1e-3f + 1e-30f;
}

}  // namespace

TEST(Distance, UdTriangleMatchesBruteForceAndClosestPoint) {
  std::mt19937 rng(12345);
  double worst_gap = 0.0, worst_exact = 0.0;
  for (int it = 0; it < 400; ++it) {
    Tri t = random_triangle(rng);
    float L = tri_scale(t);
    for (int k = 0; k < 5; ++k) {
      float3 p = (t.a + t.b + t.c) * (1.0f / 3.0f) + rand3(rng, -2.0f * L, 2.0f * L);
      if (k == 0)
        p = t.a * 0.3f + t.b * 0.3f + t.c * 0.4f + rand3(rng, -1e-3f * L, 1e-3f * L);  // near the face
      double coarse;
      double ref = brute_triangle(p, t.a, t.b, t.c, &coarse);
      float ud = ud_triangle(p, t.a, t.b, t.c);
      TriangleClosest cp = triangle_closest_point(p, t.a, t.b, t.c);
      double tol = 2e-6 * (L + length(p));
      ASSERT_LE(ud, ref + tol) << "ud_triangle above the distance to a sample point";
      ASSERT_GE(ud, ref - coarse - tol) << "ud_triangle below the sampling lower bound";
      ASSERT_LE(cp.distance, ref + tol)
          << "tri (" << t.a.x << " " << t.a.y << " " << t.a.z << ") (" << t.b.x << " " << t.b.y << " "
          << t.b.z << ") (" << t.c.x << " " << t.c.y << " " << t.c.z << ") p (" << p.x << " " << p.y << " "
          << p.z << ") ud " << ud;
      ASSERT_GE(cp.distance, ref - coarse - tol);
      ASSERT_NEAR(ud, cp.distance, 4e-6 * (L + length(p)) + 2e-6 * ud);
      worst_gap = std::max(worst_gap, std::fabs(ud - ref) / L);
      double ex = exact_triangle(p, t.a, t.b, t.c);
      double etol = 1e-6 * (L + length(p));
      ASSERT_NEAR(ud, ex, etol);
      ASSERT_NEAR(cp.distance, ex, etol);
      worst_exact =
          std::max(worst_exact, std::max(std::fabs(ud - ex), std::fabs(cp.distance - ex)) / (L + length(p)));
      // The closest point is the weighted vertex sum and lies at `distance`.
      EXPECT_GE(cp.wa, 0.0f);
      EXPECT_GE(cp.wb, 0.0f);
      EXPECT_GE(cp.wc, 0.0f);
      EXPECT_NEAR(cp.wa + cp.wb + cp.wc, 1.0f, 1e-5f);
      // The weights are conditioned like 1 / sin(smallest angle) on slivers.
      float cond = std::max(1.0f, L * L / std::max(length(cross(t.b - t.a, t.c - t.a)), 1e-30f));
      float3 q = t.a * cp.wa + t.b * cp.wb + t.c * cp.wc;
      EXPECT_LE(length(q - cp.point), 1e-6f * (L + length(p)) * cond);
      EXPECT_NEAR(length(p - cp.point), cp.distance, 1e-6f * (L + length(p)));
    }
  }
  std::printf(
      "[distance] ud_triangle vs refined brute force: max |diff| / edge = %.3g (sampling resolution)\n",
      worst_gap);
  std::printf("[distance] ud_triangle, closest point vs long double: max |diff| / (edge + |p|) = %.3g\n",
              worst_exact);
}

TEST(Distance, DegenerateTrianglesAreFinite) {
  std::mt19937 rng(7);
  const float3 a = make_f3(0.5f, -0.25f, 2.0f), b = make_f3(1.5f, 0.75f, 1.0f);
  Tri cases[] = {
      {a, a, a},                                                      // a point
      {a, a, b},                                                      // two coincident vertices
      {a, b, a + (b - a) * 0.3f},                                     // collinear, inner third vertex
      {a, b, a + (b - a) * 2.0f},                                     // collinear, outer third vertex
      {a, b, a + (b - a) * 0.5f + make_f3(0, 1e-7f, 0)},              // sliver below the plane threshold
      {make_f3(0.0f), make_f3(1e-20f, 0, 0), make_f3(0, 1e-20f, 0)},  // tiny
  };
  for (const Tri& t : cases) {
    for (int k = 0; k < 300; ++k) {
      float3 p = rand3(rng, -2.0f, 3.0f);
      if (k < 3) p = k == 0 ? t.a : (k == 1 ? t.b : (t.a + t.c) * 0.5f);
      float ud = ud_triangle(p, t.a, t.b, t.c);
      TriangleClosest cp = triangle_closest_point(p, t.a, t.b, t.c);
      float3 g;
      float dg = de_eval_grad(SDF_DE_TRIANGLE, t.a, t.b, t.c, p, g);
      ASSERT_TRUE(std::isfinite(ud) && std::isfinite(cp.distance) && std::isfinite(dg));
      ASSERT_TRUE(std::isfinite(cp.wa) && std::isfinite(cp.wb) && std::isfinite(cp.wc));
      ASSERT_NEAR(length(g), 1.0f, 1e-5f);
      double coarse;
      double ref = brute_triangle(p, t.a, t.b, t.c, &coarse);
      double tol = 1e-5 * (1.0 + length(p)) + coarse;
      EXPECT_NEAR(ud, ref, tol);
      EXPECT_NEAR(cp.distance, ref, tol);
      for (int kind = 0; kind < SDF_DE_COUNT; ++kind) {
        float3 lo, hi;
        de_base_bounds(kind, t.a, t.b, t.c, lo, hi);
        ASSERT_TRUE(std::isfinite(de_eval(kind, t.a, t.b, t.c, p)));
        ASSERT_TRUE(std::isfinite(lo.x + lo.y + lo.z + hi.x + hi.y + hi.z));
      }
    }
  }
}

// Sphere and cube: the distance to a dense sample of the surface, signed by an
// inside test, bounds |DE| from above within the sample spacing.
TEST(Distance, SphereAndBoxMatchBruteForce) {
  std::mt19937 rng(99);
  for (int it = 0; it < 40; ++it) {
    Tri t = random_triangle(rng);
    D3 a = d3(t.a), b = d3(t.b), c = d3(t.c);
    D3 m = {(a.x + b.x + c.x) / 3, (a.y + b.y + c.y) / 3, (a.z + b.z + c.z) / 3};
    double R = (dist(a, m) + dist(b, m) + dist(c, m)) / 6.0;  // half the mean centroid-vertex distance
    float3 lo, hi;
    de_base_bounds(SDF_DE_SPHERE, t.a, t.b, t.c, lo, hi);
    EXPECT_NEAR(0.5 * (hi.x - lo.x), R, 1e-5 * (R + length(t.a)));
    EXPECT_NEAR(0.5 * (hi.y + lo.y), m.y, 1e-5 * (R + length(t.a)));
    const int N = 40;  // sphere: N*N Fibonacci points; cube: 6 N*N face grids
    double sph_spacing = 4.0 * R / N, box_spacing = 2.0 * R / N * std::sqrt(0.5);
    for (int k = 0; k < 25; ++k) {
      float3 pf = make_f3(float(m.x), float(m.y), float(m.z)) + rand3(rng, -3.0f, 3.0f) * float(R);
      D3 p = d3(pf);
      double ds = 1e300;
      for (int i = 0; i < N * N; ++i) {
        double zz = 1.0 - (2.0 * i + 1.0) / (N * N), rr = std::sqrt(1.0 - zz * zz), ph = 2.39996323 * i;
        ds = std::min(ds, dist(p, {m.x + R * rr * std::cos(ph), m.y + R * rr * std::sin(ph), m.z + R * zz}));
      }
      double dp = dist(p, m);
      double sph = dp < R ? -ds : ds;
      double db = 1e300;
      for (int f = 0; f < 6; ++f)
        for (int i = 0; i <= N; ++i)
          for (int j = 0; j <= N; ++j) {
            double u = -R + 2.0 * R * i / N, v = -R + 2.0 * R * j / N, w = (f & 1) ? R : -R;
            D3 q = f < 2 ? D3{m.x + w, m.y + u, m.z + v}
                         : (f < 4 ? D3{m.x + u, m.y + w, m.z + v} : D3{m.x + u, m.y + v, m.z + w});
            db = std::min(db, dist(p, q));
          }
      bool inside = std::fabs(p.x - m.x) < R && std::fabs(p.y - m.y) < R && std::fabs(p.z - m.z) < R;
      double box = inside ? -db : db;
      double tol = 2e-6 * (R + length(pf));
      float es = de_eval(SDF_DE_SPHERE, t.a, t.b, t.c, pf), eb = de_eval(SDF_DE_BOX, t.a, t.b, t.c, pf);
      EXPECT_LE(std::fabs(es), std::fabs(sph) + tol);
      EXPECT_GE(std::fabs(es), std::fabs(sph) - sph_spacing - tol);
      EXPECT_LE(std::fabs(eb), std::fabs(box) + tol);
      EXPECT_GE(std::fabs(eb), std::fabs(box) - box_spacing - tol);
      if (std::fabs(sph) > tol + sph_spacing) {
        EXPECT_EQ(es > 0, sph > 0);
      }
      if (std::fabs(box) > tol + box_spacing) {
        EXPECT_EQ(eb > 0, box > 0);
      }
    }
  }
}

// Analytic gradients: unit length, equal to central differences where the
// DE is differentiable (off the triangle, off the sphere centre, off the
// cube's medial planes), and 1-Lipschitz pairs for all three.
TEST(Distance, GradientsMatchFiniteDifferences) {
  std::mt19937 rng(2024);
  for (int kind = 0; kind < SDF_DE_COUNT; ++kind) {
    int checked = 0;
    for (int it = 0; it < 300; ++it) {
      Tri t = random_triangle(rng);
      float L = tri_scale(t);
      float3 m = (t.a + t.b + t.c) * (1.0f / 3.0f);
      for (int k = 0; k < 10; ++k) {
        float3 p = m + rand3(rng, -1.5f * L, 1.5f * L);
        float3 g;
        float v = de_eval_grad(kind, t.a, t.b, t.c, p, g);
        ASSERT_NEAR(length(g), 1.0f, 1e-5f);
        ASSERT_NEAR(v, de_eval(kind, t.a, t.b, t.c, p), 4e-6f * (L + length(p)));
        float3 q = p + rand3(rng, -0.3f * L, 0.3f * L);
        ASSERT_LE(std::fabs(de_eval(kind, t.a, t.b, t.c, q) - v), length(q - p) + 4e-6f * (L + length(p)));
        // Skip points near the non-differentiable sets.
        // The FD error grows like h / (distance to the nearest kink or edge
        // of the set), so those are kept 0.1 L away.
        const float margin = 0.1f * L;
        if (kind == SDF_DE_TRIANGLE && v < margin) continue;
        if (kind == SDF_DE_SPHERE && length(p - m) < margin) continue;
        if (kind == SDF_DE_BOX) {
          float3 d = abs(p - m);
          float a0 = std::max(d.x, std::max(d.y, d.z)), a2 = std::min(d.x, std::min(d.y, d.z));
          float a1 = d.x + d.y + d.z - a0 - a2;
          if (v < 0.0f && a0 - a1 < margin) continue;  // near a medial plane inside
          if (std::fabs(v) < margin) continue;
        }
        float h = 1e-3f * L;
        float3 fd = make_f3(de_eval(kind, t.a, t.b, t.c, p + make_f3(h, 0, 0)) -
                                de_eval(kind, t.a, t.b, t.c, p - make_f3(h, 0, 0)),
                            de_eval(kind, t.a, t.b, t.c, p + make_f3(0, h, 0)) -
                                de_eval(kind, t.a, t.b, t.c, p - make_f3(0, h, 0)),
                            de_eval(kind, t.a, t.b, t.c, p + make_f3(0, 0, h)) -
                                de_eval(kind, t.a, t.b, t.c, p - make_f3(0, 0, h))) /
                    (2.0f * h);
        float tol = 2e-3f + h / margin + 4e-7f * length(p) / h;
        EXPECT_LE(length(fd - g), tol) << "kind " << kind;
        ++checked;
      }
    }
    EXPECT_GT(checked, 1000) << "kind " << kind;
  }
}

// On the triangle the gradient is the face normal, oriented towards p.
TEST(Distance, GradientOnTheTriangleIsTheFaceNormal) {
  float3 a = make_f3(0, 0, 0), b = make_f3(2, 0, 0), c = make_f3(0, 1, 0);
  float3 g;
  float v = de_eval_grad(SDF_DE_TRIANGLE, a, b, c, make_f3(0.5f, 0.25f, 0.0f), g);
  EXPECT_EQ(v, 0.0f);
  EXPECT_NEAR(std::fabs(g.z), 1.0f, 1e-6f);
  v = de_eval_grad(SDF_DE_TRIANGLE, a, b, c, make_f3(0.5f, 0.25f, -0.5f), g);
  EXPECT_NEAR(v, 0.5f, 1e-6f);
  EXPECT_NEAR(g.z, -1.0f, 1e-6f);
  TriangleClosest cp = triangle_closest_point(make_f3(0.5f, 0.25f, 3.0f), a, b, c);
  EXPECT_NEAR(cp.wa, 0.5f, 1e-6f);
  EXPECT_NEAR(cp.wb, 0.25f, 1e-6f);
  EXPECT_NEAR(cp.wc, 0.25f, 1e-6f);
  // Vertex and edge regions.
  cp = triangle_closest_point(make_f3(-1, -1, 0), a, b, c);
  EXPECT_EQ(cp.wa, 1.0f);
  cp = triangle_closest_point(make_f3(1, -1, 1), a, b, c);
  EXPECT_NEAR(cp.wb, 0.5f, 1e-6f);
  EXPECT_NEAR(cp.distance, std::sqrt(2.0f), 1e-6f);
}

TEST(Distance, BaseBoundsHoldTheBaseSet) {
  std::mt19937 rng(5);
  for (int it = 0; it < 200; ++it) {
    Tri t = random_triangle(rng);
    for (int kind = 0; kind < SDF_DE_COUNT; ++kind) {
      float3 lo, hi;
      de_base_bounds(kind, t.a, t.b, t.c, lo, hi);
      float L = tri_scale(t), eps = 1e-5f * (L + max_component(abs(lo)) + max_component(abs(hi)));
      for (int k = 0; k < 200; ++k) {
        float3 p = lo + (hi - lo) * 0.5f + (hi - lo) * rand3(rng, -1.0f, 1.0f);
        bool outside = p.x < lo.x - eps || p.y < lo.y - eps || p.z < lo.z - eps || p.x > hi.x + eps ||
                       p.y > hi.y + eps || p.z > hi.z + eps;
        if (outside) {
          EXPECT_GT(de_eval(kind, t.a, t.b, t.c, p), 0.0f);
        }
      }
    }
  }
}
