// Mip pyramids for the kernel's texel pool. Filtering happens on linear
// floats (averaging sRGB codes would darken every edge); only the stored
// texels are 8-bit.
#include "scene/texture_pool.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "core/primitive.h"  // linear_to_srgb: one definition of the transfer curve
#include "scene/gltf_loader.h"
#include "scene/texture.h"

namespace sdf {

namespace {

// Source texels [2i, 2i + 1] of a side of n (plus 2i + 2 for the last
// output texel of an odd side; the whole side of 1 for n == 1).
void source_span(int i, int n, int out_n, int& first, int& last) {
  if (n == 1) {
    first = last = 0;
    return;
  }
  first = 2 * i;
  last = (i == out_n - 1) ? n - 1 : 2 * i + 1;
}

uint32_t to_unorm8(float v) {
  if (!(v > 0.0f)) return 0u;  // negative and NaN
  if (v >= 1.0f) return 255u;
  return uint32_t(v * 255.0f + 0.5f);
}

}  // namespace

uint32_t pack_texel(float r, float g, float b, float a, bool srgb) {
  if (srgb) {
    r = linear_to_srgb(r);
    g = linear_to_srgb(g);
    b = linear_to_srgb(b);
  }
  return to_unorm8(r) | (to_unorm8(g) << 8) | (to_unorm8(b) << 16) | (to_unorm8(a) << 24);
}

std::vector<float> downsample_box(const std::vector<float>& rgba, int w, int h, int& out_w, int& out_h) {
  out_w = std::max(1, w / 2);
  out_h = std::max(1, h / 2);
  std::vector<float> out(size_t(out_w) * size_t(out_h) * 4);
  const int ow = out_w, oh = out_h;
  tbb::parallel_for(tbb::blocked_range<int>(0, oh), [&](const tbb::blocked_range<int>& rows) {
    for (int y = rows.begin(); y != rows.end(); ++y) {
      int y0, y1;
      source_span(y, h, oh, y0, y1);
      for (int x = 0; x < ow; ++x) {
        int x0, x1;
        source_span(x, w, ow, x0, x1);
        double sum[4] = {0, 0, 0, 0};
        for (int sy = y0; sy <= y1; ++sy)
          for (int sx = x0; sx <= x1; ++sx)
            for (int c = 0; c < 4; ++c) sum[c] += rgba[(size_t(sy) * size_t(w) + size_t(sx)) * 4 + size_t(c)];
        const double inv = 1.0 / double((y1 - y0 + 1) * (x1 - x0 + 1));
        for (int c = 0; c < 4; ++c) out[(size_t(y) * size_t(ow) + size_t(x)) * 4 + size_t(c)] = float(sum[c] * inv);
      }
    }
  });
  return out;
}

KernelTexture append_texture_levels(const Texture& tex, bool srgb, std::vector<uint32_t>& texels) {
  if (tex.width <= 0 || tex.height <= 0 || tex.channels <= 0 ||
      tex.pixels.size() < size_t(tex.width) * size_t(tex.height) * size_t(tex.channels))
    throw SceneError("texture " + tex.name + ": no pixels (" + std::to_string(tex.width) + "x" +
                     std::to_string(tex.height) + ", " + std::to_string(tex.channels) + " channels)");
  KernelTexture kt{};
  kt.width = uint32_t(tex.width);
  kt.height = uint32_t(tex.height);
  kt.flags = (srgb ? SDF_TEX_SRGB : 0u) | (texture_wrap_code(tex.wrap_s) << SDF_TEX_WRAP_S_SHIFT) |
             (texture_wrap_code(tex.wrap_t) << SDF_TEX_WRAP_T_SHIFT);

  // Level 0 as linear RGBA (texture_fetch's channel expansion).
  int w = tex.width, h = tex.height;
  std::vector<float> level(size_t(w) * size_t(h) * 4);
  tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& rows) {
    for (int y = rows.begin(); y != rows.end(); ++y)
      for (int x = 0; x < w; ++x) {
        const float4 c = texture_fetch(tex, x, y);
        float* d = &level[(size_t(y) * size_t(w) + size_t(x)) * 4];
        d[0] = c.x, d[1] = c.y, d[2] = c.z, d[3] = c.w;
      }
  });

  for (uint32_t l = 0; l < SDF_TEX_MAX_LEVELS; ++l) {
    const size_t count = size_t(w) * size_t(h);
    if (texels.size() + count > size_t(UINT32_MAX))
      throw SceneError("texture " + tex.name + ": the material textures exceed 2^32 texels");
    kt.level_offset[l] = uint32_t(texels.size());
    kt.level_count = l + 1;
    const size_t first = texels.size();
    texels.resize(first + count);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, count, 4096), [&](const tbb::blocked_range<size_t>& r) {
      for (size_t i = r.begin(); i != r.end(); ++i)
        texels[first + i] = pack_texel(level[4 * i], level[4 * i + 1], level[4 * i + 2], level[4 * i + 3], srgb);
    });
    if (w == 1 && h == 1) break;
    int nw, nh;
    level = downsample_box(level, w, h, nw, nh);
    w = nw;
    h = nh;
  }
  return kt;
}

}  // namespace sdf
