// What the Metal host code (metal_device.mm) and the Metal kernels
// (sdf_kernels.metal) agree on besides the kernel contract: the argument
// indices, the function names, the per-pass constants and the payload the
// intersector hands the intersection function. Read by both languages.
#pragma once
#include "core/compat.h"

// Compute kernel arguments ([[buffer(n)]] / setBuffer:offset:atIndex:).
#define SDF_METAL_ARG_KERNEL_DATA 0     // const device KernelData&, its pointers GPU addresses
#define SDF_METAL_ARG_ACCELERATION 1    // primitive_acceleration_structure over the items' boxes
#define SDF_METAL_ARG_FUNCTION_TABLE 2  // intersection_function_table<> holding the item intersection
#define SDF_METAL_ARG_PASS 3            // constant MetalPass&
#define SDF_METAL_ARG_ACCUM 4           // device float4*: radiance and alpha summed over the passes
// Intersection function buffers (the table's setBuffer:offset:atIndex:).
#define SDF_METAL_TABLE_KERNEL_DATA 0

// The ray-query kernel's arguments (Device::intersect).
#define SDF_METAL_ARG_RAYS 3       // const device MetalRay*
#define SDF_METAL_ARG_HITS 4       // device MetalHit*
#define SDF_METAL_ARG_RAY_COUNT 5  // constant uint&

#define SDF_METAL_KERNEL_NAME "sdf_integrate"
#define SDF_METAL_QUERY_KERNEL_NAME "sdf_intersect_rays"
#define SDF_METAL_INTERSECTION_NAME "sdf_item_intersection"

// One sample pass: every pixel of the rect (x0, y0, width x height) of the
// image traces sample `sample_index`; the grid is the rect, rounded up to
// whole threadgroups (the spare threads return early).
struct MetalPass {
  uint32_t sample_index;
  uint32_t x0, y0;
  uint32_t width, height;
  uint32_t pad;
};

// A core Ray and SurfaceHit as host and kernel exchange them: float triples,
// since their float3 members differ in size between C++ and MSL.
struct MetalRay {
  float origin[3], dir[3];
  float tmin, tmax, cone_width, cone_spread;
  uint32_t skip_flags;
};
struct MetalHit {
  float t;
  uint32_t prim;
  float ng[3];
  float eps;
  float grad_h[3];
  uint32_t found;  // 1: a hit, the rest valid; 0: a miss
};

// Carried by the intersector to the intersection function (ray_data): what
// the core's Ray holds beyond origin, direction and interval.
struct MetalRayPayload {
  float cone_width, cone_spread;
  uint32_t skip_flags;
  uint32_t any_hit;  // 1: an occlusion query, any bracketed zero will do
  uint32_t steps;    // field evaluations, summed over the items tested (TraceCounts)
  uint32_t calls;    // marched items tested
  // The closest accepted hit's HitHint (core/surface_hit.h): each accepted
  // hit is closer than the last, so the last one written.
  uint32_t hint_prim;
  float hint_wa, hint_wb;
};

// Set by the host (setBytes, shared buffers): the same bytes in C++ and MSL.
static_assert(sizeof(MetalRay) == 44 && SDF_OFFSETOF(MetalRay, tmin) == 24 &&
                  SDF_OFFSETOF(MetalRay, skip_flags) == 40,
              "MetalRay is the same in every language");
static_assert(sizeof(MetalHit) == 40 && SDF_OFFSETOF(MetalHit, ng) == 8 &&
                  SDF_OFFSETOF(MetalHit, grad_h) == 24 && SDF_OFFSETOF(MetalHit, found) == 36,
              "MetalHit is the same in every language");
static_assert(sizeof(MetalPass) == 24, "MetalPass is 24 bytes in every language");
static_assert(SDF_OFFSETOF(MetalPass, x0) == 4 && SDF_OFFSETOF(MetalPass, y0) == 8 &&
                  SDF_OFFSETOF(MetalPass, width) == 12 && SDF_OFFSETOF(MetalPass, height) == 16,
              "MetalPass offsets are the same in every language");
