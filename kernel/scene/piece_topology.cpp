#include "scene/piece_topology.h"

#include <algorithm>
#include <cstring>

#include "scene/scene.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

namespace sdf {
namespace {

// A corner's position as bits (x + 0 turns -0 into +0, so both weld), and
// the corner: sorting these groups equal positions.
struct CornerKey {
  uint32_t x, y, z, corner;
  bool operator<(const CornerKey& o) const {
    if (x != o.x) return x < o.x;
    if (y != o.y) return y < o.y;
    if (z != o.z) return z < o.z;
    return corner < o.corner;
  }
  bool same_position(const CornerKey& o) const { return x == o.x && y == o.y && z == o.z; }
};

uint32_t position_bits(float v) {
  v += 0.0f;
  uint32_t b;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

void weld(const std::vector<PackedPrimitive>& prims, const std::vector<uint32_t>& prim_ids, PieceTopology& t) {
  const size_t corners = prim_ids.size() * 3;
  std::vector<CornerKey> keys(corners);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, prim_ids.size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t tri = r.begin(); tri != r.end(); ++tri) {
      const PackedPrimitive& p = prims[prim_ids[tri]];
      const float* v[3] = {p.v0, p.v1, p.v2};
      for (int k = 0; k < 3; ++k)
        keys[tri * 3 + k] = CornerKey{position_bits(v[k][0]), position_bits(v[k][1]), position_bits(v[k][2]),
                                      uint32_t(tri * 3 + k)};
    }
  });
  tbb::parallel_sort(keys.begin(), keys.end());
  t.tri_verts.resize(corners);
  for (size_t i = 0; i < corners; ++i) {
    if (i == 0 || !keys[i].same_position(keys[i - 1])) {
      float xyz[3];
      std::memcpy(xyz, &keys[i], sizeof xyz);
      t.verts.push_back(make_f3(xyz[0], xyz[1], xyz[2]));
    }
    t.tri_verts[keys[i].corner] = uint32_t(t.verts.size() - 1);
  }
}

// Edges from the corners sorted by (edge, corner): runs of one edge, its
// corners in triangle order.
void link_edges(PieceTopology& t) {
  const size_t corners = t.tri_verts.size();
  std::vector<std::pair<uint64_t, uint32_t>> keys(corners);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, corners, 16384), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t c = r.begin(); c != r.end(); ++c) {
      size_t tri = c / 3, e = c % 3;
      uint32_t a = t.tri_verts[c], b = t.tri_verts[tri * 3 + (e + 1) % 3];
      keys[c] = {uint64_t(std::min(a, b)) << 32 | std::max(a, b), uint32_t(c)};
    }
  });
  tbb::parallel_sort(keys.begin(), keys.end());
  t.edge_corners.resize(corners);
  t.edge_of_corner.resize(corners);
  for (size_t i = 0; i < corners; ++i) {
    if (i == 0 || keys[i].first != keys[i - 1].first) {
      t.edge_start.push_back(uint32_t(i));
      t.edge_verts.push_back(uint32_t(keys[i].first >> 32));
      t.edge_verts.push_back(uint32_t(keys[i].first & 0xffffffffu));
    }
    t.edge_corners[i] = keys[i].second;
    t.edge_of_corner[keys[i].second] = uint32_t(t.edge_start.size() - 1);
  }
  t.edge_start.push_back(uint32_t(corners));
}

void link_vertices(PieceTopology& t) {
  const size_t nv = t.verts.size(), ne = t.edge_count();
  t.vertex_corner.assign(nv, UINT32_MAX);
  for (size_t c = 0; c < t.tri_verts.size(); ++c)
    if (t.vertex_corner[t.tri_verts[c]] == UINT32_MAX) t.vertex_corner[t.tri_verts[c]] = uint32_t(c);
  t.vertex_edge_start.assign(nv + 1, 0);
  for (size_t k = 0; k < ne * 2; ++k) t.vertex_edge_start[t.edge_verts[k] + 1]++;
  for (size_t v = 0; v < nv; ++v) t.vertex_edge_start[v + 1] += t.vertex_edge_start[v];
  t.vertex_edges.resize(ne * 2);
  std::vector<uint32_t> fill(t.vertex_edge_start.begin(), t.vertex_edge_start.end() - 1);
  for (size_t k = 0; k < ne * 2; ++k) t.vertex_edges[fill[t.edge_verts[k]]++] = uint32_t(k / 2);
}

// 10 bits of x spread to every third bit.
uint32_t spread_bits(uint32_t x) {
  x &= 0x3ffu;
  x = (x | (x << 16)) & 0x030000ffu;
  x = (x | (x << 8)) & 0x0300f00fu;
  x = (x | (x << 4)) & 0x030c30c3u;
  x = (x | (x << 2)) & 0x09249249u;
  return x;
}

}  // namespace

std::vector<uint32_t> spatial_order_of(const std::vector<PackedPrimitive>& prims,
                                       const std::vector<uint32_t>& prim_ids) {
  Bounds all;
  for (uint32_t id : prim_ids)
    for (const float* v : {prims[id].v0, prims[id].v1, prims[id].v2}) all.grow(make_f3(v[0], v[1], v[2]));
  const float3 extent = max(all.hi - all.lo, make_f3(1e-30f));
  const size_t n = prim_ids.size();
  std::vector<std::pair<uint32_t, uint32_t>> keys(n);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 16384), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t tri = r.begin(); tri != r.end(); ++tri) {
      const PackedPrimitive& p = prims[prim_ids[tri]];
      float3 c = (prim_v0(p) + prim_v1(p) + prim_v2(p)) * (1.0f / 3.0f);
      c = (c - all.lo) / extent;
      uint32_t q[3];
      for (int k = 0; k < 3; ++k) q[k] = uint32_t(std::clamp((&c.x)[k], 0.0f, 1.0f) * 1023.0f);
      keys[tri] = {spread_bits(q[0]) | spread_bits(q[1]) << 1 | spread_bits(q[2]) << 2, uint32_t(tri)};
    }
  });
  tbb::parallel_sort(keys.begin(), keys.end());  // distinct pairs: a deterministic order
  std::vector<uint32_t> order(n);
  for (size_t i = 0; i < n; ++i) order[i] = keys[i].second;
  return order;
}

PieceTopology make_piece_topology(const std::vector<PackedPrimitive>& prims, const std::vector<uint32_t>& prim_ids,
                                  const BuildMonitor* monitor) {
  PieceTopology t;
  weld(prims, prim_ids, t);
  throw_if_cancelled(monitor);
  link_edges(t);
  throw_if_cancelled(monitor);
  link_vertices(t);
  throw_if_cancelled(monitor);
  return t;
}

}  // namespace sdf
