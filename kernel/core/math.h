// Small vector math shared by every backend. On Metal the built-in vector
// types and functions are used; on CPU and CUDA they are defined here.
#pragma once
#include "compat.h"

#define SDF_PI 3.14159265358979323846f
#define SDF_INV_PI 0.31830988618379067154f
#define SDF_FLT_MAX 3.402823466e+38f
#define SDF_INF __builtin_huge_valf()

#if !defined(__METAL_VERSION__)
#  if !defined(__CUDACC__)
struct float2 {
  float x, y;
};
struct float3 {
  float x, y, z;
};
struct float4 {
  float x, y, z, w;
};
#  endif
SDF_DEVICE float2 make_f2(float x, float y) { float2 r; r.x = x; r.y = y; return r; }
SDF_DEVICE float3 make_f3(float x, float y, float z) { float3 r; r.x = x; r.y = y; r.z = z; return r; }
SDF_DEVICE float3 make_f3(float s) { return make_f3(s, s, s); }
SDF_DEVICE float4 make_f4(float x, float y, float z, float w) { float4 r; r.x = x; r.y = y; r.z = z; r.w = w; return r; }

SDF_DEVICE float3 operator+(float3 a, float3 b) { return make_f3(a.x + b.x, a.y + b.y, a.z + b.z); }
SDF_DEVICE float3 operator-(float3 a, float3 b) { return make_f3(a.x - b.x, a.y - b.y, a.z - b.z); }
SDF_DEVICE float3 operator-(float3 a) { return make_f3(-a.x, -a.y, -a.z); }
SDF_DEVICE float3 operator*(float3 a, float3 b) { return make_f3(a.x * b.x, a.y * b.y, a.z * b.z); }
SDF_DEVICE float3 operator*(float3 a, float s) { return make_f3(a.x * s, a.y * s, a.z * s); }
SDF_DEVICE float3 operator*(float s, float3 a) { return make_f3(a.x * s, a.y * s, a.z * s); }
SDF_DEVICE float3 operator/(float3 a, float s) { return a * (1.0f / s); }
SDF_DEVICE float3 operator/(float3 a, float3 b) { return make_f3(a.x / b.x, a.y / b.y, a.z / b.z); }
SDF_DEVICE SDF_PRIVATE float3& operator+=(SDF_PRIVATE float3& a, float3 b) { a = a + b; return a; }
SDF_DEVICE SDF_PRIVATE float3& operator-=(SDF_PRIVATE float3& a, float3 b) { a = a - b; return a; }
SDF_DEVICE SDF_PRIVATE float3& operator*=(SDF_PRIVATE float3& a, float3 b) { a = a * b; return a; }
SDF_DEVICE SDF_PRIVATE float3& operator*=(SDF_PRIVATE float3& a, float s) { a = a * s; return a; }
SDF_DEVICE float2 operator+(float2 a, float2 b) { return make_f2(a.x + b.x, a.y + b.y); }
SDF_DEVICE float2 operator-(float2 a, float2 b) { return make_f2(a.x - b.x, a.y - b.y); }
SDF_DEVICE float2 operator*(float2 a, float s) { return make_f2(a.x * s, a.y * s); }

SDF_DEVICE float dot(float3 a, float3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
SDF_DEVICE float3 cross(float3 a, float3 b) {
  return make_f3(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}
SDF_DEVICE float length(float3 a) { return sqrtf(dot(a, a)); }
SDF_DEVICE float3 normalize(float3 a) {
  float l = length(a);
  return l > 0.0f ? a / l : a;
}
SDF_DEVICE float3 min(float3 a, float3 b) { return make_f3(fminf(a.x, b.x), fminf(a.y, b.y), fminf(a.z, b.z)); }
SDF_DEVICE float3 max(float3 a, float3 b) { return make_f3(fmaxf(a.x, b.x), fmaxf(a.y, b.y), fmaxf(a.z, b.z)); }
SDF_DEVICE float3 abs(float3 a) { return make_f3(fabsf(a.x), fabsf(a.y), fabsf(a.z)); }
// lo and hi must not be NaN; a NaN x gives lo, as fminf(fmaxf(x, lo), hi)
// would, without GCC's libm calls for those.
SDF_DEVICE float clamp(float x, float lo, float hi) { return x > lo ? (x < hi ? x : hi) : lo; }
SDF_DEVICE float mix(float a, float b, float t) { return a + (b - a) * t; }
SDF_DEVICE float3 mix(float3 a, float3 b, float t) { return a + (b - a) * t; }
SDF_DEVICE float saturate(float x) { return clamp(x, 0.0f, 1.0f); }
#else
// Metal's vectors, operators and geometric functions (dot, cross, length,
// normalize, min, max, abs, clamp, mix, saturate) are built in. Members are
// assigned one by one: the same code whether the vector types are Apple's
// or the ext_vector_type stand-ins of tests/portability/msl.
SDF_DEVICE float2 make_f2(float x, float y) {
  float2 r;
  r.x = x;
  r.y = y;
  return r;
}
SDF_DEVICE float3 make_f3(float x, float y, float z) {
  float3 r;
  r.x = x;
  r.y = y;
  r.z = z;
  return r;
}
SDF_DEVICE float3 make_f3(float s) { return make_f3(s, s, s); }
SDF_DEVICE float4 make_f4(float x, float y, float z, float w) {
  float4 r;
  r.x = x;
  r.y = y;
  r.z = z;
  r.w = w;
  return r;
}
#endif

// For operands that are never NaN (the march's hot path): one instruction on
// every backend, where GCC keeps fminf / fmaxf as libm calls for their NaN rule.
SDF_DEVICE float min_f(float a, float b) { return a < b ? a : b; }
SDF_DEVICE float max_f(float a, float b) { return a > b ? a : b; }
SDF_DEVICE float sqr(float x) { return x * x; }
SDF_DEVICE float dot2(float3 a) { return dot(a, a); }
SDF_DEVICE float max_component(float3 a) { return fmaxf(a.x, fmaxf(a.y, a.z)); }
SDF_DEVICE float min_component(float3 a) { return fminf(a.x, fminf(a.y, a.z)); }
SDF_DEVICE float luminance(float3 c) { return 0.2126f * c.x + 0.7152f * c.y + 0.0722f * c.z; }
SDF_DEVICE float3 f3_load(const SDF_GLOBAL float* p) { return make_f3(p[0], p[1], p[2]); }

// Orthonormal basis around a unit normal (Duff et al. 2017, branchless).
SDF_DEVICE void make_basis(float3 n, SDF_PRIVATE float3& t, SDF_PRIVATE float3& b) {
  float s = n.z >= 0.0f ? 1.0f : -1.0f;
  float a = -1.0f / (s + n.z);
  float c = n.x * n.y * a;
  t = make_f3(1.0f + s * n.x * n.x * a, s * c, -s * n.x);
  b = make_f3(c, s + n.y * n.y * a, -n.y);
}

// A ray with a cone: the footprint width at distance t is cone_width +
// cone_spread * t, so the marcher's hit tolerance can follow the pixel size.
struct Ray {
  float3 origin;
  float3 dir;  // unit length
  float tmin;
  float tmax;
  float cone_width;   // footprint width at the origin (world units)
  float cone_spread;  // footprint growth per unit distance (radians)
  uint32_t skip_flags;  // prims with any of these SDF_PRIM_* flags are invisible to this ray (0: none)
};

SDF_DEVICE Ray make_ray(float3 origin, float3 dir, float tmin, float tmax) {
  Ray r;
  r.origin = origin;
  r.dir = dir;
  r.tmin = tmin;
  r.tmax = tmax;
  r.cone_width = 0.0f;
  r.cone_spread = 0.0f;
  r.skip_flags = 0u;
  return r;
}

SDF_DEVICE float3 ray_at(Ray r, float t) { return r.origin + r.dir * t; }
