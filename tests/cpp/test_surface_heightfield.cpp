// Surface-space displacement on a flat quad is a heightfield: z = D(x, y),
// D the height map's bilinear interpolation times scale (about midlevel).
// 1e5 rays on the Embree and the portable devices against a brute-force
// root finder of that heightfield written here from the definition (its own
// bilinear lookup, a Lipschitz-certified grid along the ray), sharing no
// code with the prisms, their tetrahedra or the min-max pyramid.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "host/kernel_geometry.h"
#include "session/device_factory.h"
#include "surface_brute_force.h"

namespace {

using sdf::DeviceKind;

using namespace surface_brute;

// g(t) = z(t) - d(x(t), y(t)) on the part of the ray over the quad [0, 1]^2
// (its UVs are (x, y)).
Root brute_force(const Heightfield& hf, const Ray& ray, double lip_uv) {
  double t0 = ray.tmin, t1 = ray.tmax;
  for (int axis = 0; axis < 2; ++axis) {
    double o = axis == 0 ? ray.origin.x : ray.origin.y, dd = axis == 0 ? ray.dir.x : ray.dir.y;
    if (std::fabs(dd) < 1e-12) {
      if (o < 0.0 || o > 1.0) return Root{};
      continue;
    }
    double a = (0.0 - o) / dd, b = (1.0 - o) / dd;
    t0 = std::max(t0, std::min(a, b));
    t1 = std::min(t1, std::max(a, b));
  }
  auto g = [&](double t) {
    double x = ray.origin.x + t * ray.dir.x, y = ray.origin.y + t * ray.dir.y, z = ray.origin.z + t * ray.dir.z;
    return z - hf.d(x, y);
  };
  return first_root(g, t0, t1, 1.0 + lip_uv, 256);
}

sdf::Scene quad_scene() {
  sdf::Scene scene;
  sdf::Mesh m;
  m.name = "quad";
  m.positions = {make_f3(0, 0, 0), make_f3(1, 0, 0), make_f3(1, 1, 0), make_f3(0, 1, 0)};
  m.normals.assign(4, make_f3(0, 0, 1));
  m.uvs = {make_f2(0, 0), make_f2(1, 0), make_f2(1, 1), make_f2(0, 1)};
  m.indices = {0, 1, 2, 0, 2, 3};
  scene.meshes.push_back(m);
  return scene;
}

sdf::SurfaceDisplacement map_settings() {
  sdf::SurfaceDisplacement s;
  s.space = sdf::DisplaceSpace::Surface;
  s.height_map = map_texture();
  s.midlevel = kMidlevel;
  s.scale = kScale;
  return s;
}

std::vector<Ray> quad_rays(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.02f, 0.98f), side(-1.0f, 1.0f);
  std::vector<Ray> rays;
  for (size_t i = 0; i < n; ++i) {
    float3 target = make_f3(u(rng), u(rng), 0.0f);
    // From above, at every angle down to grazing; a tenth from below.
    float3 origin = make_f3(u(rng) + side(rng), u(rng) + side(rng), i % 10 == 0 ? -0.3f : 0.05f + 0.5f * u(rng));
    rays.push_back(make_ray(origin, normalize(target - origin), 0.0f, 10.0f));
  }
  return rays;
}

void expect_heightfield(DeviceKind kind) {
  sdf::Scene scene = quad_scene();
  sdf::PackedScene packed = sdf::pack_scene(scene, sdf::PackOptions{});
  sdf::SurfaceDisplacement surface = map_settings();
  IntersectParams ip = sdf::make_intersect_params(SDF_DE_TRIANGLE, sdf::Strategy::Fast, make_displacement_none(),
                                                  packed.bounds);
  sdf::KernelGeometry geometry =
      sdf::build_kernel_geometry(packed, sdf::RenderMode::Sdf, ip, nullptr, &scene, &surface);
  ASSERT_EQ(geometry.surface.prisms.size(), 2u);
  std::unique_ptr<sdf::Device> device = sdf::make_device(kind, packed, geometry);
  std::vector<Ray> rays = quad_rays(100000, 11);
  std::vector<SurfaceHit> hits(rays.size());
  std::vector<uint8_t> found(rays.size());
  sdf::TraceCounters counters;
  device->intersect(rays.data(), rays.size(), hits.data(), found.data(), counters);
  Heightfield hf;
  const double lip = hf.lipschitz_uv();
  size_t n_hit = 0, near_root = 0, border = 0, misses = 0, false_hits = 0, t_off = 0, grazing = 0, normal_off = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    Root b = brute_force(hf, rays[i], lip);
    if (b.grazing && !b.hit) {
      grazing++;
      continue;
    }
    if (b.hit != bool(found[i])) {
      (b.hit ? misses : false_hits)++;
      if (getenv("SDF_DEBUG")) {
        float3 p = ray_at(rays[i], float(b.t));
        std::printf("miss/false: brute %d t %.7f at (%.6f %.6f %.6f) texel (%.5f %.5f), dir (%.5f %.5f %.5f)\n",
                    int(b.hit), b.t, p.x, p.y, p.z, p.x * kMapW - 0.5, p.y * kMapH - 0.5, rays[i].dir.x,
                    rays[i].dir.y, rays[i].dir.z);
      }
      continue;
    }
    if (!b.hit) continue;
    n_hit++;
    // A root on the quad's border, where the ray enters the shell's side
    // under the surface, is a tie the two finders may break either way.
    float3 q = ray_at(rays[i], hits[i].t);
    if (std::min(std::min(q.x, 1.0f - q.x), std::min(q.y, 1.0f - q.y)) < 1e-4f) {
      border++;
      continue;
    }
    // Off: not the brute force's root (1e-5), and either another root
    // (1e-3) or a point off the surface by more than float32 allows for the
    // shell map (its betas lose 1e-7 times the triangle-to-shell aspect,
    // here 12, of the triangle's size: |g| up to about 2e-6).
    const float dt = std::fabs(float(b.t) - hits[i].t), g = float(q.z - hf.d(q.x, q.y));
    if (dt > 1e-5f) near_root++;
    if (dt > 1e-3f || (dt > 1e-5f && std::fabs(g) > 4e-6f)) {
      t_off++;
      if (getenv("SDF_DEBUG"))
        std::printf("t off: brute %.7f ours %.7f dir.z %.4f q (%.5f %.5f %.5f) g %g\n", b.t, hits[i].t,
                    rays[i].dir.z, q.x, q.y, q.z, g);
    }
    // The normal: the heightfield's (-dD/dx, -dD/dy, 1).
    float2 gd = hf.grad(q.x, q.y);
    float3 n = normalize(make_f3(-gd.x, -gd.y, 1.0f));
    if (std::fabs(dot(n, hits[i].ng)) < 0.99999f) normal_off++;
  }
  std::printf("  %s: %zu rays, %zu hits, %zu misses, %zu false hits, %zu t off (%zu beyond 1e-5 but on the surface), %zu normals off, %zu "
              "grazing (undecided), %zu on the border\n",
              sdf::device_name(kind), rays.size(), n_hit, misses, false_hits, t_off, near_root, normal_off, grazing, border);
  EXPECT_LT(border, rays.size() / 1000);
  EXPECT_GT(n_hit, rays.size() / 2);
  EXPECT_EQ(misses, 0u);
  EXPECT_EQ(false_hits, 0u);
  EXPECT_EQ(t_off, 0u);
  // A hit on a texel border may take the derivative of either cell.
  EXPECT_LT(normal_off, rays.size() / 1000);
  EXPECT_LT(grazing, rays.size() / 1000);
}

}  // namespace

TEST(SurfaceDisplacement, FlatQuadIsTheHeightfieldOnEmbree) { expect_heightfield(DeviceKind::Embree); }
TEST(SurfaceDisplacement, FlatQuadIsTheHeightfieldOnPortable) { expect_heightfield(DeviceKind::Portable); }
