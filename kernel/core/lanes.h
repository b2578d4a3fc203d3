// Four lanes of float, uint32 and int32 for loops whose iterations are
// independent (the octaves of the fractal noises, the planes of a clip):
// SIMD registers on CPU (GCC / Clang vector extensions, SSE2 at least), the
// built-in vectors on Metal, plain structs on CUDA, where a thread is scalar
// anyway. Each lane
// does exactly the float operations the scalar code would, so lane results
// are bit-identical to scalar ones.
//
// Arithmetic is by operators (lane-wise, with scalars broadcast); masks are
// lanes_i with -1 (true) or 0; the rest is the functions below, the same
// names on every backend. lanes_transpose reads four rows of four floats
// (float4s) as four columns: lane i of x, y, z, w is row i. Like compat.h,
// the only file with #ifs for them.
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
inline lanes_f lanes_swap_pairs(lanes_f a) { return a.zwxy; }
inline lanes_f lanes_swap_neighbours(lanes_f a) { return a.yxwz; }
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
SDF_LANES_OP(lanes_i, int32_t, &)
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
__host__ __device__ inline lanes_f lanes_swap_pairs(lanes_f a) { SDF_LANES_MAP(lanes_f, a.v[i ^ 2]); }
__host__ __device__ inline lanes_f lanes_swap_neighbours(lanes_f a) { SDF_LANES_MAP(lanes_f, a.v[i ^ 1]); }
#undef SDF_LANES_MAP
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
inline lanes_f lanes_swap_pairs(lanes_f a) { return __builtin_shufflevector(a, a, 2, 3, 0, 1); }
inline lanes_f lanes_swap_neighbours(lanes_f a) { return __builtin_shufflevector(a, a, 1, 0, 3, 2); }
inline void lanes_transpose(const float* r0, const float* r1, const float* r2, const float* r3, lanes_f& x,
                            lanes_f& y, lanes_f& z, lanes_f& w) {
  lanes_f a, b, c, d;
  memcpy(&a, r0, sizeof a);
  memcpy(&b, r1, sizeof b);
  memcpy(&c, r2, sizeof c);
  memcpy(&d, r3, sizeof d);
  const lanes_f ab_xy = __builtin_shufflevector(a, b, 0, 4, 1, 5),
                cd_xy = __builtin_shufflevector(c, d, 0, 4, 1, 5);
  const lanes_f ab_zw = __builtin_shufflevector(a, b, 2, 6, 3, 7),
                cd_zw = __builtin_shufflevector(c, d, 2, 6, 3, 7);
  x = __builtin_shufflevector(ab_xy, cd_xy, 0, 1, 4, 5);
  y = __builtin_shufflevector(ab_xy, cd_xy, 2, 3, 6, 7);
  z = __builtin_shufflevector(ab_zw, cd_zw, 0, 1, 4, 5);
  w = __builtin_shufflevector(ab_zw, cd_zw, 2, 3, 6, 7);
}

// Four consecutive floats (or uint32s) as lanes.
inline lanes_f lanes_load(const float* p) {
  lanes_f v;
  memcpy(&v, p, sizeof v);
  return v;
}
inline lanes_u lanes_load(const uint32_t* p) {
  lanes_u v;
  memcpy(&v, p, sizeof v);
  return v;
}
#endif

#if defined(__METAL_VERSION__) || defined(__CUDACC__)
// A GPU thread is scalar: the rows' floats one by one.
SDF_DEVICE void lanes_transpose(const SDF_GLOBAL float* r0, const SDF_GLOBAL float* r1,
                                const SDF_GLOBAL float* r2, const SDF_GLOBAL float* r3,
                                SDF_PRIVATE lanes_f& x, SDF_PRIVATE lanes_f& y, SDF_PRIVATE lanes_f& z,
                                SDF_PRIVATE lanes_f& w) {
  const SDF_GLOBAL float* rows[4] = {r0, r1, r2, r3};
  for (int i = 0; i < 4; ++i) {
    x[i] = rows[i][0];
    y[i] = rows[i][1];
    z[i] = rows[i][2];
    w[i] = rows[i][3];
  }
}

// Four consecutive floats (or uint32s) as lanes.
SDF_DEVICE lanes_f lanes_load(const SDF_GLOBAL float* p) {
  lanes_f v;
  for (int i = 0; i < 4; ++i) v[i] = p[i];
  return v;
}
SDF_DEVICE lanes_u lanes_load(const SDF_GLOBAL uint32_t* p) {
  lanes_u v;
  for (int i = 0; i < 4; ++i) v[i] = p[i];
  return v;
}
#endif

// min_f / max_f of math.h, lane-wise.
SDF_DEVICE lanes_f lanes_min(lanes_f a, lanes_f b) { return lanes_select(lanes_less(a, b), a, b); }
SDF_DEVICE lanes_f lanes_max(lanes_f a, lanes_f b) { return lanes_select(lanes_greater(a, b), a, b); }

// clamp() of math.h, lane-wise: a NaN x gives lo.
SDF_DEVICE lanes_f lanes_clamp(lanes_f x, float lo, float hi) {
  lanes_f l = lanes_splat(lo), h = lanes_splat(hi);
  return lanes_select(lanes_greater(x, l), lanes_select(lanes_less(x, h), x, h), l);
}

// |a| lane-wise, by the sign bit (fabsf's result).
SDF_DEVICE lanes_f lanes_abs(lanes_f a) { return uint_as_float(float_as_uint(a) & 0x7fffffffu); }

// The smallest and the largest of the four lanes, by min_f / max_f: in
// two shuffles instead of three dependent scalar steps (the same value
// unless a lane is NaN).
SDF_DEVICE float lanes_hmin(lanes_f a) {
  a = lanes_min(a, lanes_swap_pairs(a));
  return lanes_min(a, lanes_swap_neighbours(a))[0];
}
SDF_DEVICE float lanes_hmax(lanes_f a) {
  a = lanes_max(a, lanes_swap_pairs(a));
  return lanes_max(a, lanes_swap_neighbours(a))[0];
}

// The sum of the four lanes, (a0 + a1) + (a2 + a3) on every backend.
SDF_DEVICE float lanes_hsum(lanes_f a) {
  a = a + lanes_swap_neighbours(a);
  return (a + lanes_swap_pairs(a))[0];
}
