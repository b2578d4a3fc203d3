// The host rendering API shared by the command line, the Python bindings and
// the benchmark: one call from a Scene to an Image with all its layers.
#pragma once
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/displacement.h"
#include "core/distance.h"
#include "scene/build_monitor.h"  // Cancelled, RenderPhase
#include "scene/scene.h"

namespace sdf {

enum class RenderMode { Sdf, Triangles };
// Where the rays are traced (host/device.h): Embree on the CPU (the default),
// the portable BVH traversal every GPU backend shares (on the CPU), CUDA, Metal.
enum class DeviceKind { Embree, Portable, Cuda, Metal };
// Fast: the clipped, ordered marcher. Reference: the seed technique (march the whole box).
enum class Strategy { Fast, Reference };
enum class PixelFilter { Box, Gaussian };
// The default sun and sky (scene.h add_default_lighting): auto adds them to a
// scene without lights and without an environment (emission does not count),
// on adds them always (the sky only where the scene has no environment), off
// never.
enum class DefaultLight { Auto, On, Off };
// "auto", "on", "off" (host/setting_names.cpp); false for any other name.
const char* default_light_name(DefaultLight light);
bool parse_default_light_name(const std::string& name, DefaultLight& light);
// Where material textures are read: at every hit's UV, filtered by the ray's
// footprint (hit), or once per triangle at its centroid UV when the scene is
// packed (centroid, the renderer's behaviour before textures at hits).
enum class TextureMode { Hit, Centroid };
// "hit", "centroid" (host/setting_names.cpp); false for any other name.
const char* texture_mode_name(TextureMode mode);
bool parse_texture_mode_name(const std::string& name, TextureMode& mode);
// Blender's mist falloffs: the ramp squared, as is, or its square root.
enum class MistFalloff { Quadratic, Linear, InverseQuadratic };

// Where the displacement is defined (design.md, "Two displacement spaces"):
// world: the operator h at the world-space point (the seed's); surface: the
// base surface moved along its normal by d (surface_prism.h).
enum class DisplaceSpace { World, Surface };
const char* displace_space_name(DisplaceSpace space);
bool parse_displace_space_name(const std::string& name, DisplaceSpace& space);

// Surface space's height source. A height_map here applies to every
// displaced mesh, d = (height - midlevel) * scale (Cycles' Displacement node);
// without one, each material's height map (Material::height_texture), and
// where a material has none, the displacement operator evaluated at the
// base point (d = h, positive outwards).
struct SurfaceDisplacement {
  DisplaceSpace space = DisplaceSpace::World;
  std::shared_ptr<const Texture> height_map;  // channel 0 is the height
  float midlevel = 0.5f;
  float scale = 1.0f;
};

// A crop window as fractions of the image, pbrt's --cropwindow convention: x
// left to right, y top to bottom, 0 <= x0 < x1 <= 1, 0 <= y0 < y1 <= 1. It
// covers pixels x in [ceil(W * x0), ceil(W * x1)) and y in [ceil(H * y0),
// ceil(H * y1)) (render_region.h).
struct CropWindow {
  double x0 = 0.0, x1 = 1.0, y0 = 0.0, y1 = 1.0;
};
// Pixels [x0, x1) x [y0, y1) of the full image, y from the top.
struct PixelRect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  int width() const { return x1 - x0; }
  int height() const { return y1 - y0; }
  bool operator==(const PixelRect& o) const { return x0 == o.x0 && y0 == o.y0 && x1 == o.x1 && y1 == o.y1; }
};

struct RenderSettings {
  int width = 640, height = 480;
  int spp = 4;
  int bounces = 4;
  RenderMode mode = RenderMode::Sdf;
  int de = SDF_DE_TRIANGLE;  // distance estimator per primitive
  uint32_t seed = 0;
  int threads = 0;  // 0: all cores
  DeviceKind device = DeviceKind::Embree;  // a build field: a Renderer keeps the device it was built on
  Strategy strategy = Strategy::Fast;
  bool smooth_shading = true;  // interpolated vertex normals where the mesh has them
  float max_edge = 0.0f;       // > 0: split longer triangle edges before packing
  // A build field, as Cycles' "Use Compact BVH": every face one shell piece
  // (build_shell_pieces): less memory and a faster build, slower renders
  // where the displacement is tall against the triangles.
  bool compact_shell = false;
  // A build field: on the Embree device, in a scene without instances of
  // 64 regions or more (a region: 4096 triangles along the space-filling
  // curve, so from about 262k marched triangles), rays first trace each
  // region through its triangles' own fields (a BVH of their boxes, built
  // in milliseconds), and a region builds its shell pieces once those rays
  // have cost a quarter of what the pieces are expected to (Embree's
  // lazy_geometry pattern, and a ski rental): a first image waits for no
  // topology and no pieces, and regions few rays reach cost little memory.
  // Between sample passes the built regions merge into one BVH (then the
  // render runs about as fast as the eager build's). false: everything is
  // built before the first sample.
  bool lazy_build = true;
  double time_limit = 0.0;     // seconds of sample passes (the build is not counted), 0: none; stops with
                               // the samples finished so far
  DefaultLight default_light = DefaultLight::Auto;
  TextureMode texture_mode = TextureMode::Hit;
  bool transparent_background = false;  // alpha 0 where the camera sees the environment
  // Film > Transparent: camera rays that miss add no environment (colour 0 there,
  // premultiplied as Cycles' film); the environment still lights the scene.
  bool film_transparent = false;
  // Scales the offset secondary and shadow rays start at, in [0, 1e4]. Values
  // below 1 (0: no offset) only serve the acne test's positive control; the
  // CLI and Python do not expose it.
  float ray_offset_scale = 1.0f;
  // Film (kernel/core/film.h): the pixel filter by importance sampling of the
  // jitter (box width 1 is the plain jitter of earlier releases), exposure in
  // stops (radiance * 2^exposure) and Blender's mist pass mapping.
  PixelFilter filter = PixelFilter::Box;
  float filter_width = 1.0f;  // pixels, in [0.01, 16]
  float exposure = 0.0f;      // stops, in [-32, 32]
  float mist_start = 5.0f;    // camera distance where the mist starts (>= 0)
  float mist_depth = 25.0f;   // distance over which it rises to 1 (> 0)
  MistFalloff mist_falloff = MistFalloff::Quadratic;
  SurfaceDisplacement surface;  // a build field
  // At most one of the two is set (the Python setters clear the other; both
  // set is an error): only those pixels are traced, each with exactly the
  // samples of the full render (the sampler hashes full-image coordinates).
  std::optional<CropWindow> region;
  std::optional<PixelRect> pixel_region;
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
  bool cancelled = false;     // stopped by the progress callback with keep_partial
  double build_seconds = 0.0; // packing, shell pieces and BVH of the RenderSession
  double build_phase_seconds[3] = {0.0, 0.0, 0.0};  // of build_seconds: packing, shell pieces or prisms, BVH
  uint64_t nonfinite_samples = 0;  // NaN or Inf samples, discarded (also a warning when > 0)
  std::vector<std::string> warnings;  // packing and scene-proportion warnings, non-finite samples
};

// Linear float layers, row 0 at the top. The arrays hold the data window:
// width x height pixels at (x_offset, y_offset) of a full_width x
// full_height image (the whole image unless a region was rendered).
struct Image {
  int width = 0, height = 0;
  int x_offset = 0, y_offset = 0;
  int full_width = 0, full_height = 0;  // 0: the same as width / height
  std::vector<float> color;     // RGBA
  std::vector<float> depth;     // ray distance of the first hit, +inf where nothing was hit
  std::vector<float> normal;    // world-space geometric normal of the first hit (XYZ)
  std::vector<float> albedo;    // base colour of the first hit, averaged over the samples
  std::vector<int32_t> prim_id; // packed primitive index of the first hit, -1 for none
  // The passes below follow Cycles: position and the indices come from each
  // pixel's first sample (as depth, normal and prim_id), the others are
  // averaged over its samples. Empty in an Image that did not render them.
  std::vector<float> position;        // world position of the first hit (XYZ), 0 for none
  std::vector<float> shading_normal;  // world shading normal of the first hit (the denoiser's), 0 for none
  std::vector<float> emission;        // emitted radiance seen directly (RGB), exposure applied
  std::vector<int32_t> object_index;  // the hit mesh's pass_index, 0 for none
  std::vector<int32_t> material_index;  // the hit material's pass_index, 0 for none
  std::vector<float> mist;            // Blender's mist: 0 near, 1 far and where nothing was hit
  RenderStats stats;
};

// Called from the thread that called render(), at least 4 times a second,
// with the finished fraction in [0, 1]. Returning false cancels.
using ProgressCallback = std::function<bool(float fraction)>;

// What a render reports to its caller, all on the caller's thread.
struct RenderCallbacks {
  // At least 4 times a second from the start of the build, with the
  // finished fraction of the samples (0 while building) and the phase.
  // Returning false cancels: the build stops within a second.
  std::function<bool(float fraction, RenderPhase phase)> progress;
  // With the samples finished so far (all layers, colour resolved by the
  // per-pixel sample counts), at most every preview_interval seconds, after
  // a whole sample pass (so every pixel has the same count); not after the
  // last pass: the final image is the render's result.
  // The image is the callee's to keep (move from it): no copy is made.
  std::function<void(Image&& image)> preview;
  double preview_interval = 2.0;
  // A cancel during the sample passes returns the samples done
  // (stats.cancelled) instead of throwing Cancelled; one during the build
  // still throws.
  bool keep_partial = false;
};

// Throws std::invalid_argument for bad settings, Cancelled when cancelled.
// One RenderSession built and rendered once (render_session.h).
Image render(const Scene& scene, const RenderSettings& settings, const DisplacementParams& displacement,
             const ProgressCallback& progress = {});
Image render(const Scene& scene, const RenderSettings& settings, const DisplacementParams& displacement,
             const RenderCallbacks& callbacks);

}  // namespace sdf
