// The CUDA runtime calls of the device's host side (see cuda_memory.h for
// why only this file includes the runtime's header).
#include "device/cuda/cuda_memory.h"

#include <cuda_runtime_api.h>

#include <sstream>
#include <stdexcept>

namespace sdf {
namespace {

void check(cudaError_t err, const char* call, const char* file, int line) {
  if (err == cudaSuccess) return;
  std::ostringstream msg;
  msg << "device 'cuda': " << call << " failed at " << file << ":" << line << ": " << cudaGetErrorName(err) << ": "
      << cudaGetErrorString(err);
  throw std::runtime_error(msg.str());
}

}  // namespace

#define SDF_CUDA_CHECK(call) check((call), #call, __FILE__, __LINE__)

void* cuda_allocate(size_t bytes) {
  void* ptr = nullptr;
  SDF_CUDA_CHECK(cudaMalloc(&ptr, bytes));
  return ptr;
}

void cuda_release(void* ptr) noexcept {
  // A failure here (the context already torn down at exit) has nowhere to
  // go, and the memory is gone with the context anyway.
  cudaFree(ptr);
}

void cuda_copy_to_device(void* dst, const void* src, size_t bytes) {
  SDF_CUDA_CHECK(cudaMemcpy(dst, src, bytes, cudaMemcpyHostToDevice));
}

void cuda_copy_to_host(void* dst, const void* src, size_t bytes) {
  SDF_CUDA_CHECK(cudaMemcpy(dst, src, bytes, cudaMemcpyDeviceToHost));
}

void cuda_fill_bytes(void* dst, int byte, size_t bytes) { SDF_CUDA_CHECK(cudaMemset(dst, byte, bytes)); }

void cuda_wait(const char* what) {
  cudaError_t err = cudaStreamSynchronize(0);
  if (err == cudaSuccess) return;
  std::ostringstream msg;
  msg << "device 'cuda': cudaStreamSynchronize after " << what << " failed: " << cudaGetErrorName(err) << ": "
      << cudaGetErrorString(err);
  throw std::runtime_error(msg.str());
}

bool cuda_probe_device_count(std::string* reason) {
  int count = 0;
  cudaError_t err = cudaGetDeviceCount(&count);
  if (err != cudaSuccess) {
    cudaGetLastError();  // the failed call left its error as the last one: clear it
    if (reason) *reason = std::string("cudaGetDeviceCount: ") + cudaGetErrorString(err);
    return false;
  }
  if (count == 0) {
    if (reason) *reason = "cudaGetDeviceCount: 0 devices";
    return false;
  }
  return true;
}

}  // namespace sdf
