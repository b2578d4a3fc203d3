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

namespace {

using sdf::DeviceKind;

constexpr int kMapW = 48, kMapH = 40;
constexpr float kScale = 0.08f, kMidlevel = 0.4f;

// A map with smooth waves, a plateau (flat: one pyramid block clears it)
// and a few single-texel spikes (what the min-max bounds must not miss).
std::vector<float> make_map() {
  std::vector<float> h(size_t(kMapW) * kMapH);
  for (int j = 0; j < kMapH; ++j)
    for (int i = 0; i < kMapW; ++i) {
      float v = 0.5f + 0.3f * std::sin(0.45f * i) * std::cos(0.3f * j);
      if (i > 30 && j > 24) v = 0.7f;
      if ((i * 7 + j * 13) % 97 == 0) v = 1.0f;
      h[size_t(j) * kMapW + i] = v;
    }
  return h;
}

// The definition, independently: texel (i, j) wraps (REPEAT), texel centres
// at ((i + 0.5) / W, (j + 0.5) / H), v = y here (the quad's UVs are (x, y)).
struct Heightfield {
  std::vector<float> map = make_map();
  float texel(int i, int j) const {
    i = ((i % kMapW) + kMapW) % kMapW;
    j = ((j % kMapH) + kMapH) % kMapH;
    return map[size_t(j) * kMapW + i];
  }
  float d(float x, float y) const {
    double fx = double(x) * kMapW - 0.5, fy = double(y) * kMapH - 0.5;
    int i = int(std::floor(fx)), j = int(std::floor(fy));
    double a = fx - i, b = fy - j;
    double h = (1 - a) * (1 - b) * texel(i, j) + a * (1 - b) * texel(i + 1, j) + (1 - a) * b * texel(i, j + 1) +
               a * b * texel(i + 1, j + 1);
    return float((h - kMidlevel) * kScale);
  }
  // grad D inside the bilinear cell holding (x, y), analytically.
  float2 grad(float x, float y) const {
    double fx = double(x) * kMapW - 0.5, fy = double(y) * kMapH - 0.5;
    int i = int(std::floor(fx)), j = int(std::floor(fy));
    double a = fx - i, b = fy - j;
    double h00 = texel(i, j), h10 = texel(i + 1, j), h01 = texel(i, j + 1), h11 = texel(i + 1, j + 1);
    double dx = (1 - b) * (h10 - h00) + b * (h11 - h01), dy = (1 - a) * (h01 - h00) + a * (h11 - h10);
    return make_f2(float(dx * kMapW * kScale), float(dy * kMapH * kScale));
  }
  // |grad D| <= scale * max texel step * texels per unit, per axis.
  float lipschitz() const {
    float step = 0.0f;
    for (int j = 0; j < kMapH; ++j)
      for (int i = 0; i < kMapW; ++i) {
        step = std::max(step, std::fabs(texel(i + 1, j) - texel(i, j)));
        step = std::max(step, std::fabs(texel(i, j + 1) - texel(i, j)));
      }
    return kScale * step * std::sqrt(float(kMapW * kMapW + kMapH * kMapH));
  }
};

struct BruteHit {
  bool hit = false, grazing = false;
  float t = 0.0f;
};

// g(t) = z(t) - D(x(t), y(t)) on the part of the ray over the quad
// [0, 1]^2, |g'| <= L; cells where |g(a)| + |g(b)| > L (b - a) hold no root.
BruteHit brute_force(const Heightfield& hf, const Ray& ray, float lip) {
  BruteHit out;
  float t0 = ray.tmin, t1 = ray.tmax;
  for (int axis = 0; axis < 2; ++axis) {
    float o = axis == 0 ? ray.origin.x : ray.origin.y, dd = axis == 0 ? ray.dir.x : ray.dir.y;
    if (std::fabs(dd) < 1e-12f) {
      if (o < 0.0f || o > 1.0f) return out;
      continue;
    }
    float a = (0.0f - o) / dd, b = (1.0f - o) / dd;
    t0 = std::max(t0, std::min(a, b));
    t1 = std::min(t1, std::max(a, b));
  }
  if (!(t0 < t1)) return out;
  auto g = [&](double t) {
    float3 p = ray_at(ray, float(t));
    return double(p.z) - double(hf.d(p.x, p.y));
  };
  const double L = 1.0 + lip;
  struct Cell { double a, b, ga, gb; };
  std::vector<Cell> stack;
  const int n = 256;
  std::vector<double> ts(n + 1), gs(n + 1);
  for (int k = 0; k <= n; ++k) {
    ts[k] = t0 + (t1 - t0) * double(k) / n;
    gs[k] = g(ts[k]);
  }
  for (int k = n - 1; k >= 0; --k) stack.push_back({ts[k], ts[k + 1], gs[k], gs[k + 1]});
  while (!stack.empty()) {
    Cell c = stack.back();
    stack.pop_back();
    if ((c.ga <= 0.0) != (c.gb <= 0.0)) {  // a root: bisect it
      for (int it = 0; it < 60; ++it) {
        double m = 0.5 * (c.a + c.b), gm = g(m);
        ((gm <= 0.0) == (c.ga <= 0.0) ? c.a : c.b) = m;
        if ((gm <= 0.0) == (c.ga <= 0.0)) c.ga = gm;
      }
      out.hit = true;
      out.t = float(0.5 * (c.a + c.b));
      return out;
    }
    if (std::fabs(c.ga) + std::fabs(c.gb) > L * (c.b - c.a)) continue;
    if (c.b - c.a < 1e-7) {
      out.grazing = true;  // a touch within L 1e-7 of zero: not decidable here
      continue;
    }
    double m = 0.5 * (c.a + c.b), gm = g(m);
    stack.push_back({m, c.b, gm, c.gb});
    stack.push_back({c.a, m, c.ga, gm});
  }
  return out;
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
  auto tex = std::make_shared<sdf::Texture>();
  tex->name = "test map";
  tex->width = kMapW;
  tex->height = kMapH;
  tex->channels = 1;
  tex->pixels = make_map();
  sdf::SurfaceDisplacement s;
  s.space = sdf::DisplaceSpace::Surface;
  s.height_map = tex;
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
  sdf::PackOptions po;
  po.vertex_ids = true;
  sdf::PackedScene packed = sdf::pack_scene(scene, po);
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
  const float lip = hf.lipschitz();
  size_t n_hit = 0, near_root = 0, border = 0, misses = 0, false_hits = 0, t_off = 0, grazing = 0, normal_off = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    BruteHit b = brute_force(hf, rays[i], lip);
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
    const float dt = std::fabs(b.t - hits[i].t), g = q.z - hf.d(q.x, q.y);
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
