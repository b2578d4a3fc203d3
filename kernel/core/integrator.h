// Unidirectional path tracing with next-event estimation (NEE) and multiple
// importance sampling (MIS, power heuristic), shared by every backend.
//
// One call computes one sample of one pixel. The loop is iterative (no
// recursion, as GPUs need) and the backend supplies the tracer, duck-typed:
//
//   bool   intersect(Ray ray, SDF_PRIVATE SurfaceHit& hit) const;  // closest hit in (tmin, tmax)
//   bool   occluded(Ray ray) const;                               // any hit in (tmin, tmax)
//   float3 shading_normal(SurfaceHit hit, float3 p) const;        // unit, any orientation
//
// Path structure. Segment 0 is the camera ray; at the vertex where segment s
// ends the path adds the vertex's emission (MIS-weighted against NEE for
// s > 0), and if s < bounces it adds NEE (one light, one shadow ray) and
// samples the BSDF for segment s + 1. So `bounces` counts segments after the
// primary hit, NEE and BSDF hits end at the same path length, and bounces = 0
// renders emission and background only. Russian roulette starts after three
// bounces (s >= 3), with survival max(throughput) capped at 0.95.
//
// MIS pairs. Area lights, emissive prims and the environment map can be
// reached by both strategies and are weighted by the power heuristic on
// solid-angle pdfs (the light's pdf times its selection probability against
// the BSDF's mixture pdf). Point, spot and sun lights are NEE only (weight
// 1); a constant environment is BSDF only (a uniform-sphere NEE would only
// add variance to what cosine sampling already does well).
//
// Surfaces. ng is turned to the side the ray came from; the shading normal
// is turned to ng's side and replaced by ng where wo is below it. NEE skips
// lights below the geometric surface, and a BSDF sample that the shading
// normal sends below ng ends the path: both would leak light through the
// surface (the energy of the rejected samples is lost, a small darkening at
// grazing angles on coarse smooth-shaded meshes, never black pixels). There
// is no transmission, so every ray leaves on the ng side.
//
// Epsilons. Secondary and shadow rays start at p + ng * eps with tmin = 0,
// where eps is the tracer's tolerance at the hit (floored at 1e-7 of the
// scene size, the float resolution of positions there); shadow rays stop at
// dist * (1 - 1e-4) - eps, so they neither hit the surface they leave nor the
// emitter they aim at. Rays carry the pixel cone: width + spread * t at each
// hit, the spread unchanged (no curvature term).
//
// Visibility. Camera rays carry SDF_PRIM_HIDDEN_CAMERA and shadow rays
// SDF_PRIM_NO_SHADOW in Ray::skip_flags (only when some prim has the flag:
// kd.visibility_flags), and the tracer passes through prims with that flag;
// bounce rays see every prim. A camera ray that hits a SDF_PRIM_HOLDOUT prim
// ends there with radiance 0 and alpha 0 (its primary passes are written);
// bounce rays shade holdout prims as any other.
//
// Emission is two-sided for prims (prim_emission is radiance on both faces,
// glTF materials being usually double-sided for lights) and one-sided for area
// lights. Radiance is returned as computed, NaN and Inf included: the render
// loop counts and discards such samples (zeroing them here hid NaN-producing
// code from every test). The emission pass is forced finite (no loop checks it).
#pragma once
#include "bsdf.h"
#include "camera.h"
#include "kernel_data.h"
#include "lights.h"
#include "math.h"
#include "primitive.h"
#include "sampling.h"
#include "surface_hit.h"
#include "surface_shade.h"

#define SDF_RR_START_BOUNCE 3
#define SDF_RR_MAX_SURVIVAL 0.95f
// Random dimensions: 2 for the pixel jitter, then a fixed block per vertex.
// The lens's 2 sit far beyond the last vertex's block (64 bounces use dims
// below 600), so a thin lens leaves every other dimension's numbers as they are.
#define SDF_RNG_DIM_PIXEL 0u
#define SDF_RNG_DIM_VERTEX 2u
#define SDF_RNG_DIMS_PER_VERTEX 8u
#define SDF_RNG_DIM_LENS 0x10000u
// Alpha-masked surfaces a ray passes through before the next one counts as
// a hit, whatever its alpha (bounds the work on stacks of cut-out cards).
#define SDF_ALPHA_MAX_LAYERS 16

// One sample's radiance and its primary-hit passes. "none": the camera ray
// hit nothing. Radiance and emission are scaled by the film's exposure.
struct PathSample {
  float3 radiance;        // this sample's estimate of the pixel's radiance
  float alpha;            // 1 where the camera ray hit a surface, 0 where it saw the background or a holdout
  float depth;            // ray distance of the primary hit, +inf for none
  float3 normal;          // geometric normal of the primary hit, facing the camera; 0 for none
  float3 albedo;          // base colour of the primary hit; 0 for none
  int32_t prim;           // primitive index of the primary hit, -1 for none
  float3 position;        // world position of the primary hit; 0 for none
  float3 shading_normal;  // world shading normal there (the denoiser's normal), facing the camera; 0 for none
  float3 emission;        // emitted radiance the camera ray sees directly (prims, area lights; not the environment)
  int32_t object_index;   // the host's pass index of the hit prim's object; 0 for none
  int32_t material_index; // the host's pass index of its material; 0 for none
  float mist;             // film_mist of the camera distance of the hit; 1 for none
};

SDF_DEVICE bool is_finite3(float3 v) {
  // fabsf(NaN) <= x is false, so this catches NaN and both infinities.
  return fabsf(v.x) <= SDF_FLT_MAX && fabsf(v.y) <= SDF_FLT_MAX && fabsf(v.z) <= SDF_FLT_MAX;
}

// Emission of the area lights whose front faces the ray crosses before
// t_end, MIS-weighted against NEE unless this is a camera ray (bsdf_pdf <= 0).
SDF_DEVICE float3 area_lights_along(const SDF_GLOBAL KernelData& kd, Ray ray, float t_end, float bsdf_pdf,
                                    float p_select) {
  float3 sum = make_f3(0.0f);
  for (uint32_t i = 0u; i < kd.light_count; ++i) {
    const SDF_GLOBAL KernelLight& l = kd.lights[i];
    float t, cos_l;
    if (!area_light_intersect(l, ray, t_end, t, cos_l)) continue;
    float w = bsdf_pdf > 0.0f ? power_heuristic(bsdf_pdf, p_select * area_light_pdf(l, t, cos_l)) : 1.0f;
    sum += light_emission(l) * (area_light_spread(l, cos_l) * w);
  }
  return sum;
}

// Where a ray goes on from past a hole at `hit`: just beyond it.
SDF_DEVICE float past_hole_tmin(const SDF_GLOBAL KernelData& kd, SurfaceHit hit) {
  return hit.t + fmaxf(hit.eps, 1e-7f * kd.scene_scale);
}

// The next hit past alpha-masked holes (surface_shade.h hit_alpha_culled):
// the ray goes on from just beyond each hole, the same origin and cone.
template <class Tracer>
SDF_DEVICE bool intersect_past_holes(const SDF_GLOBAL KernelData& kd, const SDF_PRIVATE Tracer& tracer,
                                     SDF_PRIVATE Ray& ray, SDF_PRIVATE SurfaceHit& hit) {
  bool found = tracer.intersect(ray, hit);
  for (int k = 0; found && k < SDF_ALPHA_MAX_LAYERS && hit_alpha_culled(kd, hit, ray); ++k) {
    ray.tmin = past_hole_tmin(kd, hit);
    found = tracer.intersect(ray, hit);
  }
  return found;
}

// Whether the shadow ray is blocked; with alpha-masked materials, by a
// surface that is not a hole there.
template <class Tracer>
SDF_DEVICE bool shadow_blocked(const SDF_GLOBAL KernelData& kd, const SDF_PRIVATE Tracer& tracer, Ray shadow) {
  if (kd.alpha_masked == 0u || kd.texture_mode != SDF_TEXTURE_MODE_HIT) return tracer.occluded(shadow);
  for (int k = 0; k < SDF_ALPHA_MAX_LAYERS; ++k) {
    SurfaceHit h = make_surface_hit();
    if (!tracer.intersect(shadow, h)) return false;
    if (!hit_alpha_culled(kd, h, shadow)) return true;  // broken hits (bad index) block too
    shadow.tmin = past_hole_tmin(kd, h);
  }
  return true;
}

// NEE from p: picks one source uniformly (kernel_data.h), samples it, traces
// the shadow ray and returns its MIS-weighted contribution (not yet times the
// path throughput).
template <class Tracer>
SDF_DEVICE float3 sample_direct(const SDF_GLOBAL KernelData& kd, const SDF_PRIVATE Tracer& tracer,
                                const SDF_PRIVATE BsdfParams& bp, float3 p, float3 ng, float3 ns, float3 wo,
                                float eps, Ray cone, SDF_PRIVATE RngState& rng) {
  float u_select = rng_next_float(rng);
  float u_emitter = rng_next_float(rng);
  float2 u = rng_next_float2(rng);
  uint32_t n = nee_source_count(kd);
  if (n == 0u) return make_f3(0.0f);
  uint32_t k = uint32_t(u_select * float(n));
  k = k < n - 1u ? k : n - 1u;
  bool has_emitters = kd.emitters.count > 0u && kd.emitters.total_weight > 0.0f;
  LightSample ls;
  ls.prim = SDF_NO_EMITTER;
  bool ok;
  if (k < kd.light_count) {
    ok = light_sample(kd.lights[k], p, u, ls);
  } else if (has_emitters && k == kd.light_count) {
    ok = emitter_sample(kd.emitters, kd.prims, p, u_emitter, u, ls);
    // Hit mode: the emission a BSDF ray would see there (its texture at the
    // point), not the centroid's the pdf is built from; else NEE is biased.
    if (ok && kd.texture_mode == SDF_TEXTURE_MODE_HIT && kd.material_count > 0u) {
      BaseWeights w;
      w.w0 = ls.bary[0];
      w.w1 = ls.bary[1];
      w.w2 = ls.bary[2];
      ls.weight = emission_at(kd, ls.prim, w, cone.cone_width + cone.cone_spread * ls.dist) / ls.pdf;
    }
  } else {
    ok = env_sample(kd.env, u, ls);
  }
  if (!ok || !(dot(ls.wi, ng) > 0.0f)) return make_f3(0.0f);
  float3 f = bsdf_eval(bp, ns, wo, ls.wi);
  if (!(max_component(f) > 0.0f)) return make_f3(0.0f);
  float tmax = ls.dist < SDF_FLT_MAX ? ls.dist * (1.0f - 1e-4f) - eps : SDF_FLT_MAX;
  if (!(tmax > 0.0f)) return make_f3(0.0f);
  Ray shadow = make_ray(p + ng * eps, ls.wi, 0.0f, tmax);
  shadow.skip_flags = kd.visibility_flags & SDF_PRIM_NO_SHADOW;
  shadow.cone_width = cone.cone_width;
  shadow.cone_spread = cone.cone_spread;
  if (shadow_blocked(kd, tracer, shadow)) return make_f3(0.0f);
  float p_select = 1.0f / float(n);
  float w = ls.nee_only ? 1.0f : power_heuristic(p_select * ls.pdf, bsdf_pdf(bp, ns, wo, ls.wi));
  return f * ls.weight * (w / p_select);
}

// The primary hit's position, shading normal, index and mist passes.
SDF_DEVICE void write_primary_passes(const SDF_GLOBAL KernelData& kd, float3 p, float3 ns, uint32_t prim,
                                     SDF_PRIVATE PathSample& out) {
  out.position = p;
  out.shading_normal = ns;
  if (kd.pass_indices != 0) {
    out.object_index = kd.pass_indices[2u * prim];
    out.material_index = kd.pass_indices[2u * prim + 1u];
  }
  // Blender's mist distance: along the view axis for an orthographic camera,
  // from the camera's centre otherwise (not from the lens point of a thin lens).
  float3 to = p - cam_position(kd.camera);
  float d = kd.camera.projection == SDF_CAMERA_ORTHOGRAPHIC ? dot(to, cam_forward(kd.camera)) : length(to);
  out.mist = film_mist(kd.film, d);
}

template <class Tracer>
SDF_DEVICE PathSample integrate_sample(const SDF_GLOBAL KernelData& kd, const SDF_PRIVATE Tracer& tracer,
                                       int px, int py, int sample_index) {
  PathSample out;
  out.radiance = make_f3(0.0f);
  out.alpha = 0.0f;
  out.depth = SDF_INF;
  out.normal = make_f3(0.0f);
  out.albedo = make_f3(0.0f);
  out.prim = -1;
  out.position = make_f3(0.0f);
  out.shading_normal = make_f3(0.0f);
  out.emission = make_f3(0.0f);
  out.object_index = 0;
  out.material_index = 0;
  out.mist = 1.0f;

  RngState rng = rng_init(uint32_t(py) * uint32_t(kd.width) + uint32_t(px), uint32_t(sample_index), kd.seed);
  rng_seek(rng, SDF_RNG_DIM_PIXEL);
  float2 jitter = film_filter_jitter(kd.film, rng_next_float2(rng));
  float2 lens = make_f2(0.5f, 0.5f);
  if (kd.camera.aperture_radius > 0.0f) {
    rng_seek(rng, SDF_RNG_DIM_LENS);
    lens = rng_next_float2(rng);
  }
  Ray ray = camera_generate_ray(kd.camera, px, py, kd.width, kd.height, jitter, lens);
  ray.skip_flags = kd.visibility_flags & SDF_PRIM_HIDDEN_CAMERA;
  float exposure = film_exposure_scale(kd.film);

  float3 radiance = make_f3(0.0f);
  float3 beta = make_f3(1.0f);  // path throughput
  float prev_pdf = 0.0f;        // solid-angle pdf of the BSDF sample that made `ray`; 0 for the camera ray
  float p_select = nee_select_probability(kd);
  float eps_floor = 1e-7f * kd.scene_scale;

  for (int32_t s = 0;; ++s) {
    SurfaceHit hit = make_surface_hit();
    bool found = intersect_past_holes(kd, tracer, ray, hit);
    if (found && (!(hit.t >= 0.0f && hit.t <= SDF_FLT_MAX) || hit.prim >= kd.prim_count))
      break;  // a broken hit (NaN distance, bad index): end the path rather than read garbage
    float t_end = found ? hit.t : ray.tmax;
    if (kd.light_count > 0u) {
      float3 seen = area_lights_along(kd, ray, t_end, prev_pdf, p_select);
      radiance += beta * seen;
      if (s == 0) out.emission = seen;
    }

    if (!found) {
      if (s == 0 && kd.film.transparent != 0) break;  // the film shows no background
      float w = prev_pdf > 0.0f ? power_heuristic(prev_pdf, p_select * env_pdf(kd.env, ray.dir)) : 1.0f;
      radiance += beta * env_eval(kd.env, ray.dir) * w;
      break;
    }

    const SDF_GLOBAL PackedPrimitive& prim = kd.prims[hit.prim];
    float3 p = ray_at(ray, hit.t);
    float3 wo = -ray.dir;
    float3 ng = dot(hit.ng, wo) < 0.0f ? -hit.ng : hit.ng;
    float3 ns = tracer.shading_normal(hit, p);
    // Centroid mode: the prim's packed colours; hit mode: the material's
    // textures at the hit, filtered by the cone's width there, and its normal map.
    float3 base_color = prim_base_color(prim);
    float roughness = prim_roughness(prim), metallic = prim_metallic(prim);
    float3 le = prim_emission(prim);
    if (kd.texture_mode == SDF_TEXTURE_MODE_HIT) {
      HitShading sh = shade_hit(kd, hit, ray.cone_width + ray.cone_spread * hit.t, ns);
      base_color = sh.base_color;
      roughness = sh.roughness;
      metallic = sh.metallic;
      le = sh.emission;
      ns = sh.ns;
    }
    if (dot(ns, ng) < 0.0f) ns = -ns;
    if (!(dot(ns, wo) > 0.0f) || !(fabsf(dot(ns, ns) - 1.0f) < 1e-2f)) ns = ng;
    BsdfParams bp = make_bsdf_params(base_color, roughness, metallic);

    if (s == 0) {
      out.alpha = 1.0f;
      out.depth = hit.t;
      out.normal = ng;
      out.albedo = bp.base_color;
      out.prim = int32_t(hit.prim);
      write_primary_passes(kd, p, ns, hit.prim, out);
      if ((prim.flags & kd.visibility_flags & SDF_PRIM_HOLDOUT) != 0u) {
        // A hole in the film: nothing of this path reaches the pixel.
        out.alpha = 0.0f;
        out.emission = make_f3(0.0f);
        radiance = make_f3(0.0f);
        break;
      }
      out.emission += le;
    }

    if (max_component(le) > 0.0f) {
      float w = prev_pdf > 0.0f
                    ? power_heuristic(prev_pdf, p_select * emitter_pdf(kd.emitters, prim, hit.t, ray.dir))
                    : 1.0f;
      radiance += beta * le * w;
    }
    if (s >= kd.bounces) break;

    rng_seek(rng, SDF_RNG_DIM_VERTEX + uint32_t(s) * SDF_RNG_DIMS_PER_VERTEX);
    // ray_offset_scale <= 0 (a zero-initialised KernelData) means 1; < 1 only in the acne test.
    float eps = fmaxf(hit.eps, eps_floor) * (kd.ray_offset_scale > 0.0f ? kd.ray_offset_scale : 1.0f);
    Ray cone = ray;  // the cone as it leaves this vertex
    cone.cone_width = ray.cone_width + ray.cone_spread * hit.t;

    radiance += beta * sample_direct(kd, tracer, bp, p, ng, ns, wo, eps, cone, rng);

    float2 u = rng_next_float2(rng);
    float u_lobe = rng_next_float(rng);
    float u_rr = rng_next_float(rng);
    float3 wi;
    float pdf;
    float3 w = bsdf_sample(bp, ns, wo, u, u_lobe, wi, pdf);
    if (!(max_component(w) > 0.0f) || !(pdf > 0.0f) || !(dot(wi, ng) > 0.0f)) break;
    beta *= w;
    if (s >= SDF_RR_START_BOUNCE) {
      float q = fminf(max_component(beta), SDF_RR_MAX_SURVIVAL);
      if (!(u_rr < q)) break;
      beta = beta / q;
    }
    prev_pdf = pdf;
    ray = make_ray(p + ng * eps, wi, 0.0f, SDF_FLT_MAX);
    ray.cone_width = cone.cone_width;
    ray.cone_spread = cone.cone_spread;
  }

  out.radiance = radiance * exposure;
  out.emission = is_finite3(out.emission) ? out.emission * exposure : make_f3(0.0f);
  return out;
}
