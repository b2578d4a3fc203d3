#include "host/kernel_geometry.h"

#include <algorithm>
#include <stdexcept>

namespace sdf {

MarchSettings default_march_settings(const Bounds& bounds, const DisplacementParams& d, int strategy) {
  MarchSettings ms;
  ms.step_rate = make_shell_params(d).step_rate;
  float magnitude = std::max(max_component(abs(bounds.lo)), max_component(abs(bounds.hi)));
  // Below this the float positions themselves are uncertain.
  ms.abs_eps = 1e-6f * bounds.diagonal() + 4e-7f * magnitude;
  ms.cone_fraction = 0.1f;  // of the pixel footprint
  ms.relax = strategy == SDF_STRATEGY_FAST ? 1.6f : 1.0f;
  ms.max_steps = 1024;
  ms.any_hit = 0;
  return ms;
}

IntersectParams make_intersect_params(int de_kind, Strategy strategy, const DisplacementParams& d,
                                      const Bounds& bounds) {
  IntersectParams ip;
  ip.de_kind = de_kind;
  ip.strategy = strategy == Strategy::Reference ? SDF_STRATEGY_REFERENCE : SDF_STRATEGY_FAST;
  ip.disp = d;
  ip.march = default_march_settings(bounds, d, ip.strategy);
  return ip;
}

KernelGeometry build_kernel_geometry(const PackedScene& packed, RenderMode mode, const IntersectParams& params,
                                     BuildMonitor* monitor, const Scene* scene, const SurfaceDisplacement* surface,
                                     bool compact_shell, size_t lazy_min_regions) {
  KernelGeometry g;
  g.instances = packed.instances;
  g.params = params;
  g.march_displaced = mode == RenderMode::Sdf;
  g.octaves = make_octave_table(params.disp);
  if (g.march_displaced && surface && surface->space == DisplaceSpace::Surface) {
    if (!scene) throw std::logic_error("build_kernel_geometry: surface space needs the scene");
    std::vector<uint32_t> displaced;
    for (uint32_t i = 0; i < packed.prims.size(); ++i)
      (prim_displaced(packed.prims[i]) ? displaced : g.plain).push_back(i);
    enter_phase(monitor, RenderPhase::ShellPieces);
    g.surface = build_surface_geometry(*scene, packed, displaced, *surface, params.disp, g.octaves, g.marched,
                                       g.plain, monitor);
    return g;
  }
  for (uint32_t i = 0; i < packed.prims.size(); ++i)
    (g.march_displaced && prim_displaced(packed.prims[i]) ? g.marched : g.plain).push_back(i);
  // The fast path marches the shell pieces; the bare triangle (r = 0, h = 0)
  // keeps its closed form per triangle.
  g.use_pieces = params.strategy == SDF_STRATEGY_FAST && params.de_kind == SDF_DE_TRIANGLE &&
                 !field_is_bare_triangle(params) && !g.marched.empty();
  if (g.use_pieces) {
    enter_phase(monitor, RenderPhase::ShellPieces);
    auto regions = std::make_unique<ShellPieceRegions>(packed.prims, g.marched, params.disp,
                                                       shell_piece_margin(params.march), monitor, compact_shell);
    // Instanced meshes keep the eager build: their pieces go into scenes of
    // their own, one per mesh (EmbreeAccel).
    if (lazy_min_regions > 0 && packed.instances.empty() && regions->region_count() >= lazy_min_regions)
      g.lazy_regions = std::move(regions);
    else g.pieces = regions->build_all(monitor);
  }
  return g;
}

void KernelGeometry::bind(KernelData& kd, const PackedScene& packed) const {
  kd.prims = packed.prims.data();
  kd.prim_count = uint32_t(packed.prims.size());
  kd.pieces = pieces.pieces.data();
  kd.piece_count = uint32_t(pieces.pieces.size());
  kd.piece_planes = pieces.planes.data();
  kd.octaves = &octaves;
  kd.bvh_nodes = bvh_nodes.data();
  kd.bvh_node_count = uint32_t(bvh_nodes.size());
  kd.bvh_items = bvh_items.data();
  kd.bvh_item_count = uint32_t(bvh_items.size());
  kd.intersect = params;
  kd.march_displaced = march_displaced ? 1u : 0u;
  surface.bind(kd.surface);
  // Only the maps read them: without one, update_shading may replace them.
  if (surface.reads_uvs() && !packed.uvs.empty()) kd.surface.prim_uvs = packed.uvs.data();
  kd.instances = instances.empty() ? nullptr : instances.data();
  kd.instance_count = uint32_t(instances.size());
  bind_hit_textures(kd, packed);
}

void bind_hit_textures(KernelData& kd, const PackedScene& packed) {
  auto data_or_null = [](const auto& v) { return v.empty() ? nullptr : v.data(); };
  kd.prim_uvs = data_or_null(packed.uvs);
  kd.prim_materials = data_or_null(packed.material_ids);
  kd.prim_tangents = data_or_null(packed.tangents);
  kd.object_uvs = data_or_null(packed.object_uvs);
  kd.object_count = uint32_t(packed.object_uvs.size());
  kd.materials = data_or_null(packed.materials);
  kd.material_count = uint32_t(packed.materials.size());
  kd.textures = data_or_null(packed.textures);
  kd.texture_count = uint32_t(packed.textures.size());
  kd.texels = data_or_null(packed.texels);
  kd.texel_count = uint32_t(packed.texels.size());
  kd.alpha_masked = packed.alpha_masked ? 1u : 0u;
}

void geometry_items(const KernelGeometry& g, const PackedScene& packed, std::vector<uint32_t>& items,
                    std::vector<float>& boxes, bool with_plain) {
  items.clear();
  boxes.clear();
  auto add = [&](uint32_t item, float3 lo, float3 hi) {
    items.push_back(item);
    boxes.insert(boxes.end(), {lo.x, lo.y, lo.z, hi.x, hi.y, hi.z});
  };
  if (!g.surface.empty()) {
    for (uint32_t i = 0; i < g.surface.prisms.size(); ++i) {
      const float* box = g.surface.prism_box(i);
      add(make_bvh_item(SDF_BVH_ITEM_SURFACE, i), make_f3(box[0], box[1], box[2]), make_f3(box[3], box[4], box[5]));
    }
  } else if (g.use_pieces) {
    if (g.lazy_regions) throw std::logic_error("geometry_items: the shell pieces are built lazily, by region");
    for (uint32_t i = 0; i < g.pieces.pieces.size(); ++i) {
      const float* b = &g.pieces.bounds[size_t(i) * 6];
      add(make_bvh_item(SDF_BVH_ITEM_PIECE, i), make_f3(b[0], b[1], b[2]), make_f3(b[3], b[4], b[5]));
    }
  } else {
    for (uint32_t id : g.marched) {
      float3 lo, hi;
      primitive_bounds(g.params.de_kind, packed.prims[id], g.params.disp, lo, hi);
      add(make_bvh_item(SDF_BVH_ITEM_PRIM, id), lo, hi);
    }
  }
  if (!with_plain) return;
  for (uint32_t id : g.plain) {
    const PackedPrimitive& p = packed.prims[id];
    float3 a = prim_v0(p), b = prim_v1(p), c = prim_v2(p);
    add(make_bvh_item(SDF_BVH_ITEM_TRIANGLE, id), min(a, min(b, c)), max(a, max(b, c)));
  }
}

}  // namespace sdf
