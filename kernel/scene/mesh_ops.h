// Mesh refinement and clean-up before packing. Refinement matters here
// because each triangle becomes one marched box: long triangles make big,
// overlapping boxes (the seed technique's slowness on Sponza-like scenes).
#pragma once
#include <cstddef>

#include "scene/scene.h"

namespace sdf {

// Each triangle into 4 through its edge midpoints, `levels` times (x4 triangles
// per level). Midpoints are shared between triangles that share an edge (by
// vertex index), so shared edges stay shared. Normals are interpolated and
// renormalised, UVs interpolated, material ids copied. Positions stay on the
// original planes ("flat": no smoothing), so the area is preserved.
Mesh subdivide_flat(const Mesh& mesh, int levels);

// Refines until no edge is longer than max_edge (max_edge <= 0 or non-finite:
// a copy). Each round marks every edge longer than max_edge and splits each
// triangle by its marked edges (red-green refinement: 1 marked edge -> 2
// triangles, 2 -> 3, 3 -> 4); the longest edge is always among the marked ones
// and is split first, so new edges are at most sqrt(3)/2 of the longest parent
// edge and the rounds terminate. A marked edge is split in both triangles that
// share it (the decision depends only on the edge), so no T-junction appears:
// by index where triangles share vertices, by position where they share only
// positions (UV seams), because the midpoint of equal endpoints is equal.
// Edges with a non-finite length are never split. Throws std::invalid_argument
// when the result would exceed max_triangles (a too small max_edge).
Mesh split_long_edges(const Mesh& mesh, float max_edge, size_t max_triangles = size_t(1) << 28);

// True when triangle t has all three indices in range, finite vertices and a
// non-zero area: the squared length of its edge cross product must be a normal
// positive float, because udTriangle divides by it.
bool triangle_is_valid(const Mesh& mesh, size_t t);

// Removes triangles for which triangle_is_valid is false (and their material
// ids); vertices stay. Returns how many were removed.
size_t drop_bad_triangles(Mesh& mesh);

}  // namespace sdf
