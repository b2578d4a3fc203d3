// Host side of the kernel contract's geometry (core/kernel_data.h): which
// prims are marched and how, the fast path's shell pieces, the octave
// table and, for the devices that traverse it themselves, the portable BVH.
// Built once per RenderSession; every device binds the same arrays.
#pragma once
#include <cstdint>
#include <memory>
#include <vector>

#include "core/bvh.h"
#include "core/kernel_data.h"
#include "host/device.h"
#include "host/render.h"
#include "host/surface_geometry.h"
#include "scene/build_monitor.h"
#include "scene/packing.h"
#include "scene/shell_pieces.h"

namespace sdf {

struct KernelGeometry {
  IntersectParams params{};
  bool march_displaced = false;   // sdf mode: displaced prims are marched
  bool use_pieces = false;        // the fast path's shell pieces stand in for the marched prims
  std::vector<uint32_t> marched;  // prims marched (by pieces when use_pieces, else whole)
  std::vector<uint32_t> plain;    // prims intersected as plain triangles
  ShellPieces pieces;
  // Or, built lazily (use_pieces, pieces empty): the regions an Embree
  // device traces through their triangles' own fields until building their
  // pieces pays (ShellPieceRegions, EmbreeLazyRegions).
  std::unique_ptr<ShellPieceRegions> lazy_regions;
  // When a lazy region's pieces are built: once the rays traced through its
  // triangles' own boxes have cost what its build is expected to cost (a
  // ski rental: at most about twice the cheaper of the two choices made in
  // hindsight), or, for the tests of either tier, at once or never.
  enum class LazyBuildRule { WhenItPays, OnFirstVisit, Never };
  LazyBuildRule lazy_rule = LazyBuildRule::WhenItPays;
  // Surface space: the marched prims' prisms (marched[i] has prisms[i]).
  SurfaceGeometry surface;
  OctaveTable octaves{};
  // The portable BVH (build_portable_bvh; empty until built).
  std::vector<BvhNode> bvh_nodes;
  std::vector<uint32_t> bvh_items;
  // The packed scene's instance table, with each entry's bvh_root once the
  // portable BVH is built.
  std::vector<KernelInstance> instances;

  KernelGeometry() = default;
  KernelGeometry(const KernelGeometry&) = delete;
  KernelGeometry& operator=(const KernelGeometry&) = delete;
  KernelGeometry(KernelGeometry&&) = default;
  KernelGeometry& operator=(KernelGeometry&&) = default;

  // Points kd's geometry fields (prims, pieces, planes, octaves, BVH,
  // intersect, march_displaced) and the hit-texture fields
  // (bind_hit_textures) into this and packed; both must outlive kd.
  void bind(KernelData& kd, const PackedScene& packed) const;
  // Shell pieces with their planes and boxes (the primitives' own are the
  // PackedScene's), or what the lazy regions keep to build them; the pieces
  // these build are the device's (Device::geometry_bytes).
  size_t piece_bytes() const {
    return pieces.bytes() + surface.bytes() + (lazy_regions ? lazy_regions->bytes() : 0);
  }
  size_t bvh_bytes() const {
    return bvh_nodes.size() * sizeof(BvhNode) + bvh_items.size() * sizeof(uint32_t) +
           instances.size() * sizeof(KernelInstance);
  }
};

// Memory of the primitives as RenderStats::primitive_bytes counts it: the
// packed prims, the shell pieces, and the device's own copies of them.
inline size_t primitive_bytes(const PackedScene& packed, const KernelGeometry& geometry, const Device& device) {
  return packed.prims.size() * sizeof(PackedPrimitive) + geometry.piece_bytes() + device.geometry_bytes();
}

// Points kd's texture-mode-hit arrays (UVs, materials, tangents, object
// UVs, material and texture tables, texels) into packed; texture_mode is the
// render's to set. They are frame fields, not geometry fields: the
// integrator reads them, never the traversal, so take_geometry_fields leaves
// them and a GPU device copies them with the frame (update_shading replaces
// them without a new device).
void bind_hit_textures(KernelData& kd, const PackedScene& packed);

// Copies the geometry fields (prims, pieces, planes, octaves, BVH, intersect,
// march_displaced) of `geometry` into `frame`, leaving its other fields: how a
// device puts its own copies of the geometry into a frame's contract.
inline void take_geometry_fields(KernelData& frame, const KernelData& geometry) {
  frame.prims = geometry.prims;
  frame.prim_count = geometry.prim_count;
  frame.pieces = geometry.pieces;
  frame.piece_count = geometry.piece_count;
  frame.piece_planes = geometry.piece_planes;
  frame.octaves = geometry.octaves;
  frame.bvh_nodes = geometry.bvh_nodes;
  frame.bvh_node_count = geometry.bvh_node_count;
  frame.bvh_items = geometry.bvh_items;
  frame.bvh_item_count = geometry.bvh_item_count;
  frame.intersect = geometry.intersect;
  frame.march_displaced = geometry.march_displaced;
  frame.surface = geometry.surface;
  frame.instances = geometry.instances;
  frame.instance_count = geometry.instance_count;
}

// The marcher's tolerances for a scene of this size.
MarchSettings default_march_settings(const Bounds& bounds, const DisplacementParams& d, int strategy);

// How a scene of these bounds is intersected: the estimator, the strategy,
// the displacement and default_march_settings.
IntersectParams make_intersect_params(int de_kind, Strategy strategy, const DisplacementParams& d,
                                      const Bounds& bounds);

// Sorts the prims into marched and plain for `mode` and builds the shell
// pieces where the fast path marches them. monitor (may be null): enters the
// ShellPieces phase and throws Cancelled once set. surface (with its scene,
// for the materials' height maps): in surface space, the prisms instead.
// compact_shell: every face one two-sided piece (build_shell_pieces).
// lazy_min_regions > 0: the pieces are left to the device region by region
// (lazy_regions) in a scene without instances of that many regions or more
// (RenderSession: kLazyMinRegions where RenderSettings::lazy_build). Only
// the Embree device builds them so; the others need them all first.
//
// Why a threshold: the regions' two-level traversal costs render time
// (`bench --lazy-build`, 320x240: the bunny's 17 regions sinxyz large 6.4x
// -> 8.8x of triangles, fbm large 5.3x -> 6.6x; Suzanne's 4 regions +0-30%),
// which a small mesh's build (well under a second) does not buy back. At a
// million triangles the build is seconds and most of the peak memory.
constexpr size_t kLazyMinRegions = 64;
KernelGeometry build_kernel_geometry(const PackedScene& packed, RenderMode mode, const IntersectParams& params,
                                     BuildMonitor* monitor = nullptr, const Scene* scene = nullptr,
                                     const SurfaceDisplacement* surface = nullptr, bool compact_shell = false,
                                     size_t lazy_min_regions = 0);

// Every BVH item of the geometry (pieces, whole marched prims, plain
// triangles; bvh.h) with its box, 6 floats (lo xyz, hi xyz) per item: what
// any BVH (Embree's, the portable one, Metal's) is built over.
// with_plain false: the marched items only (the Embree device keeps the
// plain triangles as native geometry, without boxes). Not for lazy regions
// (std::logic_error): their pieces are not there yet.
void geometry_items(const KernelGeometry& geometry, const PackedScene& packed, std::vector<uint32_t>& items,
                    std::vector<float>& boxes, bool with_plain = true);

// Builds geometry.bvh_nodes / bvh_items with Embree's SAH builder
// (rtcBuildBVH) over geometry_items(): the world's items and one instance
// item per instance at the top (node 0), each instanced mesh's items in a
// tree of their own (KernelInstance::bvh_root). monitor (may be null): enters the Bvh
// phase; the build polls it and throws Cancelled once set.
void build_portable_bvh(KernelGeometry& geometry, const PackedScene& packed, BuildMonitor* monitor = nullptr);

}  // namespace sdf
