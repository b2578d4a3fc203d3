// Host side of the Metal device (metal_device.h), Objective-C++ with ARC.
// Written against Apple's documented Metal API (macOS 13+ for gpuAddress)
// and not compiled here: no Apple toolchain was available when it was written.
//
// Setup order: device and queue; the kernel library (sdf_kernels.metallib,
// built by CMakeLists.txt) and a compute pipeline per kernel with the item
// intersection function linked in; an intersection function table per
// pipeline; the geometry arrays as MTLBuffers; the acceleration structure over
// the items' boxes. A frame copies its own arrays (lights, emitters,
// environment, pass indices), writes a KernelData whose pointers are GPU
// addresses, and dispatches one grid per sample pass.
#import <Metal/Metal.h>

#include "device/metal/metal_device.h"

#include <chrono>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/layout.h"
#include "device/metal/metal_bindings.h"

#if !defined(SDF_METAL_LIBRARY)
#error "SDF_METAL_LIBRARY must name sdf_kernels.metallib (kernel/device/metal/CMakeLists.txt)"
#endif

namespace sdf {
namespace {

[[noreturn]] void metal_fail(const std::string& call, NSError* error = nil) {
  std::string message = "Metal: " + call + " failed";
  if (error) message += std::string(": ") + error.localizedDescription.UTF8String;
  throw std::runtime_error(message);
}

// The contract's pointers on the device: the buffers' GPU addresses.
template <class T>
const T* gpu_pointer(id<MTLBuffer> buffer) {
  return buffer ? reinterpret_cast<const T*>(uintptr_t(buffer.gpuAddress)) : nullptr;
}

// A shared-storage copy of bytes, kept alive by `keep`; nil for no data.
id<MTLBuffer> new_buffer(id<MTLDevice> device, const void* data, size_t bytes, const char* what,
                         NSMutableArray<id<MTLBuffer>>* keep) {
  if (data == nullptr || bytes == 0) return nil;
  id<MTLBuffer> b = [device newBufferWithBytes:data length:bytes options:MTLResourceStorageModeShared];
  if (!b) metal_fail(std::string("newBufferWithBytes (") + what + ")");
  [keep addObject:b];
  return b;
}

// Waits for a command buffer and turns a GPU error into an exception.
void finish(id<MTLCommandBuffer> cmd, const char* what) {
  [cmd commit];
  [cmd waitUntilCompleted];
  if (cmd.status == MTLCommandBufferStatusError) metal_fail(what, cmd.error);
}

class MetalDevice final : public Device {
 public:
  MetalDevice(const PackedScene& packed, const KernelGeometry& geometry, BuildMonitor* monitor) {
    device_ = MTLCreateSystemDefaultDevice();
    if (!device_) metal_fail("MTLCreateSystemDefaultDevice (no Metal device)");
    if (!device_.supportsRaytracing)
      metal_fail(std::string("supportsRaytracing (") + device_.name.UTF8String + ")");
    queue_ = [device_ newCommandQueue];
    if (!queue_) metal_fail("newCommandQueue");
    buffers_ = [NSMutableArray array];
    build_pipelines();
    upload_geometry(packed, geometry, monitor);
  }

  const char* name() const override { return "metal"; }
  size_t bvh_bytes() const override { return accel_ ? size_t(accel_.size) : 0; }
  size_t geometry_bytes() const override { return geometry_bytes_; }

  void update_prims(const PackedPrimitive* prims, size_t count) override {
    if (prims_ && count * sizeof(PackedPrimitive) <= prims_.length)
      std::memcpy(prims_.contents, prims,
                  count * sizeof(PackedPrimitive));  // shared storage: seen by the next pass
  }

  Image render_frame(const FrameInputs& inputs, const RenderCallbacks& callbacks) override {
    @autoreleasepool {
      return render_passes(inputs, callbacks);
    }
  }

  void intersect(const Ray* rays, size_t n, SurfaceHit* hits, uint8_t* found,
                 TraceCounters& counters) const override {
    @autoreleasepool {
      query_rays(rays, n, hits, found, counters);
    }
  }

 private:
  Image render_passes(const FrameInputs& in, const RenderCallbacks& callbacks) {
    auto start = std::chrono::steady_clock::now();
    NSMutableArray<id<MTLBuffer>>* frame = [NSMutableArray array];
    id<MTLBuffer> kd = frame_contract(*in.kd, frame);
    const PixelRect& r = in.rect;
    size_t pixels = size_t(r.width()) * size_t(r.height());
    id<MTLBuffer> accum = [device_ newBufferWithLength:pixels * 16 options:MTLResourceStorageModeShared];
    if (!accum) metal_fail("newBufferWithLength (accumulation buffer)");
    std::memset(accum.contents, 0, pixels * 16);
    [frame addObject:accum];
    Image img;
    int done = 0;
    for (int s = 0; s < in.spp; ++s) {
      MetalPass pass{uint32_t(s),         uint32_t(r.x0),       uint32_t(r.y0),
                     uint32_t(r.width()), uint32_t(r.height()), 0u};
      id<MTLCommandBuffer> cmd = [queue_ commandBuffer];
      id<MTLComputeCommandEncoder> enc = [cmd computeCommandEncoder];
      bind_common(enc, render_pipeline_, render_table_, kd, frame);
      [enc setBytes:&pass length:sizeof pass atIndex:SDF_METAL_ARG_PASS];
      [enc setBuffer:accum offset:0 atIndex:SDF_METAL_ARG_ACCUM];
      dispatch(enc, render_pipeline_, MTLSizeMake(pass.width, pass.height, 1));
      finish(cmd, "sample pass (computeCommandEncoder dispatchThreads)");
      done = s + 1;
      double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      bool go_on =
          !callbacks.progress || callbacks.progress(float(done) / float(in.spp), RenderPhase::Rendering);
      if (!go_on && !callbacks.keep_partial) throw Cancelled();
      img.stats.cancelled = !go_on;
      img.stats.time_limited = go_on && in.time_limit > 0.0 && seconds > in.time_limit && done < in.spp;
      if (!go_on || img.stats.time_limited) break;
    }
    // Radiance and alpha only: the primary-hit passes are the CPU devices' for now.
    img.width = r.width();
    img.height = r.height();
    img.x_offset = r.x0;
    img.y_offset = r.y0;
    img.full_width = in.kd->width;
    img.full_height = in.kd->height;
    img.color.resize(pixels * 4);
    const float* sum = static_cast<const float*>(accum.contents);
    float inv = done > 0 ? 1.0f / float(done) : 0.0f;
    for (size_t i = 0; i < pixels * 4; ++i) img.color[i] = sum[i] * inv;
    if (!in.transparent_background)
      for (size_t i = 0; i < pixels; ++i) img.color[i * 4 + 3] = 1.0f;
    img.stats.samples_done = done;
    img.stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    img.stats.bvh_bytes = bvh_bytes();
    return img;
  }

  void query_rays(const Ray* rays, size_t n, SurfaceHit* hits, uint8_t* found,
                  TraceCounters& counters) const {
    if (n == 0) return;
    std::vector<MetalRay> packed_rays(n);
    for (size_t i = 0; i < n; ++i) {
      MetalRay& m = packed_rays[i];
      const Ray& ray = rays[i];
      m = MetalRay{{ray.origin.x, ray.origin.y, ray.origin.z},
                   {ray.dir.x, ray.dir.y, ray.dir.z},
                   ray.tmin,
                   ray.tmax,
                   ray.cone_width,
                   ray.cone_spread,
                   ray.skip_flags};
    }
    NSMutableArray<id<MTLBuffer>>* frame = [NSMutableArray array];
    id<MTLBuffer> kd = frame_contract(geometry_kd_, frame);
    id<MTLBuffer> ray_buffer = new_buffer(device_, packed_rays.data(), n * sizeof(MetalRay), "rays", frame);
    id<MTLBuffer> hit_buffer = [device_ newBufferWithLength:n * sizeof(MetalHit)
                                                    options:MTLResourceStorageModeShared];
    if (!hit_buffer) metal_fail("newBufferWithLength (hits)");
    [frame addObject:hit_buffer];
    uint32_t count = uint32_t(n);
    id<MTLCommandBuffer> cmd = [queue_ commandBuffer];
    id<MTLComputeCommandEncoder> enc = [cmd computeCommandEncoder];
    bind_common(enc, query_pipeline_, query_table_, kd, frame);
    [enc setBuffer:ray_buffer offset:0 atIndex:SDF_METAL_ARG_RAYS];
    [enc setBuffer:hit_buffer offset:0 atIndex:SDF_METAL_ARG_HITS];
    [enc setBytes:&count length:sizeof count atIndex:SDF_METAL_ARG_RAY_COUNT];
    dispatch(enc, query_pipeline_, MTLSizeMake(n, 1, 1));
    finish(cmd, "ray queries (computeCommandEncoder dispatchThreads)");
    const MetalHit* h = static_cast<const MetalHit*>(hit_buffer.contents);
    for (size_t i = 0; i < n; ++i) {
      found[i] = uint8_t(h[i].found);
      if (!h[i].found) continue;
      hits[i].t = h[i].t;
      hits[i].prim = h[i].prim;
      hits[i].ng = make_f3(h[i].ng[0], h[i].ng[1], h[i].ng[2]);
      hits[i].eps = h[i].eps;
      hits[i].grad_h = make_f3(h[i].grad_h[0], h[i].grad_h[1], h[i].grad_h[2]);
    }
    counters.rays += n;
  }

  // A compute pipeline for `kernel_name` with the item intersection function
  // linked, and its intersection function table (entry 0: every item's box
  // geometry has intersectionFunctionTableOffset 0).
  void make_pipeline(id<MTLLibrary> library, id<MTLFunction> isect, const char* kernel_name,
                     __strong id<MTLComputePipelineState>& pipeline,
                     __strong id<MTLIntersectionFunctionTable>& table) {
    id<MTLFunction> kernel = [library newFunctionWithName:@(kernel_name)];
    if (!kernel) metal_fail(std::string("newFunctionWithName (") + kernel_name + ")");
    MTLLinkedFunctions* linked = [MTLLinkedFunctions linkedFunctions];
    linked.functions = @[ isect ];
    MTLComputePipelineDescriptor* desc = [[MTLComputePipelineDescriptor alloc] init];
    desc.computeFunction = kernel;
    desc.linkedFunctions = linked;
    NSError* error = nil;
    pipeline = [device_ newComputePipelineStateWithDescriptor:desc
                                                      options:MTLPipelineOptionNone
                                                   reflection:nil
                                                        error:&error];
    if (!pipeline)
      metal_fail(std::string("newComputePipelineStateWithDescriptor (") + kernel_name + ")", error);
    MTLIntersectionFunctionTableDescriptor* td =
        [MTLIntersectionFunctionTableDescriptor intersectionFunctionTableDescriptor];
    td.functionCount = 1;
    table = [pipeline newIntersectionFunctionTableWithDescriptor:td];
    if (!table) metal_fail("newIntersectionFunctionTableWithDescriptor");
    id<MTLFunctionHandle> handle = [pipeline functionHandleWithFunction:isect];
    if (!handle) metal_fail("functionHandleWithFunction (" SDF_METAL_INTERSECTION_NAME ")");
    [table setFunction:handle atIndex:0];
  }

  void build_pipelines() {
    NSError* error = nil;
    NSURL* url = [NSURL fileURLWithPath:@(SDF_METAL_LIBRARY)];
    id<MTLLibrary> library = [device_ newLibraryWithURL:url error:&error];
    if (!library) metal_fail("newLibraryWithURL (" SDF_METAL_LIBRARY ")", error);
    id<MTLFunction> isect = [library newFunctionWithName:@(SDF_METAL_INTERSECTION_NAME)];
    if (!isect) metal_fail("newFunctionWithName (" SDF_METAL_INTERSECTION_NAME ")");
    make_pipeline(library, isect, SDF_METAL_KERNEL_NAME, render_pipeline_, render_table_);
    make_pipeline(library, isect, SDF_METAL_QUERY_KERNEL_NAME, query_pipeline_, query_table_);
  }

  // The geometry arrays (fixed for the device's life) and the acceleration
  // structure over the items' boxes, in geometry_items() order: Metal's
  // primitive_id is the item's index in the uploaded item array.
  void upload_geometry(const PackedScene& packed, const KernelGeometry& g, BuildMonitor* monitor) {
    enter_phase(monitor, RenderPhase::Bvh);
    KernelData host{};
    g.bind(host, packed);
    std::vector<uint32_t> items;
    std::vector<float> boxes;  // lo xyz, hi xyz: MTLAxisAlignedBoundingBox's layout (24 bytes)
    geometry_items(g, packed, items, boxes);
    prims_ = new_buffer(device_, host.prims, host.prim_count * sizeof(PackedPrimitive), "prims", buffers_);
    id<MTLBuffer> pieces =
        new_buffer(device_, host.pieces, host.piece_count * sizeof(ShellPiece), "shell pieces", buffers_);
    id<MTLBuffer> planes = new_buffer(device_, g.pieces.planes.data(),
                                      g.pieces.planes.size() * sizeof(float4), "piece planes", buffers_);
    id<MTLBuffer> octaves = new_buffer(device_, host.octaves, sizeof(OctaveTable), "octave table", buffers_);
    id<MTLBuffer> item_buffer =
        new_buffer(device_, items.data(), items.size() * sizeof(uint32_t), "BVH items", buffers_);
    const SurfaceGeometry& sg = g.surface;
    id<MTLBuffer> prisms = new_buffer(device_, sg.prisms.data(), sg.prisms.size() * sizeof(SurfacePrism),
                                      "surface prisms", buffers_);
    id<MTLBuffer> prim_prisms = new_buffer(device_, sg.prim_prisms.data(),
                                           sg.prim_prisms.size() * sizeof(uint32_t), "prim prisms", buffers_);
    id<MTLBuffer> maps =
        new_buffer(device_, sg.maps.data(), sg.maps.size() * sizeof(KernelHeightMap), "height maps", buffers_);
    id<MTLBuffer> texels =
        new_buffer(device_, sg.texels.data(), sg.texels.size() * sizeof(float), "height texels", buffers_);
    id<MTLBuffer> minmax =
        new_buffer(device_, sg.minmax.data(), sg.minmax.size() * sizeof(float), "height pyramids", buffers_);
    // The UVs the maps are read at (KernelSurface::prim_uvs): bound only with a map.
    id<MTLBuffer> surface_uvs = new_buffer(device_, host.surface.prim_uvs,
                                           host.prim_count * 6 * sizeof(float), "surface UVs", buffers_);
    for (id<MTLBuffer> b in buffers_) geometry_bytes_ += b.length;
    geometry_kd_ = host;
    geometry_kd_.prims = gpu_pointer<PackedPrimitive>(prims_);
    geometry_kd_.pieces = gpu_pointer<ShellPiece>(pieces);
    geometry_kd_.piece_planes = gpu_pointer<float4>(planes);
    geometry_kd_.octaves = gpu_pointer<OctaveTable>(octaves);
    geometry_kd_.bvh_nodes = nullptr;  // Metal traverses its own structure
    geometry_kd_.bvh_node_count = 0;
    geometry_kd_.bvh_items = gpu_pointer<uint32_t>(item_buffer);
    geometry_kd_.bvh_item_count = uint32_t(items.size());
    geometry_kd_.surface.prisms = gpu_pointer<SurfacePrism>(prisms);
    geometry_kd_.surface.prim_prisms = gpu_pointer<uint32_t>(prim_prisms);
    geometry_kd_.surface.maps = gpu_pointer<KernelHeightMap>(maps);
    geometry_kd_.surface.texels = gpu_pointer<float>(texels);
    geometry_kd_.surface.minmax = gpu_pointer<float>(minmax);
    geometry_kd_.surface.prim_uvs = gpu_pointer<float>(surface_uvs);
    if (items.empty()) return;  // nothing to build: every ray misses

    id<MTLBuffer> box_buffer =
        new_buffer(device_, boxes.data(), boxes.size() * sizeof(float), "item boxes", buffers_);
    MTLAccelerationStructureBoundingBoxGeometryDescriptor* geo =
        [MTLAccelerationStructureBoundingBoxGeometryDescriptor descriptor];
    geo.boundingBoxBuffer = box_buffer;
    geo.boundingBoxBufferOffset = 0;
    geo.boundingBoxStride = 6 * sizeof(float);
    geo.boundingBoxCount = items.size();
    geo.intersectionFunctionTableOffset = 0;
    geo.opaque = NO;  // the intersection function decides every hit
    MTLPrimitiveAccelerationStructureDescriptor* desc =
        [MTLPrimitiveAccelerationStructureDescriptor descriptor];
    desc.geometryDescriptors = @[ geo ];
    MTLAccelerationStructureSizes sizes = [device_ accelerationStructureSizesWithDescriptor:desc];
    accel_ = [device_ newAccelerationStructureWithSize:sizes.accelerationStructureSize];
    id<MTLBuffer> scratch = [device_ newBufferWithLength:sizes.buildScratchBufferSize
                                                 options:MTLResourceStorageModePrivate];
    if (!accel_ || !scratch) metal_fail("newAccelerationStructureWithSize / scratch buffer");
    id<MTLCommandBuffer> cmd = [queue_ commandBuffer];
    id<MTLAccelerationStructureCommandEncoder> enc = [cmd accelerationStructureCommandEncoder];
    [enc buildAccelerationStructure:accel_ descriptor:desc scratchBuffer:scratch scratchBufferOffset:0];
    [enc endEncoding];
    finish(cmd, "buildAccelerationStructure");
    throw_if_cancelled(monitor);
  }

  // The frame's KernelData in a buffer: `host`'s lights, emitters,
  // environment and pass indices copied into `frame`, the geometry fields
  // this device's own, every pointer a GPU address.
  id<MTLBuffer> frame_contract(const KernelData& host, NSMutableArray<id<MTLBuffer>>* frame) const {
    KernelData kd = host;
    const KernelEnvironment& env = host.env;
    size_t texels = env.pixels ? size_t(env.width) * size_t(env.height) : 0;
    uint32_t emitters = host.emitters.count;
    kd.lights = gpu_pointer<KernelLight>(
        new_buffer(device_, host.lights, host.light_count * sizeof(KernelLight), "lights", frame));
    kd.emitters.prims = gpu_pointer<uint32_t>(
        new_buffer(device_, host.emitters.prims, emitters * sizeof(uint32_t), "emitters", frame));
    kd.emitters.cdf = gpu_pointer<float>(new_buffer(
        device_, host.emitters.cdf, emitters ? (emitters + 1) * sizeof(float) : 0, "emitter CDF", frame));
    kd.env.pixels =
        gpu_pointer<float>(new_buffer(device_, env.pixels, texels * 3 * sizeof(float), "environment", frame));
    kd.env.marginal = gpu_pointer<float>(new_buffer(device_, env.marginal,
                                                    texels ? (size_t(env.height) + 1) * sizeof(float) : 0,
                                                    "environment CDF", frame));
    kd.env.conditional = gpu_pointer<float>(new_buffer(
        device_, env.conditional, texels ? size_t(env.height) * (size_t(env.width) + 1) * sizeof(float) : 0,
        "environment CDF", frame));
    kd.pass_indices = gpu_pointer<int32_t>(new_buffer(
        device_, host.pass_indices, 2 * size_t(host.prim_count) * sizeof(int32_t), "pass indices", frame));
    // Materials at hits (texture mode hit; centroid mode reads none of them).
    // Per frame, as the CUDA device does: update_shading's new tables need
    // no separate path.
    const bool hit_mode = host.texture_mode == SDF_TEXTURE_MODE_HIT;
    const size_t prims = host.prim_count;
    kd.prim_uvs = hit_mode ? gpu_pointer<float>(new_buffer(device_, host.prim_uvs, prims * 6 * sizeof(float),
                                                           "prim UVs", frame))
                           : nullptr;
    kd.prim_materials = hit_mode ? gpu_pointer<int32_t>(new_buffer(device_, host.prim_materials,
                                                                   prims * sizeof(int32_t), "prim materials", frame))
                                 : nullptr;
    kd.prim_tangents = hit_mode ? gpu_pointer<uint32_t>(new_buffer(device_, host.prim_tangents,
                                                                   prims * 4 * sizeof(uint32_t), "tangents", frame))
                                : nullptr;
    kd.object_uvs = hit_mode ? gpu_pointer<uint32_t>(new_buffer(device_, host.object_uvs,
                                                                host.object_count * sizeof(uint32_t), "object UVs",
                                                                frame))
                             : nullptr;
    kd.materials = hit_mode ? gpu_pointer<KernelMaterial>(new_buffer(device_, host.materials,
                                                                     host.material_count * sizeof(KernelMaterial),
                                                                     "materials", frame))
                            : nullptr;
    kd.textures = hit_mode ? gpu_pointer<KernelTexture>(new_buffer(device_, host.textures,
                                                                   host.texture_count * sizeof(KernelTexture),
                                                                   "textures", frame))
                           : nullptr;
    kd.texels = hit_mode ? gpu_pointer<uint32_t>(new_buffer(device_, host.texels,
                                                            size_t(host.texel_count) * sizeof(uint32_t), "texels",
                                                            frame))
                         : nullptr;
    // The geometry is this device's, whatever the host's fields point to;
    // Metal's acceleration structure stands in for the portable BVH's nodes.
    take_geometry_fields(kd, geometry_kd_);
    kd.bvh_nodes = nullptr;
    kd.bvh_node_count = 0;
    return new_buffer(device_, &kd, sizeof kd, "kernel data", frame);
  }

  // The arguments both kernels share, and residency for every buffer the
  // contract reaches only through its pointers.
  void bind_common(id<MTLComputeCommandEncoder> enc, id<MTLComputePipelineState> pipeline,
                   id<MTLIntersectionFunctionTable> table, id<MTLBuffer> kd,
                   NSArray<id<MTLBuffer>>* frame) const {
    [enc setComputePipelineState:pipeline];
    [enc setBuffer:kd offset:0 atIndex:SDF_METAL_ARG_KERNEL_DATA];
    [enc setAccelerationStructure:accel_ atBufferIndex:SDF_METAL_ARG_ACCELERATION];
    [table setBuffer:kd offset:0 atIndex:SDF_METAL_TABLE_KERNEL_DATA];
    [enc setIntersectionFunctionTable:table atBufferIndex:SDF_METAL_ARG_FUNCTION_TABLE];
    for (id<MTLBuffer> b in buffers_) [enc useResource:b usage:MTLResourceUsageRead];
    for (id<MTLBuffer> b in frame) [enc useResource:b usage:MTLResourceUsageRead | MTLResourceUsageWrite];
  }

  void dispatch(id<MTLComputeCommandEncoder> enc, id<MTLComputePipelineState> pipeline, MTLSize grid) const {
    NSUInteger w = pipeline.threadExecutionWidth;
    NSUInteger h = grid.height > 1 ? pipeline.maxTotalThreadsPerThreadgroup / w : 1;
    [enc dispatchThreads:grid threadsPerThreadgroup:MTLSizeMake(w, h, 1)];
    [enc endEncoding];
  }

  id<MTLDevice> device_ = nil;
  id<MTLCommandQueue> queue_ = nil;
  id<MTLComputePipelineState> render_pipeline_ = nil, query_pipeline_ = nil;
  id<MTLIntersectionFunctionTable> render_table_ = nil, query_table_ = nil;
  id<MTLAccelerationStructure> accel_ = nil;
  id<MTLBuffer> prims_ = nil;
  NSMutableArray<id<MTLBuffer>>* buffers_ = nil;  // the geometry's buffers, kept for the device's life
  KernelData geometry_kd_{};                      // geometry fields with GPU addresses
  size_t geometry_bytes_ = 0;
};

}  // namespace

std::unique_ptr<Device> make_metal_device(const PackedScene& packed, const KernelGeometry& geometry,
                                          BuildMonitor* monitor) {
  @autoreleasepool {
    return std::make_unique<MetalDevice>(packed, geometry, monitor);
  }
}

}  // namespace sdf
