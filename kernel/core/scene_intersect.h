// Scene queries every backend shares: one BVH item's intersection (the
// Embree callbacks and the Metal intersection function call it too), the
// finishing of a closest hit into the integrator's SurfaceHit, and the
// portable device's traversal of the contract's flattened BVH (bvh.h) with
// an explicit stack (no recursion, as GPUs need).
#pragma once
#include "bvh.h"
#include "kernel_data.h"
#include "shell_piece.h"
#include "surface_prism_intersect.h"
#include "surface_hit.h"

// Work done by one query, for the render stats.
struct TraceCounts {
  uint32_t steps;  // field evaluations of the marcher
  uint32_t calls;  // marched items tested (pieces and whole prims; not plain triangles)
};

SDF_DEVICE TraceCounts make_trace_counts() {
  TraceCounts c;
  c.steps = 0u;
  c.calls = 0u;
  return c;
}

SDF_DEVICE RayHSample make_ray_h_sample() {
  RayHSample s;
  s.t = 0.0f;
  s.h = 0.0f;
  s.valid = 0;
  return s;
}

// What the prisms' search reads, copied out of the contract (the UVs are
// the prism's to load).
SDF_DEVICE SurfaceShell make_surface_shell(const SDF_GLOBAL KernelData& kd) {
  SurfaceShell sh;
  sh.maps = kd.surface.maps;
  sh.texels = kd.surface.texels;
  sh.minmax = kd.surface.minmax;
  sh.octaves = kd.octaves;
  sh.op = SDF_LOAD(DisplacementParams, kd.intersect.disp);
  sh.layer_lo = kd.surface.layer_lo;
  sh.layer_hi = kd.surface.layer_hi;
  sh.prim_uvs = kd.surface.prim_uvs;
  return sh;
}

// The surface prism of a prim, or SDF_SURFACE_NO_PRISM.
SDF_DEVICE uint32_t prim_surface_prism(const SDF_GLOBAL KernelData& kd, uint32_t prim) {
  return kd.surface.prim_prisms != 0 && kd.march_displaced != 0u ? kd.surface.prim_prisms[prim] : SDF_SURFACE_NO_PRISM;
}

// A march's outcome as intersect_item reports it.
SDF_DEVICE bool report_item_march(MarchResult r, HitHint found, SDF_PRIVATE float& t,
                                  SDF_PRIVATE HitHint& hint, SDF_PRIVATE TraceCounts& counts) {
  counts.calls += 1u;
  counts.steps += uint32_t(r.steps);
  if (!r.hit) return false;
  t = r.t;
  hint = found;
  return true;
}

SDF_DEVICE bool item_is_skipped(const SDF_GLOBAL KernelData& kd, uint32_t item, Ray ray) {
  return ray.skip_flags != 0u && (kd.prims[bvh_item_prim(kd, item)].flags & ray.skip_flags) != 0u;
}

// intersect_item for a shell piece past its first test, on the span that
// test found; ms is the settings copy that test read.
SDF_DEVICE bool intersect_piece_item(const SDF_GLOBAL KernelData& kd, uint32_t item, Ray ray, bool any_hit,
                                     MarchSettings ms, PieceSpan span, SDF_PRIVATE RayHSample& known,
                                     SDF_PRIVATE float& t, SDF_PRIVATE HitHint& hint,
                                     SDF_PRIVATE TraceCounts& counts) {
  if (item_is_skipped(kd, item, ray)) return false;
  // The core takes its parameters by thread reference: copies out of the
  // contract (device memory on a GPU).
  DisplacementParams d = SDF_LOAD(DisplacementParams, kd.intersect.disp);
  ms.any_hit = any_hit ? 1 : 0;
  MarchResult r = march_shell_piece(kd.intersect.de_kind, d, kd.octaves, ms, kd.prims,
                                    kd.pieces[bvh_item_index(item)], kd.piece_planes, ray, span, known);
  return report_item_march(r, make_hit_hint(), t, hint, counts);
}

// intersect_item for every other item: triangles, surface prisms, whole prims.
SDF_DEVICE bool intersect_item_inside(const SDF_GLOBAL KernelData& kd, uint32_t item, Ray ray, bool any_hit,
                                      SDF_PRIVATE float& t, SDF_PRIVATE HitHint& hint,
                                      SDF_PRIVATE TraceCounts& counts) {
  uint32_t kind = bvh_item_kind(item), index = bvh_item_index(item);
  if (item_is_skipped(kd, item, ray)) return false;
  if (kind == SDF_BVH_ITEM_TRIANGLE) {
    const SDF_GLOBAL PackedPrimitive& p = kd.prims[index];
    float th = intersect_triangle(ray, prim_v0(p), prim_v1(p), prim_v2(p));
    if (th < 0.0f) return false;
    t = th;
    hint = make_hit_hint();
    return true;
  }
  MarchResult r;
  HitHint found = make_hit_hint();
  if (kind == SDF_BVH_ITEM_SURFACE) {
    MarchSettings ms = SDF_LOAD(MarchSettings, kd.intersect.march);
    ms.any_hit = any_hit ? 1 : 0;
    const SDF_GLOBAL SurfacePrism& pr = kd.surface.prisms[index];
    r = intersect_surface_prism(make_surface_shell(kd), pr, kd.prims[pr.prim], ray, ms, found);
  } else {
    IntersectParams ip = SDF_LOAD(IntersectParams, kd.intersect);
    ip.march.any_hit = any_hit ? 1 : 0;
    r = intersect_displaced_primitive(ip, kd.prims[index], ray);
  }
  return report_item_march(r, found, t, hint, counts);
}

// The item's first surface point on the ray within (tmin, tmax) into t,
// and what finish_hit may take from it into hint (surface_hit.h).
// any_hit: occlusion, the first bracketed zero unrefined. known: the value
// of h the last marched piece left on this ray (shell_piece.h); a fresh
// make_ray_h_sample() is always correct, only slower. A ray that misses a
// shell piece's slab and half-spaces (most calls on a piece) goes back
// before the march's setup, inlined into the caller.
SDF_DEVICE_INLINE bool intersect_item(const SDF_GLOBAL KernelData& kd, uint32_t item, Ray ray, bool any_hit,
                                      SDF_PRIVATE RayHSample& known, SDF_PRIVATE float& t,
                                      SDF_PRIVATE HitHint& hint, SDF_PRIVATE TraceCounts& counts) {
  if (bvh_item_kind(item) != SDF_BVH_ITEM_PIECE)
    return intersect_item_inside(kd, item, ray, any_hit, t, hint, counts);
  PieceSpan span;
  MarchSettings ms = SDF_LOAD(MarchSettings, kd.intersect.march);
  if (!clip_ray_piece(ray, kd.pieces[bvh_item_index(item)], kd.piece_planes, ms, span)) {
    counts.calls += 1u;
    return false;
  }
  return intersect_piece_item(kd, item, ray, any_hit, ms, span, known, t, hint, counts);
}

// Whether hits on this prim come from the marcher (its field's gradient is
// the normal) or from the closed-form triangle.
SDF_DEVICE bool hit_is_marched(const SDF_GLOBAL KernelData& kd, uint32_t prim) {
  return kd.march_displaced != 0u && prim_displaced(kd.prims[prim]);
}

// The offset rays spawned at the hit start at: the float resolution of the
// position plus, for marched hits, the marcher's tolerance there.
SDF_DEVICE float hit_epsilon(const SDF_GLOBAL KernelData& kd, float3 p, float t, Ray ray, bool marched) {
  float eps = 16.0f * kd.intersect.march.abs_eps + 4e-7f * max_component(abs(p));
  MarchSettings ms = SDF_LOAD(MarchSettings, kd.intersect.march);
  if (marched) eps += 2.0f * march_tolerance(ray, ms, t);
  return eps;
}

// Completes a closest hit (t and prim set) with its geometric normal, grad h,
// shading normal, base weights and epsilon, all in the space of `ray` (an
// instance's object space for instanced prims: finish_any_hit).
// ng_closed_form: the normal of a closed-form triangle hit (a backend's own,
// such as Embree's Ng; zero: the core's face normal).
SDF_DEVICE void finish_hit(const SDF_GLOBAL KernelData& kd, Ray ray, float3 ng_closed_form,
                           SDF_PRIVATE SurfaceHit& hit) {
  float3 p = ray_at(ray, hit.t);
  const SDF_GLOBAL PackedPrimitive& prim = kd.prims[hit.prim];
  bool marched = hit_is_marched(kd, hit.prim);
  hit.grad_h = make_f3(0.0f);
  hit.eps = hit_epsilon(kd, p, hit.t, ray, marched);
  uint32_t prism = marched ? prim_surface_prism(kd, hit.prim) : SDF_SURFACE_NO_PRISM;
  if (prism != SDF_SURFACE_NO_PRISM) {
    // Surface space: the exact shell map gives the normals and the base point.
    const SDF_GLOBAL SurfacePrism& pr = kd.surface.prisms[prism];
    SurfaceShell sh = make_surface_shell(kd);
    load_prism_uvs(sh.prim_uvs, pr, sh.uv);
    hit.ng = surface_prism_normals(sh, pr, prim, p, hit.hint, hit.ns, hit.base_w);
    return;
  }
  // Triangles and world space: the closest point of the base triangle.
  TriangleClosest c = prim_closest_point(prim, p);
  hit.base_w = make_f3(c.wa, c.wb, c.wc);
  if (marched) {
    IntersectParams ip = SDF_LOAD(IntersectParams, kd.intersect);
    hit.ng = displaced_hit_normal(ip, prim, p, c, hit.grad_h);
    hit.ns = field_shading_normal(kd.intersect.de_kind, prim, p, c, hit.ng, hit.grad_h);
    return;
  }
  bool given = dot(ng_closed_form, ng_closed_form) > 0.0f;
  hit.ng = given ? normalize(ng_closed_form) : prim_face_normal(prim);
  hit.ns = hit.ng;
  if (!prim_has_normals(prim)) return;
  // The vertex normals interpolated at the hit.
  float3 n = decode_octahedral(prim.n0) * c.wa + decode_octahedral(prim.n1) * c.wb +
             decode_octahedral(prim.n2) * c.wc;
  if (dot(n, n) > 1e-12f) hit.ns = normalize(n);
}

// finish_hit for a hit in world space (hit.t a world distance): through its
// instance's object space when it has one.
SDF_DEVICE void finish_any_hit(const SDF_GLOBAL KernelData& kd, Ray ray, float3 ng_closed_form,
                               SDF_PRIVATE SurfaceHit& hit) {
  if (hit.instance == SDF_NO_INSTANCE || hit.instance >= kd.instance_count) {
    hit.instance = SDF_NO_INSTANCE;
    finish_hit(kd, ray, ng_closed_form, hit);
    return;
  }
  const SDF_GLOBAL KernelInstance& inst = kd.instances[hit.instance];
  float len;
  Ray object_ray = instance_ray(inst, ray, len);
  hit.t *= len;
  finish_hit(kd, object_ray, ng_closed_form, hit);
  hit_to_world(inst, ray, len, hit);
}

// The shading normal (finish_hit's) turned to ng's side. p is not needed any
// more; kept so every backend's tracer keeps one signature.
SDF_DEVICE float3 hit_shading_normal(const SDF_GLOBAL KernelData& kd, SurfaceHit hit, float3 p) {
  (void)kd;
  (void)p;
  if (!(dot(hit.ns, hit.ns) > 0.0f)) return hit.ng;
  return dot(hit.ns, hit.ng) >= 0.0f ? hit.ns : -hit.ns;
}

// --- the portable traversal -------------------------------------------------

// 1 / d per axis, with zeros replaced by a huge value of their sign: the slab
// test then gives +-inf-like distances, never NaN.
SDF_DEVICE float3 safe_inverse_dir(float3 d) {
  const float tiny = 1e-30f, huge = 1e30f;
  return make_f3(fabsf(d.x) > tiny ? 1.0f / d.x : (d.x >= 0.0f ? huge : -huge),
                 fabsf(d.y) > tiny ? 1.0f / d.y : (d.y >= 0.0f ? huge : -huge),
                 fabsf(d.z) > tiny ? 1.0f / d.z : (d.z >= 0.0f ? huge : -huge));
}

// Entry distance of child c's box on [tmin, tmax], or false. The exit is
// widened by 2 gamma(3) (pbrt's bound on the slab test's rounding), so a box
// that holds a surface point is never culled by round-off.
SDF_DEVICE bool bvh_child_hit(const SDF_GLOBAL BvhNode& node, int c, float3 org, float3 inv, float tmin, float tmax,
                              SDF_PRIVATE float& t_enter) {
  const SDF_GLOBAL float* b = node.child_bounds + 6 * c;
  float tx0 = (b[0] - org.x) * inv.x, tx1 = (b[3] - org.x) * inv.x;
  float ty0 = (b[1] - org.y) * inv.y, ty1 = (b[4] - org.y) * inv.y;
  float tz0 = (b[2] - org.z) * inv.z, tz1 = (b[5] - org.z) * inv.z;
  float t0 = max_f(max_f(min_f(tx0, tx1), min_f(ty0, ty1)), max_f(min_f(tz0, tz1), tmin));
  float t1 = min_f(min_f(max_f(tx0, tx1), max_f(ty0, ty1)), min_f(max_f(tz0, tz1), tmax));
  t_enter = t0;
  return t0 <= t1 * 1.0000004f;
}

// Instance items at the top level: the ray goes on in the instanced mesh's
// own BVH (InstanceVisit<true>, defined below the traversal). A template
// rather than a call back into traverse_nodes: MSL has no recursion.
template <bool kTopLevel>
struct InstanceVisit {
  static SDF_DEVICE bool visit(const SDF_GLOBAL KernelData&, uint32_t, SDF_PRIVATE Ray&, bool, SDF_PRIVATE SurfaceHit&,
                               SDF_PRIVATE TraceCounts&) {
    return false;  // a mesh's own BVH holds no instances
  }
};
template <>
struct InstanceVisit<true> {
  static SDF_DEVICE bool visit(const SDF_GLOBAL KernelData& kd, uint32_t instance, SDF_PRIVATE Ray& ray, bool any_hit,
                               SDF_PRIVATE SurfaceHit& hit, SDF_PRIVATE TraceCounts& counts);
};

// Closest (any_hit false) or any hit (true) of the ray in the tree under
// node `root`; hit.t, hit.prim and hit.instance set for a closest hit (not
// finished: finish_any_hit does that), ray.tmax lowered to it.
template <bool kTopLevel>
SDF_DEVICE bool traverse_nodes(const SDF_GLOBAL KernelData& kd, uint32_t root, SDF_PRIVATE Ray& ray, bool any_hit,
                               SDF_PRIVATE SurfaceHit& hit, SDF_PRIVATE TraceCounts& counts) {
  float3 inv = safe_inverse_dir(ray.dir);
  int32_t stack_child[SDF_BVH_STACK_SIZE];
  uint32_t stack_count[SDF_BVH_STACK_SIZE];
  float stack_t[SDF_BVH_STACK_SIZE];
  int sp = 0;
  stack_child[0] = int32_t(root);
  stack_count[0] = 0u;
  stack_t[0] = ray.tmin;
  sp = 1;
  bool found = false;
  RayHSample known = make_ray_h_sample();
  while (sp > 0) {
    --sp;
    int32_t child = stack_child[sp];
    if (stack_t[sp] > ray.tmax) continue;  // a closer hit since it was pushed
    if (child < 0) {
      uint32_t first = uint32_t(~child), count = stack_count[sp];
      for (uint32_t i = 0u; i < count; ++i) {
        uint32_t item = kd.bvh_items[first + i];
        if (kTopLevel && bvh_item_kind(item) == SDF_BVH_ITEM_INSTANCE) {
          if (!InstanceVisit<kTopLevel>::visit(kd, bvh_item_index(item), ray, any_hit, hit, counts)) continue;
          if (any_hit) return true;
          found = true;
          continue;
        }
        float t;
        HitHint hint;
        if (!intersect_item(kd, item, ray, any_hit, known, t, hint, counts)) continue;
        if (any_hit) return true;
        ray.tmax = t;
        hit.t = t;
        hit.hint = hint;
        hit.prim = bvh_item_prim(kd, item);
        hit.instance = SDF_NO_INSTANCE;
        found = true;
      }
      continue;
    }
    const SDF_GLOBAL BvhNode& node = kd.bvh_nodes[child];
    float ta = 0.0f, tb = 0.0f;
    bool ha = node.count[0] != 0u || node.child[0] >= 0 ? bvh_child_hit(node, 0, ray.origin, inv, ray.tmin, ray.tmax, ta)
                                                         : false;
    bool hb = node.count[1] != 0u || node.child[1] >= 0 ? bvh_child_hit(node, 1, ray.origin, inv, ray.tmin, ray.tmax, tb)
                                                         : false;
    // Push the far child first so the near one is popped next.
    int first = (ha && hb && tb < ta) ? 1 : 0;
    for (int k = 1; k >= 0; --k) {
      int c = k == 0 ? first : 1 - first;
      bool h = c == 0 ? ha : hb;
      if (!h || sp >= SDF_BVH_STACK_SIZE) continue;
      stack_child[sp] = node.child[c];
      stack_count[sp] = node.count[c];
      stack_t[sp] = c == 0 ? ta : tb;
      ++sp;
    }
  }
  return found;
}

// The instance's mesh in its object space (a unit-direction ray, instance.h);
// a hit comes back as a world distance.
SDF_DEVICE bool InstanceVisit<true>::visit(const SDF_GLOBAL KernelData& kd, uint32_t instance, SDF_PRIVATE Ray& ray,
                                           bool any_hit, SDF_PRIVATE SurfaceHit& hit,
                                           SDF_PRIVATE TraceCounts& counts) {
  if (instance >= kd.instance_count) return false;
  const SDF_GLOBAL KernelInstance& inst = kd.instances[instance];
  float len;
  Ray object_ray = instance_ray(inst, ray, len);
  if (!traverse_nodes<false>(kd, inst.bvh_root, object_ray, any_hit, hit, counts)) return false;
  if (any_hit) return true;
  hit.t = hit.t / len;
  hit.instance = instance;
  ray.tmax = hit.t;
  return true;
}

// Closest or any hit of the ray over the whole portable BVH.
SDF_DEVICE bool traverse_bvh(const SDF_GLOBAL KernelData& kd, Ray ray, bool any_hit, SDF_PRIVATE SurfaceHit& hit,
                             SDF_PRIVATE TraceCounts& counts) {
  if (kd.bvh_node_count == 0u) return false;
  return traverse_nodes<true>(kd, 0u, ray, any_hit, hit, counts);
}

SDF_DEVICE bool scene_intersect(const SDF_GLOBAL KernelData& kd, Ray ray, SDF_PRIVATE SurfaceHit& hit,
                                SDF_PRIVATE TraceCounts& counts) {
  if (!traverse_bvh(kd, ray, false, hit, counts)) return false;
  finish_any_hit(kd, ray, make_f3(0.0f), hit);
  return true;
}

SDF_DEVICE bool scene_occluded(const SDF_GLOBAL KernelData& kd, Ray ray, SDF_PRIVATE TraceCounts& counts) {
  SurfaceHit unused = make_surface_hit();
  return traverse_bvh(kd, ray, true, unused, counts);
}
