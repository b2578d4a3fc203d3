// Shell pieces built on first use, as Embree's lazy_geometry tutorial
// builds objects: the world scene holds one user primitive per region
// (ShellPieceRegions), boxed to hold every hit its pieces can report. The
// first ray that reaches a region builds its pieces and an Embree scene of
// them, under a lock the region's other rays wait on; every ray then
// traces that scene from inside the region's callback (a nested
// rtcIntersect1 on the same context), so hits and tfar work as in one scene.
#pragma once
#include <embree3/rtcore.h>

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "device/cpu/embree_accel.h"
#include "scene/shell_pieces.h"

namespace sdf {

class EmbreeLazyRegions {
 public:
  // device, kd (the accel's geometry fields) and regions must outlive this.
  EmbreeLazyRegions(RTCDevice device, const KernelData& kd, const ShellPieceRegions& regions);
  ~EmbreeLazyRegions();
  EmbreeLazyRegions(const EmbreeLazyRegions&) = delete;
  EmbreeLazyRegions& operator=(const EmbreeLazyRegions&) = delete;

  // The regions' boxes as one user geometry of `scene`, geomID `id`.
  void attach(RTCScene scene, unsigned id);
  // The pieces (with their planes) built so far; their boxes are freed once
  // their scene is committed.
  size_t piece_bytes() const { return piece_bytes_.load(); }
  size_t built_regions() const { return built_.load(); }
  // A region whose build threw is left empty (a callback cannot throw through
  // Embree): the first such error, thrown here as std::runtime_error.
  void throw_if_failed() const;

 private:
  struct Region;
  friend void lazy_region_intersect(const RTCIntersectFunctionNArguments* args);
  friend void lazy_region_occluded(const RTCOccludedFunctionNArguments* args);
  friend void lazy_region_bounds(const RTCBoundsFunctionArguments* args);
  // Region r's scene, built on the first call; null if its build failed or
  // the ray misses its pieces' box.
  RTCScene scene_of(size_t r, const RTCRay& ray);
  void build(Region& region, size_t r);
  // The packed prim that region r's piece `piece` belongs to.
  uint32_t owner(size_t r, unsigned piece) const;

  RTCDevice device_;
  const KernelData& kd_;
  const ShellPieceRegions& regions_;
  std::unique_ptr<Region[]> region_;
  std::vector<float> boxes_;  // 6 floats per region, read during the world's commit
  std::atomic<size_t> piece_bytes_{0}, built_{0};
  mutable std::mutex failure_mutex_;
  std::string failure_;
};

}  // namespace sdf
