// Compile-only portability check: the kernel/core headers written for the
// C++17 / CUDA / Metal subset must build as CUDA device code. There is no GPU
// needed and nothing is run; a compile error here means a core header used
// something outside the subset (std:: calls, exceptions, containers, ...).
//
//   /usr/local/cuda/bin/nvcc -x cu -std=c++17 -I kernel -c tests/portability/core_cuda_check.cu -o
//   /tmp/core_cuda_check.o
//
// Run by ctest as `core_compiles_as_cuda` where nvcc is installed.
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

__global__ void core_cuda_check(const PackedPrimitive* prims, int n, DisplacementParams d, int de_kind,
                                float* out) {
  int i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i >= n) return;
  const PackedPrimitive& prim = prims[i];
  float3 a = prim_v0(prim), b = prim_v1(prim), c = prim_v2(prim);
  float3 p = (a + b + c) * (1.0f / 3.0f) + make_f3(0.1f, 0.2f, 0.3f);
  float3 gd, gh, lo, hi;
  float de = de_eval_grad(de_kind, a, b, c, p, gd);
  float h = displacement_eval_grad(d, p, gh);
  primitive_bounds(de_kind, prim, d, lo, hi);
  float hmin, hmax;
  displacement_range(d, lo, hi, hmin, hmax);
  TriangleClosest tc = triangle_closest_point(p, a, b, c);
  out[i] = de - d.offset + h + gd.x + gh.y + lo.z + hi.x + hmin + hmax + tc.wa + ud_triangle(p, a, b, c) +
           de_eval(de_kind, a, b, c, p) + displacement_eval(d, p) + cellular_f1(p, 1u) +
           gradient_noise(p, 2u);
}

// The fast path's shell-piece intersection, one piece per thread, with the
// value of h carried along the ray as the CPU backend does.
__global__ void core_cuda_shell_piece_check(const PackedPrimitive* prims, const ShellPiece* pieces, int n,
                                            const float4* more_planes, const OctaveTable* octaves,
                                            IntersectParams ip, float* out) {
  int i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i >= n) return;
  RayHSample known;
  known.t = 0.0f;
  known.h = 0.0f;
  known.valid = 0;
  Ray ray = make_ray(make_f3(0.0f, 0.0f, 2.0f), make_f3(0.0f, 0.0f, -1.0f), 0.0f, 10.0f);
  MarchResult r =
      intersect_shell_piece(ip.de_kind, ip.disp, octaves, ip.march, prims, pieces[i], more_planes, ray, known);
  out[i] = r.hit ? r.t + make_shell_params(ip.disp).reach : -1.0f;
}

// Host side of the same headers in the same translation unit.
float core_cuda_check_host() {
  DisplacementParams d = make_displacement(SDF_OP_RIDGED, 0.1f, 2.0f, 4, 2.0f, 0.5f, -1.0f, 7u);
  float3 g;
  return displacement_eval_grad(d, make_f3(0.5f), g) + displacement_lipschitz_of(d);
}

// The marcher and the path tracer, as a CUDA backend would call them: a
// tracer that marches every primitive of the array (a GPU backend swaps this
// loop for its BVH traversal).
struct ArrayTracer {
  const PackedPrimitive* prims;
  int count;
  IntersectParams ip;
  __device__ bool intersect(Ray ray, SurfaceHit& hit) const {
    bool found = false;
    for (int i = 0; i < count; ++i) {
      MarchResult m = intersect_displaced_primitive(ip, prims[i], ray);
      if (m.hit) {
        ray.tmax = m.t;
        hit.t = m.t;
        hit.prim = uint32_t(i);
        float3 p = ray_at(ray, m.t);
        hit.ng = displaced_hit_normal(ip, prims[i], p, prim_closest_point(prims[i], p), hit.grad_h);
        hit.eps = 16.0f * ip.march.abs_eps;
        found = true;
      }
    }
    return found;
  }
  __device__ bool occluded(Ray ray) const {
    SurfaceHit h;
    return intersect(ray, h);
  }
  __device__ float3 shading_normal(SurfaceHit hit, float3 p) const {
    return field_shading_normal(ip.de_kind, prims[hit.prim], p, prim_closest_point(prims[hit.prim], p), hit.ng,
                                hit.grad_h);
  }
};

__global__ void core_cuda_path_check(const KernelData* kd, IntersectParams ip, float4* out) {
  int x = blockIdx.x * blockDim.x + threadIdx.x, y = blockIdx.y;
  if (x >= kd->width) return;
  ArrayTracer tracer{kd->prims, int(kd->prim_count), ip};
  PathSample s = integrate_sample(*kd, tracer, x, y, 0);
  out[y * kd->width + x] = make_f4(s.radiance.x, s.radiance.y, s.radiance.z, s.alpha);
}
