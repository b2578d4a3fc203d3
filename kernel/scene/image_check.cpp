// PNG and JPEG structure checks (see image_check.h).
#include "scene/image_check.h"

#include <cstring>

#include "scene/gltf_loader_io.h"

namespace sdf {
namespace image_check {
namespace {

uint32_t be32(const uint8_t* p) {
  return uint32_t(p[0]) << 24 | uint32_t(p[1]) << 16 | uint32_t(p[2]) << 8 | uint32_t(p[3]);
}
uint32_t be16(const uint8_t* p) { return uint32_t(p[0]) << 8 | uint32_t(p[1]); }

uint32_t crc32(const uint8_t* p, size_t n) {
  static const struct Table {
    uint32_t v[256];
    Table() {
      for (uint32_t i = 0; i < 256; ++i) {
        uint32_t c = i;
        for (int k = 0; k < 8; ++k) c = c & 1 ? 0xEDB88320u ^ (c >> 1) : c >> 1;
        v[i] = c;
      }
    }
  } table;
  uint32_t c = 0xFFFFFFFFu;
  for (size_t i = 0; i < n; ++i) c = table.v[(c ^ p[i]) & 0xFF] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

std::string hex(uint8_t code) {
  static const char digits[] = "0123456789ABCDEF";
  return std::string("FF") + digits[code >> 4] + digits[code & 15];
}

std::string bad_jpeg(const std::string& why) { return "malformed JPEG (" + why + ")"; }

// DQT: (precision/id, 64 or 128 bytes of table) repeated, filling the segment.
bool dqt_sound(const uint8_t* p, size_t n) {
  if (n == 0) return false;
  for (size_t at = 0; at < n;) {
    const size_t table = (p[at] >> 4) ? 128 : 64;
    if ((p[at] >> 4) > 1 || (p[at] & 15) > 3 || table > n - at - 1) return false;
    at += 1 + table;
  }
  return true;
}

// DHT: (class/id, 16 code counts, that many symbols) repeated, filling the
// segment; at most 256 symbols a table.
bool dht_sound(const uint8_t* p, size_t n) {
  if (n == 0) return false;
  for (size_t at = 0; at < n;) {
    if ((p[at] >> 4) > 1 || (p[at] & 15) > 3 || n - at < 17) return false;
    size_t symbols = 0;
    for (int i = 1; i <= 16; ++i) symbols += p[at + i];
    if (symbols > 256 || symbols > n - at - 17) return false;
    at += 17 + symbols;
  }
  return true;
}

// Baseline, extended and progressive Huffman, and their arithmetic-coded
// forms: what libjpeg-turbo 2.1 decodes. Lossless and hierarchical frames
// (SOF3, 5-7, 11, 13-15) make it fail mid-decode.
bool is_frame(uint8_t c) { return (c >= 0xC0 && c <= 0xCF) && c != 0xC4 && c != 0xC8 && c != 0xCC; }
bool decodable_frame(uint8_t c) { return c == 0xC0 || c == 0xC1 || c == 0xC2 || c == 0xC9 || c == 0xCA; }

}  // namespace

std::string size_refusal(uint64_t width, uint64_t height) {
  if (width <= uint64_t(gltf_io::kMaxTextureSide) && height <= uint64_t(gltf_io::kMaxTextureSide) &&
      width * height <= gltf_io::kMaxTexturePixels)
    return "";
  return std::to_string(width) + "x" + std::to_string(height) + " is above the texture size limit (" +
         std::to_string(gltf_io::kMaxTextureSide) + " per side, " + std::to_string(gltf_io::kMaxTexturePixels) +
         " pixels)";
}

std::string png_problem(const uint8_t* d, size_t n) {
  const std::string bad = "malformed PNG (truncated chunk or bad CRC)";
  size_t at = 8;
  bool first = true;
  while (at + 12 <= n) {
    const uint32_t len = be32(d + at);
    if (len > 0x7FFFFFFFu || len > n - at - 12) return bad;
    if (first && std::memcmp(d + at + 4, "IHDR", 4) != 0) return bad;
    first = false;
    if (crc32(d + at + 4, size_t(len) + 4) != be32(d + at + 8 + len)) return bad;
    if (std::memcmp(d + at + 4, "IEND", 4) == 0) return "";
    at += 12 + size_t(len);
  }
  return bad;
}

std::string jpeg_problem(const uint8_t* d, size_t n) {
  if (n < 4 || d[0] != 0xFF || d[1] != 0xD8) return bad_jpeg("no SOI marker");
  const std::string no_eoi = bad_jpeg("truncated: no EOI marker before the end of the data");
  bool frame = false, scanned = false;
  size_t at = 2;
  for (;;) {
    if (at >= n) return no_eoi;
    if (d[at] != 0xFF) return bad_jpeg("no marker at byte " + std::to_string(at));
    while (at < n && d[at] == 0xFF) ++at;  // fill bytes
    if (at >= n) return no_eoi;
    const uint8_t code = d[at++];
    const std::string name = "segment " + hex(code);
    if (code == 0xD9) return scanned ? "" : bad_jpeg("EOI before any scan");
    if (code == 0x00 || code == 0xD8) return bad_jpeg("unexpected marker " + hex(code));
    if ((code >= 0xD0 && code <= 0xD7) || code == 0x01) continue;  // standalone markers
    if (n - at < 2) return bad_jpeg(name + ": length past the end of the data");
    const size_t len = be16(d + at);
    if (len < 2) return bad_jpeg(name + ": length " + std::to_string(len) + " is below 2");
    if (len > n - at)
      return bad_jpeg(name + " (" + std::to_string(len) + " bytes) runs past the end of the data");
    const uint8_t* p = d + at + 2;
    const size_t plen = len - 2;
    at += len;
    if (code == 0xDB && !dqt_sound(p, plen)) return bad_jpeg("malformed quantization table");
    if (code == 0xC4 && !dht_sound(p, plen)) return bad_jpeg("malformed Huffman table");
    if (is_frame(code)) {
      if (frame) return bad_jpeg("more than one frame header");
      if (!decodable_frame(code)) return bad_jpeg("unsupported coding process " + hex(code));
      if (plen < 6 || p[0] != 8) return bad_jpeg("frame header: not 8-bit samples");
      const uint32_t height = be16(p + 1), width = be16(p + 3), comps = p[5];
      if (comps == 0 || comps > 4 || plen != 6 + 3 * size_t(comps))
        return bad_jpeg("frame header: " + std::to_string(comps) + " components in " + std::to_string(plen) +
                        " bytes");
      if (width == 0 || height == 0)
        return bad_jpeg("frame size " + std::to_string(width) + "x" + std::to_string(height));
      if (std::string why = size_refusal(width, height); !why.empty()) return why;
      frame = true;
    }
    if (code != 0xDA) continue;
    if (!frame) return bad_jpeg("scan before the frame header");
    if (plen < 1 || p[0] == 0 || p[0] > 4 || plen != 4 + 2 * size_t(p[0])) return bad_jpeg("scan header");
    // Entropy-coded data up to the next marker: FF 00 is a stuffed byte,
    // FF D0..D7 a restart marker, FF FF a fill byte before a marker.
    for (;;) {
      const void* ff = at < n ? std::memchr(d + at, 0xFF, n - at) : nullptr;
      if (!ff) return no_eoi;
      at = size_t(static_cast<const uint8_t*>(ff) - d);
      if (at + 1 >= n) return no_eoi;
      const uint8_t c = d[at + 1];
      if (c == 0x00 || (c >= 0xD0 && c <= 0xD7)) {
        at += 2;
      } else if (c == 0xFF) {
        at += 1;
      } else {
        break;
      }
    }
    scanned = true;
  }
}

}  // namespace image_check
}  // namespace sdf
