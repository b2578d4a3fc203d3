// Writing rendered images: EXR with every layer (linear) or 8-bit sRGB PNG.
#pragma once
#include <string>

#include "host/render.h"

namespace sdf {

// Writes `image` to `path`, the format chosen by the extension (case-insensitive):
//   .exr  one part, 32-bit float, zip: R,G,B,A (linear colour), Z (depth, +inf
//         where nothing was hit), N.X,N.Y,N.Z (normal), albedo.R,albedo.G,albedo.B
//         and prim_id as a 32-bit UINT channel holding the int32 bit pattern, so
//         "no hit" (-1) reads as 4294967295 (and as 4.29e9 when read as float).
//         then position.X/Y/Z, shading_normal.X/Y/Z, emission.R/G/B,
//         object_index and material_index (floats, as Blender's index passes)
//         and mist before prim_id. A layer that is empty in `image` is left out. The data window is
//         the image's (x_offset, y_offset, width, height) in a display window
//         of full_width x full_height (the whole image unless a region was
//         rendered).
//   .png  just the pixels held (a region's, not the full frame), 8-bit RGBA: colour through the sRGB transfer and clamped to [0, 1];
//         alpha clamped and stored straight (no transfer, no division).
// Throws std::runtime_error naming the path for another extension, layers of
// the wrong size or a failed write.
void write_image(const Image& image, const std::string& path);

}  // namespace sdf
