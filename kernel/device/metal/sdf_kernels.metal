// The Metal backend's device code: a thin adapter binding the kernel
// contract to Metal ray tracing, the seed's design made exact. Every BVH
// item of the contract (shell piece, whole marched prim, plain triangle;
// core/bvh.h) is one box of a bounding-box geometry in a primitive
// acceleration structure, in bvh_items order, so Metal's primitive_id is the
// item's position there. Metal traverses; for each box the ray enters it
// calls sdf_item_intersection, which asks the shared core (intersect_item)
// for the item's first surface point. sdf_integrate runs the core's path
// tracer (integrate_sample), one sample of one pixel per thread, with a
// tracer built on Metal's intersector.
//
// Built by kernel/device/metal/CMakeLists.txt (xcrun metal, fast math off)
// on Apple platforms; type-checked everywhere by tests/portability/msl.
#include <metal_raytracing>
#include <metal_stdlib>

#include "core/integrator.h"
#include "core/layout.h"
#include "core/scene_intersect.h"
#include "device/metal/metal_bindings.h"

namespace mrt = metal::raytracing;

// The bounding-box intersection function's result: accept the hit at
// `distance`, and whether traversal goes on (an occlusion query stops at
// its first hit).
struct ItemHit {
  bool accept [[accept_intersection]];
  bool continue_search [[continue_search]];
  float distance [[distance]];
};

// The core's ray from what Metal passes and what the payload carries.
Ray payload_ray(float3 origin, float3 direction, float tmin, float tmax,
                const ray_data MetalRayPayload& payload) {
  Ray ray = make_ray(origin, direction, tmin, tmax);
  ray.cone_width = payload.cone_width;
  ray.cone_spread = payload.cone_spread;
  ray.skip_flags = payload.skip_flags;
  return ray;
}

// Metal calls this for every item box the ray enters, in no set order, with
// max_distance the closest hit accepted so far: intersect_item reports only
// t in (min_distance, max_distance), so each accepted hit is closer than the
// last. A fresh RayHSample each call: the h carried between pieces is only a
// speed-up, and the call order is Metal's.
[[intersection(bounding_box)]] ItemHit sdf_item_intersection(
    float3 origin [[origin]], float3 direction [[direction]], float min_distance [[min_distance]],
    float max_distance [[max_distance]], uint primitive_id [[primitive_id]],
    const device KernelData& kd [[buffer(SDF_METAL_TABLE_KERNEL_DATA)]],
    ray_data MetalRayPayload& payload [[payload]]) {
  Ray ray = payload_ray(origin, direction, min_distance, max_distance, payload);
  RayHSample known = make_ray_h_sample();
  TraceCounts counts = make_trace_counts();
  float t = max_distance;
  HitHint hint = make_hit_hint();
  bool any_hit = payload.any_hit != 0u;
  bool hit = intersect_item(kd, kd.bvh_items[primitive_id], ray, any_hit, known, t, hint, counts);
  payload.steps += counts.steps;
  payload.calls += counts.calls;
  if (hit) {
    payload.hint_prim = hint.prim;
    payload.hint_wa = hint.wa;
    payload.hint_wb = hint.wb;
  }
  ItemHit result;
  result.accept = hit;
  result.continue_search = !(hit && any_hit);
  result.distance = t;
  return result;
}

// The integrator's tracer (integrator.h): closest and any hit through the
// intersector, finished by the core as on every backend.
struct MetalTracer {
  const device KernelData* kd;
  mrt::primitive_acceleration_structure accel;
  mrt::intersection_function_table<> table;

  mrt::intersection_result<> trace(Ray ray, bool any_hit, thread MetalRayPayload& payload) const {
    payload.cone_width = ray.cone_width;
    payload.cone_spread = ray.cone_spread;
    payload.skip_flags = ray.skip_flags;
    payload.any_hit = any_hit ? 1u : 0u;
    payload.steps = 0u;
    payload.calls = 0u;
    payload.hint_prim = SDF_NO_HINT;
    mrt::intersector<> isect;
    isect.assume_geometry_type(mrt::geometry_type::bounding_box);
    isect.accept_any_intersection(any_hit);
    mrt::ray r(ray.origin, ray.dir, ray.tmin, ray.tmax);
    return isect.intersect(r, accel, table, payload);
  }

  bool intersect(Ray ray, thread SurfaceHit& hit) const {
    MetalRayPayload payload;
    mrt::intersection_result<> found = trace(ray, false, payload);
    if (found.type == mrt::intersection_type::none) return false;
    hit.t = found.distance;
    hit.prim = bvh_item_prim(*kd, kd->bvh_items[found.primitive_id]);
    hit.instance = SDF_NO_INSTANCE;  // the Metal device realizes instances (session)
    hit.hint.prim = payload.hint_prim;
    hit.hint.wa = payload.hint_wa;
    hit.hint.wb = payload.hint_wb;
    finish_hit(*kd, ray, make_f3(0.0f), hit);
    return true;
  }

  bool occluded(Ray ray) const {
    MetalRayPayload payload;
    return trace(ray, true, payload).type != mrt::intersection_type::none;
  }

  float3 shading_normal(SurfaceHit hit, float3 p) const { return hit_shading_normal(*kd, hit, p); }
};

// One sample pass: thread (x, y) traces pixel (x0 + x, y0 + y) of the
// image, sample pass.sample_index, and adds its radiance and alpha to
// accum[y * width + x] (the host divides by the passes done).
kernel void sdf_integrate(const device KernelData& kd [[buffer(SDF_METAL_ARG_KERNEL_DATA)]],
                          mrt::primitive_acceleration_structure accel [[buffer(SDF_METAL_ARG_ACCELERATION)]],
                          mrt::intersection_function_table<> table [[buffer(SDF_METAL_ARG_FUNCTION_TABLE)]],
                          constant MetalPass& pass [[buffer(SDF_METAL_ARG_PASS)]],
                          device float4* accum [[buffer(SDF_METAL_ARG_ACCUM)]],
                          uint2 xy [[thread_position_in_grid]]) {
  if (xy.x >= pass.width || xy.y >= pass.height) return;
  MetalTracer tracer;
  tracer.kd = &kd;
  tracer.accel = accel;
  tracer.table = table;
  PathSample s =
      integrate_sample(kd, tracer, int(pass.x0 + xy.x), int(pass.y0 + xy.y), int(pass.sample_index));
  uint32_t i = xy.y * pass.width + xy.x;
  accum[i] += make_f4(s.radiance.x, s.radiance.y, s.radiance.z, s.alpha);
}

// Closest hits of a batch of rays (Device::intersect): one ray per thread,
// finished as the integrator's hits are.
kernel void sdf_intersect_rays(const device KernelData& kd [[buffer(SDF_METAL_ARG_KERNEL_DATA)]],
                               mrt::primitive_acceleration_structure accel
                               [[buffer(SDF_METAL_ARG_ACCELERATION)]],
                               mrt::intersection_function_table<> table
                               [[buffer(SDF_METAL_ARG_FUNCTION_TABLE)]],
                               const device MetalRay* rays [[buffer(SDF_METAL_ARG_RAYS)]],
                               device MetalHit* hits [[buffer(SDF_METAL_ARG_HITS)]],
                               constant uint& count [[buffer(SDF_METAL_ARG_RAY_COUNT)]],
                               uint i [[thread_position_in_grid]]) {
  if (i >= count) return;
  const device MetalRay& mr = rays[i];
  Ray ray = make_ray(f3_load(mr.origin), f3_load(mr.dir), mr.tmin, mr.tmax);
  ray.cone_width = mr.cone_width;
  ray.cone_spread = mr.cone_spread;
  ray.skip_flags = mr.skip_flags;
  MetalTracer tracer;
  tracer.kd = &kd;
  tracer.accel = accel;
  tracer.table = table;
  SurfaceHit hit;
  device MetalHit& out = hits[i];
  out.found = tracer.intersect(ray, hit) ? 1u : 0u;
  if (out.found == 0u) return;
  out.t = hit.t;
  out.prim = hit.prim;
  out.ng[0] = hit.ng.x;
  out.ng[1] = hit.ng.y;
  out.ng[2] = hit.ng.z;
  out.eps = hit.eps;
  out.grad_h[0] = hit.grad_h.x;
  out.grad_h[1] = hit.grad_h.y;
  out.grad_h[2] = hit.grad_h.z;
}
