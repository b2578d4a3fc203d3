#include "host/frame_image.h"

#include <algorithm>
#include <limits>

namespace sdf {

Image make_frame_image(const FrameInputs& in) {
  const PixelRect& r = in.rect;
  Image img;
  img.width = r.width();
  img.height = r.height();
  img.x_offset = r.x0;
  img.y_offset = r.y0;
  img.full_width = int(in.kd->width);
  img.full_height = int(in.kd->height);
  size_t npix = size_t(img.width) * size_t(img.height);
  img.color.assign(npix * 4, 0.0f);
  img.depth.assign(npix, std::numeric_limits<float>::infinity());
  img.normal.assign(npix * 3, 0.0f);
  img.albedo.assign(npix * 3, 0.0f);
  img.prim_id.assign(npix, -1);
  img.position.assign(npix * 3, 0.0f);
  img.shading_normal.assign(npix * 3, 0.0f);
  img.emission.assign(npix * 3, 0.0f);
  img.object_index.assign(npix, 0);
  img.material_index.assign(npix, 0);
  img.mist.assign(npix, 1.0f);
  return img;
}

FrameBuffers frame_buffers_of(Image& img, const PixelRect& rect, std::vector<float>& sum,
                              std::vector<int32_t>& samples) {
  FrameBuffers fb;
  fb.width = rect.width();
  fb.height = rect.height();
  fb.x0 = rect.x0;
  fb.y0 = rect.y0;
  fb.sum = sum.data();
  fb.samples = samples.data();
  fb.depth = img.depth.data();
  fb.normal = img.normal.data();
  fb.prim_id = img.prim_id.data();
  fb.position = img.position.data();
  fb.object_index = img.object_index.data();
  fb.material_index = img.material_index.data();
  fb.albedo = img.albedo.data();
  fb.shading_normal = img.shading_normal.data();
  fb.emission = img.emission.data();
  fb.mist = img.mist.data();
  return fb;
}

void resolve_frame_color(const std::vector<float>& sum, const std::vector<int32_t>& samples,
                         bool transparent_background, Image& img) {
  int min_samples = samples.empty() ? 0 : samples[0];
  for (size_t i = 0; i < samples.size(); ++i) {
    int n = samples[i];
    min_samples = std::min(min_samples, n);
    float inv = n > 0 ? 1.0f / float(n) : 0.0f;
    for (int c = 0; c < 4; ++c) img.color[i * 4 + c] = sum[i * 4 + c] * inv;
    if (!transparent_background) img.color[i * 4 + 3] = 1.0f;
  }
  img.stats.samples_done = min_samples;
}

}  // namespace sdf
