// The CUDA device: the core's integrator and portable BVH traversal compiled
// by nvcc, run over the kernel contract copied to GPU memory. Plain C++ (no
// CUDA headers), so that the session's factory includes it as it is.
#pragma once
#include <memory>
#include <string>

#include "host/device.h"
#include "host/kernel_geometry.h"

namespace sdf {

// Builds geometry's portable BVH if it has none, then uploads the geometry
// once. packed and geometry must outlive the device; monitor (may be null)
// is polled during the BVH build (Cancelled). Throws std::runtime_error
// "device 'cuda': no CUDA-capable GPU found (...)" on a machine without one,
// and a message naming the failed CUDA call for any other CUDA error.
std::unique_ptr<Device> make_cuda_device(const PackedScene& packed, KernelGeometry& geometry,
                                         BuildMonitor* monitor = nullptr);

// Whether this process can use a CUDA GPU; if not, why (the runtime's words),
// into *reason. Cheap after the first call; for tests that skip without one.
bool cuda_gpu_available(std::string* reason = nullptr);

// Throws std::logic_error naming the first type or field whose size or
// offset differs between the C++ compiler's layout of the kernel contract
// and nvcc's (the device copies the host's bytes). Needs no GPU; the device
// calls it at construction.
void check_cuda_contract_layout();

}  // namespace sdf
