// Shell pieces built when they pay, as Embree's lazy_geometry tutorial
// builds objects. The world scene holds one user primitive per unbuilt
// region (ShellPieceRegions), boxed to hold every hit its triangles can
// report. Rays reaching a region trace its coarse tier first: its
// triangles' own boxes and fields (the seed technique's prims, prism-clipped;
// the same surface), whose BVH takes milliseconds. The time they spend
// there is counted, and once it reaches what the region's pieces are
// expected to cost to build (the builds so far measured, and the topology's
// weld before the first), the ray that sees it builds them (a ski rental).
// The region's other rays go on through the coarse tier meanwhile, never
// waiting. A first image of a million triangles so costs about what the
// triangles' own BVH does, and a long render the pieces' speed.
//
// Rays trace a region's scene from inside its callback (a nested
// rtcIntersect1 on the same context), so hits and tfar work as in one
// scene. Nested, the regions' boxes overlap and every ray descends into
// several (at a million triangles the render took 35 % longer than the
// eager build's): between sample passes the accel merges the built regions'
// pieces into the world scene's own BVH (attach), after which they trace as
// the eager build does, and their coarse tier is freed.
#pragma once
#include <embree3/rtcore.h>

#include <atomic>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "device/cpu/embree_accel.h"
#include "host/kernel_geometry.h"
#include "scene/shell_pieces.h"

namespace sdf {

struct TraceContext;

class EmbreeLazyRegions {
 public:
  using Rule = KernelGeometry::LazyBuildRule;
  // device, kd (the accel's geometry fields) and regions must outlive this.
  // Geometry IDs: lazy_id for the unbuilt regions' boxes, first_region_id + r
  // for region r's pieces once merged.
  EmbreeLazyRegions(RTCDevice device, const KernelData& kd, const ShellPieceRegions& regions, unsigned lazy_id,
                    unsigned first_region_id, Rule rule);
  ~EmbreeLazyRegions();
  EmbreeLazyRegions(const EmbreeLazyRegions&) = delete;
  EmbreeLazyRegions& operator=(const EmbreeLazyRegions&) = delete;

  // Into a new, uncommitted world scene: the built regions' pieces merged,
  // the others' boxes as one lazy geometry. Once it is committed and no ray
  // is in flight on the world scene before it, attached_scene_committed()
  // frees the merged regions' own scenes (a failed commit leaves the scene
  // before it as it was).
  void attach(RTCScene scene);
  void attached_scene_committed();
  // Whether a new world scene would merge enough more pieces to pay for its
  // build: a quarter more than the last one merged, or any at the first.
  bool worth_merging() const;
  // The packed prim of a hit on geometry geom_id (lazy_id or a merged
  // region's), or false for another geometry.
  bool hit_prim(unsigned geom_id, unsigned prim_id, const TraceContext& tc, uint32_t& prim) const;
  // The pieces (with their planes and boxes) built so far, and the coarse
  // tiers' prim lists.
  size_t bytes() const { return bytes_.load(); }
  // Regions whose pieces are built.
  size_t built_regions() const { return built_regions_.load(); }
  // A region whose build threw is left empty (a callback cannot throw through
  // Embree): the first such error, thrown here as std::runtime_error.
  void throw_if_failed() const;

 private:
  struct Region;
  // The unbuilt regions one world scene traces lazily: its primID i is
  // region regions[i].
  struct LazyGeometry {
    EmbreeLazyRegions* self;
    std::vector<uint32_t> regions;
  };
  friend void lazy_region_intersect(const RTCIntersectFunctionNArguments* args);
  friend void lazy_region_occluded(const RTCOccludedFunctionNArguments* args);
  friend void lazy_region_bounds(const RTCBoundsFunctionArguments* args);
  // What a ray traces in region r: its pieces' scene once built (null where
  // the ray misses their box), else its coarse tier (coarse = true), built on
  // the first call; null if a build failed.
  RTCScene scene_of(size_t r, const RTCRay& ray, bool& coarse);
  // Traces scene (region r's coarse tier when coarse) and counts the time.
  template <class Trace>
  void trace_counted(size_t r, bool coarse, Trace trace);
  bool pays_to_build(const Region& region) const;
  void try_build(Region& region, size_t r);
  void build(Region& region, size_t r);
  RTCScene coarse_scene(Region& region, size_t r);
  // Records the first failure and leaves the region empty.
  void fail(Region& region, size_t r, const char* why);
  uint32_t owner(size_t r, unsigned piece) const;
  // The packed prim of a hit on region r's scene: its piece's owner, or its
  // coarse tier's prim.
  uint32_t hit_prim_of(size_t r, bool coarse, unsigned prim_id) const;
  void release_coarse(Region& region);

  RTCDevice device_;
  const KernelData& kd_;
  const ShellPieceRegions& regions_;
  unsigned lazy_id_, first_region_id_;
  Rule rule_;
  std::unique_ptr<Region[]> region_;
  std::vector<float> boxes_;               // 6 floats per region: its box before it is built
  std::deque<LazyGeometry> lazy_geometries_;  // one per world scene attached (a deque: stable addresses)
  size_t merged_pieces_ = 0;               // pieces in the last world scene's own BVH
  std::vector<uint32_t> attached_;         // regions the last attach merged
  std::atomic<size_t> bytes_{0}, built_pieces_{0}, built_regions_{0};
  // Nanoseconds: rays in every coarse tier; the expected build of one
  // region (measured once one is built) and of the topology's weld.
  std::atomic<int64_t> coarse_ns_{0}, region_build_ns_;
  int64_t weld_ns_;
  std::mutex weld_mutex_;  // held by the one thread that welds
  mutable std::mutex failure_mutex_;
  std::string failure_;
};

}  // namespace sdf
