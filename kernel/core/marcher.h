// Sphere tracing of one primitive's field along a ray interval. Steps are
// F / L with L = 1 + Lip(h) (never past a zero), at least the footprint
// tolerance (so grazing rays terminate), and every hit is a bracketed sign
// change refined by bisection: the hit lies on the exact surface, never on
// a near miss.
#pragma once
#include "field.h"

struct MarchSettings {
  float lipschitz;      // L = 1 + Lip(h)
  float abs_eps;        // smallest step and root precision (world units)
  float cone_fraction;  // tolerance = cone_fraction * ray footprint width
  float relax;          // over-relaxation factor omega in [1, 2) (Keinert et al. 2014); 1 = plain
  int max_steps;
};

struct MarchResult {
  float t;      // on the outer side of the root (F >= 0 there for rays that start outside)
  float t_err;  // width of the final bracket
  int steps;    // field evaluations
  bool hit;
};

SDF_DEVICE float march_tolerance(Ray ray, const MarchSettings& ms, float t) {
  return fmaxf(ms.abs_eps, ms.cone_fraction * (ray.cone_width + ray.cone_spread * t));
}

// Refines a root bracketed by [ta, tb] where s * F(ta) >= 0 > s * F(tb).
SDF_DEVICE void march_refine(int de_kind, const SDF_GLOBAL PackedPrimitive& prim, const DisplacementParams& d,
                             Ray ray, float s, float ta, float fa, float tb, float fb, float precision,
                             SDF_PRIVATE MarchResult& result) {
  for (int i = 0; i < 40 && tb - ta > precision; ++i) {
    // Regula falsi guarded towards the middle, so each step shrinks the bracket.
    float w = fa / (fa - fb);
    w = clamp(w, 0.1f, 0.9f);
    float tm = ta + (tb - ta) * w;
    float fm = field_eval(de_kind, prim, d, ray_at(ray, tm));
    result.steps++;
    if (s * fm >= 0.0f) {
      ta = tm;
      fa = fm;
    } else {
      tb = tm;
      fb = fm;
    }
  }
  result.t = ta;
  result.t_err = tb - ta;
  result.hit = true;
}

// Golden-section search for the minimum of s * F on [ta, tb]. A negative
// minimum brackets a root (refined); one within abs_eps of zero is a touch
// of a zero-thickness sheet, reported as a hit there.
SDF_DEVICE bool march_find_dip(int de_kind, const SDF_GLOBAL PackedPrimitive& prim, const DisplacementParams& d,
                               Ray ray, float s, float ta, float tb, const MarchSettings& ms,
                               SDF_PRIVATE MarchResult& result) {
  const float g = 0.381966f;
  float fa = field_eval(de_kind, prim, d, ray_at(ray, ta));
  float x1 = ta + g * (tb - ta), x2 = tb - g * (tb - ta);
  float f1 = s * field_eval(de_kind, prim, d, ray_at(ray, x1));
  float f2 = s * field_eval(de_kind, prim, d, ray_at(ray, x2));
  result.steps += 3;
  for (int i = 0; i < 24 && tb - ta > ms.abs_eps; ++i) {
    float fmin = fminf(f1, f2);
    if (fmin < 0.0f) {
      float tm = f1 < f2 ? x1 : x2;
      march_refine(de_kind, prim, d, ray, s, ta, fa, tm, s * fmin, ms.abs_eps, result);
      return true;
    }
    if (f1 < f2) {
      tb = x2;
      x2 = x1;
      f2 = f1;
      x1 = ta + g * (tb - ta);
      f1 = s * field_eval(de_kind, prim, d, ray_at(ray, x1));
    } else {
      fa = s * f1;
      ta = x1;
      x1 = x2;
      f1 = f2;
      x2 = tb - g * (tb - ta);
      f2 = s * field_eval(de_kind, prim, d, ray_at(ray, x2));
    }
    result.steps++;
  }
  float fmin = fminf(f1, f2);
  // A touch: only at float precision (bare sheets; deeper dips are roots).
  if (fmin < 0.0f || fmin <= 0.01f * ms.abs_eps) {
    result.t = f1 < f2 ? x1 : x2;
    result.t_err = tb - ta;
    result.hit = true;
    return true;
  }
  return false;
}

// First zero of F_i in [t0, t1]. The caller clips [t0, t1] to the region
// that holds the primitive's zero set and to the ray's current closest hit.
SDF_DEVICE MarchResult march_primitive(int de_kind, const SDF_GLOBAL PackedPrimitive& prim,
                                       const DisplacementParams& d, Ray ray, float t0, float t1,
                                       const MarchSettings& ms) {
  MarchResult result;
  result.t = t1;
  result.t_err = 0.0f;
  result.steps = 1;
  result.hit = false;
  float t = t0;
  float f = field_eval(de_kind, prim, d, ray_at(ray, t));
  if (f == 0.0f) {
    result.t = t;
    result.hit = true;
    return result;
  }
  // A ray that starts inside the solid (F < 0) looks for the way out.
  float s = f < 0.0f ? -1.0f : 1.0f;
  float inv_l = 1.0f / ms.lipschitz;
  float omega = ms.relax;
  float t_prev = t, f_prev = f, radius_prev = s * f * inv_l;
  float t_prev2 = t;
  while (result.steps < ms.max_steps) {
    float radius = s * f * inv_l;  // no zero closer than this (Lipschitz bound)
    // Over-relaxation is kept only while consecutive safe spheres overlap;
    // otherwise step back and go on unrelaxed, so no zero can be skipped.
    if (omega > 1.0f && t > t_prev && radius_prev + radius < t - t_prev) {
      t = t_prev;
      f = f_prev;
      radius = radius_prev;
      omega = 1.0f;
    }
    if (t >= t1) return result;
    // A ray that grazes the surface crawls at steps ~ F / L. After a while
    // the smallest step doubles every 32 steps: a sign change is still
    // bracketed and a thin sliver still caught by the dip search below.
    float tol = march_tolerance(ray, ms, t);
    if (result.steps > 384) tol *= exp2f(float(result.steps - 384) * (1.0f / 32.0f));
    bool min_step = radius * omega < tol;
    float step = min_step ? tol : radius * omega;
    t_prev2 = t_prev;
    t_prev = t;
    f_prev = f;
    radius_prev = radius;
    t = fminf(t + step, t1);
    f = field_eval(de_kind, prim, d, ray_at(ray, t));
    result.steps++;
    if (s * f < 0.0f) {
      if (omega > 1.0f) {
        // A relaxed step may have passed more than one zero: redo it plainly.
        t = t_prev;
        f = f_prev;
        omega = 1.0f;
        continue;
      }
      march_refine(de_kind, prim, d, ray, s, t_prev, f_prev, t, f, ms.abs_eps, result);
      return result;
    }
    // A minimum step can pass over a sliver of the solid thinner than the
    // step (where the shell pinches, or at the end of the interval): when F
    // rises after a minimum step, or the interval ends, look for the minimum
    // over the last steps.
    if (min_step && (s * f > s * f_prev || t >= t1)) {
      float ta = t_prev > t_prev2 ? t_prev2 : t_prev;
      if (march_find_dip(de_kind, prim, d, ray, s, ta, t, ms, result)) return result;
    }
  }
  return result;  // step cap: no hit reported
}
