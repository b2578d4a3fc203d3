// Comparing a device with the Embree device (the reference): the same hits
// on 1e5 rays per operator and amplitude, and the same images. Shared by
// the portable device's tests (run everywhere) and the CUDA device's (run
// where there is a GPU).
#pragma once
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "host/kernel_geometry.h"
#include "host/render.h"
#include "scene/displacement_names.h"
#include "scene/gltf_loader.h"
#include "scene/mesh_ops.h"
#include "session/device_factory.h"

namespace device_compare {

using sdf::DeviceKind;

struct Case {
  const char* op;
  float amplitude;  // fraction of the bounding-box diagonal (the benchmark's small and large)
};

inline sdf::Scene test_scene() {
  sdf::Scene scene = sdf::load_gltf(std::string(SDF_MODELS_DIR) + "/suzanne.glb");
  for (sdf::Mesh& m : scene.meshes) m = sdf::subdivide_flat(m, 1);
  return scene;
}

inline DisplacementParams case_displacement(const Case& c, float diagonal) {
  int op = sdf::displacement_op_from_name(c.op);
  if (op == SDF_OP_NONE) return make_displacement_none();
  float wavelength = 0.05f * diagonal;
  float freq = op == SDF_OP_SINXYZ ? 2.0f * SDF_PI / wavelength : 1.0f / wavelength;
  return make_displacement(op, c.amplitude * diagonal, freq, 4, 2.0f, 0.5f, -1.0f, 0);
}

// Rays from a sphere around the mesh towards points inside its box: most hit,
// many graze, some miss.
inline std::vector<Ray> test_rays(const sdf::Bounds& b, size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f), s(-1.0f, 1.0f);
  float3 c = (b.lo + b.hi) * 0.5f, half = (b.hi - b.lo) * 0.5f;
  float radius = 1.5f * b.diagonal();
  std::vector<Ray> rays;
  rays.reserve(n);
  while (rays.size() < n) {
    float3 d = make_f3(s(rng), s(rng), s(rng));
    if (dot(d, d) > 1.0f || dot(d, d) < 1e-4f) continue;
    float3 origin = c + normalize(d) * radius;
    float3 target = c + make_f3(s(rng) * half.x, s(rng) * half.y, s(rng) * half.z);
    rays.push_back(make_ray(origin, normalize(target - origin), 0.0f, 10.0f * radius));
  }
  return rays;
}

// Whether two prims share a vertex position: the prims a root on their
// common edge or vertex may be reported on by either device.
inline bool neighbours(const sdf::PackedScene& packed, uint32_t a, uint32_t b) {
  const PackedPrimitive &p = packed.prims[a], &q = packed.prims[b];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      float3 u = prim_vertex(p, uint32_t(i)), v = prim_vertex(q, uint32_t(j));
      if (u.x == v.x && u.y == v.y && u.z == v.z) return true;
    }
  return false;
}

struct Hits {
  std::vector<SurfaceHit> hit;
  std::vector<uint8_t> found;
};

inline Hits trace(const sdf::PackedScene& packed, sdf::KernelGeometry& geometry, DeviceKind kind,
                  const std::vector<Ray>& rays) {
  std::unique_ptr<sdf::Device> device = sdf::make_device(kind, packed, geometry);
  Hits h;
  h.hit.resize(rays.size());
  h.found.resize(rays.size());
  sdf::TraceCounters counters;
  device->intersect(rays.data(), rays.size(), h.hit.data(), h.found.data(), counters);
  EXPECT_EQ(counters.rays, rays.size()) << sdf::device_name(kind);
  return h;
}

inline IntersectParams fast_params(const sdf::PackedScene& packed, const DisplacementParams& d) {
  return sdf::make_intersect_params(SDF_DE_TRIANGLE, sdf::Strategy::Fast, d, packed.bounds);
}

// 1e5 rays on `kind` and on Embree. t within 1e-5 of the scene's size (the
// issue's bar; the marcher's own tolerance is 1e-6 of it plus the
// footprint, and the rays here carry no footprint). A different prim at the
// same t is a tie: the root lies where two prims' fields meet (a shared edge
// or vertex, where overlapping shell pieces of both owners hold it) and the
// devices test them in another order. Ties are allowed only between prims
// that share a vertex (about 1 ray in 10^4 here); any other prim difference
// fails, and so does any hit/miss difference.
inline void expect_same_hits(DeviceKind kind, sdf::RenderMode mode, const Case& c) {
  sdf::Scene scene = test_scene();
  float diagonal = scene.bounds().diagonal();
  DisplacementParams d = case_displacement(c, diagonal);
  sdf::PackedScene packed = sdf::pack_scene(scene, sdf::PackOptions{});
  sdf::KernelGeometry geometry = sdf::build_kernel_geometry(packed, mode, fast_params(packed, d));
  std::vector<Ray> rays = test_rays(packed.bounds, 100000, 7);
  Hits embree = trace(packed, geometry, DeviceKind::Embree, rays);
  Hits other = trace(packed, geometry, kind, rays);
  const float t_tol = 1e-5f * diagonal;
  size_t hits = 0, found_mismatch = 0, t_mismatch = 0, prim_ties = 0, prim_mismatch = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    if (embree.found[i] != other.found[i]) {
      found_mismatch++;
      continue;
    }
    if (!embree.found[i]) continue;
    hits++;
    const SurfaceHit &a = embree.hit[i], &b = other.hit[i];
    if (std::fabs(a.t - b.t) > t_tol) t_mismatch++;
    else if (a.prim != b.prim) (neighbours(packed, a.prim, b.prim) ? prim_ties : prim_mismatch)++;
  }
  const char* name = mode == sdf::RenderMode::Triangles ? "triangles" : c.op;
  std::printf("  %s %-9s %5.3f: %zu rays, %zu hits, %zu hit/miss differ, %zu t differ, %zu neighbour ties, "
              "%zu other prims\n",
              sdf::device_name(kind), name, c.amplitude, rays.size(), hits, found_mismatch, t_mismatch, prim_ties,
              prim_mismatch);
  EXPECT_GT(hits, rays.size() / 4) << name;
  EXPECT_EQ(found_mismatch, 0u) << name << " " << c.amplitude;
  EXPECT_EQ(t_mismatch, 0u) << name << " " << c.amplitude;
  EXPECT_EQ(prim_mismatch, 0u) << name << " " << c.amplitude;
}

// Scale 0 with an offset: every prim is marched (no closed form), through
// shell pieces.
inline void expect_same_hits_offset_shell(DeviceKind kind) {
  sdf::Scene scene = test_scene();
  float diagonal = scene.bounds().diagonal();
  DisplacementParams d = make_displacement(SDF_OP_NONE, 0.0f, 1.0f, 1, 2.0f, 0.5f, 0.004f * diagonal, 0);
  sdf::PackedScene packed = sdf::pack_scene(scene, sdf::PackOptions{});
  sdf::KernelGeometry geometry = sdf::build_kernel_geometry(packed, sdf::RenderMode::Sdf, fast_params(packed, d));
  ASSERT_TRUE(geometry.use_pieces);
  std::vector<Ray> rays = test_rays(packed.bounds, 20000, 11);
  Hits a = trace(packed, geometry, DeviceKind::Embree, rays);
  Hits b = trace(packed, geometry, kind, rays);
  size_t differ = 0, hits = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    hits += a.found[i];
    if (a.found[i] != b.found[i] || (a.found[i] && std::fabs(a.hit[i].t - b.hit[i].t) > 1e-5f * diagonal)) differ++;
  }
  EXPECT_GT(hits, rays.size() / 4);
  EXPECT_EQ(differ, 0u);
}

// Whole images: the same integrator and sampler on both devices, so a pixel
// differs only where a hit's round-off (Embree's triangle test and normal
// against the core's, a root refined from another piece's interval) turns a
// path another way. Those are few, and a difference there is bounded by the
// pixel's range: at least 99% of pixels within 1e-3 and the mean absolute
// difference below 1e-3 of the mean pixel value. Every pixel of the device's
// image is finite, and at least 99% of them see the same prim first (the
// rest: ties at shared edges, grazing rays).
inline void expect_same_image(DeviceKind kind, sdf::RenderMode mode, const Case& c) {
  sdf::Scene scene = test_scene();
  DisplacementParams d = case_displacement(c, scene.bounds().diagonal());
  sdf::RenderSettings s;
  s.width = 96;
  s.height = 72;
  s.spp = 2;
  s.bounces = 2;
  s.mode = mode;
  sdf::Image e = sdf::render(scene, s, d);
  s.device = kind;
  sdf::Image p = sdf::render(scene, s, d);
  ASSERT_EQ(e.color.size(), p.color.size());
  ASSERT_EQ(e.prim_id.size(), p.prim_id.size());
  size_t close = 0, pixels = e.color.size() / 4, identical = 0, same_prim = 0;
  double sum_diff = 0.0, sum = 0.0;
  for (size_t i = 0; i < pixels; ++i) {
    float worst = 0.0f;
    for (int k = 0; k < 3; ++k) {
      float diff = std::fabs(e.color[i * 4 + k] - p.color[i * 4 + k]);
      worst = std::fmax(worst, diff);
      sum_diff += diff;
      sum += std::fabs(e.color[i * 4 + k]);
    }
    close += worst <= 1e-3f;
    identical += worst == 0.0f;
    same_prim += e.prim_id[i] == p.prim_id[i];
    for (int k = 0; k < 4; ++k) ASSERT_TRUE(std::isfinite(p.color[i * 4 + k])) << "pixel " << i << " channel " << k;
  }
  std::printf("  %s %-9s %5.3f: %zu of %zu pixels within 1e-3 (%zu identical, %zu same prim), "
              "mean |diff| / mean = %.2e\n",
              sdf::device_name(kind), mode == sdf::RenderMode::Triangles ? "triangles" : c.op, c.amplitude, close,
              pixels, identical, same_prim, sum_diff / std::fmax(sum, 1e-30));
  EXPECT_GE(double(close), 0.99 * double(pixels));
  EXPECT_LE(sum_diff, 1e-3 * sum);
  EXPECT_GE(double(same_prim), 0.99 * double(pixels));
  EXPECT_EQ(p.stats.samples_done, s.spp);
}

}  // namespace device_compare
