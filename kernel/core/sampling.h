// Random numbers and the warps that turn them into directions and points.
//
// The generator is counter based: every number is a hash of (pixel, sample,
// seed, dimension), with no state carried between pixels. An image is then
// bit-identical whatever the thread count, tile order or backend, and any
// sample of any pixel can be recomputed on its own (useful for debugging and
// for progressive rendering that resumes at sample N).
//
// All warps work in a local frame with +z as the pole; to_world() puts the
// result around a unit normal. Each warp's pdf is documented beside it.
#pragma once
#include "math.h"

// --- counter-based generator ------------------------------------------------

// PCG4D (Jarzynski & Olano, "Hash Functions for GPU Rendering", JCGT 2020): a
// 4D -> 4D hash with two rounds of cross-lane multiply-add plus a xorshift.
// It passes their statistical tests as a 4D input hash, where chaining 1D
// hashes or adding a dimension to a key shows lattice correlations. Plain
// 32-bit integer arithmetic (wrapping multiplies) is the same on CPU, CUDA
// and Metal, which is what makes results identical across backends.
SDF_DEVICE void pcg4d(SDF_PRIVATE uint32_t& x, SDF_PRIVATE uint32_t& y, SDF_PRIVATE uint32_t& z,
                      SDF_PRIVATE uint32_t& w) {
  x = x * 1664525u + 1013904223u;
  y = y * 1664525u + 1013904223u;
  z = z * 1664525u + 1013904223u;
  w = w * 1664525u + 1013904223u;
  x += y * w;
  y += z * x;
  z += x * y;
  w += y * z;
  x ^= x >> 16u;
  y ^= y >> 16u;
  z ^= z >> 16u;
  w ^= w >> 16u;
  x += y * w;
  y += z * x;
  z += x * y;
  w += y * z;
}

// The identity of one random stream plus a cursor. `dim` advances by one per
// number drawn; the integrator seeks to fixed offsets per bounce so a path's
// numbers do not depend on how many an earlier branch happened to consume.
struct RngState {
  uint32_t pixel;   // y * width + x
  uint32_t sample;  // sample index within the pixel
  uint32_t seed;    // user seed: different seeds give independent images
  uint32_t dim;     // next dimension to draw
};

SDF_DEVICE RngState rng_init(uint32_t pixel, uint32_t sample, uint32_t seed) {
  RngState s;
  s.pixel = pixel;
  s.sample = sample;
  s.seed = seed;
  s.dim = 0u;
  return s;
}

SDF_DEVICE void rng_seek(SDF_PRIVATE RngState& s, uint32_t dim) { s.dim = dim; }

// The raw 32-bit value of dimension `dim` of this stream (does not advance).
SDF_DEVICE uint32_t rng_hash(RngState s, uint32_t dim) {
  uint32_t x = s.pixel, y = s.sample, z = s.seed, w = dim;
  pcg4d(x, y, z, w);
  return x;  // after the second round x depends on all four inputs
}

SDF_DEVICE uint32_t rng_next_u32(SDF_PRIVATE RngState& s) {
  uint32_t v = rng_hash(s, s.dim);
  s.dim += 1u;
  return v;
}

// Uniform in [0, 1): the top 24 bits scaled by 2^-24, so 1.0f is never
// produced (rounding a 32-bit value into a float could give exactly 1).
SDF_DEVICE float u32_to_unit_float(uint32_t v) { return float(v >> 8u) * (1.0f / 16777216.0f); }

SDF_DEVICE float rng_next_float(SDF_PRIVATE RngState& s) { return u32_to_unit_float(rng_next_u32(s)); }

SDF_DEVICE float2 rng_next_float2(SDF_PRIVATE RngState& s) {
  float a = rng_next_float(s);
  float b = rng_next_float(s);
  return make_f2(a, b);
}

// --- frames -------------------------------------------------------------------

// Local (+z = n) to world, with the same basis make_basis() gives everywhere,
// so a direction and its pdf agree between sampling and evaluation.
SDF_DEVICE float3 to_world(float3 local, float3 n) {
  float3 t, b;
  make_basis(n, t, b);
  return t * local.x + b * local.y + n * local.z;
}
SDF_DEVICE float3 to_local(float3 world, float3 n) {
  float3 t, b;
  make_basis(n, t, b);
  return make_f3(dot(world, t), dot(world, b), dot(world, n));
}

// --- warps --------------------------------------------------------------------

// Concentric square-to-disk map (Shirley & Chiu 1997): area preserving and
// far less distorting than (sqrt(u), 2 pi v), so strata stay compact.
SDF_DEVICE float2 sample_concentric_disk(float2 u) {
  float a = 2.0f * u.x - 1.0f, b = 2.0f * u.y - 1.0f;
  if (a == 0.0f && b == 0.0f) return make_f2(0.0f, 0.0f);
  float r, phi;
  if (fabsf(a) > fabsf(b)) {
    r = a;
    phi = (SDF_PI * 0.25f) * (b / a);
  } else {
    r = b;
    phi = (SDF_PI * 0.5f) - (SDF_PI * 0.25f) * (a / b);
  }
  return make_f2(r * cosf(phi), r * sinf(phi));
}

// Cosine-weighted hemisphere around +z (Malley's method). pdf = cos(theta) / pi.
SDF_DEVICE float3 sample_cosine_hemisphere(float2 u) {
  float2 d = sample_concentric_disk(u);
  float z = sqrtf(fmaxf(0.0f, 1.0f - d.x * d.x - d.y * d.y));
  return make_f3(d.x, d.y, z);
}
SDF_DEVICE float cosine_hemisphere_pdf(float cos_theta) {
  return cos_theta > 0.0f ? cos_theta * SDF_INV_PI : 0.0f;
}

// Uniform over the unit sphere. pdf = 1 / (4 pi).
SDF_DEVICE float3 sample_uniform_sphere(float2 u) {
  float z = 1.0f - 2.0f * u.x;
  float r = sqrtf(fmaxf(0.0f, 1.0f - z * z));
  float phi = 2.0f * SDF_PI * u.y;
  return make_f3(r * cosf(phi), r * sinf(phi), z);
}
SDF_DEVICE float uniform_sphere_pdf() { return 0.25f * SDF_INV_PI; }

// Uniform over the cone of directions within acos(cos_max) of +z.
// pdf = 1 / (2 pi (1 - cos_max)). The 1 - cos_max of a narrow cone (the sun:
// 0.27 degrees gives 1.1e-5) cancels badly in float, so callers pass it
// precomputed; z is then formed from it rather than from cos_max.
SDF_DEVICE float3 sample_uniform_cone(float2 u, float one_minus_cos_max) {
  float one_minus_z = u.x * one_minus_cos_max;  // 1 - z is uniform in [0, 1 - cos_max]
  float z = 1.0f - one_minus_z;
  float r = sqrtf(fmaxf(0.0f, one_minus_z * (2.0f - one_minus_z)));  // sin from 1 - cos, no cancellation
  float phi = 2.0f * SDF_PI * u.y;
  return make_f3(r * cosf(phi), r * sinf(phi), z);
}
SDF_DEVICE float uniform_cone_pdf(float one_minus_cos_max) {
  return one_minus_cos_max > 0.0f ? 1.0f / (2.0f * SDF_PI * one_minus_cos_max) : 0.0f;
}

// 1 - cos(theta) without cancellation for small angles: 2 sin^2(theta / 2).
SDF_DEVICE float one_minus_cos(float theta) {
  float s = sinf(0.5f * theta);
  return 2.0f * s * s;
}

// Uniform point on a triangle as barycentrics (b0, b1); b2 = 1 - b0 - b1.
// pdf = 1 / area. The square-root fold (Turk 1990) is exact and branch free.
SDF_DEVICE float2 sample_uniform_triangle(float2 u) {
  float su = sqrtf(u.x);
  return make_f2(1.0f - su, u.y * su);
}

// --- multiple importance sampling ---------------------------------------------

// Power heuristic with beta = 2 (Veach 1997): weight of the strategy with pdf
// `a` against one with pdf `b`, both in the same measure and already scaled
// by their selection probabilities. Written as 1 / (1 + (b/a)^2) so huge
// pdfs (near-specular GGX reaches 1e6) never overflow to inf / inf.
SDF_DEVICE float power_heuristic(float a, float b) {
  if (!(a > 0.0f)) return 0.0f;
  if (!(b > 0.0f)) return 1.0f;
  float r = b / a;
  if (!(r < 1e18f)) return 0.0f;  // b dominates beyond float's reach (also catches inf)
  return 1.0f / (1.0f + r * r);
}

// --- discrete distributions ---------------------------------------------------

// Index i with cdf[i] <= u < cdf[i + 1] in a normalised CDF of n + 1 entries
// (cdf[0] = 0, cdf[n] = 1), by binary search. Zero-probability entries
// (cdf[i] == cdf[i + 1]) are never returned for u in [0, 1). `remapped` is u
// rescaled into [0, 1) within the chosen bin, so one number can pick a bin
// and a position inside it.
SDF_DEVICE uint32_t sample_cdf(const SDF_GLOBAL float* cdf, uint32_t n, float u,
                               SDF_PRIVATE float& remapped) {
  uint32_t lo = 0u, hi = n;  // invariant: cdf[lo] <= u < cdf[hi] (cdf[n] treated as > u)
  while (hi - lo > 1u) {
    uint32_t mid = (lo + hi) >> 1u;
    if (cdf[mid] <= u) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  float c0 = cdf[lo], c1 = cdf[lo + 1u];
  float width = c1 - c0;
  remapped = width > 0.0f ? clamp((u - c0) / width, 0.0f, 0.99999994f) : 0.5f;
  return lo;
}
