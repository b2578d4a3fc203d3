// Shell pieces built region by region on a ray's first visit
// (RenderSettings::lazy_build, device/cpu/embree_lazy_regions.h): the
// regions' boxes hold their pieces, their pieces are the eager build's, and
// the Embree device traces the same surface through them as through the
// eager build (a second method: the eager path is checked against brute
// force in test_marcher.cpp and test_shell_pieces.cpp).
#include <gtest/gtest.h>

#include <tbb/parallel_for.h>

#include <atomic>

#include "device/cpu/cpu_device.h"
#include "device_compare.h"
#include "session/render_session.h"

namespace {

using namespace device_compare;

const Case kLazyCases[] = {{"sinxyz", 0.003f}, {"sinxyz", 0.012f}, {"fbm", 0.012f}};

// Suzanne subdivided twice: 15.5k triangles, 4 regions.
sdf::Scene lazy_scene() {
  sdf::Scene scene = sdf::load_gltf(std::string(SDF_MODELS_DIR) + "/suzanne.glb");
  for (sdf::Mesh& m : scene.meshes) m = sdf::subdivide_flat(m, 2);
  return scene;
}

std::vector<uint32_t> all_prims(const sdf::PackedScene& packed) {
  std::vector<uint32_t> ids(packed.prims.size());
  for (uint32_t i = 0; i < ids.size(); ++i) ids[i] = i;
  return ids;
}

// Every piece box (what bounds the hits a piece reports) inside its region's
// box, and the regions together exactly the eager build's pieces.
TEST(LazyRegions, RegionBoxesHoldTheirPiecesAndTheRegionsAreTheEagerBuild) {
  sdf::Scene scene = lazy_scene();
  sdf::PackedScene packed = sdf::pack_scene(scene, sdf::PackOptions{});
  const std::vector<uint32_t> ids = all_prims(packed);
  for (const Case& c : kLazyCases) {
    DisplacementParams d = case_displacement(c, packed.bounds.diagonal());
    const float margin = 4e-6f * packed.bounds.diagonal();
    sdf::ShellPieceRegions regions(packed.prims, ids, d, margin);
    ASSERT_GE(regions.region_count(), 3u);
    sdf::ShellPieces eager = sdf::build_shell_pieces(packed.prims, ids, d, margin);
    size_t pieces = 0, outside = 0;
    for (size_t r = 0; r < regions.region_count(); ++r) {
      float box[6];
      regions.region_box(r, box);
      sdf::ShellPieces part = regions.build_region(r);
      for (size_t i = 0; i < part.pieces.size(); ++i, ++pieces) {
        const float* b = &part.bounds[i * 6];
        bool inside = true;
        for (int a = 0; a < 3; ++a) inside = inside && b[a] >= box[a] && b[a + 3] <= box[a + 3];
        outside += inside ? 0 : 1;
        // The same piece at the same place of the eager build.
        ASSERT_LT(pieces, eager.pieces.size());
        EXPECT_EQ(part.pieces[i].owner, eager.pieces[pieces].owner);
        EXPECT_EQ(part.pieces[i].kind, eager.pieces[pieces].kind);
        EXPECT_EQ(part.pieces[i].slab_hi, eager.pieces[pieces].slab_hi);
      }
    }
    EXPECT_EQ(pieces, eager.pieces.size()) << c.op << " " << c.amplitude;
    EXPECT_EQ(outside, 0u) << c.op << " " << c.amplitude;
  }
}

struct Differences {
  size_t hits = 0, found = 0, t = 0, prims = 0;
};

Differences compare(const sdf::PackedScene& packed, const Hits& a, const Hits& b, float t_tol) {
  Differences d;
  for (size_t i = 0; i < a.found.size(); ++i) {
    if (a.found[i] != b.found[i]) {
      d.found++;
      continue;
    }
    if (!a.found[i]) continue;
    d.hits++;
    if (std::fabs(a.hit[i].t - b.hit[i].t) > t_tol) d.t++;
    else if (a.hit[i].prim != b.hit[i].prim && !neighbours(packed, a.hit[i].prim, b.hit[i].prim)) d.prims++;
  }
  return d;
}

// 1e5 rays through the lazy regions and through the eager build, both on
// Embree: the same hits (t within 1e-5 of the scene's size, the same prim
// or, at a tie, a neighbour) and the same occlusion answers. Three times:
// with the regions nested (those one ray built before, merged into the
// world's BVH between passes, the others built by these rays), then with
// every region merged.
TEST(LazyRegions, EmbreeTracesTheEagerBuildsSurface) {
  sdf::Scene scene = lazy_scene();
  sdf::PackedScene packed = sdf::pack_scene(scene, sdf::PackOptions{});
  const float diagonal = packed.bounds.diagonal();
  const std::vector<Ray> rays = test_rays(packed.bounds, 100000, 17);
  for (const Case& c : kLazyCases) {
    DisplacementParams d = case_displacement(c, diagonal);
    IntersectParams ip = fast_params(packed, d);
    sdf::KernelGeometry eager = sdf::build_kernel_geometry(packed, sdf::RenderMode::Sdf, ip);
    sdf::KernelGeometry lazy =
        sdf::build_kernel_geometry(packed, sdf::RenderMode::Sdf, ip, nullptr, nullptr, nullptr, false, 2);
    ASSERT_TRUE(lazy.lazy_regions != nullptr);
    ASSERT_TRUE(lazy.pieces.pieces.empty());
    Hits a = trace(packed, eager, DeviceKind::Embree, rays);
    std::unique_ptr<sdf::Device> device = sdf::make_device(DeviceKind::Embree, packed, lazy);
    const auto& accel = static_cast<const sdf::CpuDevice&>(*device).accel();
    auto trace_lazy = [&](size_t n) {
      Hits b;
      b.hit.resize(n);
      b.found.resize(n);
      sdf::TraceCounters counters;
      device->intersect(rays.data(), n, b.hit.data(), b.found.data(), counters);
      return b;
    };
    trace_lazy(1);
    accel.between_passes();
    for (const char* stage : {"nested and merged", "all merged"}) {
      Hits b = trace_lazy(rays.size());
      Differences diff = compare(packed, a, b, 1e-5f * diagonal);
      // Occlusion: segments ending just short of the eager hit are free,
      // those just beyond it are blocked.
      std::atomic<size_t> occlusion_wrong{0};
      tbb::parallel_for(size_t(0), rays.size(), [&](size_t i) {
        if (!a.found[i] || i % 4 != 0) return;
        sdf::TraceCounters tc;
        Ray shorter = rays[i], longer = rays[i];
        shorter.tmax = a.hit[i].t - 1e-3f * diagonal;
        longer.tmax = a.hit[i].t + 1e-3f * diagonal;
        if (accel.occluded(shorter, &tc) || !accel.occluded(longer, &tc)) occlusion_wrong++;
      });
      std::printf("  lazy %-6s %5.3f, %s: %zu regions, %zu rays, %zu hits, %zu hit/miss differ, %zu t differ, "
                  "%zu other prims, %zu occlusion answers differ\n",
                  c.op, c.amplitude, stage, lazy.lazy_regions->region_count(), rays.size(), diff.hits, diff.found,
                  diff.t, diff.prims, occlusion_wrong.load());
      EXPECT_GT(diff.hits, rays.size() / 4);
      EXPECT_EQ(diff.found, 0u) << c.op << " " << c.amplitude << " " << stage;
      EXPECT_EQ(diff.t, 0u) << c.op << " " << c.amplitude << " " << stage;
      // A tall band's root can lie in pieces of two owners that share no
      // vertex; which reports it first follows the traversal's order (fbm
      // large: 1 ray in 64k hits here).
      EXPECT_LE(diff.prims, diff.hits / 10000) << c.op << " " << c.amplitude << " " << stage;
      EXPECT_EQ(occlusion_wrong.load(), 0u) << c.op << " " << c.amplitude << " " << stage;
      accel.between_passes();
    }
    // Every region's pieces are counted as the device's.
    EXPECT_GT(device->geometry_bytes(), 0u);
  }
}

// The product's path: a RenderSession of Suzanne at 991k triangles (242
// regions, over the threshold) renders lazily by default, merging between
// passes, and its images match the eager session's pixel for pixel: the
// same first-hit depth and prim wherever no tie decides it (at most 1 % of
// pixels), the colour within 1e-3 of the mean there. Twice: the first
// render starts nested, the second from the merged BVH.
TEST(LazyRegions, AMillionTriangleSessionRendersTheEagerImage) {
  sdf::Scene scene = sdf::load_gltf(std::string(SDF_MODELS_DIR) + "/suzanne.glb");
  for (sdf::Mesh& m : scene.meshes) m = sdf::subdivide_flat(m, 5);
  ASSERT_GE(scene.triangle_count() / sdf::ShellPieceRegions::kRegionTriangles, sdf::kLazyMinRegions);
  DisplacementParams d = case_displacement(kLazyCases[1], scene.bounds().diagonal());
  sdf::RenderSettings s;
  s.width = 32;
  s.height = 24;
  s.spp = 3;
  s.bounces = 1;
  ASSERT_TRUE(s.lazy_build);  // the default
  sdf::RenderSettings eager_settings = s;
  eager_settings.lazy_build = false;
  sdf::RenderSession eager(scene, eager_settings, d);
  const sdf::Image want = eager.render(eager_settings);
  sdf::RenderSession lazy(scene, s, d);
  // Lazy: the build before the first sample is the topology, not the pieces
  // and their BVH.
  auto pieces_and_bvh = [](const sdf::Image& img) {
    return img.stats.build_phase_seconds[int(sdf::RenderPhase::ShellPieces)] +
           img.stats.build_phase_seconds[int(sdf::RenderPhase::Bvh)];
  };
  const sdf::Image renders[2] = {lazy.render(s), lazy.render(s)};
  EXPECT_LT(pieces_and_bvh(renders[0]), 0.5 * pieces_and_bvh(want));
  for (int render = 0; render < 2; ++render) {
    const sdf::Image& got = renders[render];
    const size_t pixels = size_t(s.width) * size_t(s.height);
    size_t other_hits = 0;
    double mean = 0.0, diff = 0.0;
    for (size_t i = 0; i < pixels; ++i) {
      if (got.prim_id[i] != want.prim_id[i] || got.depth[i] != want.depth[i]) other_hits++;
      for (int c = 0; c < 3; ++c) {
        mean += want.color[i * 4 + c];
        diff += std::fabs(double(got.color[i * 4 + c]) - double(want.color[i * 4 + c]));
      }
    }
    std::printf("  lazy session, render %d: %zu of %zu pixels see another first hit, mean colour difference %.2e "
                "of %.2e\n",
                render + 1, other_hits, pixels, diff / double(pixels * 3), mean / double(pixels * 3));
    EXPECT_LE(other_hits, pixels / 100) << "render " << render + 1;
    EXPECT_LT(diff, 1e-3 * mean) << "render " << render + 1;
  }
}

// Below the threshold, or with instances, the build stays eager.
TEST(LazyRegions, SmallScenesBuildEagerly) {
  sdf::Scene scene = lazy_scene();
  sdf::PackedScene packed = sdf::pack_scene(scene, sdf::PackOptions{});
  DisplacementParams d = case_displacement(kLazyCases[0], packed.bounds.diagonal());
  sdf::KernelGeometry g = sdf::build_kernel_geometry(packed, sdf::RenderMode::Sdf, fast_params(packed, d), nullptr,
                                                     nullptr, nullptr, false, sdf::kLazyMinRegions);
  EXPECT_TRUE(g.lazy_regions == nullptr);
  EXPECT_FALSE(g.pieces.pieces.empty());
}

}  // namespace
