// Brute force for surface-space displacement tests: a height map, its
// bilinear lookup by the definition (glTF UVs: texel centres at
// ((i + 0.5) / W, (j + 0.5) / H), REPEAT), and a Lipschitz-certified first
// root of a function along a ray. Written from the definition, sharing no
// code with the prisms, their tetrahedra or the min-max pyramid.
#pragma once
#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <vector>

#include "core/math.h"
#include "scene/scene.h"

namespace surface_brute {

constexpr int kMapW = 48, kMapH = 40;
constexpr float kScale = 0.08f, kMidlevel = 0.4f;

// A map with smooth waves, a plateau (flat: one pyramid block clears it)
// and a few single-texel spikes (what the min-max bounds must not miss).
inline std::vector<float> make_map() {
  std::vector<float> h(size_t(kMapW) * kMapH);
  for (int j = 0; j < kMapH; ++j)
    for (int i = 0; i < kMapW; ++i) {
      float v = 0.5f + 0.3f * std::sin(0.45f * i) * std::cos(0.3f * j);
      if (i > 30 && j > 24) v = 0.7f;
      if ((i * 7 + j * 13) % 97 == 0) v = 1.0f;
      h[size_t(j) * kMapW + i] = v;
    }
  return h;
}

inline std::shared_ptr<sdf::Texture> map_texture() {
  auto tex = std::make_shared<sdf::Texture>();
  tex->name = "test map";
  tex->width = kMapW;
  tex->height = kMapH;
  tex->channels = 1;
  tex->pixels = make_map();
  return tex;
}

struct Heightfield {
  std::vector<float> map = make_map();
  double scale = kScale;
  float texel(int i, int j) const {
    i = ((i % kMapW) + kMapW) % kMapW;
    j = ((j % kMapH) + kMapH) % kMapH;
    return map[size_t(j) * kMapW + i];
  }
  // d at texture coordinates (u, v).
  double d(double u, double v) const {
    double fx = u * kMapW - 0.5, fy = v * kMapH - 0.5;
    int i = int(std::floor(fx)), j = int(std::floor(fy));
    double a = fx - i, b = fy - j;
    double h = (1 - a) * (1 - b) * texel(i, j) + a * (1 - b) * texel(i + 1, j) + (1 - a) * b * texel(i, j + 1) +
               a * b * texel(i + 1, j + 1);
    return (h - kMidlevel) * scale;
  }
  // grad d by (u, v) inside the bilinear cell holding (u, v).
  float2 grad(double u, double v) const {
    double fx = u * kMapW - 0.5, fy = v * kMapH - 0.5;
    int i = int(std::floor(fx)), j = int(std::floor(fy));
    double a = fx - i, b = fy - j;
    double h00 = texel(i, j), h10 = texel(i + 1, j), h01 = texel(i, j + 1), h11 = texel(i + 1, j + 1);
    double dx = (1 - b) * (h10 - h00) + b * (h11 - h01), dy = (1 - a) * (h01 - h00) + a * (h11 - h10);
    return make_f2(float(dx * kMapW * scale), float(dy * kMapH * scale));
  }
  // |grad d| by (u, v) is at most this.
  double lipschitz_uv() const {
    double step = 0.0;
    for (int j = 0; j < kMapH; ++j)
      for (int i = 0; i < kMapW; ++i) {
        step = std::max(step, double(std::fabs(texel(i + 1, j) - texel(i, j))));
        step = std::max(step, double(std::fabs(texel(i, j + 1) - texel(i, j))));
      }
    return scale * step * std::sqrt(double(kMapW * kMapW + kMapH * kMapH));
  }
};

struct Root {
  bool hit = false, grazing = false;
  double t = 0.0;
};

// First zero of g on [t0, t1], |g'| <= L: cells where |g(a)| + |g(b)| > L (b - a)
// hold none; a sign change is bisected; cells still open at 1e-9 are a touch
// within L 1e-9 of zero (grazing: undecided).
inline Root first_root(const std::function<double(double)>& g, double t0, double t1, double L, int grid = 64) {
  Root out;
  if (!(t0 < t1)) return out;
  struct Cell { double a, b, ga, gb; };
  std::vector<Cell> stack;
  std::vector<double> ts(grid + 1), gs(grid + 1);
  for (int k = 0; k <= grid; ++k) {
    ts[k] = t0 + (t1 - t0) * double(k) / grid;
    gs[k] = g(ts[k]);
  }
  for (int k = grid - 1; k >= 0; --k) stack.push_back({ts[k], ts[k + 1], gs[k], gs[k + 1]});
  while (!stack.empty()) {
    Cell c = stack.back();
    stack.pop_back();
    if ((c.ga <= 0.0) != (c.gb <= 0.0)) {
      for (int it = 0; it < 80; ++it) {
        double m = 0.5 * (c.a + c.b), gm = g(m);
        if ((gm <= 0.0) == (c.ga <= 0.0)) {
          c.a = m;
          c.ga = gm;
        } else {
          c.b = m;
        }
      }
      out.hit = true;
      out.t = 0.5 * (c.a + c.b);
      return out;
    }
    if (std::fabs(c.ga) + std::fabs(c.gb) > L * (c.b - c.a)) continue;
    if (c.b - c.a < 1e-9) {
      out.grazing = true;
      continue;
    }
    double m = 0.5 * (c.a + c.b), gm = g(m);
    stack.push_back({m, c.b, gm, c.gb});
    stack.push_back({c.a, m, c.ga, gm});
  }
  return out;
}

}  // namespace surface_brute
