// Host texture lookup and loading. Textures are stored as linear floats so a
// lookup never has to know the file's colour space.
#include "scene/texture.h"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <cmath>
#include <cstring>

#include "core/primitive.h"  // srgb_to_linear: one definition of the transfer curve
#include "scene/gltf_loader.h"

namespace sdf {

namespace {

// Positive modulo, so negative texel coordinates wrap like REPEAT.
int wrap(int i, int n) {
  int r = i % n;
  return r < 0 ? r + n : r;
}

// Converts the colour channels (not alpha) of interleaved linear-or-sRGB
// floats in place. Grey + alpha has one colour channel.
void srgb_pixels_to_linear(std::vector<float>& pixels, int channels) {
  const int colour_channels = channels >= 3 ? 3 : 1;
  for (size_t i = 0; i < pixels.size(); i += size_t(channels))
    for (int c = 0; c < colour_channels; ++c) pixels[i + size_t(c)] = srgb_to_linear(pixels[i + size_t(c)]);
}

}  // namespace

float4 texture_fetch(const Texture& tex, int x, int y) {
  if (tex.width <= 0 || tex.height <= 0 || tex.channels <= 0 ||
      tex.pixels.size() < size_t(tex.width) * size_t(tex.height) * size_t(tex.channels))
    return make_f4(1.0f, 1.0f, 1.0f, 1.0f);
  x = wrap(x, tex.width);
  y = wrap(y, tex.height);
  const float* p = &tex.pixels[(size_t(y) * size_t(tex.width) + size_t(x)) * size_t(tex.channels)];
  switch (tex.channels) {
    case 1:
      return make_f4(p[0], p[0], p[0], 1.0f);
    case 2:
      return make_f4(p[0], p[0], p[0], p[1]);
    case 3:
      return make_f4(p[0], p[1], p[2], 1.0f);
    default:
      return make_f4(p[0], p[1], p[2], p[3]);
  }
}

float4 texture_sample_bilinear(const Texture& tex, float u, float v) {
  if (tex.width <= 0 || tex.height <= 0) return texture_fetch(tex, 0, 0);
  if (!std::isfinite(u)) u = 0.0f;
  if (!std::isfinite(v)) v = 0.0f;
  // Reduce to [0, 1) first: large UVs (tiled meshes) would otherwise lose the
  // sub-texel fraction when multiplied by the resolution.
  u -= std::floor(u);
  v -= std::floor(v);
  // Texel centres sit at (i + 0.5) / n, so the continuous texel coordinate is
  // u * n - 0.5; its floor and the next texel (wrapped) are interpolated.
  const float x = u * float(tex.width) - 0.5f, y = v * float(tex.height) - 0.5f;
  const float fx0 = std::floor(x), fy0 = std::floor(y);
  const float tx = x - fx0, ty = y - fy0;
  const int x0 = int(fx0), y0 = int(fy0);
  const float4 a = texture_fetch(tex, x0, y0), b = texture_fetch(tex, x0 + 1, y0);
  const float4 c = texture_fetch(tex, x0, y0 + 1), d = texture_fetch(tex, x0 + 1, y0 + 1);
  auto lerp2 = [&](float pa, float pb, float pc, float pd) {
    return (pa * (1.0f - tx) + pb * tx) * (1.0f - ty) + (pc * (1.0f - tx) + pd * tx) * ty;
  };
  return make_f4(lerp2(a.x, b.x, c.x, d.x), lerp2(a.y, b.y, c.y, d.y), lerp2(a.z, b.z, c.z, d.z),
                 lerp2(a.w, b.w, c.w, d.w));
}

bool image_file_is_linear(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext == ".exr" || ext == ".hdr";
}

Texture load_texture_file(const std::string& path, bool srgb) {
  auto input = OIIO::ImageInput::open(path);
  if (!input) {
    std::string why = OIIO::geterror();
    std::replace(why.begin(), why.end(), '\n', ' ');
    throw SceneError("cannot open texture " + path + ": " + why);
  }
  const OIIO::ImageSpec& spec = input->spec();
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0)
    throw SceneError("texture " + path + ": empty image");
  Texture tex;
  tex.name = path;
  tex.width = spec.width;
  tex.height = spec.height;
  tex.channels = std::min(spec.nchannels, 4);  // extra channels (depth, masks) are not colour
  tex.pixels.resize(size_t(tex.width) * size_t(tex.height) * size_t(tex.channels));
  // Reading as FLOAT maps integer formats to [0, 1] without any colour
  // conversion (OIIO leaves the encoded values alone), so sRGB is undone here.
  if (!input->read_image(0, 0, 0, tex.channels, OIIO::TypeDesc::FLOAT, tex.pixels.data())) {
    std::string why = input->geterror();
    std::replace(why.begin(), why.end(), '\n', ' ');
    throw SceneError("cannot read texture " + path + ": " + why);
  }
  input->close();
  if (srgb) srgb_pixels_to_linear(tex.pixels, tex.channels);
  return tex;
}

Texture texture_from_pixels(const std::string& name, int width, int height, int channels, int bits,
                            const uint8_t* data, size_t size_bytes, bool srgb) {
  if (width <= 0 || height <= 0 || channels < 1 || channels > 4 || (bits != 8 && bits != 16))
    throw SceneError("image " + name + ": unsupported layout (" + std::to_string(width) + "x" +
                     std::to_string(height) + ", " + std::to_string(channels) + " channels, " +
                     std::to_string(bits) + " bits)");
  const size_t count = size_t(width) * size_t(height) * size_t(channels);
  const size_t bytes_per_value = size_t(bits / 8);
  if (data == nullptr || size_bytes < count * bytes_per_value)
    throw SceneError("image " + name + ": pixel data too short (" + std::to_string(size_bytes) +
                     " bytes for " + std::to_string(width) + "x" + std::to_string(height) + "x" +
                     std::to_string(channels) + ")");
  Texture tex;
  tex.name = name;
  tex.width = width;
  tex.height = height;
  tex.channels = channels;
  tex.pixels.resize(count);
  const int colour_channels = channels >= 3 ? 3 : 1;  // alpha stays linear
  if (bits == 8) {
    // Tables make the decode exact per code and cheap for big images.
    float linear[256], decoded[256];
    for (int i = 0; i < 256; ++i) {
      linear[i] = float(i) / 255.0f;
      decoded[i] = srgb ? srgb_to_linear(linear[i]) : linear[i];
    }
    for (size_t i = 0; i < count; ++i)
      tex.pixels[i] = int(i % size_t(channels)) < colour_channels ? decoded[data[i]] : linear[data[i]];
  } else {
    for (size_t i = 0; i < count; ++i) {
      uint16_t value;
      std::memcpy(&value, data + 2 * i, 2);  // the byte vector need not be 2-aligned
      tex.pixels[i] = float(value) / 65535.0f;
    }
    if (srgb) srgb_pixels_to_linear(tex.pixels, tex.channels);
  }
  return tex;
}

uint32_t texture_wrap_code(TextureWrap wrap) {
  switch (wrap) {
    case TextureWrap::ClampToEdge: return SDF_WRAP_CLAMP;
    case TextureWrap::MirroredRepeat: return SDF_WRAP_MIRROR;
    default: return SDF_WRAP_REPEAT;
  }
}

}  // namespace sdf
