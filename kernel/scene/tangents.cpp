#include "scene/tangents.h"

#include <cmath>

namespace sdf {

namespace {

bool finite3(float3 v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

}  // namespace

std::vector<float4> mesh_vertex_tangents(const Mesh& mesh) {
  const size_t n = mesh.positions.size();
  if (mesh.uvs.size() != n) return {};
  if (mesh.tangents.size() == n) return mesh.tangents;
  std::vector<float3> t_sum(n, make_f3(0.0f)), b_sum(n, make_f3(0.0f)), n_sum(n, make_f3(0.0f));
  for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
    const uint32_t i[3] = {mesh.indices[t], mesh.indices[t + 1], mesh.indices[t + 2]};
    if (i[0] >= n || i[1] >= n || i[2] >= n) continue;
    const float3 e1 = mesh.positions[i[1]] - mesh.positions[i[0]], e2 = mesh.positions[i[2]] - mesh.positions[i[0]];
    const float du1 = mesh.uvs[i[1]].x - mesh.uvs[i[0]].x, dv1 = mesh.uvs[i[1]].y - mesh.uvs[i[0]].y;
    const float du2 = mesh.uvs[i[2]].x - mesh.uvs[i[0]].x, dv2 = mesh.uvs[i[2]].y - mesh.uvs[i[0]].y;
    const float3 face = cross(e1, e2);
    const float area = length(face);
    const float r = du1 * dv2 - du2 * dv1;
    if (!(area > 0.0f) || !(std::fabs(r) > 1e-20f)) continue;
    // dp/du and dp/dv from p - p0 = dp/du (u - u0) + dp/dv (v - v0).
    const float3 dpdu = (e1 * dv2 - e2 * dv1) / r, dpdv = (e2 * du1 - e1 * du2) / r;
    if (!finite3(dpdu) || !finite3(dpdv)) continue;
    // glTF's v grows downwards in the image and the map's +Y is up: -dp/dv.
    const float3 tu = normalize(dpdu) * area, bv = normalize(dpdv) * -area;
    for (uint32_t k : i) {
      t_sum[k] += tu;
      b_sum[k] += bv;
      n_sum[k] += face;
    }
  }
  std::vector<float4> out(n, make_f4(0.0f, 0.0f, 0.0f, 1.0f));
  const bool has_normals = mesh.normals.size() == n;
  for (size_t v = 0; v < n; ++v) {
    float3 nv = has_normals ? mesh.normals[v] : n_sum[v];
    if (!(dot(nv, nv) > 1e-30f) || !finite3(nv)) continue;
    nv = normalize(nv);
    float3 t = t_sum[v] - nv * dot(nv, t_sum[v]);
    if (!(dot(t, t) > 1e-30f)) continue;
    t = normalize(t);
    const float w = dot(cross(nv, t), b_sum[v]) < 0.0f ? -1.0f : 1.0f;
    out[v] = make_f4(t.x, t.y, t.z, w);
  }
  return out;
}

}  // namespace sdf
