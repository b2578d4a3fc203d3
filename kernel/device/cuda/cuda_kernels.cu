// The CUDA device's kernels: the core integrator and the portable BVH
// traversal (core/scene_intersect.h), compiled by nvcc, over the kernel
// contract in device memory. One thread per pixel per sample pass; the
// accumulation follows the CPU loop (device/cpu/cpu_render_loop.cpp) rule by
// rule, so that the same samples give the same pixels.
#include "device/cuda/cuda_kernels.h"

#include <cstddef>
#include <stdexcept>
#include <string>

#include "core/scene_intersect.h"

namespace sdf {
namespace {

// 8 x 8 pixels: neighbouring rays of a block take similar paths through the
// BVH, which keeps warps coherent on the first bounce.
constexpr int kBlockSide = 8;
constexpr int kBlockThreads = kBlockSide * kBlockSide;
constexpr int kBatchThreads = 128;

// A thread's counts, summed into DeviceTotals once per block.
struct ThreadCounts {
  unsigned long long rays;
  unsigned long long steps;
  unsigned long long calls;
};

// The tracer integrate_sample is instantiated with (the CPU one is CpuTracer).
struct CudaTracer {
  const KernelData* kd;
  ThreadCounts* counts;
  __device__ void count(const TraceCounts& c) const {
    counts->rays += 1ull;
    counts->steps += c.steps;
    counts->calls += c.calls;
  }
  __device__ bool intersect(Ray ray, SurfaceHit& hit) const {
    TraceCounts c = make_trace_counts();
    bool found = scene_intersect(*kd, ray, hit, c);
    count(c);
    return found;
  }
  __device__ bool occluded(Ray ray) const {
    TraceCounts c = make_trace_counts();
    bool found = scene_occluded(*kd, ray, c);
    count(c);
    return found;
  }
  __device__ float3 shading_normal(SurfaceHit hit, float3 p) const { return hit_shading_normal(*kd, hit, p); }
};

// Sums the block's counts in shared memory, then one global atomic each:
// millions of threads adding to one address would serialise.
__device__ void add_block_totals(const ThreadCounts& c, unsigned long long nonfinite, DeviceTotals* totals) {
  __shared__ unsigned long long block[4];
  int t = threadIdx.x + threadIdx.y * blockDim.x;
  if (t < 4) block[t] = 0ull;
  __syncthreads();
  if (c.rays) atomicAdd(&block[0], c.rays);
  if (c.steps) atomicAdd(&block[1], c.steps);
  if (c.calls) atomicAdd(&block[2], c.calls);
  if (nonfinite) atomicAdd(&block[3], nonfinite);
  __syncthreads();
  if (t == 0) {
    atomicAdd(&totals->rays, block[0]);
    atomicAdd(&totals->march_steps, block[1]);
    atomicAdd(&totals->intersect_calls, block[2]);
    atomicAdd(&totals->nonfinite_samples, block[3]);
  }
}

__global__ void __launch_bounds__(kBlockThreads) sample_pass_kernel(const KernelData* __restrict__ kd,
                                                                    FrameBuffers fb, int sample,
                                                                    DeviceTotals* totals) {
  int lx = int(blockIdx.x) * kBlockSide + int(threadIdx.x);
  int ly = int(blockIdx.y) * kBlockSide + int(threadIdx.y);
  ThreadCounts counts{0ull, 0ull, 0ull};
  unsigned long long nonfinite = 0ull;
  // No early return: every thread of the block reaches the reduction's barriers.
  if (lx < fb.width && ly < fb.height) {
    CudaTracer tracer{kd, &counts};
    PathSample ps = integrate_sample(*kd, tracer, fb.x0 + lx, fb.y0 + ly, sample);
    uint32_t i = uint32_t(ly) * uint32_t(fb.width) + uint32_t(lx);
    // The CPU loop's rules (core/film_accumulate.h): a non-finite sample is
    // discarded and counted.
    if (!accumulate_sample(fb, i, sample, ps)) nonfinite = 1ull;
  }
  add_block_totals(counts, nonfinite, totals);
}

__global__ void __launch_bounds__(kBatchThreads) intersect_kernel(const KernelData* __restrict__ kd,
                                                                  const Ray* __restrict__ rays, size_t n,
                                                                  SurfaceHit* hits, uint8_t* found,
                                                                  DeviceTotals* totals) {
  size_t i = size_t(blockIdx.x) * kBatchThreads + threadIdx.x;
  ThreadCounts counts{0ull, 0ull, 0ull};
  if (i < n) {
    SurfaceHit hit = make_surface_hit();
    CudaTracer tracer{kd, &counts};
    bool f = tracer.intersect(rays[i], hit);
    hits[i] = hit;
    found[i] = f ? 1u : 0u;
  }
  add_block_totals(counts, 0ull, totals);
}

void check_launch(const char* kernel) {
  cudaError_t err = cudaGetLastError();
  if (err != cudaSuccess)
    throw std::runtime_error(std::string("device 'cuda': launching ") + kernel + " failed: " +
                             cudaGetErrorName(err) + ": " + cudaGetErrorString(err));
}

}  // namespace

void launch_sample_pass(const KernelData* kd, const FrameBuffers& fb, int sample, DeviceTotals* totals) {
  if (fb.width <= 0 || fb.height <= 0) return;
  dim3 block(kBlockSide, kBlockSide);
  dim3 grid(unsigned((fb.width + kBlockSide - 1) / kBlockSide), unsigned((fb.height + kBlockSide - 1) / kBlockSide));
  sample_pass_kernel<<<grid, block>>>(kd, fb, sample, totals);
  check_launch("sample_pass_kernel");
}

void launch_intersect(const KernelData* kd, const Ray* rays, size_t n, SurfaceHit* hits, uint8_t* found,
                      DeviceTotals* totals) {
  if (n == 0) return;
  unsigned blocks = unsigned((n + kBatchThreads - 1) / kBatchThreads);
  intersect_kernel<<<blocks, kBatchThreads>>>(kd, rays, n, hits, found, totals);
  check_launch("intersect_kernel");
}

ContractLayout contract_layout_nvcc() {
  ContractLayout l{};
  SDF_FILL_CONTRACT_LAYOUT(l);
  return l;
}

}  // namespace sdf
