// The kernel's texture table and texel pool (core/texture_sample.h) built
// from host textures: each texture's mip pyramid, box-filtered in linear
// space from level 0 down to 1x1, stored as RGBA8 (sRGB-encoded for colour
// textures, so 8-bit files lose nothing and take a quarter of float RGBA).
#pragma once
#include <cstdint>
#include <vector>

#include "core/texture_sample.h"
#include "scene/scene.h"

namespace sdf {

// Level l + 1 of a linear RGBA float image of w x h (level l): each texel
// the mean of its 2 x 2 parent block (1 x 2 or 2 x 1 where a side is
// already 1; an odd side's last row or column joins the block before it,
// so every parent texel is counted). Parallel over rows.
std::vector<float> downsample_box(const std::vector<float>& rgba, int w, int h, int& out_w, int& out_h);

// Appends `tex` (linear floats, any channel count 1..4, expanded as
// texture_fetch does) with all its levels to the pool and returns its table
// entry. srgb: store the colour channels sRGB-encoded (base colour,
// emission). Throws SceneError naming the texture for an empty one or a pool
// beyond 2^32 texels.
KernelTexture append_texture_levels(const Texture& tex, bool srgb, std::vector<uint32_t>& texels);

// RGBA8 of linear RGBA (clamped to [0, 1]; colour channels sRGB-encoded when srgb).
uint32_t pack_texel(float r, float g, float b, float a, bool srgb);

}  // namespace sdf
