// Compile-only portability check: the kernel/core headers written for the
// C++17 / CUDA / Metal subset must build as CUDA device code. There is no GPU
// needed and nothing is run; a compile error here means a core header used
// something outside the subset (std:: calls, exceptions, containers, ...).
//
//   /usr/local/cuda/bin/nvcc -x cu -std=c++17 -I kernel -c tests/portability/core_cuda_check.cu -o
//   /tmp/core_cuda_check.o
//
// Not wired into CMake yet (the build has no CUDA language enabled).
#include "core/bounds.h"
#include "core/displacement.h"
#include "core/distance.h"
#include "core/noise.h"
#include "core/primitive.h"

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

// Host side of the same headers in the same translation unit.
float core_cuda_check_host() {
  DisplacementParams d = make_displacement(SDF_OP_RIDGED, 0.1f, 2.0f, 4, 2.0f, 0.5f, -1.0f, 7u);
  float3 g;
  return displacement_eval_grad(d, make_f3(0.5f), g) + displacement_lipschitz_of(d);
}
