// Per-vertex tangent frames for tangent-space normal maps: the glTF file's
// TANGENT attribute where the mesh has one, else computed from positions and
// UVs in the manner of MikkTSpace (per-triangle dp/du and -dp/dv, the glTF
// "+Y up in the image" convention, summed over the triangles of each vertex
// weighted by area, orthogonalised against the vertex normal, handedness
// from the bitangent). Not bit-exact MikkTSpace: vertices are not split at
// UV seams beyond what the mesh's own vertices are.
#pragma once
#include <vector>

#include "core/math.h"
#include "scene/scene.h"

namespace sdf {

// One tangent per position: xyz unit (0 where none can be had: no UVs,
// degenerate UVs), w = +-1. Needs mesh.uvs; empty without them.
std::vector<float4> mesh_vertex_tangents(const Mesh& mesh);

}  // namespace sdf
