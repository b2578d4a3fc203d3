// The connectivity shell pieces are built from (scene/shell_pieces.cpp): the
// marched triangles welded by position, each edge with the triangles that
// share it and each vertex with its edges; and apart, for it needs no weld,
// an order of the triangles along a space-filling curve. Built with sorts rather than hash maps of vectors, so
// that a million triangles cost no million small allocations.
#pragma once
#include <cstdint>
#include <vector>

#include "core/math.h"
#include "core/primitive.h"
#include "scene/build_monitor.h"

namespace sdf {

struct PieceTopology {
  std::vector<float3> verts;
  std::vector<uint32_t> tri_verts;  // 3 per marched triangle (welded vertex ids); triangle i is prim_ids[i]

  // Corner c = tri * 3 + e is vertex e of triangle tri; it starts the edge
  // from vertex e to vertex e + 1. Edge k joins edge_verts[2k] < edge_verts[2k+1];
  // its corners, in triangle order, are edge_corners[edge_start[k] .. edge_start[k + 1]).
  std::vector<uint32_t> edge_verts, edge_start, edge_corners;
  std::vector<uint32_t> edge_of_corner;  // per corner

  // Per vertex: its first corner in triangle order (UINT32_MAX: none), and
  // its edges vertex_edges[vertex_edge_start[v] .. vertex_edge_start[v + 1]).
  std::vector<uint32_t> vertex_corner, vertex_edge_start, vertex_edges;

  size_t triangle_count() const { return tri_verts.size() / 3; }
  size_t edge_count() const { return edge_start.empty() ? 0 : edge_start.size() - 1; }
  float3 corner_pos(uint32_t corner) const { return verts[tri_verts[corner]]; }
  float3 triangle_normal(size_t tri) const {
    const uint32_t* id = &tri_verts[tri * 3];
    return normalize(cross(verts[id[1]] - verts[id[0]], verts[id[2]] - verts[id[0]]));
  }
  // The edge a corner starts is the first (the owner) of its edge's corners.
  bool corner_owns_edge(uint32_t corner) const { return edge_corners[edge_start[edge_of_corner[corner]]] == corner; }
};

// prim_ids: the marched packed primitives. monitor (may be null) is polled
// between the steps: throws Cancelled once it is set.
PieceTopology make_piece_topology(const std::vector<PackedPrimitive>& prims, const std::vector<uint32_t>& prim_ids,
                                  const BuildMonitor* monitor);

// The marched triangles (indices into prim_ids) along a Morton curve of
// their centroids.
std::vector<uint32_t> spatial_order_of(const std::vector<PackedPrimitive>& prims,
                                       const std::vector<uint32_t>& prim_ids);

}  // namespace sdf
