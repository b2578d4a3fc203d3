// Image output through OpenImageIO. The sRGB transfer for PNG is applied here
// and not left to OIIO: writing float data to PNG only quantises (see the
// platform notes), which would store linear values as if they were sRGB.
#include "io/image_output.h"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "core/primitive.h"  // linear_to_srgb: the one transfer curve of the project

namespace sdf {

namespace {

std::string lower_extension(const std::string& path) {
  const size_t dot = path.find_last_of('.');
  const size_t slash = path.find_last_of("/\\");
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string ext = path.substr(dot);
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext;
}

std::string one_line(std::string s) {
  std::replace(s.begin(), s.end(), '\n', ' ');
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

[[noreturn]] void fail(const std::string& path, const std::string& why) {
  throw std::runtime_error("cannot write image " + path + ": " + why);
}

// True when a layer with `per_pixel` values is present; throws when it has a
// size that is neither empty nor complete (a bug in whoever filled it).
bool layer_present(size_t size, size_t pixels, int per_pixel, const char* name, const std::string& path) {
  if (size == 0) return false;
  if (size != pixels * size_t(per_pixel))
    fail(path, std::string(name) + " layer has " + std::to_string(size) + " values, expected " +
                   std::to_string(pixels * size_t(per_pixel)));
  return true;
}

void write_with_oiio(const std::string& path, const OIIO::ImageSpec& spec, OIIO::TypeDesc format,
                     const void* data) {
  auto out = OIIO::ImageOutput::create(path);
  if (!out) fail(path, one_line(OIIO::geterror()));
  if (!out->open(path, spec)) fail(path, one_line(out->geterror()));
  if (!out->write_image(format, data)) {
    const std::string why = one_line(out->geterror());
    out->close();
    fail(path, why);
  }
  if (!out->close()) fail(path, one_line(out->geterror()));
}

void write_exr(const Image& image, const std::string& path) {
  const size_t n = size_t(image.width) * size_t(image.height);
  const bool has_depth = layer_present(image.depth.size(), n, 1, "depth", path);
  const bool has_normal = layer_present(image.normal.size(), n, 3, "normal", path);
  const bool has_albedo = layer_present(image.albedo.size(), n, 3, "albedo", path);
  const bool has_prim = layer_present(image.prim_id.size(), n, 1, "prim_id", path);
  const bool has_position = layer_present(image.position.size(), n, 3, "position", path);
  const bool has_shading = layer_present(image.shading_normal.size(), n, 3, "shading_normal", path);
  const bool has_emission = layer_present(image.emission.size(), n, 3, "emission", path);
  const bool has_object = layer_present(image.object_index.size(), n, 1, "object_index", path);
  const bool has_material = layer_present(image.material_index.size(), n, 1, "material_index", path);
  const bool has_mist = layer_present(image.mist.size(), n, 1, "mist", path);

  std::vector<std::string> names = {"R", "G", "B", "A"};
  if (has_depth) names.push_back("Z");
  if (has_normal) names.insert(names.end(), {"N.X", "N.Y", "N.Z"});
  if (has_albedo) names.insert(names.end(), {"albedo.R", "albedo.G", "albedo.B"});
  // prim_id last among these: its UINT format is set by position below.
  if (has_position) names.insert(names.end(), {"position.X", "position.Y", "position.Z"});
  if (has_shading) names.insert(names.end(), {"shading_normal.X", "shading_normal.Y", "shading_normal.Z"});
  if (has_emission) names.insert(names.end(), {"emission.R", "emission.G", "emission.B"});
  if (has_object) names.push_back("object_index");
  if (has_material) names.push_back("material_index");
  if (has_mist) names.push_back("mist");
  const int prim_channel = has_prim ? int(names.size()) : -1;
  if (has_prim) names.push_back("prim_id");
  const int nch = int(names.size());

  OIIO::ImageSpec spec(image.width, image.height, nch, OIIO::TypeDesc::FLOAT);
  // The data window: a region render's pixels within the full display window.
  spec.x = image.x_offset;
  spec.y = image.y_offset;
  spec.full_x = 0;
  spec.full_y = 0;
  spec.full_width = image.full_width > 0 ? image.full_width : image.width;
  spec.full_height = image.full_height > 0 ? image.full_height : image.height;
  spec.channelnames = names;
  spec.alpha_channel = 3;
  spec.z_channel = has_depth ? 4 : -1;
  // Per-channel formats: floats everywhere, prim_id as UINT so ids above 2^24
  // stay exact. Every channel is 4 bytes, so one uint32 buffer holds them all.
  spec.channelformats.assign(size_t(nch), OIIO::TypeDesc::FLOAT);
  if (has_prim) spec.channelformats[size_t(prim_channel)] = OIIO::TypeDesc::UINT;
  spec.attribute("compression", "zip");

  std::vector<uint32_t> buffer(n * size_t(nch));
  for (size_t i = 0; i < n; ++i) {
    uint32_t* px = &buffer[i * size_t(nch)];
    int c = 0;
    auto put = [&](float v) { std::memcpy(&px[c++], &v, 4); };
    for (int k = 0; k < 4; ++k) put(image.color[i * 4 + size_t(k)]);
    if (has_depth) put(image.depth[i]);
    if (has_normal)
      for (int k = 0; k < 3; ++k) put(image.normal[i * 3 + size_t(k)]);
    if (has_albedo)
      for (int k = 0; k < 3; ++k) put(image.albedo[i * 3 + size_t(k)]);
    if (has_position)
      for (int k = 0; k < 3; ++k) put(image.position[i * 3 + size_t(k)]);
    if (has_shading)
      for (int k = 0; k < 3; ++k) put(image.shading_normal[i * 3 + size_t(k)]);
    if (has_emission)
      for (int k = 0; k < 3; ++k) put(image.emission[i * 3 + size_t(k)]);
    // Index passes as floats, as Blender's IndexOB / IndexMA (exact below 2^24).
    if (has_object) put(float(image.object_index[i]));
    if (has_material) put(float(image.material_index[i]));
    if (has_mist) put(image.mist[i]);
    if (has_prim) std::memcpy(&px[c++], &image.prim_id[i], 4);  // int32 bit pattern as uint32
  }
  // TypeUnknown: the buffer is in the per-channel formats of the spec.
  write_with_oiio(path, spec, OIIO::TypeDesc::UNKNOWN, buffer.data());
}

uint8_t to_byte(float v) {
  if (!(v > 0.0f)) return 0;  // also NaN
  if (v >= 1.0f) return 255;
  return uint8_t(v * 255.0f + 0.5f);
}

void write_png(const Image& image, const std::string& path) {
  const size_t n = size_t(image.width) * size_t(image.height);
  std::vector<uint8_t> bytes(n * 4);
  for (size_t i = 0; i < n * 4; ++i) {
    const float v = image.color[i];
    const bool alpha = i % 4 == 3;
    // linear_to_srgb saturates first; NaN becomes 0 through saturate too.
    bytes[i] = to_byte(alpha ? v : linear_to_srgb(std::isnan(v) ? 0.0f : v));
  }
  OIIO::ImageSpec spec(image.width, image.height, 4, OIIO::TypeDesc::UINT8);
  spec.alpha_channel = 3;
  spec.attribute("oiio:ColorSpace", "sRGB");
  // OIIO assumes associated (premultiplied) alpha and would divide colour by
  // alpha before writing PNG; our colour is already what should be stored.
  spec.attribute("oiio:UnassociatedAlpha", 1);
  write_with_oiio(path, spec, OIIO::TypeDesc::UINT8, bytes.data());
}

}  // namespace

void write_image(const Image& image, const std::string& path) {
  if (image.width <= 0 || image.height <= 0)
    fail(path, "empty image (" + std::to_string(image.width) + "x" + std::to_string(image.height) + ")");
  const size_t n = size_t(image.width) * size_t(image.height);
  if (!layer_present(image.color.size(), n, 4, "color", path)) fail(path, "no color layer");
  const std::string ext = lower_extension(path);
  if (ext == ".exr")
    write_exr(image, path);
  else if (ext == ".png")
    write_png(image, path);
  else
    fail(path, "unsupported extension '" + ext + "' (use .exr or .png)");
}

}  // namespace sdf
