#include "host/render_region.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace sdf {
namespace {

std::string crop_text(const CropWindow& c) {
  std::ostringstream s;
  s << "(" << c.x0 << ", " << c.x1 << ", " << c.y0 << ", " << c.y1 << ")";
  return s.str();
}

std::string rect_text(const PixelRect& r) {
  std::ostringstream s;
  s << "(" << r.x0 << ", " << r.y0 << ", " << r.x1 << ", " << r.y1 << ")";
  return s.str();
}

}  // namespace

void check_crop_window(const CropWindow& c) {
  const double v[4] = {c.x0, c.x1, c.y0, c.y1};
  const char* names[4] = {"x0", "x1", "y0", "y1"};
  for (int i = 0; i < 4; ++i)
    if (!(v[i] >= 0.0 && v[i] <= 1.0)) {
      std::ostringstream m;
      m << "region " << crop_text(c) << ": " << names[i] << " = " << v[i]
        << " is out of range [0, 1] (region is (x0, x1, y0, y1))";
      throw std::invalid_argument(m.str());
    }
  if (!(c.x0 < c.x1)) throw std::invalid_argument("region " + crop_text(c) + ": x0 must be less than x1");
  if (!(c.y0 < c.y1)) throw std::invalid_argument("region " + crop_text(c) + ": y0 must be less than y1");
}

PixelRect crop_window_pixels(const CropWindow& c, int width, int height) {
  check_crop_window(c);
  PixelRect r;
  r.x0 = int(std::ceil(double(width) * c.x0));
  r.x1 = int(std::ceil(double(width) * c.x1));
  r.y0 = int(std::ceil(double(height) * c.y0));
  r.y1 = int(std::ceil(double(height) * c.y1));
  if (r.x0 >= r.x1 || r.y0 >= r.y1)
    throw std::invalid_argument("region " + crop_text(c) + " covers no pixel of a " + std::to_string(width) +
                                "x" + std::to_string(height) + " image (pixels x from ceil(W*x0) to " +
                                "ceil(W*x1)-1, y likewise)");
  return r;
}

PixelRect render_rect(const RenderSettings& s) {
  if (s.region && s.pixel_region)
    throw std::invalid_argument("region and pixel_region are both set: give one");
  if (s.region) return crop_window_pixels(*s.region, s.width, s.height);
  if (s.pixel_region) {
    const PixelRect& r = *s.pixel_region;
    if (!(0 <= r.x0 && r.x0 < r.x1 && r.x1 <= s.width && 0 <= r.y0 && r.y0 < r.y1 && r.y1 <= s.height))
      throw std::invalid_argument("pixel_region " + rect_text(r) + " must satisfy 0 <= x0 < x1 <= width (" +
                                  std::to_string(s.width) + ") and 0 <= y0 < y1 <= height (" +
                                  std::to_string(s.height) + ") (region is (x0, y0, x1, y1), ends exclusive)");
    return r;
  }
  return PixelRect{0, 0, s.width, s.height};
}

}  // namespace sdf
