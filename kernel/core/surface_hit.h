// What a backend's tracer reports for a closest hit: the only geometry the
// integrator sees. Kept in its own header so tracers (Embree adapter, test
// tracers, later CUDA/Metal) can fill it without pulling in the integrator.
#pragma once
#include "math.h"

struct SurfaceHit {
  float t;        // ray distance of the hit, tmin < t < tmax
  uint32_t prim;  // index into KernelData::prims
  float3 ng;      // unit geometric normal (the field gradient for displaced prims), any orientation
  float eps;      // the tracer's position tolerance at the hit: offset for rays spawned here
  float3 grad_h;  // grad h at the hit point for displaced prims (else 0), kept for the shading normal
  // Surface-space hits (else 0), found once with the exact shell map: the
  // smooth shading normal, on ng's side, and the base point's weights in the
  // prim's vertex order.
  float3 ns;
  float3 base_w;
};
