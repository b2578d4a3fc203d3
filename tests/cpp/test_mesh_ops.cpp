// Mesh refinement and clean-up: counts, area, edge lengths, conformity
// (no T-junctions) and attribute interpolation, checked against independent
// computations on small meshes.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <stdexcept>

#include "scene/mesh_ops.h"

using namespace sdf;

namespace {

double area(const Mesh& m) {
  double a = 0.0;
  for (size_t t = 0; t < m.triangle_count(); ++t) {
    const float3 p = m.positions[m.indices[3 * t]], q = m.positions[m.indices[3 * t + 1]],
                 r = m.positions[m.indices[3 * t + 2]];
    const double ux = q.x - p.x, uy = q.y - p.y, uz = q.z - p.z, vx = r.x - p.x, vy = r.y - p.y,
                 vz = r.z - p.z;
    const double cx = uy * vz - uz * vy, cy = uz * vx - ux * vz, cz = ux * vy - uy * vx;
    a += 0.5 * std::sqrt(cx * cx + cy * cy + cz * cz);
  }
  return a;
}

float3 face_normal(const Mesh& m, size_t t) {
  const float3 p = m.positions[m.indices[3 * t]];
  return cross(m.positions[m.indices[3 * t + 1]] - p, m.positions[m.indices[3 * t + 2]] - p);
}

// A closed, stretched tetrahedron sharing vertices by index, with UVs that are
// an affine function of the position (so interpolation can be checked exactly).
Mesh tetrahedron() {
  Mesh m;
  m.positions = {make_f3(0, 0, 0), make_f3(9, 0, 0), make_f3(0, 3, 0), make_f3(0, 0, 5)};
  for (const float3& p : m.positions)
    m.uvs.push_back(make_f2(0.1f * p.x + 0.2f * p.y, 0.3f * p.z - 0.05f * p.x));
  for (const float3& p : m.positions) m.normals.push_back(normalize(p - make_f3(1, 1, 1)));
  m.indices = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};  // outward
  m.material_ids = {4, 5, 6, 7};
  return m;
}

// Undirected edges (by vertex index) and how many triangles use each.
std::map<std::pair<uint32_t, uint32_t>, int> edge_use(const Mesh& m) {
  std::map<std::pair<uint32_t, uint32_t>, int> use;
  for (size_t t = 0; t < m.triangle_count(); ++t)
    for (int e = 0; e < 3; ++e) {
      uint32_t a = m.indices[3 * t + size_t(e)], b = m.indices[3 * t + size_t(e + 1) % 3];
      use[{std::min(a, b), std::max(a, b)}] += 1;
    }
  return use;
}

void expect_closed(const Mesh& m) {
  for (const auto& [edge, count] : edge_use(m))
    ASSERT_EQ(count, 2) << "edge " << edge.first << "-" << edge.second << " is not shared by two triangles";
}

void expect_affine_uvs(const Mesh& m) {
  for (size_t i = 0; i < m.positions.size(); ++i) {
    const float3 p = m.positions[i];
    EXPECT_NEAR(m.uvs[i].x, 0.1f * p.x + 0.2f * p.y, 1e-4f);
    EXPECT_NEAR(m.uvs[i].y, 0.3f * p.z - 0.05f * p.x, 1e-4f);
  }
}

float longest_edge(const Mesh& m) {
  float longest = 0.0f;
  for (size_t t = 0; t < m.triangle_count(); ++t)
    for (int e = 0; e < 3; ++e)
      longest = std::fmax(longest, length(m.positions[m.indices[3 * t + size_t(e)]] -
                                          m.positions[m.indices[3 * t + size_t(e + 1) % 3]]));
  return longest;
}

}  // namespace

TEST(MeshOps, SubdivideFlatCountsAreaAndTopology) {
  const Mesh base = tetrahedron();
  const double a0 = area(base);
  for (int level = 0; level <= 4; ++level) {
    const Mesh m = subdivide_flat(base, level);
    EXPECT_EQ(m.triangle_count(), base.triangle_count() << (2 * level));
    EXPECT_NEAR(area(m), a0, 1e-5 * a0);
    // A closed genus-0 mesh with shared midpoints: V = 2 + F / 2 (Euler).
    EXPECT_EQ(m.positions.size(), 2 + m.triangle_count() / 2);
    expect_closed(m);
    expect_affine_uvs(m);
    ASSERT_EQ(m.material_ids.size(), m.triangle_count());
    ASSERT_EQ(m.normals.size(), m.positions.size());
    for (const float3& n : m.normals) EXPECT_NEAR(length(n), 1.0f, 1e-5f);
  }
}

TEST(MeshOps, SubdivideFlatKeepsMaterialsAndOrientation) {
  const Mesh base = tetrahedron();
  const Mesh m = subdivide_flat(base, 2);
  // Level 2: the 16 grandchildren of triangle t are triangles 16t .. 16t+15.
  for (size_t t = 0; t < m.triangle_count(); ++t) {
    const size_t parent = t / 16;
    EXPECT_EQ(m.material_ids[t], base.material_ids[parent]);
    EXPECT_GT(dot(face_normal(m, t), face_normal(base, parent)), 0.0f) << "child " << t << " flipped";
  }
}

TEST(MeshOps, SplitLongEdgesBoundsEdgesAndStaysClosed) {
  const Mesh base = tetrahedron();
  for (float max_edge : {4.0f, 1.0f, 0.37f}) {
    const Mesh m = split_long_edges(base, max_edge);
    EXPECT_LE(longest_edge(m), max_edge * (1.0f + 1e-5f)) << "max_edge " << max_edge;
    EXPECT_NEAR(area(m), area(base), 1e-4 * area(base));
    expect_closed(m);  // every marked edge was split on both sides: no T-junctions
    expect_affine_uvs(m);
    ASSERT_EQ(m.material_ids.size(), m.triangle_count());
    // Each output triangle lies in one input face: same plane orientation.
    for (size_t t = 0; t < m.triangle_count(); ++t) {
      const float3 n = normalize(face_normal(m, t));
      bool in_a_face = false;
      for (size_t f = 0; f < base.triangle_count(); ++f)
        if (base.material_ids[f] == m.material_ids[t] && dot(n, normalize(face_normal(base, f))) > 0.9999f)
          in_a_face = true;
      EXPECT_TRUE(in_a_face) << "triangle " << t;
    }
  }
}

TEST(MeshOps, SplitLongEdgesRandomTriangles) {
  std::mt19937 rng(12345);
  std::uniform_real_distribution<float> coord(-10.0f, 10.0f);
  Mesh m;
  for (int t = 0; t < 50; ++t) {
    for (int k = 0; k < 3; ++k) {
      m.indices.push_back(uint32_t(m.positions.size()));
      m.positions.push_back(make_f3(coord(rng), coord(rng), coord(rng) * (t % 5 == 0 ? 0.01f : 1.0f)));
    }
  }
  const float max_edge = 1.5f;
  const Mesh s = split_long_edges(m, max_edge);
  EXPECT_GT(s.triangle_count(), m.triangle_count());
  EXPECT_LE(longest_edge(s), max_edge * (1.0f + 1e-5f));
  EXPECT_NEAR(area(s), area(m), 1e-4 * area(m));
}

TEST(MeshOps, SplitLongEdgesAcrossASeam) {
  // Two triangles sharing an edge by position only (duplicated vertices, as at
  // a UV seam): the edge must be split at the same points from both sides.
  Mesh m;
  m.positions = {make_f3(0, 0, 0), make_f3(8, 0, 0), make_f3(4, 1, 0),
                 make_f3(0, 0, 0), make_f3(8, 0, 0), make_f3(4, -7, 0)};
  m.indices = {0, 1, 2, 4, 3, 5};
  const Mesh s = split_long_edges(m, 1.0f);
  std::set<float> upper, lower;  // x of the vertices used on the seam y = 0, per side
  for (size_t t = 0; t < s.triangle_count(); ++t) {
    float cy = 0.0f;
    for (int k = 0; k < 3; ++k) cy += s.positions[s.indices[3 * t + size_t(k)]].y;
    for (int k = 0; k < 3; ++k) {
      const float3 p = s.positions[s.indices[3 * t + size_t(k)]];
      if (p.y == 0.0f) (cy > 0.0f ? upper : lower).insert(p.x);
    }
  }
  EXPECT_GT(upper.size(), 8u);
  EXPECT_EQ(upper, lower);
}

TEST(MeshOps, SplitLongEdgesEdgeCases) {
  const Mesh base = tetrahedron();
  EXPECT_EQ(split_long_edges(base, 0.0f).indices, base.indices);
  EXPECT_EQ(split_long_edges(base, -1.0f).indices, base.indices);
  EXPECT_EQ(split_long_edges(base, 100.0f).indices, base.indices);     // nothing longer
  EXPECT_THROW(split_long_edges(base, 1e-4f), std::invalid_argument);  // billions of triangles
}

TEST(MeshOps, DropBadTriangles) {
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  Mesh m;
  m.positions = {make_f3(0, 0, 0),   make_f3(1, 0, 0), make_f3(0, 1, 0), make_f3(nan, 0, 0),
                 make_f3(0, inf, 0), make_f3(2, 0, 0), make_f3(1, 1, 1)};
  m.indices = {0, 1, 2,   // good
               0, 1, 3,   // NaN vertex
               0, 4, 2,   // Inf vertex
               0, 1, 5,   // collinear: zero area
               1, 1, 2,   // repeated vertex
               0, 2, 99,  // index out of range
               2, 1, 6};  // good
  m.material_ids = {10, 11, 12, 13, 14, 15, 16};
  EXPECT_TRUE(triangle_is_valid(m, 0));
  EXPECT_FALSE(triangle_is_valid(m, 3));
  EXPECT_EQ(drop_bad_triangles(m), 5u);
  ASSERT_EQ(m.triangle_count(), 2u);
  EXPECT_EQ(m.indices, (std::vector<uint32_t>{0, 1, 2, 2, 1, 6}));
  EXPECT_EQ(m.material_ids, (std::vector<int32_t>{10, 16}));
  EXPECT_EQ(drop_bad_triangles(m), 0u);
}
