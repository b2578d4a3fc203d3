// Scene -> KernelData conversion for the CPU backend (see the header).
#include "host/kernel_data_builder.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "core/layout.h"

namespace sdf {
namespace {

void store3(float* dst, float3 v) {
  dst[0] = v.x;
  dst[1] = v.y;
  dst[2] = v.z;
}

bool finite3(float3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

float3 unit_or(float3 v, float3 fallback) {
  float l = length(v);
  return (l > 0.0f && std::isfinite(l)) ? v / l : fallback;
}

// Normalises a CDF accumulated in double into floats with cdf[0] = 0 and
// cdf[n] = 1 exactly; an all-zero one becomes uniform.
void normalise_cdf(const double* acc, size_t n, float* cdf) {
  double total = acc[n];
  for (size_t i = 0; i <= n; ++i) cdf[i] = total > 0.0 ? float(acc[i] / total) : float(double(i) / double(n));
  cdf[0] = 0.0f;
  cdf[n] = 1.0f;
}

}  // namespace

void check_camera(const Camera& c) {
  auto fail = [](const char* field, double value, const char* range) {
    std::ostringstream msg;
    msg << "camera " << field << " = " << value << " is out of range " << range;
    throw std::invalid_argument(msg.str());
  };
  if (c.projection == Projection::Orthographic && !(c.ortho_scale > 0.0f && c.ortho_scale <= 1e30f))
    fail("ortho_scale", c.ortho_scale, "(0, 1e30]");
  if (!(c.aperture_radius >= 0.0f && c.aperture_radius <= 1e30f))
    fail("aperture_radius", c.aperture_radius, "[0, 1e30]");
  if (!(c.focus_distance > 0.0f && c.focus_distance <= 1e30f))
    fail("focus_distance", c.focus_distance, "(0, 1e30]");
  if (!(c.aperture_blades == 0 || (c.aperture_blades >= 3 && c.aperture_blades <= 64)))
    fail("aperture_blades", c.aperture_blades, "0 (round) or [3, 64]");
  if (!(std::fabs(c.aperture_rotation) <= 1e4f)) fail("aperture_rotation", c.aperture_rotation, "[-1e4, 1e4]");
  if (!(c.aperture_ratio >= 0.01f && c.aperture_ratio <= 100.0f))
    fail("aperture_ratio", c.aperture_ratio, "[0.01, 100]");
}

KernelCamera make_kernel_camera(const Camera& c, int width, int height) {
  check_camera(c);
  const float deg = SDF_PI / 180.0f;
  KernelCamera k = ::make_kernel_camera(c.position, c.look_at, c.up, c.fov_y_deg * deg, width, height,
                                        c.shift_x, c.shift_y, c.clip_near, c.clip_far);
  switch (c.projection) {
    case Projection::Perspective: k.projection = SDF_CAMERA_PERSPECTIVE; break;
    case Projection::Orthographic: k.projection = SDF_CAMERA_ORTHOGRAPHIC; break;
    case Projection::Equirectangular: k.projection = SDF_CAMERA_EQUIRECTANGULAR; break;
  }
  // ortho_scale spans the image width; the kernel's film unit is half the height.
  k.ortho_half_height = 0.5f * c.ortho_scale / k.aspect;
  k.aperture_radius = c.aperture_radius;
  k.focus_distance = c.focus_distance;
  k.aperture_blades = c.aperture_blades;
  k.aperture_rotation = c.aperture_rotation;
  k.inv_aperture_ratio = 1.0f / c.aperture_ratio;
  return k;
}

KernelFilm make_kernel_film(const RenderSettings& s) {
  KernelFilm f{};
  f.filter_type = s.filter == PixelFilter::Gaussian ? SDF_FILTER_GAUSSIAN : SDF_FILTER_BOX;
  f.filter_width = s.filter_width;
  f.exposure_scale = float(std::exp2(double(s.exposure)));
  f.mist_start = s.mist_start;
  f.mist_inv_depth = s.mist_depth > 0.0f ? 1.0f / s.mist_depth : 0.0f;
  f.mist_falloff = s.mist_falloff == MistFalloff::Quadratic ? 2.0f : s.mist_falloff == MistFalloff::Linear ? 1.0f : 0.5f;
  f.transparent = s.film_transparent ? 1 : 0;
  return f;
}

bool convert_light(const Light& light, KernelLight& out) {
  out = KernelLight{};
  float3 emission = light.color * light.intensity;
  if (!finite3(emission) || !(max_component(emission) > 0.0f)) return false;
  emission = max(emission, make_f3(0.0f));
  store3(out.emission, emission);
  store3(out.position, light.position);
  float3 dir = unit_or(light.direction, make_f3(0.0f, -1.0f, 0.0f));
  store3(out.direction, dir);
  switch (light.type) {
    case LightType::Point:
    case LightType::Spot: {
      out.type = light.type == LightType::Point ? SDF_LIGHT_POINT : SDF_LIGHT_SPOT;
      out.radius = std::max(light.radius, 0.0f);
      float outer = std::clamp(light.outer_cone, 0.0f, SDF_PI);
      float inner = std::clamp(light.inner_cone, 0.0f, outer);
      out.cos_inner = std::cos(inner);
      out.cos_outer = std::cos(outer);
      return true;
    }
    case LightType::Sun:
      out.type = SDF_LIGHT_SUN;
      out.sun_one_minus_cos = one_minus_cos(std::clamp(light.radius, 0.0f, 0.5f * SDF_PI));
      return true;
    case LightType::Area: {
      out.type = SDF_LIGHT_AREA;
      float3 n = cross(light.u_axis, light.v_axis);
      float a = length(n);
      if (!(a > 0.0f) || !std::isfinite(a)) return false;
      n = n / a;
      if (dot(n, light.direction) < 0.0f) n = -n;  // emit towards `direction`; exactly normal to the plane
      store3(out.direction, n);
      store3(out.u_axis, light.u_axis);
      store3(out.v_axis, light.v_axis);
      out.area = 4.0f * a;
      // Blender's spread: the normalisation keeps the emitted power (the
      // integral of the factor times cos over the hemisphere is pi); below
      // h = 0.05 its Taylor form avoids the cancellation in tan h - h.
      if (light.spread < SDF_PI && light.spread > 0.0f) {
        double h = 0.5 * double(light.spread);
        out.spread_tan_half = float(std::tan(h));
        out.spread_norm = float(h > 0.05 ? 1.0 / (std::tan(h) - h) : 3.0 / (h * h * h));
      }
      return true;
    }
  }
  return false;
}

float build_emitter_cdf(const std::vector<PackedPrimitive>& prims, const std::vector<uint32_t>& candidates,
                        uint32_t exclude_flags, std::vector<uint32_t>& list, std::vector<float>& cdf) {
  list.clear();
  cdf.clear();
  std::vector<double> acc(1, 0.0);
  for (uint32_t i : candidates) {
    if (i >= prims.size()) continue;
    const PackedPrimitive& p = prims[i];
    if ((p.flags & exclude_flags) != 0u) continue;
    float w = emitter_weight(p);  // the device pdf divides by the same function's value
    if (!(w > 0.0f) || !std::isfinite(w)) continue;
    list.push_back(i);
    acc.push_back(acc.back() + double(w));
  }
  if (list.empty()) return 0.0f;
  cdf.resize(list.size() + 1);
  normalise_cdf(acc.data(), list.size(), cdf.data());
  return float(acc.back());
}

float build_env_cdf(const std::vector<float>& rgb, int width, int height, std::vector<float>& marginal,
                    std::vector<float>& conditional) {
  size_t w = size_t(std::max(width, 0)), h = size_t(std::max(height, 0));
  marginal.assign(h + 1, 0.0f);
  conditional.assign(h * (w + 1), 0.0f);
  if (w == 0 || h == 0 || rgb.size() < w * h * 3) return 0.0f;
  std::vector<double> row(w + 1), rows(h + 1, 0.0);
  for (size_t y = 0; y < h; ++y) {
    row[0] = 0.0;
    for (size_t x = 0; x < w; ++x)
      row[x + 1] = row[x] + double(env_texel_weight(rgb.data(), width, height, int32_t(y * w + x)));
    normalise_cdf(row.data(), w, conditional.data() + y * (w + 1));
    rows[y + 1] = rows[y] + row[w];
  }
  normalise_cdf(rows.data(), h, marginal.data());
  double total = rows[h];
  if (!(total > 0.0) || !std::isfinite(total)) return 0.0f;
  return float(double(w * h) / total);
}

bool texture_to_rgb(const Texture& tex, std::vector<float>& rgb) {
  size_t n = size_t(std::max(tex.width, 0)) * size_t(std::max(tex.height, 0));
  int c = tex.channels;
  if (n == 0 || c < 1 || tex.pixels.size() < n * size_t(c)) return false;
  rgb.resize(n * 3);
  for (size_t i = 0; i < n; ++i) {
    const float* px = tex.pixels.data() + i * size_t(c);
    float r = px[0], g = c >= 3 ? px[1] : px[0], b = c >= 3 ? px[2] : px[0];
    rgb[i * 3 + 0] = std::isfinite(r) ? std::max(r, 0.0f) : 0.0f;
    rgb[i * 3 + 1] = std::isfinite(g) ? std::max(g, 0.0f) : 0.0f;
    rgb[i * 3 + 2] = std::isfinite(b) ? std::max(b, 0.0f) : 0.0f;
  }
  return true;
}

void build_kernel_data(const Scene& scene, const PackedScene& packed, const Camera& camera, int width,
                       int height, int bounces, uint32_t seed, KernelDataStorage& out,
                       uint32_t emitter_exclude_flags) {
  out.lights.clear();
  for (const Light& l : scene.lights) {
    KernelLight kl;
    if (convert_light(l, kl)) out.lights.push_back(kl);
  }

  KernelData& kd = out.data;
  kd = KernelData{};
  kd.prims = packed.prims.data();
  kd.prim_count = uint32_t(packed.prims.size());
  kd.lights = out.lights.data();
  kd.light_count = uint32_t(out.lights.size());

  float total = build_emitter_cdf(packed.prims, packed.emissive_prims, emitter_exclude_flags, out.emissive,
                                  out.emissive_cdf);
  kd.emitters.prims = out.emissive.data();
  kd.emitters.cdf = out.emissive_cdf.data();
  kd.emitters.count = uint32_t(out.emissive.size());
  kd.emitters.total_weight = total;
  kd.emitters.exclude_flags = emitter_exclude_flags;

  const Environment& env = scene.environment;
  KernelEnvironment& ke = kd.env;
  store3(ke.color, finite3(env.color) ? max(env.color, make_f3(0.0f)) : make_f3(0.0f));
  ke.strength = std::isfinite(env.strength) ? std::max(env.strength, 0.0f) : 0.0f;
  out.env_pixels.clear();
  out.env_marginal.clear();
  out.env_conditional.clear();
  if (env.texture >= 0 && size_t(env.texture) < scene.textures.size() &&
      texture_to_rgb(scene.textures[size_t(env.texture)], out.env_pixels)) {
    const Texture& tex = scene.textures[size_t(env.texture)];
    ke.width = tex.width;
    ke.height = tex.height;
    ke.pixels = out.env_pixels.data();
    ke.inv_mean_weight =
        build_env_cdf(out.env_pixels, tex.width, tex.height, out.env_marginal, out.env_conditional);
    ke.marginal = out.env_marginal.data();
    ke.conditional = out.env_conditional.data();
    ke.sampled = ke.inv_mean_weight > 0.0f && ke.strength > 0.0f ? 1 : 0;
  }
  ke.rotated = env.has_rotation ? 1 : 0;
  for (int i = 0; i < 9; ++i) ke.rotation[i] = env.has_rotation ? env.rotation[i] : (i % 4 == 0 ? 1.0f : 0.0f);

  kd.pass_indices = packed.pass_indices.empty() ? nullptr : packed.pass_indices.data();
  kd.visibility_flags = packed.visibility_flags;

  kd.camera = make_kernel_camera(camera, width, height);
  kd.bounces = std::max(bounces, 0);
  kd.width = width;
  kd.height = height;
  kd.seed = seed;
  kd.scene_scale = scene_scale_of(packed.bounds);
  kd.ray_offset_scale = 1.0f;
}

float scene_scale_of(const Bounds& bounds) {
  const float diag = bounds.diagonal();
  return diag > 0.0f && std::isfinite(diag) ? diag : 1.0f;
}

}  // namespace sdf
