// Surface-space displacement (displacement mapping, as Cycles does it): the
// base triangle moved along its interpolated vertex normal by d, read at the
// base point under each surface point: an image's (height - midlevel) scale
// at its UV (height_map.h), or a procedural operator at its position.
//
// The shell. Vertex k of a triangle moves to P_k + d N_k, so the layer of
// all points at displacement d is the triangle (P_k + d N_k): the shell
// between the layers at the scene's lowest and highest displacement,
// layer_lo and layer_hi, is a prism with these six corners. A point of it
// has barycentric weights w over the base triangle and a layer parameter s in
// [0, 1] (d = layer_lo + s (layer_hi - layer_lo)). The prism is cut into
// three tetrahedra, and inside each the map from a point to (w, s) is the
// affine one that is exact at its corners (Thonat et al. 2021; shell mapping).
// The cut: with the vertices ordered a < b < c by position (x, then y, then
// z), the tetrahedra are (a0 b0 c0 c1), (a0 b0 b1 c1), (a0 a1 b1 c1), corner
// 0 being the bottom layer, 1 the top: each side quad is split along the
// diagonal from its lower-id bottom corner to its higher-id top corner, the
// same diagonal the neighbour sharing that side picks, so neighbouring
// prisms meet without gaps or overlaps.
//
// The surface is where g = d(w, s) - d(w) is zero, d(w, s) the layer's
// displacement and d(w) the height at w. Along a ray inside one
// tetrahedron, w and s are affine in the ray distance, so the image's UV is
// too: the ray is a straight line in texture space against a linear height,
// searched front to back with bounds over sub-segments (the min-max pyramid,
// or the operator's range over a box) and, in a single bilinear cell,
// solved as the quadratic it is. Every root of this affine map found is a
// root, and none is missed. The affine map is exact only at the tetrahedra's
// corners: each root is then moved to the exact map, P(w) + d(w) N(w) with N
// the linearly interpolated vertex normal (shell_map_exact.h).
//
// Where the vertex normals are the face normal (a flat quad) the affine map
// is exact and the surface is the heightfield P(w) + d(w) n.
#pragma once
#include "displacement.h"
#include "height_map.h"
#include "marcher.h"
#include "primitive.h"

#define SDF_SURFACE_NO_MAP 0xffffffffu

// Corners: bottom a b c (layer_lo), top a b c (layer_hi), a < b < c by
// position, corner i being vertex i % 3 of layer i / 3. Every tetrahedron
// has corner a0 (w = (1, 0, 0), s = 0), so each is stored as the gradients
// of w_a, w_b and s from there (made on the host in double): w_a = 1 +
// g_a . (x - a0), w_b = g_b . (x - a0), s = g_s . (x - a0), w_c = 1 - w_a -
// w_b. Weights from gradients of length 1 / (triangle size) keep float's
// digits in a thin shell, where the corners' barycentric rows (length
// 1 / thickness) would lose them. A flat tetrahedron has g_s = 0.
struct SurfacePrism {
  float a0[3];          // corner a0
  float grad[3][9];     // per tetrahedron: g_a xyz, g_b xyz, g_s xyz
  float d_lo, d_hi;     // the range of d over this triangle: its surface lies between these layers
  uint32_t prim;        // the packed primitive; its UVs are KernelSurface::prim_uvs'
  uint32_t map;         // KernelHeightMap index, or SDF_SURFACE_NO_MAP: the procedural operator
  uint32_t order;       // the prim's vertex (0..2) of a, b, c in bits 0-1, 2-3, 4-5
  uint32_t pad;
};

// The contract's part for surface space (KernelData::surface): one prism per
// displaced prim, the height maps with their texel and min-max pools, and the
// shell's layer range. All null / 0 in world space.
struct KernelSurface {
  const SDF_GLOBAL SurfacePrism* prisms;
  const SDF_GLOBAL uint32_t* prim_prisms;  // per prim: its prism, or SDF_SURFACE_NO_PRISM
  const SDF_GLOBAL KernelHeightMap* maps;
  const SDF_GLOBAL float* texels;
  const SDF_GLOBAL float* minmax;
  uint32_t prism_count, map_count;
  float layer_lo, layer_hi;
  // The packing's UVs (6 floats per prim, its vertex order; null: all 0),
  // which the maps are read at and the prisms' ranges were taken at: the
  // packing keeps this buffer as long as the prisms (update_shading).
  const SDF_GLOBAL float* prim_uvs;
};
#define SDF_SURFACE_NO_PRISM 0xffffffffu

// What one prism's search reads besides the prism.
struct SurfaceShell {
  const SDF_GLOBAL KernelHeightMap* maps;
  const SDF_GLOBAL float* texels;
  const SDF_GLOBAL float* minmax;
  const SDF_GLOBAL OctaveTable* octaves;
  DisplacementParams op;  // the procedural operator (where a prism has no map)
  float layer_lo, layer_hi;
  const SDF_GLOBAL float* prim_uvs;  // KernelSurface::prim_uvs
  // The prism's texture coordinates of a, b, c, read from prim_uvs once a
  // call needs them (load_prism_uvs): most calls miss every tetrahedron.
  float2 uv[3];
};

SDF_DEVICE uint32_t prism_prim_vertex(const SDF_GLOBAL SurfacePrism& pr, int k) { return (pr.order >> (2 * k)) & 3u; }

// Corner indices of tetrahedron k (0..2): corner i is vertex i % 3 of layer
// i / 3 (the host builds the gradients from them).
SDF_DEVICE int prism_tet_corner(int tet, int j) {
  // (a0 b0 c0 c1), (a0 b0 b1 c1), (a0 a1 b1 c1)
  const int t0 = 0 | 1 << 4 | 2 << 8 | 5 << 12, t1 = 0 | 1 << 4 | 4 << 8 | 5 << 12, t2 = 0 | 3 << 4 | 4 << 8 | 5 << 12;
  int packed = tet == 0 ? t0 : (tet == 1 ? t1 : t2);
  return (packed >> (4 * j)) & 15;
}

// One tetrahedron's affine map (see SurfacePrism).
struct TetFrame {
  float3 a0;
  float3 g_a, g_b, g_s;
  int tet;
  bool valid;
};

SDF_DEVICE TetFrame make_tet_frame(const SDF_GLOBAL SurfacePrism& pr, int tet) {
  TetFrame f;
  const SDF_GLOBAL float* g = pr.grad[tet];
  f.a0 = make_f3(pr.a0[0], pr.a0[1], pr.a0[2]);
  f.g_a = make_f3(g[0], g[1], g[2]);
  f.g_b = make_f3(g[3], g[4], g[5]);
  f.g_s = make_f3(g[6], g[7], g[8]);
  f.tet = tet;
  f.valid = dot(f.g_s, f.g_s) > 0.0f;
  return f;
}

// (w_a, w_b, w_c, s) from the gradients' dot products with x - a0 (ra, rb, rs).
SDF_DEVICE float4 coords_from_dots(float ra, float rb, float rs) {
  return make_f4(1.0f + ra, rb, -(ra + rb), rs);
}

SDF_DEVICE float4 tet_point_coords(const SDF_PRIVATE TetFrame& f, float3 x) {
  float3 r = x - f.a0;
  return coords_from_dots(dot(f.g_a, r), dot(f.g_b, r), dot(f.g_s, r));
}

// The barycentric weights of the tetrahedron's four corners at coords c
// (all >= 0 inside it): (a0 b0 c0 c1): w_a, w_b, w_c - s, s; (a0 b0 b1 c1):
// w_a, w_b + w_c - s, s - w_c, w_c; (a0 a1 b1 c1): 1 - s, s - w_b - w_c,
// w_b, w_c. Linear in c, so it maps slopes too (pass unit = 0).
SDF_DEVICE void tet_betas(int tet, float4 c, float unit, SDF_PRIVATE float* beta) {
  if (tet == 0) {
    beta[0] = c.x, beta[1] = c.y, beta[2] = c.z - c.w, beta[3] = c.w;
  } else if (tet == 1) {
    beta[0] = c.x, beta[1] = c.y + c.z - c.w, beta[2] = c.w - c.z, beta[3] = c.z;
  } else {
    beta[0] = unit - c.w, beta[1] = c.w - c.y - c.z, beta[2] = c.y, beta[3] = c.z;
  }
}

// Gradients (world) of w_a, w_b, w_c and s inside the tetrahedron.
SDF_DEVICE void tet_gradients(const SDF_PRIVATE TetFrame& f, SDF_PRIVATE float3* grad_w, SDF_PRIVATE float3& grad_s) {
  grad_w[0] = f.g_a;
  grad_w[1] = f.g_b;
  grad_w[2] = -(f.g_a + f.g_b);
  grad_s = f.g_s;
}

// --- the height under a point -------------------------------------------------

// The UVs of a, b, c from the prim's (prim_uvs may be null: all 0).
SDF_DEVICE void load_prism_uvs(const SDF_GLOBAL float* prim_uvs, const SDF_GLOBAL SurfacePrism& pr,
                               SDF_PRIVATE float2* uv) {
  for (int j = 0; j < 3; ++j) {
    const uint32_t i = 6u * pr.prim + 2u * prism_prim_vertex(pr, j);
    uv[j] = prim_uvs != 0 ? make_f2(prim_uvs[i], prim_uvs[i + 1u]) : make_f2(0.0f, 0.0f);
  }
}

SDF_DEVICE float2 prism_uv(const SDF_PRIVATE SurfaceShell& sh, float wa, float wb, float wc) {
  return make_f2(sh.uv[0].x * wa + sh.uv[1].x * wb + sh.uv[2].x * wc,
                 sh.uv[0].y * wa + sh.uv[1].y * wb + sh.uv[2].y * wc);
}

// The base point (the prim's own vertices, which are the bottom layer moved
// back to d = 0).
SDF_DEVICE float3 prism_base_vertex(const SDF_GLOBAL SurfacePrism& pr, const SDF_GLOBAL PackedPrimitive& prim, int k) {
  return prim_vertex(prim, prism_prim_vertex(pr, k));
}

// d(w) and its derivatives by w_a, w_b, w_c (the weights taken as free).
SDF_DEVICE float prism_height(const SDF_PRIVATE SurfaceShell& sh, const SDF_GLOBAL SurfacePrism& pr,
                              const SDF_GLOBAL PackedPrimitive& prim, float wa, float wb, float wc,
                              SDF_PRIVATE float* dd_dw) {
  if (pr.map != SDF_SURFACE_NO_MAP) {
    const SDF_GLOBAL KernelHeightMap& m = sh.maps[pr.map];
    float2 uv = prism_uv(sh, wa, wb, wc);
    float dx, dy;
    float2 x = map_texel_coords(m, uv);
    float h = height_at(sh.texels, m, x.x, x.y, dx, dy);
    for (int k = 0; k < 3; ++k)
      dd_dw[k] = m.scale * (dx * float(m.width) * sh.uv[k].x + dy * float(m.height) * sh.uv[k].y);
    return height_displacement(m, h);
  }
  float3 a = prism_base_vertex(pr, prim, 0), b = prism_base_vertex(pr, prim, 1), c = prism_base_vertex(pr, prim, 2);
  float3 g;
  DisplacementParams op = sh.op;
  float h = displacement_eval_grad(op, a * wa + b * wb + c * wc, g);
  dd_dw[0] = dot(g, a);
  dd_dw[1] = dot(g, b);
  dd_dw[2] = dot(g, c);
  return h;
}
