// What a backend's tracer reports for a closest hit: the only geometry the
// integrator sees. Kept in its own header so tracers (Embree adapter, test
// tracers, later CUDA/Metal) can fill it without pulling in the integrator.
#pragma once
#include "math.h"

// What an intersection learnt about its hit that finish_hit would otherwise
// work out again from the hit point: for a surface prism's hit, the base
// weights (w_a, w_b in the prism's a b c order) of the exact shell point
// its root was moved to (shell_map_exact.h). prim: the hit's prim, or
// SDF_NO_HINT; a tracer keeps the hint of the closest hit it accepted, and
// finish_hit takes it only for that prim.
#define SDF_NO_HINT 0xffffffffu
struct HitHint {
  uint32_t prim;
  float wa, wb;
};

SDF_DEVICE HitHint make_hit_hint() {
  HitHint h;
  h.prim = SDF_NO_HINT;
  h.wa = 0.0f;
  h.wb = 0.0f;
  return h;
}

struct SurfaceHit {
  float t;        // ray distance of the hit, tmin < t < tmax
  uint32_t prim;  // index into KernelData::prims
  float3 ng;      // unit geometric normal (the field gradient for displaced prims), any orientation
  float eps;      // the tracer's position tolerance at the hit: offset for rays spawned here
  float3 grad_h;  // grad h at the hit point for displaced prims (else 0)
  // Found once, by finish_hit: the unit shading normal (any orientation) and
  // the weights, in the prim's vertex order, of the base triangle's point
  // the hit stands for (surface_shade.h's attributes are read there).
  float3 ns;
  float3 base_w;
  uint32_t instance;  // KernelData::instances entry the prim was hit through, or SDF_NO_INSTANCE (0xffffffff)
  HitHint hint;       // the tracer's, for finish_hit
};

// A hit before any query has filled it.
SDF_DEVICE SurfaceHit make_surface_hit() {
  SurfaceHit h;
  h.t = 0.0f;
  h.prim = 0u;
  h.ng = make_f3(0.0f, 0.0f, 1.0f);
  h.eps = 0.0f;
  h.grad_h = make_f3(0.0f);
  h.ns = make_f3(0.0f);
  h.base_w = make_f3(0.0f);
  h.instance = 0xffffffffu;
  h.hint = make_hit_hint();
  return h;
}
