// glTF's sampler wrap modes on integer texel indices, shared by the material
// textures (texture_sample.h) and the height maps (height_map.h).
#pragma once
#include "math.h"

#define SDF_WRAP_REPEAT 0u
#define SDF_WRAP_CLAMP 1u
#define SDF_WRAP_MIRROR 2u

// Texel index i (any integer) of an axis of n texels under a wrap mode.
SDF_DEVICE int32_t wrap_texel(int32_t i, int32_t n, uint32_t wrap) {
  if (i >= 0 && i < n) return i;  // every mode: most lookups (no division)
  if (wrap == SDF_WRAP_CLAMP) return i < 0 ? 0 : n - 1;
  if (wrap == SDF_WRAP_MIRROR) {
    int32_t period = 2 * n, m = i % period;
    if (m < 0) m += period;
    return m < n ? m : period - 1 - m;
  }
  int32_t m = i % n;
  return m < 0 ? m + n : m;
}
