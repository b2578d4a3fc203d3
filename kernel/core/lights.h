// Light sources as the kernel sees them, with their sampling routines for
// next-event estimation and, for the ones a BSDF ray can also reach, the
// pdf that multiple importance sampling compares against.
//
//   kind           units of `emission`               sampled as                 BSDF rays see it
//   point          radiant intensity I [W/sr]        the sphere's cone (r > 0)  no (NEE only)
//   spot           I on the axis, glTF cone falloff  as point                   no (NEE only)
//   sun            irradiance E [W/m^2] at normal    the sun's cone             no (NEE only)
//   area rect      radiance L [W/(m^2 sr)]           uniform by area            yes (front side)
//   emissive prim  radiance (prim_emission), two-sided; uniform by area from a
//                  CDF over prims weighted by area * luminance   yes
//   environment    radiance: a colour, or an equirectangular map sampled from
//                  marginal/conditional CDFs over luminance * sin(theta)   yes (misses)
//
// A point or spot light with a radius is a sphere of uniform radiance
// L = I / (pi r^2), so its power does not change with the radius; the sun
// with angular radius a is a disc of radiance E / (pi sin^2 a). Those are
// sampled exactly by their cones but are not geometry: only NEE finds them.
// Area lights are one-sided (they emit along `direction`) and transparent:
// they add their emission to rays that cross their front face and occlude
// nothing, shadow rays included.
//
// Every sample returns weight = (radiance arriving along wi) / pdf, where pdf
// is the solid-angle density of this light's own strategy (light selection
// is the integrator's business), and `pdf` itself for MIS (0 when NEE-only).
//
// Layout: float arrays instead of float3 (see camera.h) so the structs are
// identical on every backend and copy straight into GPU buffers.
#pragma once
#include "math.h"
#include "primitive.h"
#include "sampling.h"

#define SDF_LIGHT_POINT 0
#define SDF_LIGHT_SPOT 1
#define SDF_LIGHT_SUN 2
#define SDF_LIGHT_AREA 3

struct KernelLight {
  int32_t type;             // SDF_LIGHT_*
  float position[3];        // point, spot: centre; area: rectangle centre
  float direction[3];       // unit, the way the light travels: spot axis, sun, area normal (emitting side)
  float emission[3];        // colour * intensity, units per type (table above)
  float radius;             // point, spot: sphere radius, 0 = a true point
  float cos_inner;          // spot: full intensity inside this cone
  float cos_outer;          // spot: dark outside this cone
  float sun_one_minus_cos;  // sun: 1 - cos(angular radius), 0 = a direction (kept apart: cancels in float)
  float u_axis[3];          // area: half-extent vectors (the rectangle is centre +- u +- v)
  float v_axis[3];
  float area;  // area: 4 |u x v|
  // Area: Blender's spread (a soft-box grid): radiance times
  // max(tan(h) - tan(theta), 0) * spread_norm at angle theta off the normal,
  // h = spread / 2; spread_norm = 1 / (tan h - h) keeps the emitted power.
  // spread_norm 0 (spread pi, the default) is the plain Lambertian emitter.
  float spread_tan_half;
  float spread_norm;
};

// The spread's factor for light leaving an area light at emitter cosine cos_l.
SDF_DEVICE float area_light_spread(const SDF_GLOBAL KernelLight& l, float cos_l) {
  if (!(l.spread_norm > 0.0f)) return 1.0f;
  float tan_a = sqrtf(fmaxf(0.0f, 1.0f - cos_l * cos_l)) / fmaxf(cos_l, 1e-30f);
  return fmaxf((l.spread_tan_half - tan_a) * l.spread_norm, 0.0f);
}

struct LightSample {
  float3 wi;      // unit, from the shading point towards the light
  float dist;     // distance to the sampled point, SDF_FLT_MAX for the sun and the environment
  float3 weight;  // radiance along wi / pdf
  float pdf;      // solid-angle pdf of wi under this light's strategy; 0 for NEE-only lights
  bool nee_only;  // true: no BSDF ray can find this light, the MIS weight is 1
  // An emissive prim's sample: the prim and the point's weights of its
  // vertices 0, 1, 2 (for textures read there); prim = SDF_NO_EMITTER else.
  uint32_t prim;
  float bary[3];
};
#define SDF_NO_EMITTER 0xffffffffu

SDF_DEVICE float3 light_emission(const SDF_GLOBAL KernelLight& l) { return f3_load(l.emission); }

// glTF KHR_lights_punctual spot falloff: a linear ramp in cos between the two
// cones, squared (smooth at the outer edge).
SDF_DEVICE float spot_attenuation(const SDF_GLOBAL KernelLight& l, float3 light_to_point) {
  float cd = dot(f3_load(l.direction), light_to_point);
  float scale = 1.0f / fmaxf(l.cos_inner - l.cos_outer, 1e-3f);
  float a = saturate((cd - l.cos_outer) * scale);
  return a * a;
}

// Point and spot: a true point (r = 0) or the cone of directions a sphere
// subtends. Inside the sphere it falls back to the centre, at distance >= r.
SDF_DEVICE bool sample_point_light(const SDF_GLOBAL KernelLight& l, float3 p, float2 u,
                                   SDF_PRIVATE LightSample& ls) {
  float3 c = f3_load(l.position);
  float3 to = c - p;
  float d2 = dot(to, to);
  if (!(d2 > 1e-30f)) return false;
  float d = sqrtf(d2);
  float3 axis = to / d;
  float3 intensity = light_emission(l);
  if (l.type == SDF_LIGHT_SPOT) intensity *= spot_attenuation(l, -axis);
  ls.nee_only = true;
  ls.pdf = 0.0f;
  float r = l.radius;
  if (r > 0.0f && d > r * 1.0001f) {
    float sin2 = (r * r) / d2;
    float cos_max = sqrtf(fmaxf(0.0f, 1.0f - sin2));
    float omc = sin2 / (1.0f + cos_max);  // 1 - cos_max without cancellation
    float3 local = sample_uniform_cone(u, omc);
    ls.wi = normalize(to_world(local, axis));
    // Distance to the sphere's near side along wi.
    float b = d * local.z;
    float disc = fmaxf(0.0f, r * r - d2 * (1.0f - local.z * local.z));
    ls.dist = fmaxf(b - sqrtf(disc), 0.0f);
    // Radiance I / (pi r^2) over a cone of solid angle 2 pi omc: weight = L * 2 pi omc.
    ls.weight = intensity * (2.0f * omc / (r * r));
    return true;
  }
  ls.wi = axis;
  ls.dist = d;
  ls.weight = intensity / fmaxf(d2, r * r);
  return true;
}

SDF_DEVICE bool sample_sun_light(const SDF_GLOBAL KernelLight& l, float2 u, SDF_PRIVATE LightSample& ls) {
  float3 to_sun = -f3_load(l.direction);
  float omc = l.sun_one_minus_cos;
  ls.nee_only = true;
  ls.pdf = 0.0f;
  ls.dist = SDF_FLT_MAX;
  if (omc > 0.0f) {
    ls.wi = normalize(to_world(sample_uniform_cone(u, omc), to_sun));
    // L = E / (pi sin^2 a), weight = L * 2 pi (1 - cos a) = 2 E / (1 + cos a) = 2 E / (2 - omc).
    ls.weight = light_emission(l) * (2.0f / (2.0f - omc));
  } else {
    ls.wi = to_sun;
    ls.weight = light_emission(l);
  }
  return true;
}

// Area rectangle: uniform by area, converted to solid angle.
SDF_DEVICE bool sample_area_light(const SDF_GLOBAL KernelLight& l, float3 p, float2 u,
                                  SDF_PRIVATE LightSample& ls) {
  float3 q =
      f3_load(l.position) + f3_load(l.u_axis) * (2.0f * u.x - 1.0f) + f3_load(l.v_axis) * (2.0f * u.y - 1.0f);
  float3 to = q - p;
  float d2 = dot(to, to);
  if (!(d2 > 1e-30f) || !(l.area > 0.0f)) return false;
  float d = sqrtf(d2);
  ls.wi = to / d;
  float cos_l = -dot(ls.wi, f3_load(l.direction));
  if (!(cos_l > 1e-7f)) return false;  // behind the emitting side
  ls.dist = d;
  ls.pdf = d2 / (l.area * cos_l);
  ls.weight = l.spread_norm > 0.0f ? light_emission(l) * (area_light_spread(l, cos_l) / ls.pdf)
                                   : light_emission(l) / ls.pdf;
  ls.nee_only = false;
  return true;
}

// One light of the KernelLight array. False: nothing reaches p from it.
SDF_DEVICE bool light_sample(const SDF_GLOBAL KernelLight& l, float3 p, float2 u,
                             SDF_PRIVATE LightSample& ls) {
  if (l.type == SDF_LIGHT_SUN) return sample_sun_light(l, u, ls);
  if (l.type == SDF_LIGHT_AREA) return sample_area_light(l, p, u, ls);
  return sample_point_light(l, p, u, ls);
}

// A ray against an area light's front face, for BSDF and camera rays.
// Returns true with the distance and the emitter's cosine if it crosses the
// rectangle inside (ray.tmin, tmax). Parallelograms work too (dual basis).
SDF_DEVICE bool area_light_intersect(const SDF_GLOBAL KernelLight& l, Ray ray, float tmax,
                                     SDF_PRIVATE float& t, SDF_PRIVATE float& cos_l) {
  if (l.type != SDF_LIGHT_AREA) return false;
  float3 n = f3_load(l.direction);
  float denom = dot(ray.dir, n);
  if (!(denom < -1e-7f)) return false;  // parallel, or arriving from behind
  float3 c = f3_load(l.position);
  float th = dot(c - ray.origin, n) / denom;
  if (!(th > ray.tmin && th < tmax)) return false;
  float3 d = ray.origin + ray.dir * th - c;
  float3 U = f3_load(l.u_axis), V = f3_load(l.v_axis);
  float uu = dot(U, U), vv = dot(V, V), uv = dot(U, V);
  float det = uu * vv - uv * uv;
  if (!(det > 0.0f)) return false;
  float du = dot(d, U), dv = dot(d, V);
  float a = (du * vv - dv * uv) / det, b = (dv * uu - du * uv) / det;
  if (!(fabsf(a) <= 1.0f && fabsf(b) <= 1.0f)) return false;
  t = th;
  cos_l = -denom;
  return true;
}

// Solid-angle pdf of sample_area_light for a point at distance t whose
// emitter cosine is cos_l.
SDF_DEVICE float area_light_pdf(const SDF_GLOBAL KernelLight& l, float t, float cos_l) {
  return (l.area > 0.0f && cos_l > 0.0f) ? (t * t) / (l.area * cos_l) : 0.0f;
}

// --- emissive primitives ---------------------------------------------------------

struct KernelEmitters {
  const SDF_GLOBAL uint32_t* prims;  // indices into KernelData::prims, the prims NEE samples
  const SDF_GLOBAL float* cdf;       // count + 1 entries, cdf[0] = 0, cdf[count] = 1
  uint32_t count;
  float total_weight;      // sum over the list of emitter_weight()
  uint32_t exclude_flags;  // prims with any of these flags are never in the list (BSDF-only emitters)
};

SDF_DEVICE float triangle_area(float3 a, float3 b, float3 c) { return 0.5f * length(cross(b - a, c - a)); }

// The power proxy the CDF is built from (host) and the pdf uses (device):
// one function, so both sides agree. The pi of Lambertian power and the 2
// of two-sidedness are common to all emitters and drop out.
SDF_DEVICE float emitter_weight(const SDF_GLOBAL PackedPrimitive& prim) {
  return triangle_area(prim_v0(prim), prim_v1(prim), prim_v2(prim)) * luminance(prim_emission(prim));
}

// Whether a hit on this prim could also have been found by emitter_sample.
SDF_DEVICE bool emitter_in_list(const SDF_GLOBAL KernelEmitters& e, const SDF_GLOBAL PackedPrimitive& prim) {
  return e.count > 0u && e.total_weight > 0.0f && (prim.flags & e.exclude_flags) == 0u;
}

// Picks an emitter by power (u_select), a point on it uniformly (u). The
// flat triangle is the emitter: see kernel_data_builder.cpp for why displaced
// prims are excluded from the list.
SDF_DEVICE bool emitter_sample(const SDF_GLOBAL KernelEmitters& e, const SDF_GLOBAL PackedPrimitive* prims,
                               float3 p, float u_select, float2 u, SDF_PRIVATE LightSample& ls) {
  if (e.count == 0u || !(e.total_weight > 0.0f)) return false;
  float unused;
  uint32_t i = sample_cdf(e.cdf, e.count, u_select, unused);
  const SDF_GLOBAL PackedPrimitive& prim = prims[e.prims[i]];
  float3 v0 = prim_v0(prim), v1 = prim_v1(prim), v2 = prim_v2(prim);
  float2 b = sample_uniform_triangle(u);
  float3 q = v0 * b.x + v1 * b.y + v2 * (1.0f - b.x - b.y);
  ls.prim = e.prims[i];
  ls.bary[0] = b.x;
  ls.bary[1] = b.y;
  ls.bary[2] = 1.0f - b.x - b.y;
  float3 to = q - p;
  float d2 = dot(to, to);
  if (!(d2 > 1e-30f)) return false;
  float d = sqrtf(d2);
  ls.wi = to / d;
  float cos_l = fabsf(dot(ls.wi, prim_face_normal(prim)));  // two-sided
  if (!(cos_l > 1e-7f)) return false;
  float3 le = prim_emission(prim);
  // Area density (w_i / W) / A_i = luminance_i / W, to solid angle.
  float pdf_area = luminance(le) / e.total_weight;
  ls.pdf = pdf_area * d2 / cos_l;
  if (!(ls.pdf > 0.0f)) return false;
  ls.weight = le / ls.pdf;
  ls.dist = d;
  ls.nee_only = false;
  return true;
}

// Solid-angle pdf of emitter_sample for a hit on `prim` at distance t seen
// along direction `dir`.
SDF_DEVICE float emitter_pdf(const SDF_GLOBAL KernelEmitters& e, const SDF_GLOBAL PackedPrimitive& prim,
                             float t, float3 dir) {
  if (!emitter_in_list(e, prim)) return 0.0f;
  float cos_l = fabsf(dot(dir, prim_face_normal(prim)));
  if (!(cos_l > 1e-7f)) return 0.0f;
  return luminance(prim_emission(prim)) / e.total_weight * (t * t) / cos_l;
}

// --- environment -------------------------------------------------------------------

// Equirectangular, Y up, in the map's frame (world directions are turned
// into it by KernelEnvironment::rotation first): direction (x, y, z) <-> u = 0.5 + atan2(x, -z) / (2 pi),
// v = acos(y) / pi; v = 0 is the top row (+y, the zenith) and u = 0.5 the
// centre column, looking down -z; u grows towards +x. Texels are looked up
// nearest (piecewise constant, like the sampling density, so the importance
// sampling is exact per texel).
struct KernelEnvironment {
  float color[3];                       // radiance when there is no map
  float strength;                       // multiplies the colour or the map
  const SDF_GLOBAL float* pixels;       // RGB, width * height * 3, top row first; null: the colour
  const SDF_GLOBAL float* marginal;     // height + 1 entries: CDF over rows
  const SDF_GLOBAL float* conditional;  // height * (width + 1): CDF over columns, per row
  int32_t width, height;
  float inv_mean_weight;  // 1 / mean texel weight: pdf in (u, v) = weight * inv_mean_weight
  int32_t sampled;        // 1: NEE samples the map. 0 (constant colour, black map): BSDF rays only
  // World to map directions, row-major 3x3 rotation (d_map = R d_world), so
  // a map of any convention (Blender's Z-up one, a turned sky) can be used.
  float rotation[9];
  int32_t rotated;  // 0: the identity (rotation unread)
};

// World direction to the map's frame, and back (R is orthonormal: R^-1 = R^T).
SDF_DEVICE float3 env_to_map(const SDF_GLOBAL KernelEnvironment& env, float3 d) {
  if (env.rotated == 0) return d;
  const SDF_GLOBAL float* r = env.rotation;
  return make_f3(r[0] * d.x + r[1] * d.y + r[2] * d.z, r[3] * d.x + r[4] * d.y + r[5] * d.z,
                 r[6] * d.x + r[7] * d.y + r[8] * d.z);
}
SDF_DEVICE float3 env_from_map(const SDF_GLOBAL KernelEnvironment& env, float3 d) {
  if (env.rotated == 0) return d;
  const SDF_GLOBAL float* r = env.rotation;
  return make_f3(r[0] * d.x + r[3] * d.y + r[6] * d.z, r[1] * d.x + r[4] * d.y + r[7] * d.z,
                 r[2] * d.x + r[5] * d.y + r[8] * d.z);
}

SDF_DEVICE float2 env_direction_to_uv(float3 d) {
  float u = 0.5f + atan2f(d.x, -d.z) * (0.5f * SDF_INV_PI);
  float v = acosf(clamp(d.y, -1.0f, 1.0f)) * SDF_INV_PI;
  return make_f2(u - floorf(u), v);
}

SDF_DEVICE float3 env_uv_to_direction(float2 uv) {
  float phi = 2.0f * SDF_PI * (uv.x - 0.5f), theta = SDF_PI * uv.y;
  float s = sinf(theta);
  return make_f3(s * sinf(phi), cosf(theta), -s * cosf(phi));
}

SDF_DEVICE int32_t env_texel_index(const SDF_GLOBAL KernelEnvironment& env, float2 uv) {
  int32_t x = int32_t(uv.x * float(env.width)), y = int32_t(uv.y * float(env.height));
  x = x < 0 ? 0 : (x >= env.width ? env.width - 1 : x);
  y = y < 0 ? 0 : (y >= env.height ? env.height - 1 : y);
  return y * env.width + x;
}

// The sampling weight of a texel: luminance times sin(theta) at the row
// centre (the map's area element). The host builds the CDFs from exactly this.
SDF_DEVICE float env_texel_weight(const SDF_GLOBAL float* pixels, int32_t width, int32_t height,
                                  int32_t index) {
  int32_t y = index / width;
  float theta = SDF_PI * (float(y) + 0.5f) / float(height);
  return fmaxf(luminance(f3_load(pixels + 3 * index)), 0.0f) * sinf(theta);
}

SDF_DEVICE float3 env_eval(const SDF_GLOBAL KernelEnvironment& env, float3 dir) {
  if (env.pixels == 0) return f3_load(env.color) * env.strength;
  int32_t i = env_texel_index(env, env_direction_to_uv(env_to_map(env, dir)));
  return f3_load(env.pixels + 3 * i) * env.strength;
}

// Solid-angle density of a direction in texel `index` at polar sine
// sin_theta: pdf_uv / (2 pi^2 sin(theta)), the Jacobian of the equirectangular map.
SDF_DEVICE float env_texel_pdf(const SDF_GLOBAL KernelEnvironment& env, int32_t index, float sin_theta) {
  if (!(sin_theta > 1e-6f)) return 0.0f;  // the poles: a set of measure zero
  float w = env_texel_weight(env.pixels, env.width, env.height, index);
  return w * env.inv_mean_weight / (2.0f * SDF_PI * SDF_PI * sin_theta);
}

// Solid-angle pdf of env_sample, for MIS at BSDF rays that escape.
SDF_DEVICE float env_pdf(const SDF_GLOBAL KernelEnvironment& env, float3 dir) {
  if (env.sampled == 0 || env.pixels == 0) return 0.0f;
  dir = env_to_map(env, dir);
  int32_t i = env_texel_index(env, env_direction_to_uv(dir));
  return env_texel_pdf(env, i,
                       sqrtf(dir.x * dir.x + dir.z * dir.z));  // not sqrt(1 - y^2): cancels near the poles
}

// Picks a texel from the marginal then the conditional CDF and a point in it
// uniformly in (u, v). The pdf and radiance come from the chosen texel, not
// from re-mapping the direction: at a texel edge rounding could otherwise
// land in a black neighbour.
SDF_DEVICE bool env_sample(const SDF_GLOBAL KernelEnvironment& env, float2 u, SDF_PRIVATE LightSample& ls) {
  if (env.sampled == 0 || env.pixels == 0) return false;
  float ry, rx;
  uint32_t y = sample_cdf(env.marginal, uint32_t(env.height), u.y, ry);
  uint32_t x = sample_cdf(env.conditional + y * uint32_t(env.width + 1), uint32_t(env.width), u.x, rx);
  float2 uv = make_f2((float(x) + rx) / float(env.width), (float(y) + ry) / float(env.height));
  ls.wi = env_from_map(env, env_uv_to_direction(uv));
  int32_t index = int32_t(y) * env.width + int32_t(x);
  ls.pdf = env_texel_pdf(env, index, sinf(SDF_PI * uv.y));
  if (!(ls.pdf > 0.0f)) return false;
  ls.weight = f3_load(env.pixels + 3 * index) * (env.strength / ls.pdf);
  ls.dist = SDF_FLT_MAX;
  ls.nee_only = false;
  return true;
}
