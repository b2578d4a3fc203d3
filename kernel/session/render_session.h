// Build once, render many: the packed scene and its BVH are built once
// (cancellable, with progress) and then rendered with any per-frame settings,
// camera or updated shading, without a rebuild. render() in render.h is one
// session rendered once.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "host/device.h"
#include "host/kernel_geometry.h"
#include "host/render.h"
#include "scene/packing.h"
#include "session/instance_sharing.h"

namespace sdf {

class RenderSession {
 public:
  // Packs `scene` and builds the BVH on a worker thread, the callbacks'
  // progress served on this one (phases packing, shell_pieces, bvh). Copies
  // what it needs: the scene may change or go afterwards. Throws
  // std::invalid_argument for bad settings, displacement or an empty scene,
  // Cancelled when cancelled.
  RenderSession(const Scene& scene, const RenderSettings& settings, const DisplacementParams& displacement,
                const RenderCallbacks& callbacks = {});
  ~RenderSession();
  RenderSession(const RenderSession&) = delete;
  RenderSession& operator=(const RenderSession&) = delete;

  // One frame. settings' build fields (mode, de, strategy, smooth_shading,
  // max_edge, compact_shell, lazy_build) must equal the construction's
  // (std::invalid_argument naming the field); camera (may be null) overrides
  // the scene's. Not thread-safe: one render at a time.
  Image render(const RenderSettings& settings, const RenderCallbacks& callbacks = {},
               const Camera* camera = nullptr);

  // Re-reads materials, lights, environment and camera from a scene with the
  // same triangles (same packed positions and displaced flags, compared
  // exactly; else std::invalid_argument "geometry changed: build a new
  // Renderer") and updates the packed primitives' shading without touching
  // the BVH.
  void update_shading(const Scene& scene);

  // Throws std::invalid_argument naming the first build field of `settings`
  // that differs from the construction settings.
  void check_build_fields(const RenderSettings& settings) const;

  double build_seconds() const { return build_seconds_; }
  size_t prim_count() const { return packed_->prims.size(); }
  const std::vector<std::string>& warnings() const { return warnings_; }
  const RenderSettings& build_settings() const { return build_settings_; }
  // The device the session renders on, its geometry and packed prims.
  const Device& device() const { return *device_; }
  const KernelGeometry& geometry() const { return *geometry_; }
  const PackedScene& packed() const { return *packed_; }

 private:
  // realized (may be null): the meshes and instances packed instead of the scene's.
  PackOptions pack_options(const BuildMonitor* monitor, const RealizedMeshes* realized) const;
  void set_shading(const Scene& scene, std::vector<std::string> pack_warnings);

  RenderSettings build_settings_;
  DisplacementParams displacement_;
  std::unique_ptr<PackedScene> packed_;  // geometry and device point into it: stable address
  std::unique_ptr<KernelGeometry> geometry_;
  std::unique_ptr<Device> device_;
  Scene shading_;  // lights, environment, camera, materials; meshes without their arrays
  std::vector<std::string> warnings_;
  double build_seconds_ = 0.0;
  double build_phase_seconds_[3] = {0.0, 0.0, 0.0};  // packing, shell pieces or prisms, BVH
};

}  // namespace sdf
