// Mesh refinement and clean-up. All refinement shares one rule for new
// vertices (midpoint of an edge, keyed by its two vertex indices), which is
// what keeps shared edges shared.
#include "scene/mesh_ops.h"

#include <cfloat>
#include <cmath>
#include <stdexcept>
#include <string>
#include <unordered_map>

namespace sdf {

namespace {

uint64_t edge_key(uint32_t a, uint32_t b) {
  if (a > b) std::swap(a, b);
  return (uint64_t(a) << 32) | b;
}

// A copy of the vertices of `mesh` with no triangles, keeping only the
// attributes whose sizes are consistent (a malformed attribute is dropped
// rather than read out of range).
Mesh copy_vertices(const Mesh& mesh) {
  Mesh out;
  out.name = mesh.name;
  out.displaced = mesh.displaced;
  out.visible_camera = mesh.visible_camera;
  out.visible_shadow = mesh.visible_shadow;
  out.holdout = mesh.holdout;
  out.pass_index = mesh.pass_index;
  out.positions = mesh.positions;
  if (mesh.normals.size() == mesh.positions.size()) out.normals = mesh.normals;
  if (mesh.uvs.size() == mesh.positions.size()) out.uvs = mesh.uvs;
  return out;
}

bool indices_in_range(const Mesh& mesh, size_t t) {
  const size_t n = mesh.positions.size();
  return mesh.indices[3 * t] < n && mesh.indices[3 * t + 1] < n && mesh.indices[3 * t + 2] < n;
}

// Midpoint vertex of edge (a, b), created once per edge.
struct Midpoints {
  Mesh& mesh;
  std::unordered_map<uint64_t, uint32_t> map;

  uint32_t get(uint32_t a, uint32_t b) {
    auto [it, inserted] = map.try_emplace(edge_key(a, b), 0u);
    if (!inserted) return it->second;
    // Evaluated into temporaries before push_back, so a reallocation cannot
    // invalidate the operands.
    const float3 p = (mesh.positions[a] + mesh.positions[b]) * 0.5f;
    mesh.positions.push_back(p);
    if (!mesh.normals.empty()) {
      const float3 s = mesh.normals[a] + mesh.normals[b];
      mesh.normals.push_back(dot(s, s) > 0.0f ? normalize(s)
                                              : mesh.normals[a]);  // opposite normals: keep one
    }
    if (!mesh.uvs.empty()) {
      const float2 uv = (mesh.uvs[a] + mesh.uvs[b]) * 0.5f;
      mesh.uvs.push_back(uv);
    }
    it->second = uint32_t(mesh.positions.size() - 1);
    return it->second;
  }
  const uint32_t* find(uint32_t a, uint32_t b) const {
    auto it = map.find(edge_key(a, b));
    return it == map.end() ? nullptr : &it->second;
  }
};

void emit(Mesh& out, uint32_t a, uint32_t b, uint32_t c, bool has_ids, int32_t id) {
  out.indices.push_back(a);
  out.indices.push_back(b);
  out.indices.push_back(c);
  if (has_ids) out.material_ids.push_back(id);
}

float edge_length2(const Mesh& m, uint32_t a, uint32_t b) { return dot2(m.positions[a] - m.positions[b]); }

float triangle_area(const Mesh& m, size_t t) {
  const float3 a = m.positions[m.indices[3 * t]], b = m.positions[m.indices[3 * t + 1]],
               c = m.positions[m.indices[3 * t + 2]];
  return 0.5f * length(cross(b - a, c - a));
}

// One round of red-green refinement (see mesh_ops.h); false when no edge was
// longer than max_edge.
bool split_round(const Mesh& in, Mesh& out, float max_edge2, size_t max_triangles) {
  out = copy_vertices(in);
  const bool has_ids = in.material_ids.size() == in.triangle_count();
  Midpoints mids{out, {}};
  size_t result_triangles = 0;
  for (size_t t = 0; t < in.triangle_count(); ++t) {
    if (!indices_in_range(in, t)) continue;
    result_triangles += 1;
    for (int e = 0; e < 3; ++e) {
      const uint32_t a = in.indices[3 * t + size_t(e)], b = in.indices[3 * t + size_t(e + 1) % 3];
      const float l2 = edge_length2(in, a, b);
      if (std::isfinite(l2) && l2 > max_edge2) {
        mids.get(a, b);
        result_triangles += 1;
      }
    }
  }
  if (mids.map.empty()) return false;
  if (result_triangles > max_triangles)
    throw std::invalid_argument("split_long_edges: max_edge too small, over " +
                                std::to_string(max_triangles) + " triangles");
  out.indices.reserve(3 * result_triangles);
  for (size_t t = 0; t < in.triangle_count(); ++t) {
    if (!indices_in_range(in, t)) continue;
    const uint32_t* tri = &in.indices[3 * t];
    const int32_t id = has_ids ? in.material_ids[t] : 0;
    // Rotate so that edge (v0, v1) is the longest marked edge.
    int first = -1;
    float longest = -1.0f;
    for (int e = 0; e < 3; ++e) {
      const uint32_t a = tri[e], b = tri[(e + 1) % 3];
      if (mids.find(a, b) && edge_length2(in, a, b) > longest) {
        longest = edge_length2(in, a, b);
        first = e;
      }
    }
    if (first < 0) {
      emit(out, tri[0], tri[1], tri[2], has_ids, id);
      continue;
    }
    const uint32_t v0 = tri[first], v1 = tri[(first + 1) % 3], v2 = tri[(first + 2) % 3];
    const uint32_t m01 = *mids.find(v0, v1);
    const uint32_t* m12 = mids.find(v1, v2);
    const uint32_t* m20 = mids.find(v2, v0);
    if (m12 && m20) {  // red: regular 1-to-4
      emit(out, v0, m01, *m20, has_ids, id);
      emit(out, m01, v1, *m12, has_ids, id);
      emit(out, *m20, *m12, v2, has_ids, id);
      emit(out, m01, *m12, *m20, has_ids, id);
    } else if (m12) {  // bisect the longest edge, then the half holding (v1, v2)
      emit(out, v0, m01, v2, has_ids, id);
      emit(out, m01, v1, *m12, has_ids, id);
      emit(out, m01, *m12, v2, has_ids, id);
    } else if (m20) {  // bisect the longest edge, then the half holding (v2, v0)
      emit(out, v0, m01, *m20, has_ids, id);
      emit(out, m01, v2, *m20, has_ids, id);
      emit(out, m01, v1, v2, has_ids, id);
    } else {  // green: bisect the longest edge
      emit(out, v0, m01, v2, has_ids, id);
      emit(out, m01, v1, v2, has_ids, id);
    }
  }
  return true;
}

}  // namespace

Mesh subdivide_flat(const Mesh& mesh, int levels) {
  Mesh current = mesh;
  for (int level = 0; level < levels; ++level) {
    Mesh out = copy_vertices(current);
    const bool has_ids = current.material_ids.size() == current.triangle_count();
    Midpoints mids{out, {}};
    mids.map.reserve(current.indices.size());  // about 1.5 edges per triangle, with slack
    out.indices.reserve(4 * current.indices.size());
    for (size_t t = 0; t < current.triangle_count(); ++t) {
      if (!indices_in_range(current, t)) continue;  // cannot be refined; dropped
      const uint32_t a = current.indices[3 * t], b = current.indices[3 * t + 1],
                     c = current.indices[3 * t + 2];
      const uint32_t ab = mids.get(a, b), bc = mids.get(b, c), ca = mids.get(c, a);
      const int32_t id = has_ids ? current.material_ids[t] : 0;
      emit(out, a, ab, ca, has_ids, id);
      emit(out, ab, b, bc, has_ids, id);
      emit(out, ca, bc, c, has_ids, id);
      emit(out, ab, bc, ca, has_ids, id);
    }
    current = std::move(out);
  }
  return current;
}

Mesh split_long_edges(const Mesh& mesh, float max_edge, size_t max_triangles) {
  if (!(max_edge > 0.0f) || !std::isfinite(max_edge)) return mesh;
  // Early refusal before any allocation: a triangle with all edges <= max_edge
  // has at most the equilateral area sqrt(3)/4 max_edge^2, which bounds the
  // result's triangle count from below.
  double area = 0.0;
  for (size_t t = 0; t < mesh.triangle_count(); ++t)
    if (indices_in_range(mesh, t) && std::isfinite(triangle_area(mesh, t))) area += triangle_area(mesh, t);
  const double min_count = area / (0.4330127 * double(max_edge) * double(max_edge));
  if (min_count > double(max_triangles))
    throw std::invalid_argument("split_long_edges: max_edge " + std::to_string(max_edge) +
                                " would need over " + std::to_string(max_triangles) + " triangles");
  Mesh current = mesh, next;
  const float max_edge2 = max_edge * max_edge;
  while (split_round(current, next, max_edge2, max_triangles)) std::swap(current, next);
  return current;
}

bool triangle_is_valid(const Mesh& mesh, size_t t) {
  if (3 * t + 2 >= mesh.indices.size() || !indices_in_range(mesh, t)) return false;
  const float3 a = mesh.positions[mesh.indices[3 * t]], b = mesh.positions[mesh.indices[3 * t + 1]],
               c = mesh.positions[mesh.indices[3 * t + 2]];
  for (float v : {a.x, a.y, a.z, b.x, b.y, b.z, c.x, c.y, c.z})
    if (!std::isfinite(v)) return false;
  const float n2 = dot2(cross(b - a, c - a));
  return std::isfinite(n2) && n2 >= FLT_MIN;
}

size_t drop_bad_triangles(Mesh& mesh) {
  const size_t n = mesh.triangle_count();
  const bool has_ids = mesh.material_ids.size() == n;
  size_t kept = 0;
  for (size_t t = 0; t < n; ++t) {
    if (!triangle_is_valid(mesh, t)) continue;
    for (int k = 0; k < 3; ++k) mesh.indices[3 * kept + size_t(k)] = mesh.indices[3 * t + size_t(k)];
    if (has_ids) mesh.material_ids[kept] = mesh.material_ids[t];
    ++kept;
  }
  mesh.indices.resize(3 * kept);
  if (has_ids) mesh.material_ids.resize(kept);
  return n - kept;
}

}  // namespace sdf
