// Qualifier macros so the core headers compile unchanged as C++17, CUDA and
// Metal Shading Language, and the bit casts each spells differently.
// Algorithms never use #ifdef; only this file does.
#pragma once

#if defined(__METAL_VERSION__)
#  include <metal_stdlib>
using namespace metal;
#  define SDF_DEVICE inline
#  define SDF_GLOBAL device
#  define SDF_CONSTANT constant
#  define SDF_PRIVATE thread
#  define SDF_KERNEL_GPU 1
typedef uint uint32_t;
typedef int int32_t;
inline uint32_t float_as_uint(float f) { return as_type<uint32_t>(f); }
inline float uint_as_float(uint32_t u) { return as_type<float>(u); }
#elif defined(__CUDACC__)
#  define SDF_DEVICE __host__ __device__ inline
#  define SDF_GLOBAL
#  define SDF_CONSTANT __constant__
// Core tables are const and statically initialised, so the host shadow copy
// nvcc keeps holds the same values: reading it from host code is correct.
#  pragma nv_diag_suppress 20091
#  define SDF_PRIVATE
#  define SDF_KERNEL_GPU 1
#  define SDF_KERNEL_CUDA 1
#  include <stdint.h>
#  include <string.h>
#else
#  include <cmath>
#  include <cstdint>
#  include <string.h>
#  define SDF_DEVICE inline
#  define SDF_GLOBAL
#  define SDF_CONSTANT
#  define SDF_PRIVATE
#  define SDF_KERNEL_CPU 1
#endif

#if !defined(__METAL_VERSION__)
// Bit casts by memcpy (CUDA's __float_as_uint is device-only; these serve
// host code too).
SDF_DEVICE uint32_t float_as_uint(float f) {
  uint32_t u;
  memcpy(&u, &f, sizeof u);
  return u;
}
SDF_DEVICE float uint_as_float(uint32_t u) {
  float f;
  memcpy(&f, &u, sizeof f);
  return f;
}
#endif
