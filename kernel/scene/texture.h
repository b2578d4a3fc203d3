// Texture lookup and texture construction for the host side (packing reads
// material textures once per triangle, so a plain bilinear lookup suffices:
// no mipmaps, no filtering footprint).
#pragma once
#include <cstdint>
#include <string>

#include "core/texture_wrap.h"
#include "scene/scene.h"

namespace sdf {

// Texel (x, y) as RGBA, row 0 at the top. Coordinates wrap (REPEAT).
// Channel expansion: 1 = grey -> (g, g, g, 1); 2 = grey + alpha -> (g, g, g, a);
// 3 = RGB -> (r, g, b, 1); 4 = RGBA. An empty texture reads as (1, 1, 1, 1), so
// multiplying a material factor by it leaves the factor unchanged.
float4 texture_fetch(const Texture& tex, int x, int y);

// Bilinear lookup with glTF UV conventions: v = 0 is the top row, pixel centres
// at ((i + 0.5) / width, (j + 0.5) / height), REPEAT wrap in both directions.
// Non-finite coordinates read as (0, 0).
float4 texture_sample_bilinear(const Texture& tex, float u, float v);

// The kernel's SDF_WRAP_* code of a wrap mode.
uint32_t texture_wrap_code(TextureWrap wrap);

// Reads an image file through OpenImageIO into linear floats. srgb: the file
// holds sRGB-encoded colour (glTF base colour and emissive textures); the
// colour channels (not alpha) are converted to linear. Throws SceneError
// naming the file.
Texture load_texture_file(const std::string& path, bool srgb);

// Whether an image file holds linear values by its format: EXR and HDR
// (Radiance) do, every other format is read as sRGB-encoded. The rule for
// environment maps, which come in either.
bool image_file_is_linear(const std::string& path);

// Builds a texture from 8-bit (bits = 8) or 16-bit (bits = 16, native-endian
// uint16) interleaved pixels, top row first, as tinygltf delivers decoded
// images. srgb as for load_texture_file. Throws SceneError on inconsistent
// sizes.
Texture texture_from_pixels(const std::string& name, int width, int height, int channels, int bits,
                            const uint8_t* data, size_t size_bytes, bool srgb);

}  // namespace sdf
