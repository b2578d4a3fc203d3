// Bytes and files for the glTF loader (see gltf_loader_io.h). Nothing here
// expands a path or hands one to a shell: tinygltf's default callbacks are
// replaced by ones that only read plain relative files inside the asset's
// folder.
#include "scene/gltf_loader_io.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cctype>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "scene/image_check.h"

namespace sdf {
namespace gltf_io {

namespace fs = std::filesystem;

std::string one_line(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '\n' || c == '\r')
      out += "; ";
    else
      out += (c >= 0x20 && c < 0x7f) ? c : '?';
  }
  while (out.size() >= 2 && out.compare(out.size() - 2, 2, "; ") == 0) out.resize(out.size() - 2);
  return out.size() > 400 ? out.substr(0, 400) + "..." : out;
}

namespace {

uint32_t le32(const uint8_t* p) {
  return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
}

// The uri relative to the base folder, or "" when `path` is not under it
// (tinygltf also tries "./<uri>": that lookup is always refused).
bool relative_to(const std::string& path, const std::string& base, std::string* rel) {
  if (base.empty() || path.size() <= base.size() + 1 || path.compare(0, base.size(), base) != 0 ||
      path[base.size()] != '/')
    return false;
  *rel = path.substr(base.size() + 1);
  return true;
}

void refuse(ExternalAccess* a, const std::string& uri, const std::string& why) {
  const std::string line = "'" + one_line(uri) + "' refused: " + why;
  if (std::find(a->refusals.begin(), a->refusals.end(), line) == a->refusals.end()) a->refusals.push_back(line);
}

// Lexical and file-system checks together; records a refusal and returns
// false when `path` may not be read.
bool allowed(const std::string& path, ExternalAccess* a) {
  if (a->base_dir.empty()) {
    refuse(a, path, "external files cannot be read for a scene loaded from memory");
    return false;
  }
  std::string rel;
  if (!relative_to(path, a->base_dir, &rel)) return false;  // tinygltf's "./" fallback
  if (const std::string why = uri_refusal(rel); !why.empty()) {
    refuse(a, rel, why);
    return false;
  }
  std::error_code ec;
  const fs::path base = fs::canonical(a->base_dir, ec);
  if (ec) {
    refuse(a, rel, "the asset's folder cannot be resolved");
    return false;
  }
  const fs::path target = fs::weakly_canonical(base / rel, ec);
  const std::string b = base.string(), t = target.string();
  if (ec || t.size() <= b.size() || t.compare(0, b.size(), b) != 0 || (b != "/" && t[b.size()] != '/')) {
    refuse(a, rel, "it leaves the asset's folder (symbolic link)");
    return false;
  }
  if (!fs::exists(target, ec)) {
    refuse(a, rel, "no such file");
    return false;
  }
  if (!fs::is_regular_file(target, ec)) {
    refuse(a, rel, "not a regular file");
    return false;
  }
  return true;
}

bool cb_file_exists(const std::string& path, void* user) {
  return allowed(path, static_cast<ExternalAccess*>(user));
}

std::string cb_expand(const std::string& path, void*) { return path; }  // never expanded

bool cb_read(std::vector<unsigned char>* out, std::string* err, const std::string& path, void* user) {
  if (!allowed(path, static_cast<ExternalAccess*>(user))) {
    if (err) *err += "refused";
    return false;
  }
  std::ifstream f(path, std::ios::binary | std::ios::ate);
  if (!f) {
    if (err) *err += "cannot open";
    return false;
  }
  const std::streamoff n = f.tellg();
  if (n < 0 || uint64_t(n) > kMaxFileBytes) {
    if (err) *err += "larger than " + std::to_string(kMaxFileBytes) + " bytes";
    return false;
  }
  out->resize(size_t(n));
  f.seekg(0);
  if (n > 0 && !f.read(reinterpret_cast<char*>(out->data()), n)) {
    if (err) *err += "read error";
    return false;
  }
  return true;
}

bool cb_write(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
  if (err) *err += "writing is disabled";
  return false;
}

}  // namespace

std::string check_glb_layout(const uint8_t* data, size_t size, size_t* glb_length) {
  if (size < 12) return "truncated GLB header (" + std::to_string(size) + " bytes)";
  const uint32_t version = le32(data + 4), length = le32(data + 8);
  if (version != 2) return "GLB container version " + std::to_string(version) + ", expected 2";
  if (length > size)
    return "truncated: the GLB header declares " + std::to_string(length) + " bytes, the file has " +
           std::to_string(size);
  if (length < 20) return "GLB length " + std::to_string(length) + " leaves no room for the JSON chunk";
  const uint64_t json_length = le32(data + 12), json_type = le32(data + 16);
  if (json_type != 0x4E4F534Au) return "the first GLB chunk is not JSON";
  if (json_length == 0) return "the GLB JSON chunk is empty";
  const uint64_t json_end = 20 + json_length;
  if (json_end > length)
    return "the GLB JSON chunk (" + std::to_string(json_length) + " bytes) runs past the end of the file";
  if (json_end < length) {
    if (json_end + 8 > length) return "truncated GLB chunk header after the JSON chunk";
    const uint64_t bin_length = le32(data + json_end), bin_type = le32(data + json_end + 4);
    if (bin_type != 0x004E4942u) return "the second GLB chunk is not BIN";
    if (json_end + 8 + bin_length > length)
      return "the GLB BIN chunk (" + std::to_string(bin_length) + " bytes) runs past the end of the file";
    if (bin_length < 4 || bin_length % 4 != 0)
      return "the GLB BIN chunk length " + std::to_string(bin_length) + " is not a positive multiple of 4";
  }
  *glb_length = length;
  return "";
}

std::string uri_refusal(const std::string& uri) {
  if (uri.empty()) return "empty path";
  for (unsigned char c : uri)
    if (c < 0x20 || c == 0x7f) return "contains control characters";
  if (uri[0] == '/' || uri[0] == '\\') return "absolute path";
  if (uri[0] == '~') return "home-directory expansion is not supported";
  // A scheme ("http:", "file:") or a drive letter ("C:").
  const size_t colon = uri.find(':');
  if (colon != std::string::npos) {
    bool scheme = colon > 0 && std::isalpha(static_cast<unsigned char>(uri[0]));
    for (size_t i = 1; i < colon && scheme; ++i)
      scheme = std::isalnum(static_cast<unsigned char>(uri[i])) || uri[i] == '+' || uri[i] == '-' || uri[i] == '.';
    if (scheme) return colon == 1 ? "absolute path (drive letter)" : "URLs are not supported";
  }
  if (uri.find_first_of("$`;|&<>*?\\\"'{}") != std::string::npos)
    return "looks like shell syntax (contains one of $`;|&<>*?\\\"'{})";
  size_t start = 0;
  while (start <= uri.size()) {
    const size_t end = std::min(uri.find('/', start), uri.size());
    if (uri.compare(start, end - start, "..") == 0) return "'..' leaves the asset's folder";
    start = end + 1;
  }
  return "";
}

tinygltf::FsCallbacks fs_callbacks(ExternalAccess* access) {
  tinygltf::FsCallbacks cb;
  cb.FileExists = &cb_file_exists;
  cb.ExpandFilePath = &cb_expand;
  cb.ReadWholeFile = &cb_read;
  cb.WriteWholeFile = &cb_write;
  cb.user_data = access;
  return cb;
}

namespace {

bool decode_image(tinygltf::Image* image, int image_idx, const unsigned char* bytes, size_t size,
                  ExternalAccess* access) {
  const std::string label = "image " + std::to_string(image_idx) +
                            (image->name.empty() ? std::string() : " (" + one_line(image->name) + ")");
  auto refuse_image = [&](const std::string& why) {
    access->image_warnings.push_back(label + ": " + why + "; the material's factors are used instead");
    return true;  // not a load failure: the texture is skipped
  };
  if (bytes == nullptr || size == 0) return refuse_image("no image data");
  static const unsigned char png[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  const char* fake_name = nullptr;  // OIIO picks the reader by extension
  std::string problem;
  if (size >= 8 && std::memcmp(bytes, png, 8) == 0) {
    problem = image_check::png_problem(bytes, size);
    fake_name = "image.png";
  } else if (size >= 3 && bytes[0] == 0xff && bytes[1] == 0xd8 && bytes[2] == 0xff) {
    problem = image_check::jpeg_problem(bytes, size);
    fake_name = "image.jpg";
  } else {
    return refuse_image("not a PNG or JPEG image");
  }
  // Checked before OpenImageIO sees the bytes (image_check.h says why).
  if (!problem.empty()) return refuse_image(problem);
  OIIO::Filesystem::IOMemReader proxy(bytes, size);
  auto input = OIIO::ImageInput::open(fake_name, nullptr, &proxy);
  if (!input) {
    (void)OIIO::geterror();
    return refuse_image("cannot be decoded");
  }
  const OIIO::ImageSpec& spec = input->spec();
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0 || spec.depth > 1)
    return refuse_image("empty or volumetric image");
  if (std::string why = image_check::size_refusal(uint64_t(spec.width), uint64_t(spec.height)); !why.empty())
    return refuse_image(why);
  const int channels = std::min(spec.nchannels, 4);
  const bool wide = spec.format.size() > 1;
  std::vector<unsigned char> pixels(size_t(spec.width) * size_t(spec.height) * size_t(channels) * (wide ? 2 : 1));
  if (!input->read_image(0, 0, 0, channels, wide ? OIIO::TypeDesc::UINT16 : OIIO::TypeDesc::UINT8, pixels.data())) {
    (void)input->geterror();
    return refuse_image("cannot be decoded");
  }
  image->width = spec.width;
  image->height = spec.height;
  image->component = channels;
  image->bits = wide ? 16 : 8;
  image->pixel_type = wide ? TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT : TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE;
  image->image.swap(pixels);
  return true;
}

}  // namespace

bool load_image(tinygltf::Image* image, const int image_idx, std::string*, std::string*, int, int,
                const unsigned char* bytes, int size, void* user) {
  // tinygltf 2.7 hands a bufferView image over without checking the view
  // against its buffer (fuzzer finding, tests/data/bad/fuzz_jpeg_*): those are
  // decoded after parsing, by decode_view_images.
  if (image->bufferView >= 0) return true;
  return decode_image(image, image_idx, bytes, size > 0 ? size_t(size) : 0, static_cast<ExternalAccess*>(user));
}

void decode_view_images(tinygltf::Model& model, ExternalAccess* access) {
  for (size_t i = 0; i < model.images.size(); ++i) {
    tinygltf::Image& image = model.images[i];
    if (image.bufferView < 0) continue;
    // tinygltf has checked that the view and its buffer exist.
    const tinygltf::BufferView& view = model.bufferViews[size_t(image.bufferView)];
    const std::vector<unsigned char>& data = model.buffers[size_t(view.buffer)].data;
    if (view.byteOffset > data.size() || view.byteLength > data.size() - view.byteOffset) {
      access->image_warnings.push_back("image " + std::to_string(i) + ": bufferView " +
                                       std::to_string(image.bufferView) + " runs past the end of buffer " +
                                       std::to_string(view.buffer) + "; the material's factors are used instead");
      continue;
    }
    decode_image(&image, int(i), data.data() + view.byteOffset, view.byteLength, access);
  }
}

}  // namespace gltf_io
}  // namespace sdf
