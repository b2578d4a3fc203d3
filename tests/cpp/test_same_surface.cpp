// The fast path (shell pieces, over-relaxation) renders the same surface as
// the seed-style reference (a box per triangle, march the whole box), for
// every operator at small and large amplitude; and, since both share the
// marcher, the same surface as the brute-force root finder of the union
// field (brute_force_surface.h) on a subset of the fast render's pixels.
#include <gtest/gtest.h>

#include <cmath>

#include "host/render.h"
#include "marched_depth_check.h"
#include "scene/displacement_names.h"
#include "scene/gltf_loader.h"
#include "scene/mesh_ops.h"

namespace {

struct Amplitude {
  const char* name;
  float fraction;  // of the bounding-box diagonal, wavelength 5% of it (as the benchmark)
};

class SameSurface : public ::testing::TestWithParam<int> {};

TEST_P(SameSurface, FastMatchesReference) {
  int op = GetParam();
  sdf::Scene scene = sdf::load_gltf(std::string(SDF_MODELS_DIR) + "/suzanne.glb");
  for (sdf::Mesh& m : scene.meshes) m = sdf::subdivide_flat(m, 1);
  float diagonal = scene.bounds().diagonal();
  float wavelength = 0.05f * diagonal;
  float freq = op == SDF_OP_SINXYZ ? 2.0f * SDF_PI / wavelength : 1.0f / wavelength;
  sdf::RenderSettings s;
  s.width = 160;
  s.height = 120;
  s.spp = 1;
  s.bounces = 0;
  sdf::PackedScene packed = sdf::pack_scene(scene, sdf::PackOptions{});
  sdf::Camera cam = bruteforce::render_camera(scene, packed, s);
  // The model covers a tenth of the frame: the subset is drawn from its
  // projected box, of which it covers about a third.
  sdf::PixelRect box = bruteforce::projected_box(cam, s, packed.bounds.lo, packed.bounds.hi);
  for (Amplitude a : {Amplitude{"small", 0.003f}, Amplitude{"large", 0.012f}}) {
    DisplacementParams d = make_displacement(op, a.fraction * diagonal, freq, 4, 2.0f, 0.5f, -1.0f, 0);
    s.strategy = sdf::Strategy::Reference;
    sdf::Image ref = sdf::render(scene, s, d);
    s.strategy = sdf::Strategy::Fast;
    sdf::Image fast = sdf::render(scene, s, d);
    size_t n = ref.depth.size(), agree = 0, hit_mismatch = 0, hits = 0;
    for (size_t i = 0; i < n; ++i) {
      float r = ref.depth[i], f = fast.depth[i];
      bool rh = std::isfinite(r), fh = std::isfinite(f);
      hits += rh;
      if (rh != fh) {
        hit_mismatch++;
        std::printf("    pixel (%zu, %zu): reference %s at %g, fast %s at %g\n", i % s.width, i / s.width,
                    rh ? "hits" : "misses", r, fh ? "hits" : "misses", f);
      }
      if ((!rh && !fh) || (rh && fh && std::fabs(r - f) <= 1e-3f * r)) agree++;
    }
    EXPECT_GT(hits, n / 10);
    EXPECT_EQ(hit_mismatch, 0u) << sdf::displacement_op_name(op) << " " << a.name;
    EXPECT_GE(double(agree), 0.999 * double(n)) << sdf::displacement_op_name(op) << " " << a.name;
    std::printf("  %-7s %-5s: %zu of %zu pixels agree, fast %.3f s, reference %.3f s\n",
                sdf::displacement_op_name(op), a.name, agree, n, fast.stats.seconds, ref.stats.seconds);

    // 300 pixels against the brute force: tolerances and the meaning of
    // "sure" and "unjudged" in marched_depth_check.h.
    bruteforce::UnionField field(bruteforce::displaced_prims(packed), d, bruteforce::grid_step(d, diagonal));
    bruteforce::DepthCheck bf = bruteforce::check_depths(fast, field, cam, s, 300, &box);
    std::printf("  %-7s %-5s: fast against brute force: %s\n", sdf::displacement_op_name(op), a.name,
                bf.summary().c_str());
    EXPECT_GE(bf.sure_hits, 60) << sdf::displacement_op_name(op) << " " << a.name;
    EXPECT_LE(bf.unjudged, 15) << sdf::displacement_op_name(op) << " " << a.name;
    EXPECT_EQ(bf.missed_hits, 0) << sdf::displacement_op_name(op) << " " << a.name;
    EXPECT_EQ(bf.false_hits, 0) << sdf::displacement_op_name(op) << " " << a.name;
    EXPECT_EQ(bf.out_of_band, 0) << sdf::displacement_op_name(op) << " " << a.name;
    EXPECT_GE(double(bf.at_first_zero), 0.98 * double(bf.sure_hits)) << sdf::displacement_op_name(op) << " " << a.name;
  }
}

INSTANTIATE_TEST_SUITE_P(Ops, SameSurface,
                         ::testing::Values(int(SDF_OP_SINXYZ), int(SDF_OP_FBM), int(SDF_OP_CELLS),
                                           int(SDF_OP_RIDGED)),
                         [](const ::testing::TestParamInfo<int>& info) {
                           return std::string(sdf::displacement_op_name(info.param));
                         });

}  // namespace
