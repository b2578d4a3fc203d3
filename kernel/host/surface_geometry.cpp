#include "host/surface_geometry.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "scene/texture.h"

namespace sdf {

namespace {

// Larger maps are refused: the pools are indexed by 32 bits, and a map of
// 2^28 texels already takes 1 GiB as floats.
constexpr int64_t kMaxHeightMapSide = 65536;
constexpr int64_t kMaxHeightMapTexels = int64_t(1) << 28;
// Pyramid blocks read per axis for a triangle's height range: near the
// exact texel range for triangles up to 16 texels a side, where the
// search's 2 give up to 4x the range and boxes that much taller.
constexpr int kBuildRangeBlocks = 16;
constexpr int kBands = 16;

// The height range under a triangle of texel coordinates (x[k], y[k]): band
// by band in y (at most kBands), each over the triangle's x extent there,
// rather than over its bounding rectangle, which holds twice its area.
void triangle_height_range(const SurfaceGeometry& g, const KernelHeightMap& m, const float* x, const float* y,
                           float& h_lo, float& h_hi) {
  const float y0 = std::min({y[0], y[1], y[2]}), y1 = std::max({y[0], y[1], y[2]});
  h_lo = SDF_FLT_MAX;
  h_hi = -SDF_FLT_MAX;
  // Non-finite or far out (where float no longer steps by a texel row, and
  // bands would not advance): the rectangle's bound takes it.
  if (!(std::fabs(y0) < 1e6f && std::fabs(y1) < 1e6f)) {
    height_range(g.texels.data(), g.minmax.data(), m, std::min({x[0], x[1], x[2]}), std::max({x[0], x[1], x[2]}), y0,
                 y1, kBuildRangeBlocks, h_lo, h_hi);
    return;
  }
  // Bands end on texel rows: a band [ya, yb] reads rows floor(ya) .. floor(yb) + 1.
  const float band = std::max(1.0f, std::ceil((y1 - y0) / float(kBands)));
  for (float ya = y0; ya <= y1;) {
    const float yb = std::min(y1, std::floor(ya / band) * band + band);
    float xa = SDF_FLT_MAX, xb = -SDF_FLT_MAX;
    for (int k = 0; k < 3; ++k) {
      if (y[k] >= ya && y[k] <= yb) xa = std::min(xa, x[k]), xb = std::max(xb, x[k]);
      const int n = (k + 1) % 3;
      for (float yl : {ya, yb})
        if ((y[k] - yl) * (y[n] - yl) < 0.0f) {
          const float xl = x[k] + (x[n] - x[k]) * ((yl - y[k]) / (y[n] - y[k]));
          xa = std::min(xa, xl), xb = std::max(xb, xl);
        }
    }
    if (xa <= xb) {
      float lo, hi;
      height_range(g.texels.data(), g.minmax.data(), m, xa, xb, ya, yb, kBuildRangeBlocks, lo, hi);
      h_lo = std::min(h_lo, lo), h_hi = std::max(h_hi, hi);
    }
    if (yb >= y1) break;
    ya = yb;
  }
}

// Level l + 1 of the min-max pyramid from level l (`src` holds min, max
// pairs, or single texels when `single`).
void reduce_level(const float* src, bool single, uint32_t w, uint32_t h, float* dst) {
  const uint32_t dw = (w + 1u) / 2u, dh = (h + 1u) / 2u;
  tbb::parallel_for(tbb::blocked_range<uint32_t>(0, dh, 64), [&](const tbb::blocked_range<uint32_t>& rows) {
    for (uint32_t j = rows.begin(); j != rows.end(); ++j)
      for (uint32_t i = 0; i < dw; ++i) {
        float lo = SDF_FLT_MAX, hi = -SDF_FLT_MAX;
        for (uint32_t y = 2 * j; y < std::min(2 * j + 2, h); ++y)
          for (uint32_t x = 2 * i; x < std::min(2 * i + 2, w); ++x) {
            const size_t at = size_t(y) * w + x;
            lo = std::min(lo, single ? src[at] : src[2 * at]);
            hi = std::max(hi, single ? src[at] : src[2 * at + 1]);
          }
        dst[2 * (size_t(j) * dw + i)] = lo;
        dst[2 * (size_t(j) * dw + i) + 1] = hi;
      }
  });
}

float3 vertex_normal(const PackedPrimitive& p, uint32_t k, float3 face) {
  if (!prim_has_normals(p)) return face;
  const uint32_t enc = k == 0 ? p.n0 : (k == 1 ? p.n1 : p.n2);
  return decode_octahedral(enc);
}

// Double precision for the prisms' frames: a thin shell's rows are long, and
// float would cost them (and so the texture coordinates) digits.
struct Vec {
  double x, y, z;
};
Vec vec(float3 v) { return {v.x, v.y, v.z}; }
Vec operator+(Vec a, Vec b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
Vec operator-(Vec a, Vec b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
Vec operator*(Vec a, double s) { return {a.x * s, a.y * s, a.z * s}; }
double dot(Vec a, Vec b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
Vec cross(Vec a, Vec b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }

// Tetrahedron t's gradients of w_a, w_b and s (SurfacePrism), from its
// corners' barycentric rows; zeros where it is flat.
void store_tet_gradients(const Vec* corner, int t, float* out) {
  int c[4];
  for (int j = 0; j < 4; ++j) c[j] = prism_tet_corner(t, j);
  const Vec v0 = corner[c[0]];
  const Vec e1 = corner[c[1]] - v0, e2 = corner[c[2]] - v0, e3 = corner[c[3]] - v0;
  const double det = dot(e1, cross(e2, e3));
  const double scale2 = dot(e1, e1) * dot(e2, e2) * dot(e3, e3);
  for (int k = 0; k < 9; ++k) out[k] = 0.0f;
  if (!(det * det > 1e-20 * scale2 && scale2 > 0.0)) return;
  Vec grad_beta[4];
  grad_beta[1] = cross(e2, e3) * (1.0 / det);
  grad_beta[2] = cross(e3, e1) * (1.0 / det);
  grad_beta[3] = cross(e1, e2) * (1.0 / det);
  grad_beta[0] = (grad_beta[1] + grad_beta[2] + grad_beta[3]) * -1.0;
  Vec ga{0, 0, 0}, gb{0, 0, 0}, gs{0, 0, 0};
  for (int j = 0; j < 4; ++j) {
    if (c[j] % 3 == 0) ga = ga + grad_beta[j];
    if (c[j] % 3 == 1) gb = gb + grad_beta[j];
    if (c[j] >= 3) gs = gs + grad_beta[j];
  }
  const Vec g[3] = {ga, gb, gs};
  for (int k = 0; k < 3; ++k) {
    out[3 * k] = float(g[k].x);
    out[3 * k + 1] = float(g[k].y);
    out[3 * k + 2] = float(g[k].z);
  }
}

// The prism's box between its own layers: tetrahedron by tetrahedron, the
// hull of where the bottom-to-top edges cross those layers; grown for the
// tetrahedra's barycentric slack (surface_prism_intersect.h) and round-off.
void prism_box(const Vec* corner, const SurfacePrism& pr, float layer_lo, float layer_hi, float* box) {
  const double span = double(layer_hi) - layer_lo;
  const double s_lo = (pr.d_lo - double(layer_lo)) / span, s_hi = (pr.d_hi - double(layer_lo)) / span;
  Bounds b;
  const int edges[6][2] = {{0, 5}, {1, 5}, {2, 5}, {0, 4}, {1, 4}, {0, 3}};
  for (const auto& e : edges) {
    const Vec a = corner[e[0]], c = corner[e[1]];
    for (double s : {s_lo, s_hi}) {
      const Vec q = a + (c - a) * s;
      b.grow(make_f3(float(q.x), float(q.y), float(q.z)));
    }
  }
  const float pad = 2e-5f * b.diagonal() + 4e-7f * std::max(max_component(abs(b.lo)), max_component(abs(b.hi)));
  box[0] = b.lo.x - pad, box[1] = b.lo.y - pad, box[2] = b.lo.z - pad;
  box[3] = b.hi.x + pad, box[4] = b.hi.y + pad, box[5] = b.hi.z + pad;
}

}  // namespace

uint32_t add_height_map(SurfaceGeometry& g, const Texture& tex, float midlevel, float scale, const std::string& what) {
  if (tex.width <= 0 || tex.height <= 0 || tex.channels <= 0 || tex.pixels.empty())
    throw std::invalid_argument(what + ": the image is empty");
  if (tex.width > kMaxHeightMapSide || tex.height > kMaxHeightMapSide ||
      int64_t(tex.width) * tex.height > kMaxHeightMapTexels)
    throw std::invalid_argument(what + ": " + std::to_string(tex.width) + " x " + std::to_string(tex.height) +
                                " texels is over the limit (at most " + std::to_string(kMaxHeightMapSide) +
                                " per side and 2^28 in all)");
  if (size_t(tex.width) * size_t(tex.height) * size_t(tex.channels) != tex.pixels.size())
    throw std::invalid_argument(what + ": pixel array does not match its size");
  if (!std::isfinite(midlevel) || !std::isfinite(scale))
    throw std::invalid_argument(what + ": midlevel and scale must be finite");
  const uint32_t w = uint32_t(tex.width), h = uint32_t(tex.height);
  const size_t n = size_t(w) * h;
  if (g.texels.size() + n > 0xffffffffu) throw std::invalid_argument(what + ": the height maps together are too large");
  KernelHeightMap m{};
  m.texels = uint32_t(g.texels.size());
  m.width = int32_t(w);
  m.height = int32_t(h);
  m.wrap_s = texture_wrap_code(tex.wrap_s);
  m.wrap_t = texture_wrap_code(tex.wrap_t);
  m.midlevel = midlevel;
  m.scale = scale;
  g.texels.resize(g.texels.size() + n);
  float* dst = g.texels.data() + m.texels;
  for (size_t i = 0; i < n; ++i) {
    const float v = tex.pixels[i * size_t(tex.channels)];
    if (!std::isfinite(v))
      throw std::invalid_argument(what + ": texel (" + std::to_string(i % w) + ", " + std::to_string(i / w) +
                                  ") is not finite");
    dst[i] = v;
  }
  // The pyramid, level by level, until one block covers the map.
  uint32_t lw = w, lh = h;
  size_t prev = 0;
  bool single = true;
  while (lw > 1u || lh > 1u) {
    const uint32_t dw = (lw + 1u) / 2u, dh = (lh + 1u) / 2u;
    const size_t at = g.minmax.size();
    if (m.levels >= SDF_HEIGHT_MAX_LEVELS || at > 0xffffffffu)
      throw std::invalid_argument(what + ": the height maps together are too large");
    m.level_offset[m.levels] = uint32_t(at);
    g.minmax.resize(at + 2 * size_t(dw) * dh);
    const float* src = single ? g.texels.data() + m.texels : g.minmax.data() + prev;
    reduce_level(src, single, lw, lh, g.minmax.data() + at);
    prev = at;
    single = false;
    lw = dw;
    lh = dh;
    ++m.levels;
  }
  if (g.minmax.size() > 0xffffffffu) throw std::invalid_argument(what + ": the height maps together are too large");
  g.maps.push_back(m);
  return uint32_t(g.maps.size() - 1);
}

void SurfaceGeometry::bind(KernelSurface& ks) const {
  ks = KernelSurface{};
  if (prisms.empty()) return;
  ks.prisms = prisms.data();
  ks.prim_prisms = prim_prisms.data();
  ks.maps = maps.data();
  ks.texels = texels.data();
  ks.minmax = minmax.data();
  ks.prism_count = uint32_t(prisms.size());
  ks.map_count = uint32_t(maps.size());
  ks.layer_lo = layer_lo;
  ks.layer_hi = layer_hi;
}

SurfaceGeometry build_surface_geometry(const Scene& scene, const PackedScene& packed,
                                       const std::vector<uint32_t>& displaced, const SurfaceDisplacement& settings,
                                       const DisplacementParams& op, const OctaveTable& octaves,
                                       std::vector<uint32_t>& marched_out, std::vector<uint32_t>& plain_out,
                                       BuildMonitor* monitor) {
  SurfaceGeometry g;
  // Height source per material: a map index, or none (-1: the operator, or no displacement).
  const uint32_t kNone = SDF_SURFACE_NO_MAP;
  uint32_t global_map = kNone;
  if (settings.height_map)
    global_map = add_height_map(g, *settings.height_map, settings.midlevel, settings.scale,
                                "height map '" + settings.height_map->name + "'");
  std::vector<uint32_t> material_map(scene.materials.size(), kNone);
  if (global_map == kNone) {
    for (size_t m = 0; m < scene.materials.size(); ++m) {
      const Material& mat = scene.materials[m];
      if (mat.height_texture < 0) continue;
      const std::string what = "material '" + mat.name + "' height map";
      if (size_t(mat.height_texture) >= scene.textures.size())
        throw std::invalid_argument(what + ": texture index " + std::to_string(mat.height_texture) +
                                    " does not exist");
      const Texture& tex = scene.textures[size_t(mat.height_texture)];
      material_map[m] = add_height_map(g, tex, mat.height_midlevel, mat.height_scale, what + " '" + tex.name + "'");
    }
  }
  const bool procedural = op.op != SDF_OP_NONE;
  std::vector<uint32_t> source(displaced.size());
  for (size_t i = 0; i < displaced.size(); ++i) {
    const uint32_t prim = displaced[i];
    const int32_t mat = packed.material_ids.empty() ? -1 : packed.material_ids[prim];
    uint32_t map = global_map != kNone ? global_map : (mat >= 0 ? material_map[size_t(mat)] : kNone);
    source[i] = map;
    if (map == kNone && !procedural) {
      plain_out.push_back(prim);
      continue;
    }
    const uint32_t mesh = prim_object(packed.prims[prim]);
    if (map != kNone && (mesh >= packed.mesh_has_uvs.size() || !packed.mesh_has_uvs[mesh])) {
      const std::string name = mesh < scene.meshes.size() ? scene.meshes[mesh].name : std::to_string(mesh);
      throw std::invalid_argument("mesh '" + name + "': a height map needs texture coordinates (UVs), and this mesh " +
                                  "has none");
    }
    marched_out.push_back(prim);
  }
  if (marched_out.empty()) return g;
  throw_if_cancelled(monitor);

  g.prisms.resize(marched_out.size());
  // The range of d over each triangle: the map over its UV footprint, or the
  // operator over its box.
  std::vector<uint32_t> prism_source;
  prism_source.reserve(marched_out.size());
  for (size_t i = 0; i < displaced.size(); ++i)
    if (source[i] != kNone || procedural) prism_source.push_back(source[i]);
  const float diag = packed.bounds.diagonal();
  tbb::parallel_for(tbb::blocked_range<size_t>(0, marched_out.size(), 1024), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i != r.end(); ++i) {
      const uint32_t prim = marched_out[i];
      const PackedPrimitive& p = packed.prims[prim];
      SurfacePrism& pr = g.prisms[i];
      pr = SurfacePrism{};
      pr.prim = prim;
      pr.map = prism_source[i];
      // Split order: the vertices by position (surface_prism.h), so that
      // copies of a vertex (split at a UV seam) sort alike too.
      uint32_t k[3] = {0, 1, 2};
      auto before = [&](uint32_t a, uint32_t b) {
        const float3 pa = prim_vertex(p, a), pb = prim_vertex(p, b);
        if (pa.x != pb.x) return pa.x < pb.x;
        if (pa.y != pb.y) return pa.y < pb.y;
        if (pa.z != pb.z) return pa.z < pb.z;
        return a < b;
      };
      std::sort(k, k + 3, before);
      pr.order = k[0] | (k[1] << 2) | (k[2] << 4);
      float lo, hi;
      if (pr.map != kNone) {
        const KernelHeightMap& m = g.maps[pr.map];
        float2 uv[3];
        load_prism_uvs(packed.uvs.empty() ? nullptr : packed.uvs.data(), pr, uv);
        float x[3], y[3];
        for (int j = 0; j < 3; ++j) {
          const float2 t = map_texel_coords(m, uv[j]);
          x[j] = t.x, y[j] = t.y;
        }
        float h_lo, h_hi;
        triangle_height_range(g, m, x, y, h_lo, h_hi);
        displacement_range(m, h_lo, h_hi, lo, hi);
      } else {
        const float3 a = prim_v0(p), b = prim_v1(p), c = prim_v2(p);
        displacement_range_with(op, &octaves, min(a, min(b, c)), max(a, max(b, c)), lo, hi);
      }
      const float pad = 1e-6f * (std::fabs(lo) + std::fabs(hi)) + 1e-7f * diag;
      pr.d_lo = lo - pad;
      pr.d_hi = hi + pad;
    }
  });
  throw_if_cancelled(monitor);
  g.layer_lo = SDF_FLT_MAX;
  g.layer_hi = -SDF_FLT_MAX;
  for (const SurfacePrism& pr : g.prisms) {
    g.layer_lo = std::min(g.layer_lo, pr.d_lo);
    g.layer_hi = std::max(g.layer_hi, pr.d_hi);
  }
  // A shell of no thickness has no tetrahedra: give it a hair.
  const float min_span = 1e-5f * diag;
  if (g.layer_hi - g.layer_lo < min_span) {
    const float mid = 0.5f * (g.layer_lo + g.layer_hi);
    g.layer_lo = mid - 0.5f * min_span;
    g.layer_hi = mid + 0.5f * min_span;
  }
  g.boxes.resize(6 * g.prisms.size());
  tbb::parallel_for(tbb::blocked_range<size_t>(0, g.prisms.size(), 1024), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i != r.end(); ++i) {
      SurfacePrism& pr = g.prisms[i];
      const PackedPrimitive& p = packed.prims[pr.prim];
      const float3 face = prim_face_normal(p);
      Vec corner[6];
      for (int j = 0; j < 3; ++j) {
        const uint32_t k = prism_prim_vertex(pr, j);
        const Vec v = vec(prim_vertex(p, k)), n = vec(vertex_normal(p, k, face));
        corner[j] = v + n * double(g.layer_lo);
        corner[3 + j] = v + n * double(g.layer_hi);
      }
      pr.a0[0] = float(corner[0].x), pr.a0[1] = float(corner[0].y), pr.a0[2] = float(corner[0].z);
      for (int t = 0; t < 3; ++t) store_tet_gradients(corner, t, pr.grad[t]);
      prism_box(corner, pr, g.layer_lo, g.layer_hi, &g.boxes[6 * i]);
    }
  });
  g.prim_prisms.assign(packed.prims.size(), SDF_SURFACE_NO_PRISM);
  for (size_t i = 0; i < g.prisms.size(); ++i) g.prim_prisms[g.prisms[i].prim] = uint32_t(i);
  return g;
}

}  // namespace sdf
