// CPU device: the contract's items (core/bvh.h) in an Embree 3 scene, the
// marched ones (shell pieces, or whole prims) as user geometry whose
// callbacks call the core's intersect_item, the plain ones as native
// triangles (the 1.0x reference). An instanced mesh's items go into an
// Embree scene of their own, drawn by one Embree instance per transform. A
// thin adapter: all surface logic lives in kernel/core. Lazily built shell
// regions (KernelGeometry::lazy_regions) go through embree_lazy_regions.h.
#pragma once
#include <embree3/rtcore.h>

#include <atomic>
#include <cstdint>
#include <deque>
#include <memory>
#include <vector>

#include "device/cpu/cpu_accel.h"
#include "host/kernel_geometry.h"

namespace sdf {

class EmbreeLazyRegions;

class EmbreeAccel : public CpuAccel {
 public:
  // packed and geometry must outlive the accel. monitor (may be null): the
  // build enters the Bvh phase and throws Cancelled once it is set (the BVH
  // build polls it through Embree's progress monitor).
  EmbreeAccel(const PackedScene& packed, const KernelGeometry& geometry, BuildMonitor* monitor = nullptr);
  ~EmbreeAccel() override;
  EmbreeAccel(const EmbreeAccel&) = delete;
  EmbreeAccel& operator=(const EmbreeAccel&) = delete;

  bool intersect(Ray ray, SurfaceHit& hit, TraceCounters* counters) const override;
  bool occluded(Ray ray, TraceCounters* counters) const override;
  // With lazy regions, what Embree holds now (the regions built so far).
  size_t bvh_bytes() const override;
  // Embree's own copy of the plain triangles' vertices and indices, and the
  // lazy regions' pieces built so far.
  size_t geometry_bytes() const override;
  void throw_if_build_failed() const override;
  // Merges the lazy regions built so far into the world scene's BVH.
  void between_passes() const override;
  // Lazy regions whose pieces are built (0 without lazy regions).
  size_t lazy_built_regions() const;
  const KernelData& geometry() const override { return kd_; }

  // Per-geometry data the Embree callbacks read.
  struct GeometryData {
    const KernelData* kd = nullptr;
    uint32_t item_kind = SDF_BVH_ITEM_TRIANGLE;
    // Embree primID -> the contract's index of that kind (packed prim, piece
    // or prism); empty: the primID itself.
    std::vector<uint32_t> prim_index;
    std::vector<float> boxes;  // user geometry: 6 floats per primID, read during the commit
    // Or borrowed: the shell pieces' own boxes (read in place, not copied).
    const float* borrowed_boxes = nullptr;
    size_t borrowed_count = 0;
    const float* box(uint32_t prim) const { return (borrowed_boxes ? borrowed_boxes : boxes.data()) + size_t(prim) * 6; }
    // Native triangles: Embree's copy of their vertices (xyz + one float of
    // padding) and indices.
    std::vector<float> vertices;
    std::vector<uint32_t> indices;
  };

 private:
  // The items one Embree scene holds: the world's, or one instanced mesh's
  // (in its object space).
  struct ItemGroup {
    std::vector<uint32_t> marched;  // marched items (one kind per KernelGeometry); empty: 0, 1, 2 ...
    std::vector<float> marched_boxes;
    const float* borrowed_boxes = nullptr;  // instead of marched_boxes: items 0 .. borrowed_count - 1
    size_t borrowed_count = 0;
    std::vector<uint32_t> plain;  // plain triangle prims
  };
  void fill_scene(RTCScene scene, ItemGroup& group, uint32_t marched_kind);
  void commit(RTCScene scene, BuildMonitor* monitor);
  void add_user_geometry(RTCScene scene, GeometryData data);
  void add_triangle_geometry(RTCScene scene, const std::vector<uint32_t>& prim_ids);
  void add_instances(const KernelGeometry& geometry);

  const PackedScene& packed_;
  KernelData kd_{};  // geometry fields only
  RTCDevice device_ = nullptr;
  mutable RTCScene scene_ = nullptr;  // replaced by between_passes
  std::vector<RTCScene> mesh_scenes_;  // per packed object index: its instanced scene, or null
  // Indexed by geomID (unique over the top scene and every mesh scene); a
  // deque, so the callbacks' pointers stay valid as it grows.
  std::deque<GeometryData> geometries_;
  uint32_t instance_base_ = 0;  // the top scene's geomID of instance 0
  std::unique_ptr<EmbreeLazyRegions> lazy_;  // geometry.lazy_regions, if any
  unsigned lazy_geom_id_ = RTC_INVALID_GEOMETRY_ID;
  std::vector<unsigned> world_ids_;  // with lazy regions: the world scene's other geometries
  int64_t bytes_before_build_ = 0;
  std::atomic<int64_t> device_bytes_{0};
  size_t bvh_bytes_ = 0;
};

}  // namespace sdf
