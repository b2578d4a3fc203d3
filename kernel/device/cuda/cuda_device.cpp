// The CUDA device's construction, geometry upload and ray batches (the
// frame loop is cuda_frame.cpp, the kernels cuda_kernels.cu).
#include "device/cuda/cuda_device_impl.h"

#include <cstddef>
#include <mutex>
#include <sstream>
#include <stdexcept>

namespace sdf {
namespace {

ContractLayout contract_layout_cxx() {
  ContractLayout l{};
  SDF_FILL_CONTRACT_LAYOUT(l);
  return l;
}

// cudaGetDeviceCount once per process: the answer does not change, and the
// first call initialises the runtime (slow without a driver).
struct GpuProbe {
  bool available = false;
  std::string reason;
};
const GpuProbe& gpu_probe() {
  static GpuProbe probe;
  static std::once_flag once;
  std::call_once(once, [] { probe.available = cuda_probe_device_count(&probe.reason); });
  return probe;
}

}  // namespace

// The kernels read the host's bytes as nvcc laid the types out: a core
// change that makes the two layouts differ (a float2 or float4 member,
// 8- and 16-byte aligned under CUDA) must fail here, not corrupt a render.
void check_cuda_contract_layout() {
  ContractLayout host = contract_layout_cxx(), device = contract_layout_nvcc();
  for (int i = 0; i < ContractLayout::kEntries; ++i)
    if (host.value[i] != device.value[i]) {
      std::ostringstream msg;
      msg << "device 'cuda': the kernel contract's layout differs between the C++ compiler and nvcc: "
          << host.name[i] << " is " << host.value[i] << " on the host and " << device.value[i] << " in the kernels";
      throw std::logic_error(msg.str());
    }
}

bool cuda_gpu_available(std::string* reason) {
  const GpuProbe& p = gpu_probe();
  if (reason) *reason = p.reason;
  return p.available;
}

CudaDevice::CudaDevice(const PackedScene& packed, const KernelGeometry& geometry) {
  check_cuda_contract_layout();
  prims_.upload(packed.prims);
  pieces_.upload(geometry.pieces.pieces);
  piece_planes_.upload(geometry.pieces.planes);
  octaves_.upload(&geometry.octaves, 1);
  bvh_nodes_.upload(geometry.bvh_nodes);
  bvh_items_.upload(geometry.bvh_items);
  instances_.upload(geometry.instances);
  const SurfaceGeometry& surface = geometry.surface;
  surface_prisms_.upload(surface.prisms);
  prim_prisms_.upload(surface.prim_prisms);
  height_maps_.upload(surface.maps);
  height_texels_.upload(surface.texels);
  height_minmax_.upload(surface.minmax);
  geometry.bind(geometry_kd_, packed);  // counts, intersect params, march_displaced, layers
  if (geometry_kd_.surface.prim_uvs) surface_uvs_.upload(packed.uvs);
  geometry_kd_.prims = prims_.get();
  geometry_kd_.pieces = pieces_.get();
  geometry_kd_.piece_planes = piece_planes_.get();
  geometry_kd_.octaves = octaves_.get();
  geometry_kd_.bvh_nodes = bvh_nodes_.get();
  geometry_kd_.bvh_items = bvh_items_.get();
  geometry_kd_.instances = geometry.instances.empty() ? nullptr : instances_.get();
  if (!surface.empty()) {
    geometry_kd_.surface.prisms = surface_prisms_.get();
    geometry_kd_.surface.prim_prisms = prim_prisms_.get();
    geometry_kd_.surface.maps = height_maps_.get();
    geometry_kd_.surface.texels = height_texels_.get();
    geometry_kd_.surface.minmax = height_minmax_.get();
    if (geometry_kd_.surface.prim_uvs) geometry_kd_.surface.prim_uvs = surface_uvs_.get();
  }
  batch_kd_.upload(&geometry_kd_, 1);
}

void CudaDevice::update_prims(const PackedPrimitive* prims, size_t count) {
  // Same count (update_shading changes shading only): the copy goes into the
  // same allocation, so every device KernelData stays valid.
  if (count != prims_.size()) {
    prims_.upload(prims, count);
    geometry_kd_.prims = prims_.get();
    geometry_kd_.prim_count = uint32_t(count);
    batch_kd_.upload(&geometry_kd_, 1);
    return;
  }
  prims_.overwrite(prims, count);
}

void CudaDevice::intersect(const Ray* rays, size_t n, SurfaceHit* hits, uint8_t* found,
                           TraceCounters& counters) const {
  if (n == 0) return;
  DeviceArray<Ray> d_rays;
  d_rays.upload(rays, n);
  DeviceArray<SurfaceHit> d_hits(n);
  DeviceArray<uint8_t> d_found(n);
  DeviceArray<DeviceTotals> d_totals(1);
  d_totals.fill_bytes(0);
  launch_intersect(batch_kd_.get(), d_rays.get(), n, d_hits.get(), d_found.get(), d_totals.get());
  cuda_wait("intersect_kernel");
  d_hits.download(hits, n);
  d_found.download(found, n);
  DeviceTotals t{};
  d_totals.download(&t, 1);
  counters.rays += t.rays;
  counters.march_steps += t.march_steps;
  counters.intersect_calls += t.intersect_calls;
}

std::unique_ptr<Device> make_cuda_device(const PackedScene& packed, KernelGeometry& geometry,
                                         BuildMonitor* monitor) {
  std::string reason;
  if (!cuda_gpu_available(&reason))
    throw std::runtime_error("device 'cuda': no CUDA-capable GPU found (" + reason + ")");
  if (geometry.bvh_nodes.empty()) build_portable_bvh(geometry, packed, monitor);
  return std::make_unique<CudaDevice>(packed, geometry);
}

}  // namespace sdf
