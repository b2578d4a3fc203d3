// Host side of kernel/core/kernel_data.h: converts a Scene's lights, camera
// and environment into the kernel's flat arrays and fills a KernelData that
// points into them.
//
// Units (scene.h, glTF KHR_lights_punctual style, radiometric): point and
// spot `intensity` is radiant intensity [W/sr] (I/d^2 is the irradiance at
// normal incidence), sun `intensity` is irradiance [W/m^2], area `intensity`
// is radiance; each is multiplied by `color`. Converting a glTF file's
// photometric candela / lux or Blender's light power is the loader's job.
#pragma once
#include <cstdint>
#include <vector>

#include "core/kernel_data.h"
#include "host/render.h"
#include "scene/packing.h"
#include "scene/scene.h"

namespace sdf {

// Owns every array a KernelData points to (the prims stay in the
// PackedScene, which must outlive it). Movable (vectors keep their buffers,
// so the pointers stay valid), not copyable.
struct KernelDataStorage {
  std::vector<KernelLight> lights;
  std::vector<uint32_t> emissive;      // prim indices NEE samples
  std::vector<float> emissive_cdf;     // emissive.size() + 1
  std::vector<float> env_pixels;       // RGB, top row first
  std::vector<float> env_marginal;     // env height + 1
  std::vector<float> env_conditional;  // env height * (env width + 1)
  KernelData data{};

  KernelDataStorage() = default;
  KernelDataStorage(const KernelDataStorage&) = delete;
  KernelDataStorage& operator=(const KernelDataStorage&) = delete;
  KernelDataStorage(KernelDataStorage&&) = default;
  KernelDataStorage& operator=(KernelDataStorage&&) = default;
};

// Fills `out` for rendering `packed` (from `scene`) through `camera` at
// width x height. The environment is scene.environment as is: a scene with
// neither lights nor environment is expected to have had default lighting
// added by the caller.
//
// Emissive prims carrying any of `emitter_exclude_flags` are left out of NEE
// and found by BSDF rays only (MIS weight 1). The default excludes displaced
// prims: their surface is not the flat triangle NEE would sample, so sampling
// the triangle would put light where there is none and shadow-test points
// inside the displaced shell (biased, and self-occluded by the shell). Pass 0
// when rendering plain triangles (RenderMode::Triangles), where every prim is
// flat.
void build_kernel_data(const Scene& scene, const PackedScene& packed, const Camera& camera, int width,
                       int height, int bounces, uint32_t seed, KernelDataStorage& out,
                       uint32_t emitter_exclude_flags = SDF_PRIM_DISPLACED);

// The pieces, exposed for tests and other backends.

// Throws std::invalid_argument naming the field for a degenerate camera
// (ortho_scale <= 0, negative aperture, focus distance <= 0, 1 or 2 blades).
void check_camera(const Camera& camera);
// The kernel's camera (checked first).
KernelCamera make_kernel_camera(const Camera& camera, int width, int height);

// KernelData::scene_scale for a scene of these bounds: the diagonal, or 1
// where it is 0 or not finite.
float scene_scale_of(const Bounds& bounds);

// The film of RenderSettings (filter, exposure, mist); the settings are
// checked already (settings_check.h). exposure_scale is 2^exposure exactly
// for whole stops.
KernelFilm make_kernel_film(const RenderSettings& settings);

// False (and nothing appended) for a light that emits nothing or is degenerate.
bool convert_light(const Light& light, KernelLight& out);

// Power CDF over the candidate emissive prims (weight: emitter_weight()),
// skipping prims with exclude_flags and zero weight. Returns the total weight.
float build_emitter_cdf(const std::vector<PackedPrimitive>& prims, const std::vector<uint32_t>& candidates,
                        uint32_t exclude_flags, std::vector<uint32_t>& list, std::vector<float>& cdf);

// Marginal (rows) and conditional (columns per row) CDFs of an RGB
// equirectangular map by env_texel_weight(), accumulated in double. Returns
// 1 / mean weight, or 0 when the map is black (then it is not sampled).
float build_env_cdf(const std::vector<float>& rgb, int width, int height, std::vector<float>& marginal,
                    std::vector<float>& conditional);

// The texture as RGB floats (grey and grey-alpha expanded, alpha dropped,
// negative and non-finite values set to 0). False if it has no pixels.
bool texture_to_rgb(const Texture& tex, std::vector<float>& rgb);

}  // namespace sdf
