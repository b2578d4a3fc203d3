// The CUDA runtime as the CUDA device's host code uses it: device memory,
// copies and waits, every error an exception naming the failed call. No
// CUDA header here: the runtime's vector_types.h defines float2 / float3 /
// float4, which the core defines itself for the C++ compiler, so the
// runtime is only included by cuda_memory.cpp (and by nvcc in the kernels).
#pragma once
#include <algorithm>
#include <cstddef>
#include <string>
#include <vector>

namespace sdf {

// Each throws std::runtime_error "device 'cuda': <call> failed at
// file:line: <error name>: <error string>" when the runtime reports an error.
void* cuda_allocate(size_t bytes);
void cuda_release(void* ptr) noexcept;  // no check: used by destructors
void cuda_copy_to_device(void* dst, const void* src, size_t bytes);
void cuda_copy_to_host(void* dst, const void* src, size_t bytes);
void cuda_fill_bytes(void* dst, int byte, size_t bytes);
// Waits for everything enqueued on the legacy default stream (the kernels
// and the copies); a fault inside a kernel is reported here, with `what`.
void cuda_wait(const char* what);
// Whether cudaGetDeviceCount finds a GPU; if not, why into *reason.
bool cuda_probe_device_count(std::string* reason);

// One allocation of device memory holding n elements of T (trivially
// copyable). Movable, not copyable; freed on destruction.
template <class T>
class DeviceArray {
 public:
  DeviceArray() = default;
  explicit DeviceArray(size_t n) { resize(n); }
  ~DeviceArray() { release(); }
  DeviceArray(const DeviceArray&) = delete;
  DeviceArray& operator=(const DeviceArray&) = delete;
  DeviceArray(DeviceArray&& o) noexcept : ptr_(o.ptr_), size_(o.size_) {
    o.ptr_ = nullptr;
    o.size_ = 0;
  }
  DeviceArray& operator=(DeviceArray&& o) noexcept {
    if (this != &o) {
      release();
      ptr_ = o.ptr_;
      size_ = o.size_;
      o.ptr_ = nullptr;
      o.size_ = 0;
    }
    return *this;
  }

  // Reallocates only when the size changes; the contents are undefined then.
  void resize(size_t n) {
    if (n == size_) return;
    release();
    if (n > 0) ptr_ = static_cast<T*>(cuda_allocate(n * sizeof(T)));
    size_ = n;
  }
  // Sized to n and filled from host memory (null or n == 0: empty, a null
  // device pointer, which the kernels read as "none" as the CPU does).
  void upload(const T* host, size_t n) {
    resize(host ? n : 0);
    if (size_ > 0) cuda_copy_to_device(ptr_, host, n * sizeof(T));
  }
  void upload(const std::vector<T>& host) { upload(host.data(), host.size()); }
  // Into the same allocation (n <= size()), so pointers to it stay valid.
  void overwrite(const T* host, size_t n) {
    if (n > 0) cuda_copy_to_device(ptr_, host, std::min(n, size_) * sizeof(T));
  }
  // The first n elements back to host memory.
  void download(T* host, size_t n) const {
    if (n > 0) cuda_copy_to_host(host, ptr_, std::min(n, size_) * sizeof(T));
  }
  void download(std::vector<T>& host) const { download(host.data(), host.size()); }
  void fill_bytes(int byte) {
    if (size_ > 0) cuda_fill_bytes(ptr_, byte, size_ * sizeof(T));
  }

  T* get() const { return ptr_; }
  size_t size() const { return size_; }
  size_t bytes() const { return size_ * sizeof(T); }

 private:
  void release() {
    if (ptr_) cuda_release(ptr_);
    ptr_ = nullptr;
    size_ = 0;
  }
  T* ptr_ = nullptr;
  size_t size_ = 0;
};

}  // namespace sdf
