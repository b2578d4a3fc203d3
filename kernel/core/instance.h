// Instances in the kernel contract: a mesh's prims (and their pieces or
// prisms) stored once in object space, drawn at several places by a table of
// transforms. Every device traces the same way: the world ray goes into the
// instance's object space with a unit direction (the marchers and the
// prisms' search assume one), the item is intersected there, and the hit's
// distance, normals and epsilon come back to world space here.
#pragma once
#include "math.h"
#include "surface_hit.h"

#define SDF_NO_INSTANCE 0xffffffffu

// Row-major 3x4 transforms (the last column the translation).
struct KernelInstance {
  float to_world[12];   // object to world
  float to_object[12];  // its inverse
  uint32_t bvh_root;    // the portable BVH's node of the instanced mesh (bvh.h)
  uint32_t mesh;        // the packed prims' object index of the instanced mesh
  float world_scale;    // an upper bound of |to_world v| / |v|: object lengths to world
  uint32_t mirrored;    // 1: to_world's determinant is negative (bitangents flip)
};

SDF_DEVICE float3 xform_point(const SDF_GLOBAL float* m, float3 p) {
  return make_f3(m[0] * p.x + m[1] * p.y + m[2] * p.z + m[3], m[4] * p.x + m[5] * p.y + m[6] * p.z + m[7],
                 m[8] * p.x + m[9] * p.y + m[10] * p.z + m[11]);
}

SDF_DEVICE float3 xform_vector(const SDF_GLOBAL float* m, float3 v) {
  return make_f3(m[0] * v.x + m[1] * v.y + m[2] * v.z, m[4] * v.x + m[5] * v.y + m[6] * v.z,
                 m[8] * v.x + m[9] * v.y + m[10] * v.z);
}

// A normal (or a gradient) goes by the inverse transpose: inv is the inverse
// of the transform the points take.
SDF_DEVICE float3 xform_normal(const SDF_GLOBAL float* inv, float3 n) {
  return make_f3(inv[0] * n.x + inv[4] * n.y + inv[8] * n.z, inv[1] * n.x + inv[5] * n.y + inv[9] * n.z,
                 inv[2] * n.x + inv[6] * n.y + inv[10] * n.z);
}

// The ray with a unit direction, its distances rescaled to match: t_unit =
// t * length. length: |dir| (1 for the world's rays). The cone's width is a
// length, so it scales too; its spread is per unit distance and does not.
SDF_DEVICE Ray unit_length_ray(Ray r, SDF_PRIVATE float& len) {
  len = length(r.dir);
  if (!(len > 0.0f)) {
    len = 1.0f;
    return r;
  }
  r.dir = r.dir / len;
  r.tmin *= len;
  r.tmax = r.tmax < SDF_FLT_MAX ? r.tmax * len : r.tmax;
  r.cone_width *= len;
  return r;
}

// The world ray in the instance's object space, unit-direction (len as in
// unit_length_ray: object distances per world distance).
SDF_DEVICE Ray instance_ray(const SDF_GLOBAL KernelInstance& inst, Ray world, SDF_PRIVATE float& len) {
  Ray r = world;
  r.origin = xform_point(inst.to_object, world.origin);
  r.dir = xform_vector(inst.to_object, world.dir);
  return unit_length_ray(r, len);
}

// A hit finished in object space (hit.t in the object ray's distances) back
// to world space: distance, normals, grad h (a gradient, like the normals)
// and the spawn epsilon (object lengths grow by at most world_scale; the
// world position's own float resolution is added).
SDF_DEVICE void hit_to_world(const SDF_GLOBAL KernelInstance& inst, Ray world, float len,
                             SDF_PRIVATE SurfaceHit& hit) {
  hit.t = hit.t / len;
  hit.ng = normalize(xform_normal(inst.to_object, hit.ng));
  if (dot(hit.ns, hit.ns) > 0.0f) hit.ns = normalize(xform_normal(inst.to_object, hit.ns));
  hit.grad_h = xform_normal(inst.to_object, hit.grad_h);
  float3 p = ray_at(world, hit.t);
  hit.eps = hit.eps * inst.world_scale + 4e-7f * max_component(abs(p));
}

// The world-space area of a prim's triangle with edges e1, e2 (object space
// under an instance).
SDF_DEVICE float instance_area2(const SDF_GLOBAL KernelInstance* instances, uint32_t instance, float3 e1, float3 e2) {
  if (instance == SDF_NO_INSTANCE || instances == 0) return length(cross(e1, e2));
  const SDF_GLOBAL KernelInstance& inst = instances[instance];
  return length(cross(xform_vector(inst.to_world, e1), xform_vector(inst.to_world, e2)));
}
