// The host's side of a frame's accumulation (core/film_accumulate.h), shared
// by every device: the Image a frame fills, and its colour resolved from the
// per-pixel sums and counts.
#pragma once
#include <cstdint>
#include <vector>

#include "core/film_accumulate.h"
#include "host/device.h"

namespace sdf {

// in.rect's Image with every layer allocated and cleared (depth +inf, prim id
// -1, mist 1, the rest 0), offsets and full size set.
Image make_frame_image(const FrameInputs& in);

// A FrameBuffers writing into img's layers and the given colour sums (4 per
// pixel) and counts, for rectangle rect.
FrameBuffers frame_buffers_of(Image& img, const PixelRect& rect, std::vector<float>& sum,
                              std::vector<int32_t>& samples);

// img.color from the sums by each pixel's own sample count (with whole passes
// the counts are equal, but a pixel is never divided by samples it did not
// get); alpha 1 unless transparent_background. stats.samples_done: the
// smallest count.
void resolve_frame_color(const std::vector<float>& sum, const std::vector<int32_t>& samples,
                         bool transparent_background, Image& img);

}  // namespace sdf
