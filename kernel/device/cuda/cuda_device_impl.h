// The CUDA device class (host side, compiled by the C++ compiler): device
// copies of the geometry, made once, and of each frame's arrays, made per
// render_frame (cuda_frame.cpp); the kernels are cuda_kernels.cu.
#pragma once
#include <cstdint>

#include "device/cuda/cuda_device.h"
#include "device/cuda/cuda_kernels.h"
#include "device/cuda/cuda_memory.h"

namespace sdf {

class CudaDevice : public Device {
 public:
  // geometry's portable BVH must be built (make_cuda_device does it).
  CudaDevice(const PackedScene& packed, const KernelGeometry& geometry);
  const char* name() const override { return "cuda"; }
  Image render_frame(const FrameInputs& in, const RenderCallbacks& callbacks) override;
  void intersect(const Ray* rays, size_t n, SurfaceHit* hits, uint8_t* found,
                 TraceCounters& counters) const override;
  size_t bvh_bytes() const override { return bvh_nodes_.bytes() + bvh_items_.bytes() + instances_.bytes(); }
  size_t geometry_bytes() const override {
    return prims_.bytes() + pieces_.bytes() + piece_planes_.bytes() + octaves_.bytes() +
           surface_prisms_.bytes() + prim_prisms_.bytes() + height_maps_.bytes() + height_texels_.bytes() +
           height_minmax_.bytes() + surface_uvs_.bytes();
  }
  void update_prims(const PackedPrimitive* prims, size_t count) override;

  // A frame's contract in device memory: kd's values, the device's geometry
  // pointers and device copies of the frame's own arrays (lights, emitters,
  // environment, pass indices), which `frame` holds.
  struct FrameArrays {
    DeviceArray<KernelLight> lights;
    DeviceArray<uint32_t> emitter_prims;
    DeviceArray<float> emitter_cdf;
    DeviceArray<float> env_pixels, env_marginal, env_conditional;
    DeviceArray<int32_t> pass_indices;
    // Materials at hits (texture mode hit): copied per frame like the rest,
    // so an update_shading's new tables need no separate path.
    DeviceArray<float> prim_uvs;
    DeviceArray<int32_t> prim_materials;
    DeviceArray<uint32_t> prim_tangents, object_uvs, texels;
    DeviceArray<KernelMaterial> materials;
    DeviceArray<KernelTexture> textures;
    DeviceArray<KernelData> kd;  // one element
  };
  void upload_frame(const KernelData& host, FrameArrays& frame) const;

 private:
  // The contract's geometry fields (pointers into the arrays below); the
  // frame's fields are zero.
  KernelData geometry_kd_{};
  DeviceArray<PackedPrimitive> prims_;
  DeviceArray<ShellPiece> pieces_;
  DeviceArray<float4> piece_planes_;
  DeviceArray<OctaveTable> octaves_;
  DeviceArray<BvhNode> bvh_nodes_;
  DeviceArray<uint32_t> bvh_items_;
  DeviceArray<KernelInstance> instances_;
  // Surface space (empty in world space).
  DeviceArray<SurfacePrism> surface_prisms_;
  DeviceArray<uint32_t> prim_prisms_;
  DeviceArray<KernelHeightMap> height_maps_;
  DeviceArray<float> height_texels_, height_minmax_;
  DeviceArray<float> surface_uvs_;    // the UVs the maps are read at (KernelSurface::prim_uvs)
  DeviceArray<KernelData> batch_kd_;  // geometry_kd_ in device memory, for intersect()
};

}  // namespace sdf
