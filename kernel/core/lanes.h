// Four lanes of float, uint32 and int32 for loops whose iterations are
// independent (the octaves of the fractal noises): SIMD registers on CPU
// (GCC / Clang vector extensions, SSE2 at least), the built-in vectors on
// Metal, plain structs on CUDA, where a thread is scalar anyway. Each lane
// does exactly the float operations the scalar code would, so lane results
// are bit-identical to scalar ones.
//
// Arithmetic is by operators (lane-wise, with scalars broadcast); masks are
// lanes_i with -1 (true) or 0; the rest is the functions below, the same
// names on every backend. Like compat.h, the only file with #ifs for them.
#pragma once
#include "compat.h"

#if defined(__METAL_VERSION__)
typedef float4 lanes_f;
typedef uint4 lanes_u;
typedef int4 lanes_i;
inline lanes_f lanes_splat(float x) { return float4(x); }
inline lanes_u lanes_splat(uint32_t x) { return uint4(x); }
inline lanes_i lanes_greater(lanes_f a, lanes_f b) { return select(int4(0), int4(-1), a > b); }
inline lanes_i lanes_less(lanes_f a, lanes_f b) { return select(int4(0), int4(-1), a < b); }
inline lanes_f lanes_select(lanes_i m, lanes_f a, lanes_f b) { return select(b, a, m != 0); }
inline lanes_i lanes_trunc(lanes_f a) { return int4(a); }
inline lanes_f lanes_float(lanes_i a) { return float4(a); }
inline lanes_u lanes_uint(lanes_i a) { return as_type<uint4>(a); }
inline lanes_u float_as_uint(lanes_f a) { return as_type<uint4>(a); }
inline lanes_f uint_as_float(lanes_u a) { return as_type<float4>(a); }
#elif defined(__CUDACC__)
#  define SDF_LANES_STRUCT(T, S)                                      \
    struct T {                                                        \
      S v[4];                                                         \
      __host__ __device__ S& operator[](int i) { return v[i]; }       \
      __host__ __device__ S operator[](int i) const { return v[i]; } \
    };
#  define SDF_LANES_OP(T, S, op)                                                   \
    __host__ __device__ inline T operator op(T a, T b) {                         \
      T r;                                                                         \
      for (int i = 0; i < 4; ++i) r.v[i] = a.v[i] op b.v[i];                       \
      return r;                                                                    \
    }                                                                              \
    __host__ __device__ inline T operator op(T a, S s) {                         \
      T r;                                                                         \
      for (int i = 0; i < 4; ++i) r.v[i] = a.v[i] op s;                            \
      return r;                                                                    \
    }                                                                              \
    __host__ __device__ inline T operator op(S s, T a) {                         \
      T r;                                                                         \
      for (int i = 0; i < 4; ++i) r.v[i] = s op a.v[i];                            \
      return r;                                                                    \
    }                                                                              \
    __host__ __device__ inline T& operator op##=(T& a, T b) { return a = a op b; } \
    __host__ __device__ inline T& operator op##=(T& a, S s) { return a = a op s; }
SDF_LANES_STRUCT(lanes_f, float)
SDF_LANES_STRUCT(lanes_u, uint32_t)
SDF_LANES_STRUCT(lanes_i, int32_t)
SDF_LANES_OP(lanes_f, float, +)
SDF_LANES_OP(lanes_f, float, -)
SDF_LANES_OP(lanes_f, float, *)
SDF_LANES_OP(lanes_f, float, /)
SDF_LANES_OP(lanes_u, uint32_t, +)
SDF_LANES_OP(lanes_u, uint32_t, *)
SDF_LANES_OP(lanes_u, uint32_t, ^)
SDF_LANES_OP(lanes_u, uint32_t, &)
SDF_LANES_OP(lanes_u, uint32_t, >>)
SDF_LANES_OP(lanes_u, uint32_t, <<)
SDF_LANES_OP(lanes_i, int32_t, +)
SDF_LANES_OP(lanes_i, int32_t, |)
#  undef SDF_LANES_OP
#  undef SDF_LANES_STRUCT
// One lane-wise function body for the helpers below.
#  define SDF_LANES_MAP(R, expr) \
    R r;                         \
    for (int i = 0; i < 4; ++i) r.v[i] = (expr);  \
    return r
__host__ __device__ inline lanes_f operator-(lanes_f a) { SDF_LANES_MAP(lanes_f, -a.v[i]); }
__host__ __device__ inline lanes_f lanes_splat(float x) { SDF_LANES_MAP(lanes_f, x); }
__host__ __device__ inline lanes_u lanes_splat(uint32_t x) { SDF_LANES_MAP(lanes_u, x); }
__host__ __device__ inline lanes_i lanes_greater(lanes_f a, lanes_f b) { SDF_LANES_MAP(lanes_i, a.v[i] > b.v[i] ? -1 : 0); }
__host__ __device__ inline lanes_i lanes_less(lanes_f a, lanes_f b) { SDF_LANES_MAP(lanes_i, a.v[i] < b.v[i] ? -1 : 0); }
__host__ __device__ inline lanes_f lanes_select(lanes_i m, lanes_f a, lanes_f b) {
  SDF_LANES_MAP(lanes_f, m.v[i] ? a.v[i] : b.v[i]);
}
__host__ __device__ inline lanes_i lanes_trunc(lanes_f a) { SDF_LANES_MAP(lanes_i, int32_t(a.v[i])); }
__host__ __device__ inline lanes_f lanes_float(lanes_i a) { SDF_LANES_MAP(lanes_f, float(a.v[i])); }
__host__ __device__ inline lanes_u lanes_uint(lanes_i a) { SDF_LANES_MAP(lanes_u, uint32_t(a.v[i])); }
__host__ __device__ inline lanes_u float_as_uint(lanes_f a) { SDF_LANES_MAP(lanes_u, float_as_uint(a.v[i])); }
__host__ __device__ inline lanes_f uint_as_float(lanes_u a) { SDF_LANES_MAP(lanes_f, uint_as_float(a.v[i])); }
#  undef SDF_LANES_MAP
#else
typedef float lanes_f __attribute__((vector_size(16)));
typedef uint32_t lanes_u __attribute__((vector_size(16)));
typedef int32_t lanes_i __attribute__((vector_size(16)));
inline lanes_f lanes_splat(float x) { return lanes_f{x, x, x, x}; }
inline lanes_u lanes_splat(uint32_t x) { return lanes_u{x, x, x, x}; }
inline lanes_i lanes_greater(lanes_f a, lanes_f b) { return a > b; }
inline lanes_i lanes_less(lanes_f a, lanes_f b) { return a < b; }
inline lanes_f lanes_select(lanes_i m, lanes_f a, lanes_f b) { return m ? a : b; }
inline lanes_i lanes_trunc(lanes_f a) { return __builtin_convertvector(a, lanes_i); }
inline lanes_f lanes_float(lanes_i a) { return __builtin_convertvector(a, lanes_f); }
inline lanes_u lanes_uint(lanes_i a) { return lanes_u(a); }
inline lanes_u float_as_uint(lanes_f a) { return lanes_u(a); }
inline lanes_f uint_as_float(lanes_u a) { return lanes_f(a); }
#endif

// min_f / max_f of math.h, lane-wise.
SDF_DEVICE lanes_f lanes_min(lanes_f a, lanes_f b) { return lanes_select(lanes_less(a, b), a, b); }
SDF_DEVICE lanes_f lanes_max(lanes_f a, lanes_f b) { return lanes_select(lanes_greater(a, b), a, b); }

// clamp() of math.h, lane-wise: a NaN x gives lo.
SDF_DEVICE lanes_f lanes_clamp(lanes_f x, float lo, float hi) {
  lanes_f l = lanes_splat(lo), h = lanes_splat(hi);
  return lanes_select(lanes_greater(x, l), lanes_select(lanes_less(x, h), x, h), l);
}
