// The pixels a render traces: the whole image, a crop window (fractions,
// pbrt's rule) or a pixel rectangle.
#pragma once
#include "host/render.h"

namespace sdf {

// pbrt's rule: x in [ceil(W * x0), ceil(W * x1)), y likewise with H, so the
// windows of a partition of [0, 1] partition the pixels. Throws
// std::invalid_argument naming the field for values outside [0, 1], NaN,
// x0 >= x1 or y0 >= y1, or a window that covers no pixel at this size.
PixelRect crop_window_pixels(const CropWindow& crop, int width, int height);

// The rectangle settings.region or settings.pixel_region selects, the whole
// image when neither is set. Throws std::invalid_argument for both set, a
// bad crop window or a pixel rectangle that is empty or leaves the image.
PixelRect render_rect(const RenderSettings& settings);

// The size-independent checks of settings.region (check_render_settings).
void check_crop_window(const CropWindow& crop);

}  // namespace sdf
