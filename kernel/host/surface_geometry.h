// Host side of surface-space displacement (core/surface_prism.h): the height
// maps with their min-max pyramids, one prism per displaced prim with the
// range of d over its triangle, and the shell's layers. Built once per
// RenderSession with the rest of the KernelGeometry.
#pragma once
#include <cstdint>
#include <vector>

#include "core/kernel_data.h"
#include "host/render.h"
#include "scene/build_monitor.h"
#include "scene/packing.h"

namespace sdf {

struct SurfaceGeometry {
  std::vector<SurfacePrism> prisms;
  std::vector<uint32_t> prim_prisms;  // per prim: its prism or SDF_SURFACE_NO_PRISM (empty: none)
  std::vector<KernelHeightMap> maps;
  std::vector<float> texels, minmax;
  std::vector<float> boxes;  // per prism: lo xyz, hi xyz (host only: for the BVH builds)
  float layer_lo = 0.0f, layer_hi = 0.0f;

  bool empty() const { return prisms.empty(); }
  // Whether prisms read the packing's UVs (KernelSurface::prim_uvs): only
  // under a height map.
  bool reads_uvs() const { return !prisms.empty() && !maps.empty(); }
  size_t bytes() const {
    return prisms.size() * sizeof(SurfacePrism) + prim_prisms.size() * sizeof(uint32_t) + boxes.size() * sizeof(float) +
           maps.size() * sizeof(KernelHeightMap) + (texels.size() + minmax.size()) * sizeof(float);
  }
  void bind(KernelSurface& ks) const;
  const float* prism_box(uint32_t prism) const { return &boxes[6 * size_t(prism)]; }
};

// Appends texture channel 0 as a height map with its pyramid; returns its
// index. midlevel, scale: d = (height - midlevel) * scale. Throws
// std::invalid_argument naming `what` for an empty, non-finite or
// oversized map.
uint32_t add_height_map(SurfaceGeometry& g, const Texture& texture, float midlevel, float scale,
                        const std::string& what);

// Which prims get a prism and from which height source (settings.height_map,
// else the material's map, else `op` when it displaces at all); builds
// them. `displaced`: the prims sdf mode marches; those without a height
// source are returned in `plain_out`. Throws std::invalid_argument naming
// the mesh or map for a map given to a mesh without UVs and for bad maps.
SurfaceGeometry build_surface_geometry(const Scene& scene, const PackedScene& packed,
                                       const std::vector<uint32_t>& displaced, const SurfaceDisplacement& settings,
                                       const DisplacementParams& op, const OctaveTable& octaves,
                                       std::vector<uint32_t>& marched_out, std::vector<uint32_t>& plain_out,
                                       BuildMonitor* monitor = nullptr);

}  // namespace sdf
