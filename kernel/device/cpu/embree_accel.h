// CPU backend: the packed primitives in an Embree 3 scene, either as user
// geometry marched by the core (sdf mode) or as native triangles (the 1.0x
// reference). A thin adapter: all surface logic lives in kernel/core.
#pragma once
#include <embree3/rtcore.h>

#include <atomic>
#include <cstdint>
#include <vector>

#include "core/primitive_intersect.h"
#include "core/surface_hit.h"
#include "host/render.h"
#include "scene/packing.h"
#include "scene/shell_pieces.h"

namespace sdf {

struct TraceCounters {
  uint64_t rays = 0;
  uint64_t march_steps = 0;
  uint64_t intersect_calls = 0;
  void add(const TraceCounters& o) {
    rays += o.rays;
    march_steps += o.march_steps;
    intersect_calls += o.intersect_calls;
  }
};

class EmbreeAccel {
 public:
  // packed must outlive the accel. monitor (may be null): the build enters
  // the ShellPieces and Bvh phases and throws Cancelled once it is set (the
  // BVH build polls it through Embree's progress monitor).
  EmbreeAccel(const PackedScene& packed, RenderMode mode, const IntersectParams& params,
              BuildMonitor* monitor = nullptr);
  ~EmbreeAccel();
  EmbreeAccel(const EmbreeAccel&) = delete;
  EmbreeAccel& operator=(const EmbreeAccel&) = delete;

  bool intersect(Ray ray, SurfaceHit& hit, TraceCounters* counters) const;
  bool occluded(Ray ray, TraceCounters* counters) const;
  float3 shading_normal(const SurfaceHit& hit, float3 p) const;

  size_t bvh_bytes() const { return bvh_bytes_; }
  size_t primitive_bytes() const;
  const IntersectParams& params() const { return params_; }
  const PackedScene& packed() const { return packed_; }

  // Per-geometry data the Embree callbacks read.
  struct GeometryData {
    const PackedPrimitive* prims = nullptr;
    std::vector<uint32_t> prim_index;  // Embree primID -> packed primitive index
    const IntersectParams* params = nullptr;
    const ShellPieces* pieces = nullptr;  // shell-piece geometry: primID -> piece
    const OctaveTable* octaves = nullptr;  // the noise octaves' constants (fast path)
  };

 private:
  void build(BuildMonitor* monitor);
  void add_user_geometry(const std::vector<uint32_t>& prim_ids);
  void add_triangle_geometry(const std::vector<uint32_t>& prim_ids);
  void add_piece_geometry(const std::vector<uint32_t>& prim_ids);
  void attach_user_geometry(GeometryData data, unsigned count, RTCBoundsFunction bounds,
                            RTCIntersectFunctionN intersect, RTCOccludedFunctionN occluded);
  float hit_epsilon(float3 p, float t, Ray ray, bool displaced) const;

  const PackedScene& packed_;
  RenderMode mode_;
  IntersectParams params_;
  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
  std::vector<GeometryData> geometries_;  // indexed by geomID, reserved so pointers stay valid
  std::vector<bool> geometry_displaced_;
  std::vector<float> triangle_vertices_;  // all native-triangle vertices, xyz + padding
  std::vector<uint32_t> triangle_indices_;
  BuildMonitor* monitor_ = nullptr;
  ShellPieces pieces_;
  OctaveTable octaves_;
  std::atomic<int64_t> device_bytes_{0};
  size_t bvh_bytes_ = 0;
};

// The tracer the core integrator is instantiated with on the CPU.
struct CpuTracer {
  const EmbreeAccel* accel;
  TraceCounters* counters;
  bool intersect(Ray ray, SDF_PRIVATE SurfaceHit& hit) const { return accel->intersect(ray, hit, counters); }
  bool occluded(Ray ray) const { return accel->occluded(ray, counters); }
  float3 shading_normal(SurfaceHit hit, float3 p) const { return accel->shading_normal(hit, p); }
};

// The marcher's tolerances for a scene of this size.
MarchSettings default_march_settings(const Bounds& bounds, const DisplacementParams& d, int strategy);

}  // namespace sdf
