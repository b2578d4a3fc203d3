// Shell pieces built on first use, as Embree's lazy_geometry tutorial
// builds objects. The world scene holds one user primitive per unbuilt
// region (ShellPieceRegions), boxed to hold every hit its pieces can
// report. The first ray that reaches a region builds its pieces and an
// Embree scene of them, under a lock the region's other rays wait on; rays
// then trace that scene from inside the region's callback (a nested
// rtcIntersect1 on the same context), so hits and tfar work as in one scene.
//
// Nested, the regions' boxes overlap and every ray descends into several
// (at a million triangles the render took 35 % longer than the eager
// build's): between sample passes the accel merges the built regions'
// pieces into the world scene's own BVH (attach), after which they trace as
// the eager build does.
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
#include "scene/shell_pieces.h"

namespace sdf {

struct TraceContext;

class EmbreeLazyRegions {
 public:
  // device, kd (the accel's geometry fields) and regions must outlive this.
  // Geometry IDs: lazy_id for the unbuilt regions' boxes, first_region_id + r
  // for region r's pieces once merged.
  EmbreeLazyRegions(RTCDevice device, const KernelData& kd, const ShellPieceRegions& regions, unsigned lazy_id,
                    unsigned first_region_id);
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
  // The pieces (with their planes and boxes) built so far.
  size_t piece_bytes() const { return piece_bytes_.load(); }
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
  // Region r's scene, built on the first call; null if its build failed or
  // the ray misses its pieces' box.
  RTCScene scene_of(size_t r, const RTCRay& ray);
  void build(Region& region, size_t r);
  // Records the first failure and leaves the region empty.
  void fail(Region& region, size_t r, const char* why);
  uint32_t owner(size_t r, unsigned piece) const;

  RTCDevice device_;
  const KernelData& kd_;
  const ShellPieceRegions& regions_;
  unsigned lazy_id_, first_region_id_;
  std::unique_ptr<Region[]> region_;
  std::vector<float> boxes_;               // 6 floats per region: its box before it is built
  std::deque<LazyGeometry> lazy_geometries_;  // one per world scene attached (a deque: stable addresses)
  size_t merged_pieces_ = 0;               // pieces in the last world scene's own BVH
  std::vector<uint32_t> attached_;         // regions the last attach merged
  std::atomic<size_t> piece_bytes_{0}, built_pieces_{0};
  mutable std::mutex failure_mutex_;
  std::string failure_;
};

}  // namespace sdf
