// CPU device: the contract's items (core/bvh.h) in an Embree 3 scene, the
// marched ones (shell pieces, or whole prims) as user geometry whose
// callbacks call the core's intersect_item, the plain ones as native
// triangles (the 1.0x reference). A thin adapter: all surface logic lives in
// kernel/core.
#pragma once
#include <embree3/rtcore.h>

#include <atomic>
#include <cstdint>
#include <vector>

#include "device/cpu/cpu_accel.h"
#include "host/kernel_geometry.h"

namespace sdf {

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
  size_t bvh_bytes() const override { return bvh_bytes_; }
  // Embree's own copy of the plain triangles' vertices and indices.
  size_t geometry_bytes() const override;
  const KernelData& geometry() const override { return kd_; }

  // Per-geometry data the Embree callbacks read.
  struct GeometryData {
    const KernelData* kd = nullptr;
    uint32_t item_kind = SDF_BVH_ITEM_TRIANGLE;
    std::vector<uint32_t> prim_index;  // Embree primID -> packed prim (whole prims, triangles); empty for pieces
    const std::vector<float>* boxes = nullptr;  // user geometry: 6 floats per primID, read during the commit
  };

 private:
  void build(BuildMonitor* monitor);
  void add_user_geometry(GeometryData data, const KernelGeometry& geometry);
  void add_triangle_geometry(const std::vector<uint32_t>& prim_ids);

  const PackedScene& packed_;
  KernelData kd_{};  // geometry fields only
  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
  std::vector<GeometryData> geometries_;  // indexed by geomID, reserved so pointers stay valid
  std::vector<float> triangle_vertices_;  // all native-triangle vertices, xyz + padding
  std::vector<uint32_t> triangle_indices_;
  std::vector<float> marched_boxes_;  // the marched items' boxes, until the commit has read them
  std::atomic<int64_t> device_bytes_{0};
  size_t bvh_bytes_ = 0;
};

}  // namespace sdf
