// Compile-only check that every kernel/core header is valid Metal Shading
// Language as far as tests/portability/msl's stand-in headers can tell:
// every reference and pointer names its address space, libm is mapped, the
// contract's layouts (core/layout.h) hold with MSL's 16-byte float3. The core
// is called as a Metal backend would: from kernels whose arguments are device
// buffers, with thread-space copies of the parameters.
//
//   clang++ -std=c++17 -fsyntax-only -nostdinc -nostdinc++ -D__METAL_VERSION__=300 \
//       -I tests/portability/msl -I kernel -x c++ tests/portability/msl/core_msl_check.metal
//
// Run by ctest as part of `core_compiles_as_msl` (tests/portability/msl/check_msl.sh).
#include "core/bounds.h"
#include "core/displacement.h"
#include "core/film_accumulate.h"
#include "core/distance.h"
#include "core/integrator.h"
#include "core/layout.h"
#include "core/noise.h"
#include "core/primitive.h"
#include "core/primitive_intersect.h"
#include "core/scene_intersect.h"
#include "core/shell_params.h"
#include "core/shell_piece.h"

// The geometry functions on one primitive of a device array.
kernel void core_msl_geometry(const device PackedPrimitive* prims [[buffer(0)]],
                              constant DisplacementParams& disp [[buffer(1)]],
                              const device OctaveTable* octaves [[buffer(2)]],
                              device float* out [[buffer(3)]], uint i [[thread_position_in_grid]]) {
  DisplacementParams d = SDF_LOAD(DisplacementParams, disp);
  const device PackedPrimitive& prim = prims[i];
  float3 a = prim_v0(prim), b = prim_v1(prim), c = prim_v2(prim);
  float3 p = (a + b + c) * (1.0f / 3.0f) + make_f3(0.1f, 0.2f, 0.3f);
  float3 gd, gh, lo, hi;
  float de = de_eval_grad(SDF_DE_TRIANGLE, a, b, c, p, gd);
  float h = displacement_eval_grad(d, p, gh);
  primitive_bounds_tight(SDF_DE_TRIANGLE, prim, d, lo, hi);
  float hmin, hmax;
  displacement_range_with(d, octaves, lo, hi, hmin, hmax);
  ShellParams shell = make_shell_params(d);
  OctaveTable table = make_octave_table(d);
  out[i] = de - shell.offset + h + gd.x + gh.y + lo.z + hi.x + hmin + hmax +
           displacement_eval_with(d, octaves, p) + cellular_f1(p, 1u) + gradient_noise(p, 2u) +
           float(table.count) + shell.step_rate;
}

// The shell-piece intersection, with the piece arrays in device memory.
kernel void core_msl_shell_piece(const device PackedPrimitive* prims [[buffer(0)]],
                                 const device ShellPiece* pieces [[buffer(1)]],
                                 const device float4* more_planes [[buffer(2)]],
                                 const device OctaveTable* octaves [[buffer(3)]],
                                 constant IntersectParams& params [[buffer(4)]],
                                 device float* out [[buffer(5)]], uint i [[thread_position_in_grid]]) {
  IntersectParams ip = SDF_LOAD(IntersectParams, params);
  RayHSample known;
  known.t = 0.0f;
  known.h = 0.0f;
  known.valid = 0;
  Ray ray = make_ray(make_f3(0.0f, 0.0f, 2.0f), make_f3(0.0f, 0.0f, -1.0f), 0.0f, 10.0f);
  MarchResult r = intersect_shell_piece(ip.de_kind, ip.disp, octaves, ip.march, prims, pieces[i], more_planes,
                                        ray, known);
  float3 grad_h;
  float3 p = ray_at(ray, r.t);
  float3 n = displaced_hit_normal(ip, prims[pieces[i].owner], p, prim_closest_point(prims[pieces[i].owner], p), grad_h);
  out[i] = r.hit ? r.t + n.x : -1.0f;
}

// The path tracer with a tracer that marches every primitive of the array
// (the Metal backend's tracer uses the intersector instead).
struct ArrayTracer {
  const device PackedPrimitive* prims;
  uint32_t count;
  IntersectParams ip;
  bool intersect(Ray ray, thread SurfaceHit& hit) const {
    bool found = false;
    for (uint32_t i = 0u; i < count; ++i) {
      MarchResult m = intersect_displaced_primitive(ip, prims[i], ray);
      if (!m.hit) continue;
      ray.tmax = m.t;
      hit.t = m.t;
      hit.prim = i;
      float3 p = ray_at(ray, m.t);
      hit.ng = displaced_hit_normal(ip, prims[i], p, prim_closest_point(prims[i], p), hit.grad_h);
      hit.eps = 16.0f * ip.march.abs_eps;
      found = true;
    }
    return found;
  }
  bool occluded(Ray ray) const {
    SurfaceHit h;
    return intersect(ray, h);
  }
  float3 shading_normal(SurfaceHit hit, float3 p) const {
    return field_shading_normal(ip.de_kind, prims[hit.prim], p, prim_closest_point(prims[hit.prim], p), hit.ng,
                                hit.grad_h);
  }
};

kernel void core_msl_path(const device KernelData& kd [[buffer(0)]],
                          constant IntersectParams& params [[buffer(1)]], device float4* out [[buffer(2)]],
                          uint2 xy [[thread_position_in_grid]]) {
  ArrayTracer tracer;
  tracer.prims = kd.prims;
  tracer.count = kd.prim_count;
  tracer.ip = SDF_LOAD(IntersectParams, params);
  PathSample s = integrate_sample(kd, tracer, int(xy.x), int(xy.y), 0);
  out[xy.y * uint(kd.width) + xy.x] = make_f4(s.radiance.x, s.radiance.y, s.radiance.z, s.alpha);
}

// The frame accumulation every device shares, into device buffers.
kernel void core_msl_accumulate(const device KernelData& kd [[buffer(0)]],
                                constant IntersectParams& params [[buffer(1)]],
                                const device FrameBuffers& frame [[buffer(2)]], device uint* nonfinite [[buffer(3)]],
                                uint2 xy [[thread_position_in_grid]]) {
  ArrayTracer tracer;
  tracer.prims = kd.prims;
  tracer.count = kd.prim_count;
  tracer.ip = SDF_LOAD(IntersectParams, params);
  FrameBuffers fb = SDF_LOAD(FrameBuffers, frame);
  PathSample s = integrate_sample(kd, tracer, fb.x0 + int(xy.x), fb.y0 + int(xy.y), 1);
  if (!accumulate_sample(fb, xy.y * uint(fb.width) + xy.x, 1, s)) nonfinite[0] = 1u;
}
