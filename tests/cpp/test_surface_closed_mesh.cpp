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

// The brute force's first root over every prism and tetrahedron.
Root brute_force(const sdf::PackedScene& packed, const std::vector<std::array<D3, 6>>& corners,
                 const std::vector<std::array<float2, 3>>& uvs, const Heightfield& hf, double layer_lo,
                 double layer_hi, const Ray& ray) {
  const int tets[3][4] = {{0, 1, 2, 5}, {0, 1, 4, 5}, {0, 3, 4, 5}};
  const double lip_uv = hf.lipschitz_uv();
  D3 o = d3(ray.origin), dir = d3(ray.dir);
  Root best;
  best.t = ray.tmax;
  for (size_t p = 0; p < corners.size(); ++p) {
    const auto& c = corners[p];
    for (const auto& tc : tets) {
      D3 v0 = c[tc[0]], e1 = c[tc[1]] - v0, e2 = c[tc[2]] - v0, e3 = c[tc[3]] - v0;
      double det = dot(e1, cross(e2, e3));
      if (std::fabs(det) < 1e-18) continue;
      D3 rows[3] = {cross(e2, e3) * (1 / det), cross(e3, e1) * (1 / det), cross(e1, e2) * (1 / det)};
      double b0[4], b1[4];
      for (int j = 0; j < 3; ++j) {
        b0[j + 1] = dot(rows[j], o - v0);
        b1[j + 1] = dot(rows[j], dir);
      }
      b0[0] = 1 - b0[1] - b0[2] - b0[3];
      b1[0] = -(b1[1] + b1[2] + b1[3]);
      double t0 = ray.tmin, t1 = best.t;
      for (int j = 0; j < 4; ++j) {
        if (std::fabs(b1[j]) < 1e-300) {
          if (b0[j] < 0) t1 = -1;
          continue;
        }
        double l = -b0[j] / b1[j];
        if (b1[j] > 0) t0 = std::max(t0, l);
        else t1 = std::min(t1, l);
      }
      if (!(t0 < t1)) continue;
      // (w_a, w_b, w_c, s) at ray distance t.
      auto coords = [&](double t, double* w, double& s) {
        w[0] = w[1] = w[2] = s = 0;
        for (int j = 0; j < 4; ++j) {
          double beta = b0[j] + t * b1[j];
          w[tc[j] % 3] += beta;
          if (tc[j] >= 3) s += beta;
        }
      };
      auto g = [&](double t) {
        double w[3], s;
        coords(t, w, s);
        double u = w[0] * uvs[p][0].x + w[1] * uvs[p][1].x + w[2] * uvs[p][2].x;
        double v = w[0] * uvs[p][0].y + w[1] * uvs[p][1].y + w[2] * uvs[p][2].y;
        return layer_lo + s * (layer_hi - layer_lo) - hf.d(u, v);
      };
      // Slopes per unit t: the layer's and the UV's (constant in a tetrahedron).
      double wa[3], sa, wb[3], sb;
      coords(0.0, wa, sa);
      coords(1.0, wb, sb);
      double du = 0, dv = 0;
      for (int k = 0; k < 3; ++k) {
        du += (wb[k] - wa[k]) * uvs[p][k].x;
        dv += (wb[k] - wa[k]) * uvs[p][k].y;
      }
      double L = std::fabs((sb - sa) * (layer_hi - layer_lo)) + lip_uv * std::sqrt(du * du + dv * dv);
      Root r = first_root(g, t0, t1, L * 1.000001 + 1e-12, 16);
      best.grazing = best.grazing || r.grazing;
      if (r.hit && r.t < best.t) {
        best.hit = true;
        best.t = r.t;
      }
    }
  }
  return best;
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
  size_t n_hit = 0, misses = 0, false_hits = 0, t_off = 0, grazing = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    Root b = brute_force(packed, corners, uvs, hf, lo, hi, rays[i]);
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
  }
  std::printf("  %s, scale %g: %zu rays, %zu hits, %zu misses, %zu false hits, %zu t off by > 2e-5, %zu grazing\n",
              sdf::device_name(kind), scale, rays.size(), n_hit, misses, false_hits, t_off, grazing);
  EXPECT_GT(n_hit, rays.size() / 4);
  EXPECT_EQ(misses, 0u);
  EXPECT_EQ(false_hits, 0u);
  EXPECT_LE(t_off, rays.size() / 500);
  EXPECT_LT(grazing, rays.size() / 100);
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
