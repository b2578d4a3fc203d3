// Checks a render's Depth pass against the brute-force root finder
// (brute_force_surface.h) on a deterministic subset of pixels, on exactly
// the camera rays the render traced.
//
// The camera rays: integrate_sample itself generates them, with a tracer
// that records its first ray and reports a miss, over a KernelData holding
// only the render's camera, film, size and seed. So the jitter, the filter
// and the camera model are the renderer's own, and the test needs no tiny
// filter or spp trick (Depth comes from each pixel's sample 0).
//
// What the marcher promises (marcher.h): every hit is a bracketed sign change
// of F, refined to max(abs_eps, a hundredth of the pixel footprint), and no
// zero is skipped except dips thinner than its tolerance (a tenth of the
// footprint). So per pixel, with footprint w(t) = cone_width + cone_spread t:
//   * F has no zero on the ray (and no undecided touch): a sure miss;
//   * F + 0.1 w(t) has a zero (the solid reaches a tenth of a footprint deep):
//     a sure hit, whose depth must lie in [t0 - tol, t_deep + tol] (t0 the
//     first zero of F, t_deep that of F + 0.1 w), and usually within tol of t0;
//   * otherwise (a dip shallower than the tolerance) it is not judged.
// tol = 0.02 w(t) + 2e-6 t: twice the marcher's refinement, plus the brute
// force's own 1e-6 t bisection and the float resolution of positions.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "brute_force_surface.h"
#include "core/integrator.h"
#include "host/kernel_data_builder.h"
#include "host/render.h"
#include "scene/packing.h"

namespace bruteforce {

// The tracer that records the primary ray and reports a miss.
struct FirstRayRecorder {
  mutable Ray first{};
  mutable bool seen = false;
  bool intersect(Ray ray, SurfaceHit&) const {
    if (!seen) first = ray;
    seen = true;
    return false;
  }
  bool occluded(Ray) const { return false; }
  float3 shading_normal(SurfaceHit hit, float3) const { return hit.ng; }
};

// The camera a render of `scene` uses (as RenderSession::render picks it).
inline sdf::Camera render_camera(const sdf::Scene& scene, const sdf::PackedScene& packed,
                                 const sdf::RenderSettings& s) {
  return scene.camera ? *scene.camera : sdf::auto_camera(packed.bounds, float(s.width) / float(s.height));
}

// The camera ray of pixel (px, py), sample `sample`, of a render with settings s.
inline Ray primary_ray(const sdf::Camera& cam, const sdf::RenderSettings& s, int px, int py, int sample = 0) {
  KernelData kd{};
  kd.camera = sdf::make_kernel_camera(cam, s.width, s.height);
  kd.film = sdf::make_kernel_film(s);
  kd.width = s.width;
  kd.height = s.height;
  kd.seed = s.seed;
  kd.scene_scale = 1.0f;
  FirstRayRecorder rec;
  integrate_sample(kd, rec, px, py, sample);
  return rec.first;
}

// The displaced prims of a packed scene, as the brute force's input.
inline std::vector<PackedPrimitive> displaced_prims(const sdf::PackedScene& packed) {
  std::vector<PackedPrimitive> out;
  for (const PackedPrimitive& p : packed.prims)
    if (prim_displaced(p)) out.push_back(p);
  return out;
}

struct DepthCheck {
  int pixels = 0, sure_hits = 0, sure_misses = 0, unjudged = 0;
  int missed_hits = 0;     // the render misses a sure hit
  int false_hits = 0;      // the render hits a sure miss
  int out_of_band = 0;     // a sure hit's depth outside [t0 - tol, t_deep + tol]
  int at_first_zero = 0;   // sure hits with |depth - t0| <= tol
  float worst = 0.0f;      // the largest |depth - t0| of those, in pixel footprints
  long evaluations = 0;
  std::string summary() const {
    char buf[320];
    std::snprintf(buf, sizeof buf,
                  "%d pixels: %d sure hits (%d at the first zero, within %.2g footprints), %d sure misses, "
                  "%d unjudged; %d missed hits, %d false hits, %d out of band",
                  pixels, sure_hits, at_first_zero, double(worst), sure_misses, unjudged, missed_hits, false_hits,
                  out_of_band);
    return buf;
  }
};

// Pixel k of n, spread over the rectangle without a pattern (7919 is prime,
// so k * 7919 mod (w h) visits distinct pixels for k < w h unless w h is a
// multiple of it).
inline void sample_pixel(int k, const sdf::PixelRect& rect, int& x, int& y) {
  long w = rect.width(), i = (long(k) * 7919L) % (w * long(rect.height()));
  x = rect.x0 + int(i % w);
  y = rect.y0 + int(i / w);
}
inline void sample_pixel(int k, int w, int h, int& x, int& y) { sample_pixel(k, sdf::PixelRect{0, 0, w, h}, x, y); }

// The pixels a perspective camera sees the box [lo, hi] in (grown by two
// pixels, clipped to the image): where a model small in the frame is, so
// that a pixel subset still holds hits. The box must lie in front of the camera.
inline sdf::PixelRect projected_box(const sdf::Camera& cam, const sdf::RenderSettings& s, float3 lo, float3 hi) {
  KernelCamera kc = sdf::make_kernel_camera(cam, s.width, s.height);
  float x0 = 1e30f, x1 = -1e30f, y0 = 1e30f, y1 = -1e30f;
  for (int k = 0; k < 8; ++k) {
    float3 p = make_f3(k & 1 ? hi.x : lo.x, k & 2 ? hi.y : lo.y, k & 4 ? hi.z : lo.z);
    float3 d = p - cam_position(kc);
    float z = dot(d, cam_forward(kc));
    // camera_generate_ray inverted: fx = sx tan, sx = (2 px / W - 1) aspect.
    float sx = dot(d, cam_right(kc)) / (z * kc.tan_half_fov_y), sy = dot(d, cam_up(kc)) / (z * kc.tan_half_fov_y);
    float px = (sx / kc.aspect + 1.0f) * 0.5f * float(s.width), py = (1.0f - sy) * 0.5f * float(s.height);
    x0 = std::fmin(x0, px);
    x1 = std::fmax(x1, px);
    y0 = std::fmin(y0, py);
    y1 = std::fmax(y1, py);
  }
  auto clip = [](float v, int n) { return std::max(0, std::min(n, int(std::floor(v)))); };
  return sdf::PixelRect{clip(x0 - 2.0f, s.width), clip(y0 - 2.0f, s.height), clip(x1 + 3.0f, s.width),
                        clip(y1 + 3.0f, s.height)};
}

// image: a full-frame render with settings s of a scene whose displaced
// prims and camera are given; n_pixels of `window` (null: the whole image).
inline DepthCheck check_depths(const sdf::Image& image, const UnionField& field, const sdf::Camera& cam,
                               const sdf::RenderSettings& s, int n_pixels, const sdf::PixelRect* window = nullptr) {
  DepthCheck c;
  sdf::PixelRect rect = window ? *window : sdf::PixelRect{0, 0, s.width, s.height};
  for (int k = 0; k < n_pixels; ++k) {
    int x, y;
    sample_pixel(k, rect, x, y);
    Ray ray = primary_ray(cam, s, x, y);
    float depth = image.depth[size_t(y) * size_t(s.width) + size_t(x)];
    bool rendered_hit = std::isfinite(depth);
    float t_far = std::fmin(ray.tmax, 1e30f);
    Root f = field.first_root(ray.origin, ray.dir, ray.tmin, t_far);
    c.evaluations += f.evaluations;
    c.pixels++;
    if (!f.hit) {
      if (f.grazing) {
        c.unjudged++;
        continue;
      }
      c.sure_misses++;
      if (rendered_hit) {
        c.false_hits++;
        std::printf("    pixel (%d, %d): brute force misses, render hits at %g\n", x, y, depth);
      }
      continue;
    }
    // The deep surface (F + 0.1 w(t) = 0) starts no earlier than t0.
    Root deep = field.first_root(ray.origin, ray.dir, f.t, t_far, -0.1f * ray.cone_width, -0.1f * ray.cone_spread);
    c.evaluations += deep.evaluations;
    if (!deep.hit) {
      c.unjudged++;
      continue;
    }
    c.sure_hits++;
    float tol = 0.02f * (ray.cone_width + ray.cone_spread * f.t) + 2e-6f * f.t;
    float tol_deep = 0.02f * (ray.cone_width + ray.cone_spread * deep.t) + 2e-6f * deep.t;
    if (!rendered_hit) {
      c.missed_hits++;
      std::printf("    pixel (%d, %d): brute force hits at %g (deep at %g), render misses\n", x, y, f.t, deep.t);
      continue;
    }
    if (depth < f.t - tol || depth > deep.t + tol_deep) {
      c.out_of_band++;
      std::printf("    pixel (%d, %d): render depth %.7g outside [%.7g, %.7g] (first zero %.7g, tol %.2g)\n", x, y,
                  depth, f.t - tol, deep.t + tol_deep, f.t, tol);
    }
    if (std::fabs(depth - f.t) <= tol) {
      c.at_first_zero++;
      c.worst = std::fmax(c.worst, std::fabs(depth - f.t) / (ray.cone_width + ray.cone_spread * f.t));
    }
  }
  return c;
}

}  // namespace bruteforce
