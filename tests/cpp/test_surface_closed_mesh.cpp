// Surface-space displacement on a closed mesh (an icosphere, smooth normals,
// planar UVs): the fast path (BVH, per-prism layer clip, tetrahedron
// clipping with slack, min-max pyramid search, per-cell quadratic) against
// a brute force of the same field: every prism's three tetrahedra built
// here in double from the packed vertices and normals by the documented
// rule (vertices ordered by position; (a0 b0 c0 c1), (a0 b0 b1 c1),
// (a0 a1 b1 c1)), the ray clipped to each, and g = layer - d searched with
// a Lipschitz certificate (surface_brute_force.h). No BVH, no pyramid.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <map>
#include <random>
#include <vector>

#include "host/kernel_geometry.h"
#include "session/device_factory.h"
#include "surface_brute_force.h"

namespace {

using namespace surface_brute;

struct D3 {
  double x, y, z;
};
D3 d3(float3 v) { return {v.x, v.y, v.z}; }
D3 operator+(D3 a, D3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
D3 operator-(D3 a, D3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
D3 operator*(D3 a, double s) { return {a.x * s, a.y * s, a.z * s}; }
double dot(D3 a, D3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
D3 cross(D3 a, D3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
double len(D3 a) { return std::sqrt(dot(a, a)); }

sdf::Mesh icosphere(int levels) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<D3> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                       {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  std::vector<std::array<int, 3>> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                       {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                       {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                       {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[a] + v[b]) * 0.5);
      return mid[key] = int(v.size()) - 1;
    };
    std::vector<std::array<int, 3>> g;
    for (auto& tri : f) {
      int a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]), c = midpoint(tri[2], tri[0]);
      g.push_back({tri[0], a, c});
      g.push_back({tri[1], b, a});
      g.push_back({tri[2], c, b});
      g.push_back({a, b, c});
    }
    f = g;
  }
  sdf::Mesh m;
  m.name = "icosphere";
  for (D3 p : v) {
    D3 n = p * (1.0 / len(p));
    m.positions.push_back(make_f3(float(n.x), float(n.y), float(n.z)));
    m.normals.push_back(make_f3(float(n.x), float(n.y), float(n.z)));
    m.uvs.push_back(make_f2(float(0.5 + 0.45 * n.x), float(0.5 + 0.45 * n.y)));
  }
  for (auto& tri : f)
    for (int k : tri) m.indices.push_back(uint32_t(k));
  return m;
}

struct Tet {
  D3 v0, row[3];
  int corner[4];
};

// A root of the sweep below, with where it is: its prism and base weights.
struct SweepRoot : Root {
  size_t prism = 0;
  double w[3] = {0, 0, 0};
};

// The brute force's first root over every prism, by a sweep through its
// layers: the layer at d is the triangle (P_k + d N_k), which the ray meets
// in one point (t(d), w(d)); the surface is where F(d) = d - height(w(d)) is
// zero with w(d) inside the triangle. F is sampled densely over the layer
// range, every sign change bisected, and the nearest t kept. Nothing here
// uses tetrahedra, Newton or the fast path's bounds.
SweepRoot brute_force(const std::vector<std::array<D3, 6>>& corners, const std::vector<std::array<float2, 3>>& uvs,
                      const Heightfield& hf, double layer_lo, double layer_hi, const Ray& ray) {
  D3 o = d3(ray.origin), dir = d3(ray.dir);
  SweepRoot best;
  best.t = ray.tmax;
  const double span = layer_hi - layer_lo;
  for (size_t p = 0; p < corners.size(); ++p) {
    const auto& c = corners[p];
    // The layer at d: corners c[k] + (c[3 + k] - c[k]) (d - lo) / span.
    auto meet = [&](double d, double& t, double* w) {
      double s = (d - layer_lo) / span;
      D3 v[3];
      for (int k = 0; k < 3; ++k) v[k] = c[k] + (c[3 + k] - c[k]) * s;
      D3 e1 = v[1] - v[0], e2 = v[2] - v[0], pv = cross(dir, e2);
      double det = dot(e1, pv);
      if (std::fabs(det) < 1e-14) return false;
      D3 tv = o - v[0], qv = cross(tv, e1);
      w[1] = dot(tv, pv) / det;
      w[2] = dot(dir, qv) / det;
      w[0] = 1 - w[1] - w[2];
      t = dot(e2, qv) / det;
      return true;
    };
    double w[3];
    auto F = [&](double d, double& t, bool& inside) {
      inside = false;
      if (!meet(d, t, w)) return 1.0;
      inside = w[0] >= -1e-9 && w[1] >= -1e-9 && w[2] >= -1e-9 && t > ray.tmin && t < ray.tmax;
      double u = w[0] * uvs[p][0].x + w[1] * uvs[p][1].x + w[2] * uvs[p][2].x;
      double v = w[0] * uvs[p][0].y + w[1] * uvs[p][1].y + w[2] * uvs[p][2].y;
      return d - hf.d(u, v);
    };
    // A quick reject: the box of the prism's six corners, padded.
    double lo3[3] = {1e300, 1e300, 1e300}, hi3[3] = {-1e300, -1e300, -1e300};
    for (const D3& q : c) {
      const double xs[3] = {q.x, q.y, q.z};
      for (int k = 0; k < 3; ++k) lo3[k] = std::min(lo3[k], xs[k]), hi3[k] = std::max(hi3[k], xs[k]);
    }
    const double os[3] = {o.x, o.y, o.z}, ds[3] = {dir.x, dir.y, dir.z};
    double ta = ray.tmin, tb = best.t;
    for (int k = 0; k < 3; ++k) {
      double pad = 1e-3 * (hi3[k] - lo3[k]) + 1e-6;
      if (std::fabs(ds[k]) < 1e-300) {
        if (os[k] < lo3[k] - pad || os[k] > hi3[k] + pad) tb = -1;
        continue;
      }
      double t0 = (lo3[k] - pad - os[k]) / ds[k], t1 = (hi3[k] + pad - os[k]) / ds[k];
      ta = std::max(ta, std::min(t0, t1));
      tb = std::min(tb, std::max(t0, t1));
    }
    if (!(ta <= tb)) continue;
    const int n = 2000;
    double t_prev, f_prev;
    bool in_prev;
    f_prev = F(layer_lo, t_prev, in_prev);
    for (int i = 1; i <= n; ++i) {
      double d = layer_lo + span * double(i) / n, t;
      bool in;
      double f = F(d, t, in);
      if ((f <= 0.0) != (f_prev <= 0.0) && (in || in_prev)) {
        double a = layer_lo + span * double(i - 1) / n, b = d, fa = f_prev;
        for (int it = 0; it < 60; ++it) {
          double m = 0.5 * (a + b), tm;
          bool inm;
          double fm = F(m, tm, inm);
          if ((fm <= 0.0) == (fa <= 0.0)) {
            a = m;
            fa = fm;
          } else {
            b = m;
          }
        }
        double tr;
        bool inr;
        F(0.5 * (a + b), tr, inr);
        if (inr && tr < best.t) {
          best.hit = true;
          best.t = tr;
          best.prism = p;
          for (int k = 0; k < 3; ++k) best.w[k] = w[k];
        }
      }
      t_prev = t, f_prev = f, in_prev = in;
    }
  }
  return best;
}

// The surface's unit normal at base weights w of prism p, by central
// differences of X(w) = P(w) + height(w) N(w) (P, N from the corners),
// turned to N's side.
D3 brute_normal(const std::array<D3, 6>& c, const std::array<float2, 3>& uv, const Heightfield& hf, double layer_lo,
                double layer_hi, const double* w0) {
  const double span = layer_hi - layer_lo;
  auto X = [&](const double* w) {
    D3 P{0, 0, 0}, N{0, 0, 0};
    double u = 0, v = 0;
    for (int k = 0; k < 3; ++k) {
      D3 nk = (c[3 + k] - c[k]) * (1.0 / span);
      P = P + (c[k] - nk * layer_lo) * w[k];
      N = N + nk * w[k];
      u += w[k] * uv[k].x;
      v += w[k] * uv[k].y;
    }
    return std::make_pair(P + N * hf.d(u, v), N);
  };
  const double h = 1e-6;
  D3 tangent[2];
  for (int k = 0; k < 2; ++k) {
    double wp[3] = {w0[0], w0[1], w0[2]}, wm[3] = {w0[0], w0[1], w0[2]};
    wp[k] += h, wp[2] -= h, wm[k] -= h, wm[2] += h;
    tangent[k] = (X(wp).first - X(wm).first) * (0.5 / h);
  }
  D3 n = cross(tangent[0], tangent[1]);
  n = n * (1.0 / len(n));
  return dot(n, X(w0).second) >= 0 ? n : n * -1.0;
}

void expect_closed_mesh(sdf::DeviceKind kind, double scale) {
  sdf::Scene scene;
  scene.meshes.push_back(icosphere(3));
  sdf::SurfaceDisplacement surface;
  surface.space = sdf::DisplaceSpace::Surface;
  surface.height_map = map_texture();
  surface.midlevel = kMidlevel;
  surface.scale = float(scale);
  sdf::PackedScene packed = sdf::pack_scene(scene, sdf::PackOptions{});
  IntersectParams ip = sdf::make_intersect_params(SDF_DE_TRIANGLE, sdf::Strategy::Fast, make_displacement_none(),
                                                  packed.bounds);
  sdf::KernelGeometry geometry =
      sdf::build_kernel_geometry(packed, sdf::RenderMode::Sdf, ip, nullptr, &scene, &surface);
  ASSERT_EQ(geometry.surface.prisms.size(), packed.prims.size());
  const double lo = geometry.surface.layer_lo, hi = geometry.surface.layer_hi;
  // Corners in split order from the packed prims (their stored normals).
  std::vector<std::array<D3, 6>> corners;
  std::vector<std::array<float2, 3>> uvs;
  for (size_t i = 0; i < packed.prims.size(); ++i) {
    const PackedPrimitive& p = packed.prims[i];
    int k[3] = {0, 1, 2};
    std::sort(k, k + 3, [&](int a, int b) {
      float3 pa = prim_vertex(p, uint32_t(a)), pb = prim_vertex(p, uint32_t(b));
      if (pa.x != pb.x) return pa.x < pb.x;
      if (pa.y != pb.y) return pa.y < pb.y;
      return pa.z < pb.z;
    });
    std::array<D3, 6> c;
    std::array<float2, 3> uv;
    const uint32_t n[3] = {p.n0, p.n1, p.n2};
    for (int j = 0; j < 3; ++j) {
      D3 v = d3(prim_vertex(p, uint32_t(k[j]))), nn = d3(decode_octahedral(n[k[j]]));
      c[j] = v + nn * lo;
      c[3 + j] = v + nn * hi;
      uv[j] = make_f2(packed.uvs[6 * i + 2 * k[j]], packed.uvs[6 * i + 2 * k[j] + 1]);
    }
    corners.push_back(c);
    uvs.push_back(uv);
  }
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> s(-1.0f, 1.0f);
  std::vector<Ray> rays;
  while (rays.size() < 4000) {
    float3 a = make_f3(s(rng), s(rng), s(rng)), b = make_f3(s(rng), s(rng), s(rng));
    if (dot(a, a) > 1 || dot(a, a) < 1e-3f) continue;
    float3 origin = normalize(a) * 3.0f, target = b * 1.1f;
    rays.push_back(make_ray(origin, normalize(target - origin), 0.0f, 10.0f));
  }
  std::unique_ptr<sdf::Device> device = sdf::make_device(kind, packed, geometry);
  std::vector<SurfaceHit> hits(rays.size());
  std::vector<uint8_t> found(rays.size());
  sdf::TraceCounters counters;
  device->intersect(rays.data(), rays.size(), hits.data(), found.data(), counters);
  Heightfield hf;
  hf.scale = float(scale);
  size_t n_hit = 0, misses = 0, false_hits = 0, t_off = 0, grazing = 0, n_normals = 0;
  double angle_sum = 0.0;
  for (size_t i = 0; i < rays.size(); ++i) {
    SweepRoot b = brute_force(corners, uvs, hf, lo, hi, rays[i]);
    if (b.grazing && !b.hit) {
      grazing++;
      continue;
    }
    if (b.hit != bool(found[i])) {
      (b.hit ? misses : false_hits)++;
      continue;
    }
    if (!b.hit) continue;
    n_hit++;
    if (std::fabs(b.t - hits[i].t) > 2e-5) t_off++;
    // The normal, where both found the hit on the same prism (at an edge
    // either may claim it).
    if (hits[i].prim != b.prism) continue;
    D3 nb = brute_normal(corners[b.prism], uvs[b.prism], hf, lo, hi, b.w), nf = d3(hits[i].ng);
    double cosine = std::fabs(dot(nb, nf)) / len(nf);
    angle_sum += std::acos(std::min(1.0, cosine)) * 180.0 / M_PI;
    n_normals++;
  }
  const double mean_angle = n_normals ? angle_sum / double(n_normals) : 0.0;
  std::printf("  %s, scale %g: %zu rays, %zu hits, %zu misses, %zu false hits, %zu t off by > 2e-5, %zu grazing; "
              "mean normal angle %.6f deg over %zu hits\n",
              sdf::device_name(kind), scale, rays.size(), n_hit, misses, false_hits, t_off, grazing, mean_angle,
              n_normals);
  EXPECT_GT(n_hit, rays.size() / 4);
  EXPECT_EQ(misses, 0u);
  EXPECT_EQ(false_hits, 0u);
  EXPECT_LE(t_off, rays.size() / 500);
  EXPECT_LT(grazing, rays.size() / 100);
  EXPECT_GT(n_normals, n_hit * 9 / 10);
  EXPECT_LT(mean_angle, 0.05);
}

}  // namespace

TEST(SurfaceDisplacement, ClosedMeshEqualsBruteForceOnEmbree) { expect_closed_mesh(sdf::DeviceKind::Embree, kScale); }
TEST(SurfaceDisplacement, ClosedMeshEqualsBruteForceOnPortable) { expect_closed_mesh(sdf::DeviceKind::Portable, kScale); }
// A shell far thinner than the clipping's float slack (4 abs_eps, about 1.6e-5
// here): a slack given along the ray would let a tetrahedron's sliver faces
// reach past the triangle, and prisms would spill onto their neighbours.
TEST(SurfaceDisplacement, ThinClosedShellEqualsBruteForceOnEmbree) { expect_closed_mesh(sdf::DeviceKind::Embree, 2e-6); }
TEST(SurfaceDisplacement, ThinClosedShellEqualsBruteForceOnPortable) {
  expect_closed_mesh(sdf::DeviceKind::Portable, 2e-6);
}
