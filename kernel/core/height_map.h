// Height maps for surface-space displacement: one channel of floats per map
// in a shared texel pool, bilinear with glTF's wrap modes, and a min-max
// pyramid that bounds the height over any texel rectangle with at most a
// few reads (the idea behind RMIP: flat regions of a map are cleared by one
// coarse block instead of texel by texel).
//
// Conventions (glTF / OIIO): row 0 is the top of the image, v = 0 the top;
// texel (i, j) has its centre at ((i + 0.5) / width, (j + 0.5) / height).
// Continuous texel coordinates x = u width - 0.5, y = v height - 0.5 put
// texel centres on integers, so the bilinear cell (i, j) = (floor x, floor y)
// blends texels i, i + 1 and j, j + 1.
//
// The pyramid: level 0 is the map itself (min = max = the texel); block (i, j)
// of level l > 0 holds the min and max of blocks 2i .. 2i + 1, 2j .. 2j + 1 of
// level l - 1 (those that exist), so it covers texels [i 2^l, (i + 1) 2^l).
// Levels l > 0 are stored one after another, 2 floats (min, max) per block,
// level l from KernelHeightMap::level_offset[l - 1] on (in floats, in the
// min-max pool), with ceil(width / 2^l) x ceil(height / 2^l) blocks in rows
// of level_width(l). Together at most 2/3 of the map's own floats x 2.
#pragma once
#include "math.h"
#include "texture_wrap.h"

// Pyramid levels above the map: enough for 65536 texels a side.
#define SDF_HEIGHT_MAX_LEVELS 16

struct KernelHeightMap {
  uint32_t texels;  // offset of texel (0, 0) in the texel pool
  int32_t width, height;
  uint32_t levels;  // pyramid levels above the map (0 for a 1 x 1 map)
  uint32_t wrap_s, wrap_t;  // SDF_WRAP_*
  float midlevel, scale;    // displacement d = (height - midlevel) * scale
  uint32_t level_offset[SDF_HEIGHT_MAX_LEVELS];  // level l + 1's first block in the min-max pool
};

// Continuous texel coordinates of texture coordinates uv (the header's
// convention: texel centres on integers).
SDF_DEVICE float2 map_texel_coords(const SDF_GLOBAL KernelHeightMap& map, float2 uv) {
  return make_f2(uv.x * float(map.width) - 0.5f, uv.y * float(map.height) - 0.5f);
}

// Blocks per row of pyramid level l (level 0: the texels).
SDF_DEVICE uint32_t level_width(const SDF_GLOBAL KernelHeightMap& map, uint32_t level) {
  return (uint32_t(map.width) + (1u << level) - 1u) >> level;
}

SDF_DEVICE float height_texel(const SDF_GLOBAL float* texels, const SDF_GLOBAL KernelHeightMap& map, int32_t i,
                              int32_t j) {
  int32_t x = wrap_texel(i, map.width, map.wrap_s), y = wrap_texel(j, map.height, map.wrap_t);
  return texels[map.texels + uint32_t(y) * uint32_t(map.width) + uint32_t(x)];
}

// The four texels of bilinear cell (i, j): h00 = (i, j), h10 = (i + 1, j),
// h01 = (i, j + 1), h11 = (i + 1, j + 1).
struct HeightCell {
  float h00, h10, h01, h11;
};

SDF_DEVICE HeightCell height_cell(const SDF_GLOBAL float* texels, const SDF_GLOBAL KernelHeightMap& map, int32_t i,
                                  int32_t j) {
  HeightCell c;
  if (i >= 0 && j >= 0 && i + 1 < map.width && j + 1 < map.height) {  // most cells: no wrapping
    uint32_t at = map.texels + uint32_t(j) * uint32_t(map.width) + uint32_t(i);
    c.h00 = texels[at];
    c.h10 = texels[at + 1u];
    c.h01 = texels[at + uint32_t(map.width)];
    c.h11 = texels[at + uint32_t(map.width) + 1u];
    return c;
  }
  c.h00 = height_texel(texels, map, i, j);
  c.h10 = height_texel(texels, map, i + 1, j);
  c.h01 = height_texel(texels, map, i, j + 1);
  c.h11 = height_texel(texels, map, i + 1, j + 1);
  return c;
}

// The bilinear height at fractions (fx, fy) of a cell, and its derivatives
// along x and y (per texel).
SDF_DEVICE float cell_height(HeightCell c, float fx, float fy, SDF_PRIVATE float& dx, SDF_PRIVATE float& dy) {
  float cross_term = c.h00 - c.h10 - c.h01 + c.h11;
  dx = (c.h10 - c.h00) + cross_term * fy;
  dy = (c.h01 - c.h00) + cross_term * fx;
  return c.h00 + (c.h10 - c.h00) * fx + (c.h01 - c.h00) * fy + cross_term * fx * fy;
}

// Height and its derivatives in continuous texel coordinates (x, y).
SDF_DEVICE float height_at(const SDF_GLOBAL float* texels, const SDF_GLOBAL KernelHeightMap& map, float x, float y,
                           SDF_PRIVATE float& dx, SDF_PRIVATE float& dy) {
  float fi = floorf(x), fj = floorf(y);
  HeightCell c = height_cell(texels, map, int32_t(fi), int32_t(fj));
  return cell_height(c, x - fi, y - fj, dx, dy);
}

// --- bounds over texel ranges --------------------------------------------------

// An integer texel range [a, b] of one axis, unwrapped, as at most two
// ranges inside [0, n): a range shorter than n crosses at most one tile
// border (under mirroring every other tile runs backwards). Longer ones
// cover the axis. Returns the number of ranges (1 or 2) in lo / hi.
SDF_DEVICE int wrapped_ranges(int32_t a, int32_t b, int32_t n, uint32_t wrap, SDF_PRIVATE int32_t* lo,
                              SDF_PRIVATE int32_t* hi) {
  if (a >= 0 && b < n) {  // inside the map: most queries
    lo[0] = a;
    hi[0] = b;
    return 1;
  }
  if (wrap == SDF_WRAP_CLAMP) {
    lo[0] = wrap_texel(a, n, wrap);
    hi[0] = wrap_texel(b, n, wrap);
    return 1;
  }
  if (b - a + 1 >= n) {
    lo[0] = 0;
    hi[0] = n - 1;
    return 1;
  }
  // Tile of a: floor(a / n); the range splits where the next tile starts.
  int32_t tile = a >= 0 ? a / n : -((-a + n - 1) / n);
  int32_t split = (tile + 1) * n;  // first index of the next tile
  int count = 0;
  for (int part = 0; part < 2; ++part) {
    int32_t s = part == 0 ? a : split, e = part == 0 ? (b < split ? b : split - 1) : b;
    if (s > e) continue;
    int32_t ws = wrap_texel(s, n, wrap), we = wrap_texel(e, n, wrap);
    lo[count] = ws < we ? ws : we;
    hi[count] = ws < we ? we : ws;
    ++count;
  }
  return count;
}

// Min and max over texels [x0, x1] x [y0, y1] inside the map: the coarsest
// level where each axis spans at most `blocks` blocks, and those blocks,
// which cover the range (and a little more: a bound, not the exact
// extremes). With 2 a side the bound can reach 4x past the range (a block
// edge falls anywhere): the search's steps take that (more saved them no
// steps in the bench); the build, once per triangle, reads more.
SDF_DEVICE void height_range_inside(const SDF_GLOBAL float* texels, const SDF_GLOBAL float* minmax,
                                    const SDF_GLOBAL KernelHeightMap& map, int32_t x0, int32_t x1, int32_t y0,
                                    int32_t y1, int32_t blocks, SDF_PRIVATE float& lo, SDF_PRIVATE float& hi) {
  uint32_t level = 0u;
  while (level < map.levels &&
         ((x1 >> level) - (x0 >> level) >= blocks || (y1 >> level) - (y0 >> level) >= blocks))
    ++level;
  if (level == 0u) {
    for (int32_t j = y0; j <= y1; ++j)
      for (int32_t i = x0; i <= x1; ++i) {
        float h = texels[map.texels + uint32_t(j) * uint32_t(map.width) + uint32_t(i)];
        lo = min_f(lo, h);
        hi = max_f(hi, h);
      }
    return;
  }
  uint32_t offset = map.level_offset[level - 1u], lw = level_width(map, level);
  for (int32_t j = y0 >> level; j <= (y1 >> level); ++j)
    for (int32_t i = x0 >> level; i <= (x1 >> level); ++i) {
      uint32_t at = offset + 2u * (uint32_t(j) * lw + uint32_t(i));
      lo = min_f(lo, minmax[at]);
      hi = max_f(hi, minmax[at + 1u]);
    }
}

// Min and max of the bilinear height over the continuous texel rectangle
// [x0, x1] x [y0, y1] (any values; wrapped): every point there blends texels
// floor(x0) .. floor(x1) + 1 and likewise in y. blocks: the most pyramid
// blocks read per axis (height_range_inside; at least 2).
SDF_DEVICE void height_range(const SDF_GLOBAL float* texels, const SDF_GLOBAL float* minmax,
                             const SDF_GLOBAL KernelHeightMap& map, float x0, float x1, float y0, float y1,
                             int32_t blocks, SDF_PRIVATE float& lo, SDF_PRIVATE float& hi) {
  // Far outside the map (or non-finite): every texel.
  const float limit = 1e8f;
  if (!(fabsf(x0) < limit && fabsf(x1) < limit && fabsf(y0) < limit && fabsf(y1) < limit)) {
    x0 = y0 = 0.0f;
    x1 = float(map.width) * 2.0f;
    y1 = float(map.height) * 2.0f;
  }
  int32_t xlo[2], xhi[2], ylo[2], yhi[2];
  int nx = wrapped_ranges(int32_t(floorf(x0)), int32_t(floorf(x1)) + 1, map.width, map.wrap_s, xlo, xhi);
  int ny = wrapped_ranges(int32_t(floorf(y0)), int32_t(floorf(y1)) + 1, map.height, map.wrap_t, ylo, yhi);
  lo = SDF_FLT_MAX;
  hi = -SDF_FLT_MAX;
  for (int b = 0; b < ny; ++b)
    for (int a = 0; a < nx; ++a) height_range_inside(texels, minmax, map, xlo[a], xhi[a], ylo[b], yhi[b], blocks, lo, hi);
}

// The displacement of a height and of a height range: (h - midlevel) scale.
SDF_DEVICE float height_displacement(const SDF_GLOBAL KernelHeightMap& map, float h) {
  return (h - map.midlevel) * map.scale;
}
SDF_DEVICE void displacement_range(const SDF_GLOBAL KernelHeightMap& map, float h_lo, float h_hi,
                                   SDF_PRIVATE float& d_lo, SDF_PRIVATE float& d_hi) {
  float a = height_displacement(map, h_lo), b = height_displacement(map, h_hi);
  d_lo = min_f(a, b);
  d_hi = max_f(a, b);
}
