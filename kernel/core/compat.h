// Qualifier macros so the core headers compile unchanged as C++17, CUDA and
// Metal Shading Language, the bit casts each spells differently, and the
// libm names mapped onto Metal's. Algorithms never use #ifdef; only this file
// (and the type definitions of math.h and lanes.h) does.
//
// Address spaces: every reference or pointer a core function takes or a core
// struct holds names one: SDF_PRIVATE (thread: locals and by-value copies),
// SDF_GLOBAL (device: the kernel contract's buffers), SDF_CONSTANT (constant:
// the core's own tables). MSL rejects a reference without one, and binding a
// device object to a thread reference; tests/portability/msl checks both.
#pragma once

#if defined(__METAL_VERSION__)
#  include <metal_stdlib>
using namespace metal;
#  define SDF_DEVICE inline
#  define SDF_DEVICE_INLINE inline __attribute__((always_inline))
#  define SDF_GLOBAL device
#  define SDF_CONSTANT constant
#  define SDF_PRIVATE thread
#  define SDF_KERNEL_GPU 1
#  define SDF_KERNEL_METAL 1
typedef uint uint32_t;
typedef int int32_t;
inline uint32_t float_as_uint(float f) { return as_type<uint32_t>(f); }
inline float uint_as_float(uint32_t u) { return as_type<float>(u); }
// libm: MSL has no C names, its overloaded metal:: functions take their place
// (with fast math off, as the Metal host compiles the kernels, they keep the
// IEEE results the bounds' proofs assume for +-, *, / and sqrt).
#  define fabsf metal::fabs
#  define fminf metal::fmin
#  define fmaxf metal::fmax
#  define sqrtf metal::sqrt
#  define sinf metal::sin
#  define cosf metal::cos
#  define tanf metal::tan
#  define acosf metal::acos
#  define atan2f metal::atan2
#  define floorf metal::floor
#  define ceilf metal::ceil
#  define expf metal::exp
#  define exp2f metal::exp2
#  define logf metal::log
#  define log2f metal::log2
#  define powf metal::pow
#elif defined(__CUDACC__)
#  define SDF_DEVICE __host__ __device__ inline
#  define SDF_DEVICE_INLINE __host__ __device__ __forceinline__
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
#  define SDF_DEVICE_INLINE inline __attribute__((always_inline))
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

// A thread-space copy of a kernel-contract struct held in device or constant
// memory (IntersectParams ip = SDF_LOAD(IntersectParams, kd.intersect)), for
// the core functions that take their parameters by SDF_PRIVATE reference. MSL
// and every other backend copy across address spaces implicitly; clang in
// C++ mode does not, so under the stand-in MSL headers of tests/portability/msl
// (which define SDF_MSL_STANDIN) the bytes are copied.
#if defined(SDF_MSL_STANDIN)
#  define SDF_LOAD(type, x) __builtin_bit_cast(type, x)
#else
#  define SDF_LOAD(type, x) (x)
#endif

// Byte offset of a member, for the layout asserts (layout.h); the builtin
// is the same in GCC, Clang, nvcc and Apple's Metal compiler.
#define SDF_OFFSETOF(type, member) __builtin_offsetof(type, member)
