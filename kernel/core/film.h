// The film as the kernel sees it: the pixel filter (by importance sampling
// the sub-pixel jitter), the exposure and the mist pass's mapping.
//
// Filter importance sampling: every sample of pixel (x, y) is traced through
// (x, y) + 0.5 + an offset drawn from the filter's density and counts with
// weight 1 in that pixel only (no splatting), so a pixel's value depends on
// its own samples alone and tiles stay deterministic. The offset may leave
// the pixel's square: a wider filter blurs more.
//
//   box       width w: the offset is uniform in [-w/2, w/2]^2 (w = 1: the
//             plain jitter of a pixel's square, the renderer's default)
//   gaussian  width w: an isotropic Gaussian of standard deviation w / 4 per
//             axis, cut off at radius 1.5 w (6 sigma), as Cycles' Gaussian
//             of the same filter_width (Cycles builds its table over
//             [-1.5 w, 1.5 w] with exp(-8 x^2 / w^2)). Cycles' Blackman-Harris of
//             width w (support [-w, w]) has standard deviation 0.277 w: the
//             Gaussian of the same spread has width 1.108 w.
//
// A zeroed KernelFilm means box, width 1, exposure scale 1: the images of
// every KernelData that predates it.
#pragma once
#include "math.h"

#define SDF_FILTER_BOX 0
#define SDF_FILTER_GAUSSIAN 1

struct KernelFilm {
  int32_t filter_type;   // SDF_FILTER_*
  float filter_width;    // pixels; <= 0 means 1
  float exposure_scale;  // radiance multiplier 2^exposure, set by the host; <= 0 means 1
  float mist_start;      // camera distance where the mist pass starts to rise from 0
  float mist_inv_depth;  // 1 / the distance over which it reaches 1
  float mist_falloff;    // exponent of the ramp: 2 quadratic, 1 linear, 0.5 inverse quadratic
  int32_t transparent;   // 1: camera rays that miss add no environment (Film > Transparent)
};

// The sub-pixel position (0.5, 0.5 = the centre) of a sample with the two
// pixel random numbers u in [0, 1)^2.
SDF_DEVICE float2 film_filter_jitter(const SDF_GLOBAL KernelFilm& f, float2 u) {
  float w = f.filter_width > 0.0f ? f.filter_width : 1.0f;
  if (f.filter_type == SDF_FILTER_GAUSSIAN) {
    // Box-Muller on the cut-off radial distribution: the radius's cdf is
    // (1 - exp(-r^2 / 2 s^2)) / (1 - exp(-R^2 / 2 s^2)); each axis of the
    // uncut distribution is N(0, s^2).
    float sigma = 0.25f * w;
    float tail = expf(-18.0f);  // exp(-R^2 / 2 s^2) at R = 6 s
    float r = sigma * sqrtf(fmaxf(0.0f, -2.0f * logf(1.0f - u.x * (1.0f - tail))));
    float phi = 2.0f * SDF_PI * u.y;
    return make_f2(0.5f + r * cosf(phi), 0.5f + r * sinf(phi));
  }
  if (w == 1.0f) return u;  // the renderer's plain jitter, bit for bit
  return make_f2(0.5f + (u.x - 0.5f) * w, 0.5f + (u.y - 0.5f) * w);
}

SDF_DEVICE float film_exposure_scale(const SDF_GLOBAL KernelFilm& f) {
  return f.exposure_scale > 0.0f ? f.exposure_scale : 1.0f;
}

// Blender's mist pass at camera distance d: 0 up to mist_start, 1 from
// mist_start + depth on, the ramp between raised to mist_falloff.
SDF_DEVICE float film_mist(const SDF_GLOBAL KernelFilm& f, float d) {
  float m = saturate((d - f.mist_start) * f.mist_inv_depth);
  if (f.mist_falloff == 2.0f) return m * m;
  if (f.mist_falloff == 1.0f) return m;
  if (f.mist_falloff == 0.5f) return sqrtf(m);
  return powf(m, f.mist_falloff);
}
