// The CUDA device's kernels as the host code sees them: plain C++
// declarations (no CUDA syntax), implemented by cuda_kernels.cu. Only that
// file is compiled by nvcc, so no core function is ever compiled twice for
// the host (once by g++, once through nvcc's host pass) and merged by the
// linker.
#pragma once
#include <cstddef>
#include <cstdint>

#include "core/film_accumulate.h"
#include "core/kernel_data.h"
#include "core/surface_hit.h"

namespace sdf {

// One frame's per-pixel state in device memory is a FrameBuffers
// (core/film_accumulate.h) whose pointers are device pointers, laid out as
// Image's layers so that each one comes back with a single copy.

// What the kernels count, summed over their threads (atomics, one per block).
struct DeviceTotals {
  unsigned long long rays;
  unsigned long long march_steps;
  unsigned long long intersect_calls;
  unsigned long long nonfinite_samples;  // discarded radiance samples (sample pass only)
};

// One sample pass over the rectangle: integrate_sample for every pixel, the
// CPU loop's accumulation rules. kd: a KernelData in device memory whose
// pointers are device pointers. Enqueued on the legacy default stream
// (ordered with the copies of cuda_memory.h); returns without waiting
// (cuda_wait). Throws, naming the kernel, if the launch fails.
void launch_sample_pass(const KernelData* kd, const FrameBuffers& fb, int sample, DeviceTotals* totals);

// Closest hits of n rays (finished: scene_intersect); a miss leaves a zeroed
// hit and found 0. All pointers are device pointers.
void launch_intersect(const KernelData* kd, const Ray* rays, size_t n, SurfaceHit* hits, uint8_t* found,
                      DeviceTotals* totals);

// Sizes and offsets of the contract's types as one compiler laid them out.
// nvcc sees CUDA's own float3 / float4 (float4 16-byte aligned) where g++
// sees the core's structs: the device copies the host's bytes, so both
// layouts must agree, and the device checks that they do at construction.
#define SDF_CONTRACT_LAYOUT(X)                                                                   \
  X(sizeof(KernelData)) X(sizeof(PackedPrimitive)) X(sizeof(ShellPiece)) X(sizeof(float4))       \
  X(sizeof(OctaveTable)) X(sizeof(BvhNode)) X(sizeof(KernelLight)) X(sizeof(KernelEmitters))     \
  X(sizeof(KernelEnvironment)) X(sizeof(KernelCamera)) X(sizeof(KernelFilm))                     \
  X(sizeof(IntersectParams)) X(sizeof(Ray)) X(sizeof(SurfaceHit))                                \
  X(offsetof(KernelData, intersect)) X(offsetof(KernelData, lights)) X(offsetof(KernelData, emitters)) \
  X(offsetof(KernelData, env)) X(offsetof(KernelData, camera)) X(offsetof(KernelData, film))     \
  X(offsetof(KernelData, pass_indices)) X(offsetof(KernelData, ray_offset_scale))                 \
  X(offsetof(KernelData, surface)) X(sizeof(SurfacePrism)) X(sizeof(KernelHeightMap))

#define SDF_CONTRACT_LAYOUT_COUNT(expr) +1
struct ContractLayout {
  static constexpr int kEntries = 0 SDF_CONTRACT_LAYOUT(SDF_CONTRACT_LAYOUT_COUNT);
  size_t value[kEntries];
  const char* name[kEntries];
};

// Fills ContractLayout l as the compiler of the file that expands it lays the
// types out. A macro, not an inline function: one definition compiled by two
// compilers with different layouts would be an ODR violation, and the linker
// would keep one of them, hiding the very difference it is there to find.
#define SDF_FILL_CONTRACT_LAYOUT(l)                                      \
  do {                                                                  \
    int k_ = 0;                                                         \
    SDF_CONTRACT_LAYOUT(SDF_CONTRACT_LAYOUT_ENTRY)                      \
  } while (0)
#define SDF_CONTRACT_LAYOUT_ENTRY(expr) l.value[k_] = (expr), l.name[k_] = #expr, ++k_;

// The layout as nvcc compiled it (cuda_kernels.cu).
ContractLayout contract_layout_nvcc();

}  // namespace sdf
