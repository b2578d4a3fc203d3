// How a sample becomes part of a pixel, the same on every device: the CPU
// tile loop and the GPU sample-pass kernels call accumulate_sample on a
// FrameBuffers pointing at their own memory (Image's layers on the CPU,
// device arrays on a GPU), so every backend's image follows one set of rules.
//
// Pixel i of the traced rectangle is (y - y0) * width + x - x0. The colour
// is summed in sample order (deterministic) with a count per pixel, and
// resolved by that count on the host. Sample 0 writes depth, normal, prim id,
// position and the indices (as Cycles writes those once); every sample
// blends into the averaged passes (albedo, shading normal, emission, mist)
// by a running mean. A non-finite sample never reaches a pixel: its radiance
// and alpha count as 0 (the pixel keeps its other samples), and the caller
// counts it.
#pragma once
#include "integrator.h"

struct FrameBuffers {
  int32_t width, height;  // the rectangle's size
  int32_t x0, y0;         // its origin in full-image pixels (the sampler hashes those)
  SDF_GLOBAL float* sum;        // RGBA summed over the samples, 4 per pixel
  SDF_GLOBAL int32_t* samples;  // samples finished per pixel
  SDF_GLOBAL float* depth;
  SDF_GLOBAL float* normal;  // 3 per pixel, as position, albedo, shading_normal and emission
  SDF_GLOBAL int32_t* prim_id;
  SDF_GLOBAL float* position;
  SDF_GLOBAL int32_t* object_index;
  SDF_GLOBAL int32_t* material_index;
  SDF_GLOBAL float* albedo;
  SDF_GLOBAL float* shading_normal;
  SDF_GLOBAL float* emission;
  SDF_GLOBAL float* mist;
};

SDF_DEVICE void film_store3(SDF_GLOBAL float* dst, float3 v) {
  dst[0] = v.x;
  dst[1] = v.y;
  dst[2] = v.z;
}

// The running mean of a pixel's samples: they arrive in order, so after
// sample s (weight w = 1 / (s + 1)) it is the mean of 0..s.
SDF_DEVICE float film_blend(float old, float v, float w) { return old + (v - old) * w; }
SDF_DEVICE void film_blend3(SDF_GLOBAL float* dst, float3 v, float w) {
  dst[0] = film_blend(dst[0], v.x, w);
  dst[1] = film_blend(dst[1], v.y, w);
  dst[2] = film_blend(dst[2], v.z, w);
}

// Adds sample `sample` of pixel i; false when it was non-finite (discarded).
// 32-bit indices: at most 16384 x 16384 pixels, times 4 channels, fit.
SDF_DEVICE bool accumulate_sample(const SDF_PRIVATE FrameBuffers& fb, uint32_t i, int sample,
                                  PathSample ps) {
  bool finite = is_finite3(ps.radiance) && fabsf(ps.alpha) <= SDF_FLT_MAX;
  if (!finite) {
    ps.radiance = make_f3(0.0f);
    ps.alpha = 0.0f;
  }
  SDF_GLOBAL float* sum = fb.sum + i * 4u;
  sum[0] += ps.radiance.x;
  sum[1] += ps.radiance.y;
  sum[2] += ps.radiance.z;
  sum[3] += ps.alpha;
  fb.samples[i] += 1;
  if (sample == 0) {
    fb.depth[i] = ps.depth;
    film_store3(fb.normal + i * 3u, ps.normal);
    fb.prim_id[i] = ps.prim;
    film_store3(fb.position + i * 3u, ps.position);
    fb.object_index[i] = ps.object_index;
    fb.material_index[i] = ps.material_index;
    film_store3(fb.albedo + i * 3u, ps.albedo);
    film_store3(fb.shading_normal + i * 3u, ps.shading_normal);
    film_store3(fb.emission + i * 3u, ps.emission);
    fb.mist[i] = ps.mist;
    return finite;
  }
  float w = 1.0f / float(sample + 1);
  film_blend3(fb.albedo + i * 3u, ps.albedo, w);
  film_blend3(fb.shading_normal + i * 3u, ps.shading_normal, w);
  film_blend3(fb.emission + i * 3u, ps.emission, w);
  fb.mist[i] = film_blend(fb.mist[i], ps.mist, w);
  return finite;
}
