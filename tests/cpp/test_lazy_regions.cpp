// Shell pieces built region by region when they pay (RenderSettings::
// lazy_build, device/cpu/embree_lazy_regions.h): the regions' boxes hold
// their pieces and their triangles' own boxes, their pieces are the eager
// build's, and the Embree device traces the same surface through the
// regions' coarse tier and through their pieces as through the eager build (a second method: the eager path is checked against brute
// force in test_marcher.cpp and test_shell_pieces.cpp).
#include <gtest/gtest.h>

#include <tbb/parallel_for.h>

#include <atomic>

#include "device/cpu/cpu_device.h"
#include "device/cpu/embree_accel.h"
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

size_t accel_built_regions(const sdf::CpuAccel& accel) {
  return static_cast<const sdf::EmbreeAccel&>(accel).lazy_built_regions();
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
  size_t hits = 0, found = 0, t = 0, prims = 0, touches = 0;
};

// A ray within about a degree of the surface's tangent plane at the hit
// (|cos| < 0.02 to the normal of whichever found it): it touches the
// surface within the marcher's root precision, and two marchers may tell it
// apart (Marcher.MatchesBruteForce allows 1 in 1000 such touches).
bool grazes(const Ray& ray, const SurfaceHit& hit) { return std::fabs(dot(ray.dir, hit.ng)) < 0.02f; }

Differences compare(const sdf::PackedScene& packed, const std::vector<Ray>& rays, const Hits& a, const Hits& b,
                    float t_tol) {
  Differences d;
  for (size_t i = 0; i < a.found.size(); ++i) {
    if (a.found[i] != b.found[i]) {
      (grazes(rays[i], a.found[i] ? a.hit[i] : b.hit[i]) ? d.touches : d.found)++;
      continue;
    }
    if (!a.found[i]) continue;
    d.hits++;
    if (std::fabs(a.hit[i].t - b.hit[i].t) > t_tol) (grazes(rays[i], a.hit[i]) ? d.touches : d.t)++;
    else if (a.hit[i].prim != b.hit[i].prim && !neighbours(packed, a.hit[i].prim, b.hit[i].prim)) d.prims++;
  }
  return d;
}

// 1e5 rays through the lazy regions and through the eager build, both on
// Embree: the same hits (t within 1e-5 of the scene's size, the same prim
// or, at a tie, a neighbour) and the same occlusion answers. With every
// region on its coarse tier (the triangles' own fields), then built on its
// first visit: nested (those one ray built before merged into the world's
// BVH between passes, the others built by these rays), then all merged.
TEST(LazyRegions, EmbreeTracesTheEagerBuildsSurface) {
  using Rule = sdf::KernelGeometry::LazyBuildRule;
  sdf::Scene scene = lazy_scene();
  sdf::PackedScene packed = sdf::pack_scene(scene, sdf::PackOptions{});
  const float diagonal = packed.bounds.diagonal();
  const std::vector<Ray> rays = test_rays(packed.bounds, 100000, 17);
  for (const Case& c : kLazyCases) {
    DisplacementParams d = case_displacement(c, diagonal);
    IntersectParams ip = fast_params(packed, d);
    sdf::KernelGeometry eager = sdf::build_kernel_geometry(packed, sdf::RenderMode::Sdf, ip);
    Hits a = trace(packed, eager, DeviceKind::Embree, rays);
    for (Rule rule : {Rule::Never, Rule::OnFirstVisit}) {
      sdf::KernelGeometry lazy =
          sdf::build_kernel_geometry(packed, sdf::RenderMode::Sdf, ip, nullptr, nullptr, nullptr, false, 2);
      ASSERT_TRUE(lazy.lazy_regions != nullptr);
      ASSERT_TRUE(lazy.pieces.pieces.empty());
      ASSERT_FALSE(lazy.lazy_regions->welded());  // the coarse tier needs no topology
      lazy.lazy_rule = rule;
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
      const bool coarse = rule == Rule::Never;
      for (const char* stage : coarse ? std::vector<const char*>{"coarse"}
                                      : std::vector<const char*>{"nested and merged", "all merged"}) {
        Hits b = trace_lazy(rays.size());
        Differences diff = compare(packed, rays, a, b, 1e-5f * diagonal);
        // Occlusion: segments ending just short of the eager hit are free,
        // those just beyond it are blocked.
        std::atomic<size_t> occlusion_wrong{0};
        tbb::parallel_for(size_t(0), rays.size(), [&](size_t i) {
          if (!a.found[i] || i % 4 != 0 || grazes(rays[i], a.hit[i])) return;
          sdf::TraceCounters tc;
          Ray shorter = rays[i], longer = rays[i];
          shorter.tmax = a.hit[i].t - 1e-3f * diagonal;
          longer.tmax = a.hit[i].t + 1e-3f * diagonal;
          if (accel.occluded(shorter, &tc) || !accel.occluded(longer, &tc)) occlusion_wrong++;
        });
        std::printf("  lazy %-6s %5.3f, %s: %zu regions (%zu built), %zu rays, %zu hits, %zu hit/miss differ, "
                    "%zu t differ, %zu other prims, %zu touches differ, %zu occlusion answers differ\n",
                    c.op, c.amplitude, stage, lazy.lazy_regions->region_count(), accel_built_regions(accel),
                    rays.size(), diff.hits, diff.found, diff.t, diff.prims, diff.touches, occlusion_wrong.load());
        EXPECT_EQ(accel_built_regions(accel), coarse ? 0u : lazy.lazy_regions->region_count()) << stage;
        EXPECT_EQ(lazy.lazy_regions->welded(), !coarse) << stage;
        EXPECT_GT(diff.hits, rays.size() / 4);
        EXPECT_EQ(diff.found, 0u) << c.op << " " << c.amplitude << " " << stage;
        EXPECT_EQ(diff.t, 0u) << c.op << " " << c.amplitude << " " << stage;
        // A tall band's root can lie in pieces of two owners that share no
        // vertex; which reports it first follows the traversal's order (fbm
        // large: 1 ray in 64k hits here).
        EXPECT_LE(diff.prims, diff.hits / 10000) << c.op << " " << c.amplitude << " " << stage;
        EXPECT_EQ(occlusion_wrong.load(), 0u) << c.op << " " << c.amplitude << " " << stage;
        // The pieces' marcher is the eager build's: touches agree too. The
        // coarse tier marches each triangle's whole field (1-3 rays in 64k).
        EXPECT_LE(diff.touches, coarse ? diff.hits / 10000 : 0u) << c.op << " " << c.amplitude << " " << stage;
        accel.between_passes();
      }
      // Every region's pieces or prim lists are counted as the device's.
      EXPECT_GT(device->geometry_bytes(), 0u);
    }
  }
}

// The product's path: a RenderSession of Suzanne at 991k triangles (242
// regions, over the threshold) renders lazily by default, its first image
// through the coarse tier (no build pays at 32x24), and matches the eager
// session's: first hits at the same depth within the marcher's tolerance
// (a tenth of the pixel footprint, either side; at 32x24 that spans several
// of these triangles, so the prim seen first differs in about 15 % of the
// pixels, reported only), and a colour difference well under the image's
// own noise (the eager image with another seed). Twice: the second render
// starts from what the first left.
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
  sdf::RenderSettings reseeded = eager_settings;
  reseeded.seed = 1;
  const sdf::Image noise = eager.render(reseeded);
  sdf::RenderSession lazy(scene, s, d);
  // Lazy: the build before the first sample is the triangles' order, not the
  // topology, the pieces and their BVH.
  auto pieces_and_bvh = [](const sdf::Image& img) {
    return img.stats.build_phase_seconds[int(sdf::RenderPhase::ShellPieces)] +
           img.stats.build_phase_seconds[int(sdf::RenderPhase::Bvh)];
  };
  const sdf::Image renders[2] = {lazy.render(s), lazy.render(s)};
  EXPECT_LT(pieces_and_bvh(renders[0]), 0.2 * pieces_and_bvh(want));
  const size_t pixels = size_t(s.width) * size_t(s.height);
  auto colour_difference = [&](const sdf::Image& a, const sdf::Image& b) {
    double diff = 0.0;
    for (size_t i = 0; i < pixels * 4; ++i)
      if (i % 4 != 3) diff += std::fabs(double(a.color[i]) - double(b.color[i]));
    return diff / double(pixels * 3);
  };
  const double noise_difference = colour_difference(want, noise);
  // The pixel's footprint at unit depth: the film's height over the camera's
  // vertical field of view.
  const sdf::Camera camera =
      scene.camera ? *scene.camera : sdf::auto_camera(scene.bounds(), float(s.width) / float(s.height));
  const float footprint = 2.0f * std::tan(0.5f * camera.fov_y_deg * SDF_PI / 180.0f) / float(s.height);
  for (int render = 0; render < 2; ++render) {
    const sdf::Image& got = renders[render];
    size_t other_prims = 0, other_depths = 0;
    for (size_t i = 0; i < pixels; ++i) {
      if (got.prim_id[i] != want.prim_id[i]) other_prims++;
      if (std::isinf(want.depth[i]) && got.depth[i] == want.depth[i]) continue;  // both miss
      const float tolerance = 2.0f * 0.1f * footprint * want.depth[i] + 1e-5f * scene.bounds().diagonal();
      if (!(std::fabs(got.depth[i] - want.depth[i]) <= tolerance)) other_depths++;
    }
    const double difference = colour_difference(got, want);
    std::printf("  lazy session, render %d: %zu of %zu pixels see another prim, %zu another depth; mean colour "
                "difference %.2e, against %.2e with another seed\n",
                render + 1, other_prims, pixels, other_depths, difference, noise_difference);
    EXPECT_EQ(other_depths, 0u) << "render " << render + 1;
    EXPECT_LT(difference, 0.25 * noise_difference) << "render " << render + 1;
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
