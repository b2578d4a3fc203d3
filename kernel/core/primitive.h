// The packed primitive: one per triangle, the same 64-byte layout on every
// backend. Material attributes were fetched from the textures at the
// triangle's centroid UV when the scene was packed.
#pragma once
#include "math.h"

// Flags in PackedPrimitive::flags.
#define SDF_PRIM_HAS_NORMALS 1u  // n0..n2 hold vertex normals (smooth shading)
#define SDF_PRIM_DISPLACED 2u    // marched with the displacement; else a plain triangle
// Ray visibility (zero: visible to every ray, the default). A tracer skips a
// prim whose flags share a bit with the ray's Ray::skip_flags.
#define SDF_PRIM_HIDDEN_CAMERA 4u  // camera rays pass through it
#define SDF_PRIM_NO_SHADOW 8u      // shadow rays pass through it (it casts no shadow)
#define SDF_PRIM_HOLDOUT 16u       // camera rays that hit it see nothing: radiance 0, alpha 0

// Aligned to a cache line, so that reading one prim touches one line (an
// array from malloc starts 16 bytes into one: every prim straddled two).
struct alignas(64) PackedPrimitive {
  float v0[3], v1[3], v2[3];  // world-space vertex positions
  uint32_t n0, n1, n2;        // octahedral unit vertex normals, 2 x 16 bit
  uint32_t base_color;        // linear RGB, 3 x 8 bit sRGB-encoded, + 8 bit spare
  uint32_t rough_metal;       // roughness (16 bit unorm) | metallic (16 bit unorm) << 16
  uint32_t emission;          // linear RGB radiance as RGB9E5 (shared exponent)
  uint32_t flags;             // SDF_PRIM_* bits | object index << 8
};

// 64 bytes in every language: asserted with the contract's other layouts in layout.h.

// --- encodings -------------------------------------------------------------

SDF_DEVICE float unorm16_to_float(uint32_t v) { return float(v & 0xffffu) * (1.0f / 65535.0f); }
SDF_DEVICE uint32_t float_to_unorm16(float f) { return uint32_t(saturate(f) * 65535.0f + 0.5f); }

SDF_DEVICE float srgb_to_linear(float c) {
  return c <= 0.04045f ? c * (1.0f / 12.92f) : powf((c + 0.055f) * (1.0f / 1.055f), 2.4f);
}
SDF_DEVICE float linear_to_srgb(float c) {
  c = saturate(c);
  return c <= 0.0031308f ? c * 12.92f : 1.055f * powf(c, 1.0f / 2.4f) - 0.055f;
}

SDF_DEVICE uint32_t encode_color_srgb8(float3 linear) {
  uint32_t r = uint32_t(linear_to_srgb(linear.x) * 255.0f + 0.5f);
  uint32_t g = uint32_t(linear_to_srgb(linear.y) * 255.0f + 0.5f);
  uint32_t b = uint32_t(linear_to_srgb(linear.z) * 255.0f + 0.5f);
  return r | (g << 8) | (b << 16);
}
SDF_DEVICE float3 decode_color_srgb8(uint32_t v) {
  return make_f3(srgb_to_linear(float(v & 0xffu) / 255.0f), srgb_to_linear(float((v >> 8) & 0xffu) / 255.0f),
                 srgb_to_linear(float((v >> 16) & 0xffu) / 255.0f));
}

// Octahedral normal encoding (Cigolle et al. 2014), 16 bits per coordinate.
SDF_DEVICE float sign_not_zero(float v) { return v >= 0.0f ? 1.0f : -1.0f; }
SDF_DEVICE uint32_t encode_octahedral(float3 n) {
  float s = fabsf(n.x) + fabsf(n.y) + fabsf(n.z);
  float u = n.x / s, v = n.y / s;
  if (n.z < 0.0f) {
    float pu = (1.0f - fabsf(v)) * sign_not_zero(u);
    float pv = (1.0f - fabsf(u)) * sign_not_zero(v);
    u = pu;
    v = pv;
  }
  return float_to_unorm16(u * 0.5f + 0.5f) | (float_to_unorm16(v * 0.5f + 0.5f) << 16);
}
SDF_DEVICE float3 decode_octahedral(uint32_t e) {
  float u = unorm16_to_float(e) * 2.0f - 1.0f;
  float v = unorm16_to_float(e >> 16) * 2.0f - 1.0f;
  float3 n = make_f3(u, v, 1.0f - fabsf(u) - fabsf(v));
  if (n.z < 0.0f) {
    float nx = (1.0f - fabsf(n.y)) * sign_not_zero(n.x);
    float ny = (1.0f - fabsf(n.x)) * sign_not_zero(n.y);
    n.x = nx;
    n.y = ny;
  }
  return normalize(n);
}

// RGB9E5 shared-exponent HDR colour (as in OpenGL's EXT_texture_shared_exponent).
SDF_DEVICE uint32_t encode_rgb9e5(float3 c) {
  const float max_value = 65408.0f;  // (511/512) * 2^(31-15)
  float r = clamp(c.x, 0.0f, max_value), g = clamp(c.y, 0.0f, max_value), b = clamp(c.z, 0.0f, max_value);
  float m = fmaxf(r, fmaxf(g, b));
  if (m < 1e-9f) return 0u;
  int e = int(floorf(log2f(m))) + 1;  // m < 2^e
  if (e < -15) e = -15;
  float scale = exp2f(float(9 - e));
  int mm = int(floorf(m * scale + 0.5f));
  if (mm > 511) {
    e += 1;
    scale *= 0.5f;
  }
  uint32_t ri = uint32_t(floorf(r * scale + 0.5f)), gi = uint32_t(floorf(g * scale + 0.5f)),
           bi = uint32_t(floorf(b * scale + 0.5f));
  ri = ri > 511u ? 511u : ri;
  gi = gi > 511u ? 511u : gi;
  bi = bi > 511u ? 511u : bi;
  return ri | (gi << 9) | (bi << 18) | (uint32_t(e + 15) << 27);
}
SDF_DEVICE float3 decode_rgb9e5(uint32_t v) {
  int e = int(v >> 27) - 15;
  float scale = exp2f(float(e - 9));
  return make_f3(float(v & 511u) * scale, float((v >> 9) & 511u) * scale, float((v >> 18) & 511u) * scale);
}

// --- accessors ---------------------------------------------------------------

SDF_DEVICE float3 prim_v0(const SDF_GLOBAL PackedPrimitive& p) { return make_f3(p.v0[0], p.v0[1], p.v0[2]); }
SDF_DEVICE float3 prim_v1(const SDF_GLOBAL PackedPrimitive& p) { return make_f3(p.v1[0], p.v1[1], p.v1[2]); }
SDF_DEVICE float3 prim_v2(const SDF_GLOBAL PackedPrimitive& p) { return make_f3(p.v2[0], p.v2[1], p.v2[2]); }
// Vertex k in 0..2.
SDF_DEVICE float3 prim_vertex(const SDF_GLOBAL PackedPrimitive& p, uint32_t k) {
  return k == 0u ? prim_v0(p) : (k == 1u ? prim_v1(p) : prim_v2(p));
}
SDF_DEVICE float prim_roughness(const SDF_GLOBAL PackedPrimitive& p) { return unorm16_to_float(p.rough_metal); }
SDF_DEVICE float prim_metallic(const SDF_GLOBAL PackedPrimitive& p) { return unorm16_to_float(p.rough_metal >> 16); }
SDF_DEVICE float3 prim_base_color(const SDF_GLOBAL PackedPrimitive& p) { return decode_color_srgb8(p.base_color); }
SDF_DEVICE float3 prim_emission(const SDF_GLOBAL PackedPrimitive& p) { return decode_rgb9e5(p.emission); }
SDF_DEVICE bool prim_displaced(const SDF_GLOBAL PackedPrimitive& p) { return (p.flags & SDF_PRIM_DISPLACED) != 0u; }
SDF_DEVICE bool prim_has_normals(const SDF_GLOBAL PackedPrimitive& p) { return (p.flags & SDF_PRIM_HAS_NORMALS) != 0u; }
SDF_DEVICE uint32_t prim_object(const SDF_GLOBAL PackedPrimitive& p) { return p.flags >> 8; }
SDF_DEVICE float3 prim_face_normal(const SDF_GLOBAL PackedPrimitive& p) {
  return normalize(cross(prim_v1(p) - prim_v0(p), prim_v2(p) - prim_v0(p)));
}
