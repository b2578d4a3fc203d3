// The host rendering API shared by the command line, the Python bindings and
// the benchmark: one call from a Scene to an Image with all its layers.
#pragma once
#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/displacement.h"
#include "core/distance.h"
#include "scene/scene.h"

namespace sdf {

enum class RenderMode { Sdf, Triangles };
// Fast: the clipped, ordered marcher. Reference: the seed technique (march the whole box).
enum class Strategy { Fast, Reference };

struct RenderSettings {
  int width = 640, height = 480;
  int spp = 4;
  int bounces = 4;
  RenderMode mode = RenderMode::Sdf;
  int de = SDF_DE_TRIANGLE;  // distance estimator per primitive
  uint32_t seed = 0;
  int threads = 0;  // 0: all cores
  Strategy strategy = Strategy::Fast;
  bool smooth_shading = true;  // interpolated vertex normals where the mesh has them
  float max_edge = 0.0f;       // > 0: split longer triangle edges before packing
  double time_limit = 0.0;     // seconds, 0: none; stops with the samples finished so far
  bool transparent_background = false;  // alpha 0 where the camera sees the environment
  // Scales the offset secondary and shadow rays start at, in [0, 1e4]. Values
  // below 1 (0: no offset) only serve the acne test's positive control; the
  // CLI and Python do not expose it.
  float ray_offset_scale = 1.0f;
};

struct RenderStats {
  double seconds = 0.0;
  uint64_t rays = 0;
  double rays_per_second = 0.0;
  uint64_t march_steps = 0;     // field evaluations in the marcher
  uint64_t intersect_calls = 0; // user-geometry intersection callbacks
  size_t primitive_bytes = 0;
  size_t bvh_bytes = 0;
  int samples_done = 0;
  bool time_limited = false;
  std::vector<std::string> warnings;  // packing and scene-proportion warnings, non-finite samples
};

// Linear float layers, row 0 at the top.
struct Image {
  int width = 0, height = 0;
  std::vector<float> color;     // RGBA
  std::vector<float> depth;     // ray distance of the first hit, +inf where nothing was hit
  std::vector<float> normal;    // world-space geometric normal of the first hit (XYZ)
  std::vector<float> albedo;    // base colour of the first hit
  std::vector<int32_t> prim_id; // packed primitive index of the first hit, -1 for none
  RenderStats stats;
};

// Called from the thread that called render(), at least 4 times a second,
// with the finished fraction in [0, 1]. Returning false cancels.
using ProgressCallback = std::function<bool(float fraction)>;

struct Cancelled : std::runtime_error {
  Cancelled() : std::runtime_error("render cancelled") {}
};

// Throws std::invalid_argument for bad settings, Cancelled when cancelled.
Image render(const Scene& scene, const RenderSettings& settings, const DisplacementParams& displacement,
             const ProgressCallback& progress = {});

}  // namespace sdf
