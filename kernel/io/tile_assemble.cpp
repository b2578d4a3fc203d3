#include "io/tile_assemble.h"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cctype>
#include <cstring>
#include <stdexcept>

namespace sdf {
namespace {

std::string one_line(std::string s) {
  std::replace(s.begin(), s.end(), '\n', ' ');
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

[[noreturn]] void fail(const std::string& path, const std::string& why) {
  throw std::runtime_error("cannot assemble " + path + ": " + why);
}

std::string window_text(const OIIO::ImageSpec& s) {
  return std::to_string(s.full_width) + "x" + std::to_string(s.full_height) + " at (" + std::to_string(s.full_x) +
         ", " + std::to_string(s.full_y) + ")";
}

std::string channels_text(const OIIO::ImageSpec& s) {
  std::string t;
  for (int c = 0; c < s.nchannels; ++c) {
    if (c) t += ",";
    t += s.channelnames[size_t(c)] + ":" + s.channelformat(c).c_str();
  }
  return t;
}

struct Tile {
  OIIO::ImageSpec spec;
  std::vector<unsigned char> pixels;  // native per-channel formats, data window rows
};

Tile read_tile(const std::string& path) {
  auto in = OIIO::ImageInput::open(path);
  if (!in) fail(path, one_line(OIIO::geterror()));
  Tile t;
  t.spec = in->spec();
  if (t.spec.depth > 1) fail(path, "volume images are not tiles");
  t.pixels.resize(size_t(t.spec.image_bytes(true)));
  // TypeUnknown: each channel in its own format, so bits survive unchanged.
  if (!in->read_image(0, 0, 0, t.spec.nchannels, OIIO::TypeDesc::UNKNOWN, t.pixels.data()))
    fail(path, one_line(in->geterror()));
  in->close();
  return t;
}

}  // namespace

void assemble_tiles(const std::vector<std::string>& tiles, const std::string& out_path) {
  if (tiles.empty()) throw std::invalid_argument("assemble: no tiles given");
  std::string ext = out_path.size() >= 4 ? out_path.substr(out_path.size() - 4) : "";
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  if (ext != ".exr") throw std::invalid_argument("--out: '" + out_path + "' must end in .exr (tiles hold float layers)");
  Tile first = read_tile(tiles[0]);
  const OIIO::ImageSpec ref = first.spec;  // a copy: `first` is moved from below
  OIIO::ImageSpec full = ref;
  full.x = ref.full_x;
  full.y = ref.full_y;
  full.width = ref.full_width;
  full.height = ref.full_height;
  const size_t px_bytes = size_t(ref.pixel_bytes(true));
  std::vector<unsigned char> canvas(size_t(full.width) * size_t(full.height) * px_bytes, 0);

  for (size_t k = 0; k < tiles.size(); ++k) {
    Tile t = k == 0 ? std::move(first) : read_tile(tiles[k]);
    const OIIO::ImageSpec& s = t.spec;
    if (s.full_x != ref.full_x || s.full_y != ref.full_y || s.full_width != ref.full_width ||
        s.full_height != ref.full_height)
      fail(tiles[k], "display window " + window_text(s) + " differs from " + tiles[0] + "'s " + window_text(ref));
    if (channels_text(s) != channels_text(ref))
      fail(tiles[k], "channels " + channels_text(s) + " differ from " + tiles[0] + "'s " + channels_text(ref));
    if (s.x < ref.full_x || s.y < ref.full_y || s.x + s.width > ref.full_x + ref.full_width ||
        s.y + s.height > ref.full_y + ref.full_height)
      fail(tiles[k], "data window leaves the display window " + window_text(ref));
    const size_t row = size_t(s.width) * px_bytes;
    for (int y = 0; y < s.height; ++y) {
      size_t dst = (size_t(s.y - full.y + y) * size_t(full.width) + size_t(s.x - full.x)) * px_bytes;
      std::memcpy(&canvas[dst], &t.pixels[size_t(y) * row], row);
    }
  }

  auto out = OIIO::ImageOutput::create(out_path);
  if (!out) throw std::runtime_error("cannot write image " + out_path + ": " + one_line(OIIO::geterror()));
  if (!out->open(out_path, full) || !out->write_image(OIIO::TypeDesc::UNKNOWN, canvas.data())) {
    std::string why = one_line(out->geterror());
    out->close();
    throw std::runtime_error("cannot write image " + out_path + ": " + why);
  }
  if (!out->close()) throw std::runtime_error("cannot write image " + out_path + ": " + one_line(out->geterror()));
}

}  // namespace sdf
