// Material texture lookups at a hit, shared by every backend: one texture
// table entry per texture (size, wrap modes, colour space, mip levels) and
// one texel pool of RGBA8 texels (r | g << 8 | b << 16 | a << 24) holding
// every level of every texture. Colour textures keep their sRGB encoding in
// the pool (a quarter of float RGBA's memory) and are decoded per texel here,
// before interpolation, so filtering happens in linear space.
//
// Filtering: trilinear between the two mip levels around the ray's
// footprint. The footprint is the ray cone's width at the hit (Ray's
// cone_width + cone_spread * t) times the triangle's texels per world unit
// (the square root of its UV area over its world area, so isotropic).
// The cone's foreshortening (1 / cos) is left out, and the width halved
// (SDF_TEX_FOOTPRINT_SCALE), on purpose: the film averages jittered samples
// over the pixel, which is already the pixel's box filter, so the texture
// filter only has to bridge the gaps between samples. A footprint on the
// small side leaves some aliasing for the samples to average; a large one
// blurs what every sample sees (measured against Cycles' unfiltered lookups
// on DamagedHelmet: the full width blurred texture edges visibly).
#pragma once
#include "math.h"
#include "primitive.h"
#include "texture_wrap.h"

#define SDF_TEX_MAX_LEVELS 16u
#define SDF_TEX_FOOTPRINT_SCALE 0.5f  // of the cone's width (see above)

// KernelTexture::flags: the colour space and the two wrap modes.
#define SDF_TEX_SRGB 1u  // rgb are sRGB-encoded (base colour, emission); alpha is always linear
#define SDF_TEX_WRAP_S_SHIFT 1u  // 2 bits each
#define SDF_TEX_WRAP_T_SHIFT 3u

struct KernelTexture {
  uint32_t width, height;  // level 0, texels; level l is max(1, width >> l) x max(1, height >> l)
  uint32_t level_count;    // 1..SDF_TEX_MAX_LEVELS
  uint32_t flags;          // SDF_TEX_SRGB | wrap_s << SDF_TEX_WRAP_S_SHIFT | wrap_t << SDF_TEX_WRAP_T_SHIFT
  uint32_t level_offset[SDF_TEX_MAX_LEVELS];  // first texel of each level in KernelData::texels
};

SDF_DEVICE uint32_t tex_level_size(uint32_t size0, uint32_t level) {
  uint32_t s = size0 >> level;
  return s > 0u ? s : 1u;
}

// A texture coordinate brought near [0, 1] in a way the wrap mode does not
// notice, so that multiplying by the size keeps the sub-texel fraction for
// large UVs (tiled meshes); non-finite coordinates read as 0.
SDF_DEVICE float tex_reduce_coord(float u, uint32_t mode) {
  if (!(fabsf(u) <= 1e30f)) return 0.0f;
  if (mode == SDF_WRAP_CLAMP) return clamp(u, -1.0f, 2.0f);
  float period = mode == SDF_WRAP_MIRROR ? 2.0f : 1.0f;
  return u - period * floorf(u / period);
}

SDF_DEVICE float4 tex_decode_texel(uint32_t t, bool srgb) {
  float r = float(t & 0xffu) * (1.0f / 255.0f), g = float((t >> 8) & 0xffu) * (1.0f / 255.0f);
  float b = float((t >> 16) & 0xffu) * (1.0f / 255.0f), a = float(t >> 24) * (1.0f / 255.0f);
  if (srgb) {
    r = srgb_to_linear(r);
    g = srgb_to_linear(g);
    b = srgb_to_linear(b);
  }
  return make_f4(r, g, b, a);
}

SDF_DEVICE float4 tex_lerp4(float4 a, float4 b, float t) {
  return make_f4(a.x + (b.x - a.x) * t, a.y + (b.y - a.y) * t, a.z + (b.z - a.z) * t, a.w + (b.w - a.w) * t);
}

// Bilinear lookup in one level (glTF UVs: v = 0 is the top row; texel
// centres at (i + 0.5) / size).
SDF_DEVICE float4 tex_sample_level(const SDF_GLOBAL KernelTexture& kt, const SDF_GLOBAL uint32_t* texels,
                                   uint32_t level, float u, float v) {
  uint32_t ws = (kt.flags >> SDF_TEX_WRAP_S_SHIFT) & 3u, wt = (kt.flags >> SDF_TEX_WRAP_T_SHIFT) & 3u;
  bool srgb = (kt.flags & SDF_TEX_SRGB) != 0u;
  int32_t w = int32_t(tex_level_size(kt.width, level)), h = int32_t(tex_level_size(kt.height, level));
  const SDF_GLOBAL uint32_t* base = texels + kt.level_offset[level];
  float x = tex_reduce_coord(u, ws) * float(w) - 0.5f, y = tex_reduce_coord(v, wt) * float(h) - 0.5f;
  float fx = floorf(x), fy = floorf(y);
  float tx = x - fx, ty = y - fy;
  int32_t x0 = wrap_texel(int32_t(fx), w, ws), x1 = wrap_texel(int32_t(fx) + 1, w, ws);
  int32_t y0 = wrap_texel(int32_t(fy), h, wt), y1 = wrap_texel(int32_t(fy) + 1, h, wt);
  float4 a = tex_decode_texel(base[uint32_t(y0 * w + x0)], srgb);
  float4 b = tex_decode_texel(base[uint32_t(y0 * w + x1)], srgb);
  float4 c = tex_decode_texel(base[uint32_t(y1 * w + x0)], srgb);
  float4 d = tex_decode_texel(base[uint32_t(y1 * w + x1)], srgb);
  return tex_lerp4(tex_lerp4(a, b, tx), tex_lerp4(c, d, tx), ty);
}

// The mip level for a footprint of `texels` level-0 texels (its width):
// log2, clamped to the levels there are.
SDF_DEVICE float tex_level_of_footprint(const SDF_GLOBAL KernelTexture& kt, float texels) {
  float top = float(kt.level_count - 1u);
  if (!(texels > 1.0f)) return 0.0f;  // magnified (or NaN): the finest level
  float l = log2f(texels);
  return l < top ? l : top;
}

// The footprint in level-0 texels of a world-space width on a triangle whose
// UV area over world area is uv_per_area (both of the base triangle).
SDF_DEVICE float tex_footprint_texels(const SDF_GLOBAL KernelTexture& kt, float world_width, float uv_per_area) {
  float texels_per_unit = sqrtf(fmaxf(uv_per_area, 0.0f) * float(kt.width) * float(kt.height));
  return SDF_TEX_FOOTPRINT_SCALE * world_width * texels_per_unit;
}

// Trilinear lookup at level `level` (fractional).
SDF_DEVICE float4 tex_sample_trilinear(const SDF_GLOBAL KernelTexture& kt, const SDF_GLOBAL uint32_t* texels,
                                       float level, float u, float v) {
  float top = float(kt.level_count - 1u);
  level = clamp(level, 0.0f, top);
  float l0 = floorf(level);
  float f = level - l0;
  uint32_t i0 = uint32_t(l0);
  float4 a = tex_sample_level(kt, texels, i0, u, v);
  if (!(f > 0.0f) || i0 + 1u >= kt.level_count) return a;
  return tex_lerp4(a, tex_sample_level(kt, texels, i0 + 1u, u, v), f);
}

// Texture `index` of the table at (u, v) for a footprint of world_width on
// a triangle with uv_per_area; (1, 1, 1, 1) for none (index < 0 or beyond
// the table), so multiplying a factor by it leaves the factor alone.
SDF_DEVICE float4 tex_lookup(const SDF_GLOBAL KernelTexture* table, uint32_t count, const SDF_GLOBAL uint32_t* texels,
                             int32_t index, float u, float v, float world_width, float uv_per_area) {
  if (index < 0 || uint32_t(index) >= count || texels == 0) return make_f4(1.0f, 1.0f, 1.0f, 1.0f);
  const SDF_GLOBAL KernelTexture& kt = table[index];
  float level = tex_level_of_footprint(kt, tex_footprint_texels(kt, world_width, uv_per_area));
  return tex_sample_trilinear(kt, texels, level, u, v);
}
