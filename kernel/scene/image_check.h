// Structural checks of PNG and JPEG bytes before OpenImageIO decodes them.
// OpenImageIO 2.4's readers leak (libpng / libjpeg longjmp over its C++
// frames) or read garbage when the data is cut short or a length field lies,
// so such files never reach the decoder: the image is refused with a warning
// and the material's factors are used (fuzzer finding, tests/data/bad/fuzz_*).
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>

namespace sdf {
namespace image_check {

// "WxH is above the texture size limit (...)" when the size is over
// gltf_io::kMaxTextureSide per side or kMaxTexturePixels, else "".
std::string size_refusal(uint64_t width, uint64_t height);

// PNG (the 8-byte signature already matched): IHDR first, every chunk inside
// the data with a correct CRC, up to IEND. "" when sound, else why not.
std::string png_problem(const uint8_t* data, size_t size);

// JPEG (FF D8 already matched): every marker segment's length inside the
// data, exactly one frame header (SOF) before the first scan, its dimensions
// non-zero and within the size limit, each scan's entropy-coded data ending
// at a marker, and an EOI. "" when sound, else why not.
std::string jpeg_problem(const uint8_t* data, size_t size);

}  // namespace image_check
}  // namespace sdf
